"""A sweep's batches as Ray tasks: the ``mirrorsim_ray`` launcher's work.

Hydra's own Ray launcher (``hydra/launcher=ray``, hydra-ray-launcher) composes every job's config in
the launching process, one after the other, and sends each job as a task of its own with Hydra's
state pickled along: the launching process then caps the rate of the whole cluster, whatever the
number of machines (``benchmarks/ray_scale.py`` measures it). Here, as with the ``mirrorsim``
launcher (:mod:`mirrorsim.application.batch`), the jobs go out in batches of consecutive jobs, each
batch one task that composes its config once where it runs; the launching process only cuts the
batches and waits.

A batch whose worker dies (a machine lost, a process killed) is run again by Ray (the task's
``max_retries``, Ray's default 3): its jobs that had finished are skipped (a complete
``metrics.json``), the unfinished one is run afresh. A batch lost for good ends the command with
one line, once every other batch is done, saying how many jobs are done: the same command runs
what is missing.
"""

from __future__ import annotations

import logging
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from mirrorsim.application import batch, interrupt

log = logging.getLogger(__name__)

#: the object store a local Ray gets unless told otherwise: a batch's arguments and returns
#: are small, and Ray's default (30% of memory) is more than a small machine spares
LOCAL_OBJECT_STORE = 78_643_200
#: Ray's switch for clusters beyond this machine ("0": a local Ray on the loopback address)
LOCAL_ONLY = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"
#: exit status of a sweep that lost batches for good (not bad input: the same command resumes)
EXIT_LOST = 1


def _plain(node: Any) -> dict:
    if isinstance(node, DictConfig):
        return OmegaConf.to_container(node, resolve=True)  # type: ignore[return-value]
    return dict(node or {})


def start(init: dict) -> None:
    """``ray.init(**init)`` (its null values left out) unless Ray is running in this process
    already. A Ray of the command's own (``address: local``, the default) gets a small object
    store and no dashboard unless ``init`` says otherwise, and stays on the loopback address."""
    import ray

    if ray.is_initialized():
        return
    init = {k: v for k, v in init.items() if v is not None}
    if init.get("address") == "local":  # a cluster's own settings are its own
        init.setdefault("object_store_memory", LOCAL_OBJECT_STORE)
        init.setdefault("include_dashboard", False)  # nothing here reads it: ~1 s, 100 MB less
        # nothing outside this machine joins it: on the loopback address (Ray otherwise gives
        # its processes the machine's network address; this switch, named for the systems where
        # it is the default, keeps a Ray to one node)
        os.environ.setdefault(LOCAL_ONLY, "0")
    ray.init(**init)


def _mirrorsim_batch(
    jobs: Sequence[batch.Job],
    hydra_context: Any,
    master_config: DictConfig,
    task_function: Any,
    singleton_state: dict,
    cwd: str,
) -> list[Any]:
    """One batch in a Ray worker, from the launching command's folder (the sweep's relative
    paths mean the same there: on a cluster, a folder every machine sees)."""
    if not os.path.isdir(cwd):
        raise RuntimeError(
            f"the sweep's folder {cwd} is not on this Ray node: run the sweep from a folder "
            "every node of the cluster sees"
        )
    os.chdir(cwd)
    return batch.run_batch(jobs, hydra_context, master_config, task_function, singleton_state)


def launch(launcher: Any, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> list:
    """Hydra's ``Launcher.launch`` for the ``mirrorsim_ray`` launcher: the jobs in batches, about
    ``batches_per_worker`` for each CPU of the cluster, as Ray tasks; their JobReturns in job
    order. Exits the command (:data:`EXIT_LOST`) after the other batches when one is lost."""
    import ray
    from hydra.core.singleton import Singleton
    from hydra.core.utils import configure_log, filter_overrides, setup_globals

    setup_globals()
    config = launcher.config
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    Path(str(config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
    ray_cfg = _plain(launcher.ray_cfg)
    start(_plain(ray_cfg.get("init")))
    remote = {k: v for k, v in _plain(ray_cfg.get("remote")).items() if v is not None}
    per_task = float(remote.get("num_cpus", 1) or 1)
    workers = max(1, int(ray.cluster_resources().get("CPU", 1) // per_task))
    start_s = time.perf_counter()
    jobs = [(initial_job_idx + i, list(o)) for i, o in enumerate(job_overrides)]
    parts = batch.batches(batch.by_seed(jobs), workers, int(launcher.batches_per_worker))
    log.debug(f"mirrorsim_ray launcher: {len(jobs)} jobs in {len(parts)} batches, {workers} CPUs")
    for idx, overrides in jobs:
        log.debug(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
    task = ray.remote(**remote)(_mirrorsim_batch) if remote else ray.remote(_mirrorsim_batch)
    # what every batch shares goes into the object store once, not once per batch
    shared = [
        ray.put(x)
        for x in (
            launcher.hydra_context,
            config,
            launcher.task_function,
            Singleton.get_state(),
            os.getcwd(),
        )
    ]
    pending = {task.remote(part, *shared): i for i, part in enumerate(parts)}
    sent = time.perf_counter() - start_s
    results: list[list[Any] | None] = [None] * len(parts)
    lost: list[BaseException] = []
    waiting = list(pending)
    read = 0.0
    while waiting:
        ready, waiting = ray.wait(waiting, num_returns=1)
        t0 = time.perf_counter()
        for ref in ready:
            try:
                results[pending[ref]] = ray.get(ref)
            except ray.exceptions.RayError as exc:  # its worker died, retries spent
                lost.append(exc)
        read += time.perf_counter() - t0
    # the launching process's own work, what no number of machines shares out
    # (benchmarks/ray_scale.py reads it)
    log.debug(f"mirrorsim_ray launcher: batches sent in {sent:.4f} s, results read in {read:.4f} s")
    if lost:
        _say_lost(lost, sum(len(parts[i]) for i, r in enumerate(results) if r is None))
    return batch.in_job_order(jobs, parts, results)


def _say_lost(lost: list[BaseException], jobs: int) -> None:
    """End the command: the lost batches' cause, the jobs done, and how to finish."""
    # a batch that raised (not one whose worker died) carries the exception it raised
    exc = getattr(lost[0], "cause", None) or lost[0]
    cause = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    what = type(exc).__name__ + (f" ({cause})" if cause else "")
    done = interrupt.sweep_stopped() or "some jobs done"
    print(
        f"mirrorsim: {len(lost)} Ray batch(es) of {jobs} jobs lost: {what}; {done}; "
        "run the same command to finish",
        file=sys.stderr,
        flush=True,
    )
    raise SystemExit(EXIT_LOST)
