"""A sweep's jobs in batches: one Hydra compose per batch, each next job's config set in place.

Hydra's launchers compose every job's config afresh (defaults list, structured configs), deep-copy
it twice more in ``run_job`` and send each job to a worker on its
own, with Hydra's global state pickled along. A sweep's jobs differ only in the values they sweep,
so here a worker gets a *batch* of jobs (a seed's together: :func:`by_seed`), composes the first as
Hydra does, and moves that one config from job to job by setting the values that differ
(:class:`JobConfig`): the config Hydra would compose for the job, node for node
(``tests/test_batch.py`` checks it), without a compose. A job whose overrides differ in anything but
plain values (:func:`mirrorsim.application.plain_values.sets_plain_value`, the rule the command's
checks use too) is composed in full. Each job
then gets what Hydra's ``run_job`` gives it (:func:`run_one`): its folder, its ``.hydra/`` record
(``config.yaml``, ``hydra.yaml``, ``overrides.yaml``: the same bytes), its log file, the callbacks,
the environment; the task gets the config without its ``hydra`` node, read-only (the next job's
values go into the same object). The JobReturns carry the status, the return value and the
overrides, not the configs (no launcher or sweeper of a mirrorsim sweep reads them).

Used by the ``mirrorsim`` launcher (``hydra/launcher=mirrorsim``, the paper's experiments' own:
``hydra_plugins/mirrorsim_launcher``).
"""

from __future__ import annotations

import copy
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from mirrorsim.application import freed_memory, hydra_internals, plain_values

log = logging.getLogger(__name__)

#: A job: its index in the sweep and its overrides.
Job = tuple[int, list[str]]


def _parse(overrides: Sequence[str]) -> list[Any]:
    from hydra.core.override_parser.overrides_parser import OverridesParser

    return OverridesParser.create().parse_overrides(list(overrides))


def _plain_change(old: Any, new: Any, cfg: DictConfig) -> bool:
    """Whether override ``new`` differs from ``old`` only in a plain value: the same key, and
    :func:`mirrorsim.application.plain_values.sets_plain_value` (the rule the command's checks use
    too)."""
    if (new.key_or_group, new.type, new.package) != (old.key_or_group, old.type, old.package):
        return False
    return plain_values.sets_plain_value(new, cfg, set(cfg.hydra.runtime.choices))


class JobConfig:
    """One composed sweep config, moved from job to job in place.

    Args:
        hydra_context, master_config: the launcher's.
        overrides: the job to compose in full (Hydra's ``load_sweep_config``).
    """

    def __init__(self, hydra_context: Any, master_config: DictConfig, overrides: Sequence[str]):
        from hydra.core.hydra_config import HydraConfig

        self.master = master_config
        self.cfg = hydra_context.config_loader.load_sweep_config(master_config, list(overrides))
        self.overrides = list(overrides)
        self.parsed = _parse(overrides)
        # the task's view: the same values, no hydra node (made once; a job's changes go into
        # both), read-only so that a task cannot leave a change for the next job
        self.task = copy.deepcopy(self.cfg)  # as run_job makes it (once here, not per job)
        with read_write(self.task), open_dict(self.task):
            del self.task["hydra"]
        OmegaConf.set_readonly(self.task, True)
        HydraConfig.instance().set_config(self.cfg)
        self.hydra = HydraConfig.instance().cfg  # Hydra's own copy of the node, {"hydra": ...}
        self._hydra_text: dict[str, str] = {}

    def move_to(self, overrides: Sequence[str]) -> bool:
        """Make this the config of the job ``overrides``; False (and nothing changed) if that
        needs a compose of its own."""
        overrides = list(overrides)
        if overrides == self.overrides:
            return True
        if len(overrides) != len(self.overrides):
            return False
        parsed = _parse(overrides)
        changed = []
        for old, new in zip(self.parsed, parsed, strict=True):
            if old.input_line != new.input_line:
                if not _plain_change(old, new, self.cfg):
                    return False
                changed.append(new)
        with read_write(self.task):
            for override in changed:
                for cfg in (self.cfg, self.task):
                    plain_values.set_value(cfg, override)
        app = [o for o in parsed if not o.is_hydra_override()]
        d = self.cfg.hydra.job.config.override_dirname
        dirname = hydra_internals.overrides_dirname(
            app, exclude_keys=d.exclude_keys, item_sep=d.item_sep, kv_sep=d.kv_sep
        )
        self.set_hydra(("overrides", "task"), [o.input_line for o in app])
        self.set_hydra(("job", "override_dirname"), dirname)
        self.overrides, self.parsed = overrides, parsed
        return True

    def hydra_yaml(self) -> str:
        """``hydra.yaml``'s text for the current job, as ``OmegaConf.to_yaml`` writes it.

        A block mapping's YAML is its entries' YAML one after the other, so the entries no job
        changes (all but ``overrides``, ``job`` and ``runtime``) are dumped once per batch:
        the hydra node is most of the text and most of the time of a job's record.
        """
        hydra = self.hydra.hydra
        plain = lambda node: OmegaConf.to_container(node, resolve=False, enum_to_str=True)  # noqa: E731
        if not self._hydra_text:  # once per batch: every entry
            whole = plain(hydra)
            for key, value in whole.items():
                self._hydra_text[key] = _dump({"hydra": {key: value}})[len("hydra:\n") :]
        parts = []
        for key in hydra:
            if key in self.PER_JOB:  # dicts, each: converted on their own
                parts.append(_dump({"hydra": {key: plain(hydra[key])}})[len("hydra:\n") :])
            else:
                parts.append(self._hydra_text[key])
        return "hydra:\n" + "".join(parts)

    #: the entries of the hydra node that change from job to job
    PER_JOB = ("overrides", "job", "runtime")

    def set_hydra(self, path: tuple[str, ...], value: Any) -> None:
        """Set ``hydra.<path>`` in the config and in Hydra's copy of the node alike."""
        for root in (self.cfg, self.hydra):
            node = root.hydra
            for key in path[:-1]:
                node = node[key]
            with read_write(node), open_dict(node):
                node[path[-1]] = value


def by_seed(jobs: Sequence[Job]) -> list[Job]:
    """``jobs`` ordered by their ``seed`` override (then as given), so a seed's jobs run one after
    another in one batch.

    A seed's first job makes what its other jobs share (the per-seed controls: ``nearest``'s
    search, ``snapshot``, the constants), and Hydra's sweeper orders a ``novelty x seed`` sweep
    novelty first: cut into consecutive batches, two workers then start on the same seeds at once
    and both make their shared results. Jobs without a ``seed`` override keep their order.
    """

    return sorted(jobs, key=lambda job: (_seed(job), job[0]))


def _seed(job: Job) -> int:
    """The job's ``seed`` override, -1 where it has none (or not a whole number)."""
    for override in job[1]:
        key, _, value = override.partition("=")
        if key.lstrip("+~") == "seed":
            try:
                return int(value)
            except ValueError:
                return -1
    return -1


def batches(jobs: Sequence[Job], workers: int, per_worker: int = 4) -> list[list[Job]]:
    """``jobs`` cut into batches, about ``per_worker`` a worker (so a worker that finishes early
    takes another batch while the rest run: none waits long), each a run of consecutive jobs.

    Where the jobs have at least as many seeds as there are batches, a batch ends only where the
    ``seed`` changes: a seed's jobs are then in one batch (:func:`by_seed`), and two batches
    running at once never both make a seed's shared results. Those batches shrink as the sweep
    goes (:func:`_shrinking`), down to one seed each, so the workers finish together. With fewer
    seeds (fig9: 5), whole seeds would make too few batches to keep the workers busy to the end:
    each seed's jobs are cut into equal pieces instead, and the pieces go out a round at a time
    (every seed's first piece, then every seed's second, ...: :func:`_in_rounds`), so the batches
    that start together are on different seeds, and a seed's later pieces find its shared results
    made."""
    if not jobs:
        return []
    count = max(1, workers) * per_worker
    seeds = {_seed(job) for job in jobs}
    if len(seeds - {-1}) >= count:
        return _shrinking(jobs, count)
    return _in_rounds(jobs, math.ceil(count / len(seeds)))


def _in_rounds(jobs: Sequence[Job], pieces: int) -> list[list[Job]]:
    """Each seed's jobs (in their order) cut into ``pieces`` runs of about equal length (fewer
    where the seed has fewer jobs), ordered by round: the first run of every seed (in the seeds'
    order), then the second of every seed, and so on."""
    groups: dict[int, list[Job]] = {}
    for job in jobs:
        groups.setdefault(_seed(job), []).append(job)
    rounds: list[list[list[Job]]] = [[] for _ in range(pieces)]
    for group in groups.values():
        size = math.ceil(len(group) / pieces)
        for r, start in enumerate(range(0, len(group), size)):
            rounds[r].append(group[start : start + size])
    return [part for round_ in rounds for part in round_]


def _shrinking(jobs: Sequence[Job], count: int) -> list[list[Job]]:
    """Whole seeds a batch, each batch ``1 / count`` of the jobs still left (guided scheduling).

    Equal batches of ``1 / count`` each left one worker alone on its last batch while the other
    had none. Shrinking batches end in batches of one seed, and there are only a few more of
    them (a compose each)."""
    out: list[list[Job]] = []
    current: list[Job] = []
    left = len(jobs)
    for i, job in enumerate(jobs):
        if current and _seed(job) != _seed(jobs[i - 1]):
            if len(current) >= math.ceil(left / count):
                out.append(current)
                left -= len(current)
                current = []
        current.append(job)
    out.append(current)
    return out


def run_batch(
    jobs: Sequence[Job],
    hydra_context: Any,
    master_config: DictConfig,
    task_function: Any,
    singleton_state: dict,
) -> list[Any]:
    """Run a batch of jobs in this process (a worker's, or the launcher's); their JobReturns."""
    from hydra.core.singleton import Singleton
    from hydra.core.utils import setup_globals

    setup_globals()
    Singleton.set_state(singleton_state)
    returns = []
    current: JobConfig | None = None
    for idx, overrides in jobs:
        if current is None or not current.move_to(overrides):
            current = JobConfig(hydra_context, master_config, overrides)
        returns.append(run_one(current, idx, hydra_context, task_function))
    return returns


def _dump(container: Any) -> str:
    """``OmegaConf.to_yaml``'s text of a container already made plain (the same bytes)."""
    from omegaconf._utils import get_omega_conf_dumper

    return yaml.dump(
        container,
        default_flow_style=False,
        allow_unicode=True,
        sort_keys=False,
        Dumper=get_omega_conf_dumper(),
    )


def run_one(job: JobConfig, idx: int, hydra_context: Any, task_function: Any) -> Any:
    """Job ``idx`` of ``job``'s config as Hydra's ``run_job`` runs it (no working-folder
    change: mirrorsim's jobs keep ``hydra.job.chdir=false``)."""
    from hydra.core.utils import (
        JobReturn,
        JobRuntime,
        JobStatus,
        _flush_loggers,
        configure_log,
        env_override,
    )

    cfg = job.cfg
    job.set_hydra(("job", "id"), f"{cfg.hydra.job.name}_{idx}")
    job.set_hydra(("job", "num"), idx)
    OmegaConf.copy_cache(from_config=job.master, to_config=cfg)
    output_dir = os.path.join(
        str(OmegaConf.select(cfg, "hydra.sweep.dir")),
        str(OmegaConf.select(cfg, "hydra.sweep.subdir")),
    )
    job.set_hydra(("runtime", "output_dir"), os.path.abspath(output_dir))
    callbacks = hydra_context.callbacks
    ret = JobReturn()
    ret.overrides = list(OmegaConf.to_container(cfg.hydra.overrides.task))
    Path(output_dir).mkdir(parents=True, exist_ok=True)
    ret.working_dir = os.getcwd()
    configure_log(cfg.hydra.job_logging, cfg.hydra.verbose)
    if cfg.hydra.output_subdir is not None:
        record = Path(cfg.hydra.runtime.output_dir) / str(cfg.hydra.output_subdir)
        record.mkdir(parents=True, exist_ok=True)
        task = OmegaConf.to_container(job.task, resolve=False, enum_to_str=True)
        overrides = OmegaConf.to_container(cfg.hydra.overrides.task)
        for name, text in (
            ("config.yaml", _dump(task)),
            ("hydra.yaml", job.hydra_yaml()),
            ("overrides.yaml", _dump(overrides)),
        ):
            (record / name).write_text(text, encoding="utf-8")
    with env_override(OmegaConf.to_container(cfg.hydra.job.env_set)):
        callbacks.on_job_start(config=cfg, task_function=task_function)
        try:
            ret.return_value = task_function(job.task)
            ret.status = JobStatus.COMPLETED
        except Exception as e:
            ret.return_value = e
            ret.status = JobStatus.FAILED
    ret.task_name = JobRuntime.instance().get("name")
    _flush_loggers()
    callbacks.on_job_end(config=cfg, job_return=ret)
    freed_memory.give_back()  # what the job freed, for the worker's next jobs' neighbours too
    return ret


def launch(launcher: Any, job_overrides: Sequence[Sequence[str]], initial_job_idx: int) -> list:
    """Hydra's ``Launcher.launch`` for the ``mirrorsim`` launcher: the jobs in batches on
    ``n_jobs`` worker processes (joblib's loky: workers are reused between sweeps), or in this
    process for ``n_jobs=1``; their JobReturns in job order."""
    from hydra.core.singleton import Singleton
    from hydra.core.utils import configure_log, filter_overrides, setup_globals

    setup_globals()
    config = launcher.config
    configure_log(config.hydra.hydra_logging, config.hydra.verbose)
    sweep_dir = Path(str(config.hydra.sweep.dir))
    sweep_dir.mkdir(parents=True, exist_ok=True)
    jobs = [(initial_job_idx + i, list(o)) for i, o in enumerate(job_overrides)]
    n_jobs = int(launcher.n_jobs)
    if n_jobs < 0:
        import os

        n_jobs = max(1, (os.cpu_count() or 1) + 1 + n_jobs)
    parts = batches(by_seed(jobs), n_jobs, int(launcher.batches_per_worker))
    # debug, not info: the sweep's first line and its progress bar say what runs
    log.debug(f"mirrorsim launcher: {len(jobs)} jobs in {len(parts)} batches on {n_jobs} workers")
    for idx, overrides in jobs:
        log.debug(f"\t#{idx} : {' '.join(filter_overrides(overrides))}")
    state = Singleton.get_state()
    args = (launcher.hydra_context, config, launcher.task_function, state)
    if n_jobs == 1:
        results = [run_batch(part, *args) for part in parts]
    else:
        from joblib import Parallel, delayed

        results = Parallel(n_jobs=n_jobs, backend="loky", pre_dispatch="all")(
            delayed(run_batch)(part, *args) for part in parts
        )
    return in_job_order(jobs, parts, results)


def in_job_order(jobs: Sequence[Job], parts: Sequence[Sequence[Job]], results) -> list:
    """The batches' JobReturns (``results[i]`` those of ``parts[i]``) in the order of ``jobs``
    (the batches ran them by seed: :func:`by_seed`)."""
    order = [idx for part in parts for idx, _ in part]
    returns = dict(zip(order, (ret for part in results for ret in part), strict=True))
    return [returns[idx] for idx, _ in jobs]
