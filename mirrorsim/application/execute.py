"""Execute a run and write its run folder; :func:`mirrorsim.run`.

Used by the ``mirrorsim`` command (one Hydra job: :func:`execute`) and by :func:`mirrorsim.run`
(:func:`run`: the config composed with Hydra's compose API and checked as the command checks
it), so notebooks and tests get exactly what the command line gets. Building the run from its
config is :mod:`mirrorsim.application.assembly`'s; the names it had here stay importable from here.
"""

from __future__ import annotations

import logging
import os
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

import mirrorsim.controls
from mirrorsim import cloning, plugins
from mirrorsim.application import interrupt
from mirrorsim.application import overrides as overrides_

# what mirrorsim.application.execute held before mirrorsim.application.assembly did (callers of
# these names keep working)
from mirrorsim.application.assembly import (  # noqa: F401
    DEFAULT_DATASETS,
    SCHEMA_NAME,
    WORLD_DEFAULT,
    build_run,
    check_run_folder,
    compose,
    conf_dir,
    inverse_model_node,
    no_world_message,
    plugin_options,
    recording_slot,
    registry,
    run_identity,
    shared_key,
    sweep_name,
    world_hash,
)
from mirrorsim.engine.scheduler import Run
from mirrorsim.errors import MirrorsimError, RunError
from mirrorsim.outputs import logs, pages
from mirrorsim.outputs import render as rendering
from mirrorsim.store import atomic, datasets, run_lock
from mirrorsim.store.locations import check_folder

log = logging.getLogger(__name__)


@dataclass
class RunResult:
    """What a run returns: its metrics and the folder it wrote (``reused``: the folder held a
    complete run already, read back instead of run again)."""

    metrics: dict[str, Any]
    run_dir: Path
    reused: bool = False


def execute(
    cfg: DictConfig,
    reg: plugins.Registry,
    run_dir: Path,
    datasets_dir: Path | None = None,
    progress: bool = False,
) -> RunResult:
    """Build the run ``cfg`` describes, execute it and write ``run_dir``.

    The recording is cached in ``cfg.datasets_dir`` when set, else in ``datasets_dir`` (a sweep
    passes its own folder, so its jobs share nothing but the sweep folder), else ``runs/datasets``.
    ``progress`` draws a progress line on a terminal. Each phase is logged with its duration.

    Raises:
        RunInterrupted: on Ctrl-C, once what the run wrote is removed; its message says where
            the run was and what is left.
    """
    run_dir = Path(run_dir)
    # a finished run of this config is read back; one of another config is refused, untouched
    finished = check_run_folder(run_dir, cfg)
    if finished is not None:
        return RunResult(finished, run_dir, reused=True)
    created = not run_dir.is_dir()
    with run_lock.held(run_dir):  # one process at a time: the same sweep started twice
        finished = check_run_folder(run_dir, cfg)  # by the process we waited for
        if finished is not None:
            return RunResult(finished, run_dir, reused=True)
        # what a failed or interrupted run leaves: what was there before it (not the lock)
        existing = set() if created else {e.name for e in run_dir.iterdir()} - {run_lock.NAME}
        return _execute_unlocked(cfg, reg, run_dir, datasets_dir, progress, existing)


def _execute_unlocked(cfg, reg, run_dir: Path, datasets_dir, progress: bool, existing):
    """:func:`execute` once the run folder is this process's."""
    where = interrupt.Whereabouts()
    try:
        return _execute(cfg, reg, run_dir, datasets_dir, progress, where)
    except KeyboardInterrupt:
        with interrupt.held():  # the clean-up must not be cut short in turn
            if where.run is not None and where.run.progress is not None:
                where.run.progress.close()  # the line goes below a cleared progress bar
            removed = interrupt.discard_unfinished(run_dir, existing)
            message = where.describe(run_dir, removed)
        raise interrupt.RunInterrupted(message) from None
    except (MirrorsimError, OSError, MemoryError) as exc:
        # a run that failed leaves no half-written folder (what was there before it stays)
        with interrupt.held():
            if where.run is not None and where.run.progress is not None:
                where.run.progress.close()
            interrupt.discard_unfinished(run_dir, existing)
        if isinstance(exc, MirrorsimError):
            raise
        what = "ran out of memory" if isinstance(exc, MemoryError) else f"failed: {exc}"
        run = where.run
        stage = where.stage or (f"the {run.phase} phase" if run is not None else "setting up")
        raise RunError(f"the run {what} during {stage}; removed its unfinished folder") from exc


def _execute(
    cfg, reg, run_dir: Path, datasets_dir, progress: bool, where: interrupt.Whereabouts
) -> RunResult:
    done = run_dir / "metrics.json"
    identity = run_identity(cfg)
    t0 = time.perf_counter()
    run = build_run(cfg, reg, progress)
    where.run = run
    world, w, seed = run.world, run.world.config, run.seed
    inverse_node = inverse_model_node(cfg, world)
    try:
        controls = mirrorsim.controls.resolve(cfg.controls, world.constant_controls)
        baselines = cloning.resolve(cfg.get("baselines", ["world"]), list(world.baselines()))
        options = cloning.options(cfg.get("cloning"))
        folder = Path(cfg.datasets_dir or datasets_dir or DEFAULT_DATASETS)
        path, expect = recording_slot(cfg, world, folder)
        where.recording, where.episodes = path, int(w.learn.episodes)
        live = w.learn.episodes * w.learn.steps
        if run.progress is not None:
            recalls = 1 + len(baselines) + len(controls)
            run.progress.start(2 * live + recalls * w.recall.episodes * w.recall.steps)
        recording, recorded = datasets.load_or_record_episodes(
            path, expect, run.record_episode, int(w.learn.episodes)
        )
        fresh = recorded > 0
        logs.record_phase(run, path, recorded)
        if run.progress is not None and recorded < w.learn.episodes:
            run.progress.advance(live - recorded * w.learn.steps, "recording cached")
        prepare = getattr(run.inverse_model, "prepare", None)
        if callable(prepare):  # one that learns from its own exploration caches it beside
            prepare(folder)  # the recording (b21_explored)
        shared = mirrorsim.controls.SharedResults(folder / "controls", shared_key(cfg, run))
        world.share_results(shared.folder)  # what the world's recalls share (its own results)
        if cfg.get("render", True):
            run.frames = rendering.keeper(world)  # None where the world cannot draw here
        try:
            metrics = run.execute(recording, controls, shared, baselines, options)
        finally:
            if run.progress is not None:
                run.progress.close()
        logs.run_phases(run, metrics, controls)
        metrics.update(
            world=world.name,
            seed=seed,
            record_seed=int(w.record_seed),
            novelty=_maybe_float(cfg.attention.get("novelty")),
            attention=cfg.attention.name,
            schema=cfg.schema.name,
            recall_mode=str(getattr(w.recall, "mode", "watch")),
            inverse_model=inverse_node if isinstance(inverse_node, str) else inverse_node.name,
            controls=controls,
            baselines=baselines,
            dataset=str(path),
            dataset_recorded=fresh,
            **{k: round(v, 4) for k, v in run.timings.items()},
        )
        where.stage = "writing the run folder"
        t1 = time.perf_counter()
        _write_outputs(run_dir, run, world, metrics, bool(cfg.figures), bool(cfg.control_traces))
        log.info("outputs: written in %.3f s", time.perf_counter() - t1)
        metrics["duration_s"] = round(time.perf_counter() - t0, 3)
        metrics["config_hash"] = identity
        metrics["complete"] = True
        where.stage = "the plug-ins' on_run_end"
        run.end(metrics)  # the whole record, as metrics.json will hold it
        where.stage = "writing the run folder"
        pages.run_page(run_dir, metrics)  # lists the figures and videos written by now
        atomic.write_json(done, metrics)  # last: its presence means the run is complete
        where.stage = "its last line"
        return RunResult(metrics, run_dir)
    finally:
        run.close()  # its physics and arrays go now, not when the cycle collector finds them


def _maybe_float(value: Any) -> float | None:
    return None if value is None else float(value)


def _write_outputs(
    run_dir: Path, run: Run, world, metrics: dict, with_figures: bool, with_references: bool
) -> None:
    net = run.network
    targets = run.mirror.targets()
    atomic.savez(
        run_dir / "network.npz",
        weights=net.weights,
        edges=net.edges,
        edge_ages=net.edge_ages,
        habituation=net.habituation,
        frozen=net.frozen,
        node_ids=net.node_ids,
        schema_targets=targets,
        schema_targets_world=run.perception.to_world(targets)
        if len(targets)
        else np.zeros((0, world.stimulus_dim)),
    )
    arrays = {}
    references = run.reference_traces.items() if with_references else ()
    for prefix, traces in [("", run.traces), *[(f"{k}/", v) for k, v in references]]:
        for key in traces[0]:
            arrays[f"{prefix}{key}"] = np.stack([t[key] for t in traces])
    atomic.savez(run_dir / "recall_trace.npz", **arrays)
    if not with_figures:
        rendering.write(run_dir, run, metrics)  # fig 2 / fig 7 and recall.mp4, if frames were kept
        return
    from mirrorsim.outputs import figures  # matplotlib is slow to import: only when drawing

    names = world.figure_names
    vectors = run.perception.to_world(net.weights) if len(net) else net.weights
    figures.network_figure(
        run_dir / f"{names['network']}.png",
        net.weights,
        net.edges,
        labels=world.node_labels(vectors) if len(net) else None,
        title=f"{world.name}: attention network, {len(net)} nodes (novelty {metrics['novelty']})",
    )
    figures.activation_figure(
        run_dir / f"{names['activation']}.png",
        [t["winner"] for t in run.traces],
        title=f"{world.name}: winning node per recall step",
    )
    if "self_winner" in run.traces[0]:  # the mirror activation (beyond the paper), where there
        from mirrorsim.outputs.mirror_figure import mirror_figure

        mirror_figure(
            run_dir / f"{names.get('mirror', 'mirror_activation')}.png",
            run.traces[0]["demo_node"],
            run.traces[0]["self_winner"],
            int(metrics["mirror_lag_steps"]),
            float(metrics["mirror_index"]),
            float(metrics["mirror_index_lag"]),
            title=f"{world.name}: the node recognised from the demonstrator and from the "
            f"imitator's own body, {len(net)} nodes (novelty {metrics['novelty']})",
        )
    world.figures(run_dir, net, run.traces, metrics)
    rendering.write(run_dir, run, metrics)  # after the figures: matplotlib is imported by now


def default_run_dir(world: str) -> Path:
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
    return Path("runs") / world / f"{stamp}-{os.getpid()}"


def run(overrides: list[str], run_dir: Path | None = None) -> RunResult:
    """Run ``mirrorsim <overrides>`` from Python; returns the metrics and the run folder.

    Raises :class:`~mirrorsim.errors.MirrorsimError` (one sentence) on bad input.
    """
    reg = registry(*plugin_options(overrides))
    overrides = overrides_.name_inverse_model(list(overrides), reg)
    cfg = overrides_.check_overrides(overrides, reg)
    # absolute, as the command line prints it
    run_dir = (Path(run_dir) if run_dir else default_run_dir(cfg.world.name)).absolute()
    check_folder(run_dir, "the run folder")
    check_run_folder(run_dir, cfg)  # another config's finished run: refused before writing
    # the same record of the config that a Hydra job leaves in its run folder
    atomic.write_bytes(run_dir / ".hydra" / "config.yaml", OmegaConf.to_yaml(cfg).encode())
    atomic.write_bytes(
        run_dir / ".hydra" / "overrides.yaml", OmegaConf.to_yaml(list(overrides)).encode()
    )
    # the run folder's mirrorsim.log, as a Hydra job's: the warnings, the phases, the summary
    with logs.run_log(run_dir / "mirrorsim.log"):
        for line in reg.failures:
            log.warning(line, extra=logs.FILE_ONLY)  # said on loading already
        result = execute(cfg, reg, run_dir)
        if not result.reused:
            world_cls = reg.get("world", result.metrics["world"]).factory
            log.info("%s: %s", result.run_dir, summary_line(result.metrics, world_cls))
    return result


def summary_line(metrics: dict, world_cls: type | None = None) -> str:
    """A run's one line: who it was, its network, and each of the world's headline measures
    (:attr:`~mirrorsim.world.World.headline_measures`; else its sweep figures' measures) with
    the controls and baselines beside it."""
    fmt = lambda v: f"{v:.4g}" if isinstance(v, float) else str(v)  # noqa: E731
    parts = [f"{k}={fmt(metrics[k])}" for k in ("world", "seed", "novelty", "nodes", "edges")]
    headline = tuple(getattr(world_cls, "headline_measures", ()) or ()) or tuple(
        spec.measure for spec in getattr(world_cls, "sweep_figures", {}).values()
    )
    references = [*metrics.get("baselines", ()), *metrics.get("controls", ())]
    for key in headline:
        if key not in metrics:
            continue
        beside = [
            f"{name} {fmt(metrics[f'{key}_{name}'])}"
            for name in references
            if f"{key}_{name}" in metrics
        ]
        parts.append(f"{key}={fmt(metrics[key])}" + (f" ({', '.join(beside)})" if beside else ""))
    parts.append(f"duration_s={fmt(metrics.get('duration_s', 0.0))}")
    return ", ".join(parts)
