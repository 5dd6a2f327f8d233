"""Assemble a run from its config, execute it and write its run folder.

Used by the ``mirrorsim`` command (through Hydra's app) and by :func:`mirrorsim.run` (through
Hydra's compose API), so notebooks and tests get exactly what the command line gets.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import os
import sys
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from mirrorsim import atomic, datasets, interrupt, logs, pages, plugins
from mirrorsim import controls as ctl
from mirrorsim import render as rendering
from mirrorsim.config import ComponentConfig, RunConfig
from mirrorsim.errors import ConfigError, MirrorsimError, PluginError, RunError
from mirrorsim.progress import RunProgress
from mirrorsim.scheduler import Lengths, Run, derive_rng

log = logging.getLogger(__name__)


def sweep_name(task_overrides: list[str] | None = None) -> str:
    """A sweep folder's name, the same for the same sweep command: ``<experiment or world>-<hash>``.

    Re-running a sweep therefore finds its earlier jobs and skips the complete ones. Launcher
    choices and plug-in paths do not change the name (they do not change the results). Without an
    argument it reads the command line: Hydra resolves ``hydra.sweep.dir`` once per job, from the
    job's own overrides, but caches this resolver's value from the sweep's master config.
    """
    items = [o for o in (sys.argv[1:] if task_overrides is None else task_overrides)]
    kept = sorted(
        o
        for o in items
        if not o.startswith("-")
        and not o.lstrip("+~").startswith(("hydra/launcher", "hydra.", "plugins."))
    )
    named = {o.lstrip("+~").split("=", 1)[0]: o.split("=", 1)[1] for o in kept if "=" in o}
    label = named.get("experiment") or named.get("world") or "sweep"
    return f"{label}-{datasets.config_hash(kept)[:8]}"


OmegaConf.register_new_resolver(
    "mirrorsim_sweep", lambda: sweep_name(), use_cache=True, replace=True
)

#: Name of the ``inverse_model`` option that means "the world's own inverse model".
WORLD_DEFAULT = "world"
SCHEMA_NAME = "mirrorsim_schema"
DEFAULT_DATASETS = Path("runs") / "datasets"


def conf_dir() -> Path:
    """The folder of ``conf/`` as installed: the repository's in an editable install, else the
    copy inside site-packages (it ships as the private package ``_mirrorsim_conf``)."""
    spec = importlib.util.find_spec("_mirrorsim_conf")
    if spec is None or not spec.submodule_search_locations:
        raise MirrorsimError("mirrorsim's config folder is missing: reinstall mirrorsim")
    return Path(next(iter(spec.submodule_search_locations)))


_registry: plugins.Registry | None = None
_registry_key: tuple | None = None


def registry(
    paths: tuple[str, ...] = (), strict: bool = False, announce: bool = True
) -> plugins.Registry:
    """Load plug-ins (once per distinct ``paths``/``strict``) and store their configs for Hydra.

    ``announce``: log each plug-in that failed as a warning when they are loaded (a sweep job
    does not: the command has said it once already).
    """
    global _registry, _registry_key
    key = (tuple(paths), strict, tuple(id(p) for p, _ in plugins._extra))
    if _registry is None or key != _registry_key:
        from hydra.core.config_store import ConfigStore

        _registry = plugins.load(paths, strict)
        for line in _registry.failures if announce else ():
            log.warning(line)
        _registry_key = key
        cs = ConfigStore.instance()
        cs.store(name=SCHEMA_NAME, node=RunConfig)
        cs.store(
            group="inverse_model", name=WORLD_DEFAULT, node=ComponentConfig(name=WORLD_DEFAULT)
        )
        _registry.store_configs()
        _register_launcher()
    return _registry


def _register_launcher() -> None:
    """The ``mirrorsim`` and ``mirrorsim_ray`` launchers (``hydra/launcher=...``) for Hydra,
    whether or not its plug-in scan finds them (an editable install's ``hydra_plugins`` path
    hides them from the scan). Neither imports Ray here."""
    from hydra.core.plugins import Plugins

    from hydra_plugins.mirrorsim_launcher.mirrorsim_launcher import MirrorsimLauncher
    from hydra_plugins.mirrorsim_launcher.mirrorsim_ray_launcher import MirrorsimRayLauncher

    Plugins.instance().register(MirrorsimLauncher)
    Plugins.instance().register(MirrorsimRayLauncher)


def plugin_options(overrides: list[str]) -> tuple[tuple[str, ...], bool]:
    """``plugins.paths`` and ``plugins.strict`` from command-line overrides, read before Hydra
    composes anything (plug-ins must be loaded first: they bring config groups of their own)."""
    paths: tuple[str, ...] = ()
    strict = False
    for item in overrides:
        key, _, value = item.lstrip("+~").partition("=")
        if key == "plugins.paths":
            value = value.strip()
            inner = value[1:-1] if value.startswith("[") and value.endswith("]") else value
            paths = tuple(p.strip().strip("'\"") for p in inner.split(",") if p.strip())
        elif key == "plugins.strict":
            strict = value.strip().lower() in ("true", "1", "yes")
    return paths, strict


@dataclass
class RunResult:
    """What a run returns: its metrics and the folder it wrote (``reused``: the folder held a
    complete run already, read back instead of run again)."""

    metrics: dict[str, Any]
    run_dir: Path
    reused: bool = False


def world_hash(world_cfg: DictConfig, world_type: type | None = None) -> str:
    """Hash of everything that shapes the recording (not the recall): the world config and the
    source of the world's plug-in package and of the engine's recording step (``world_type``:
    the world's class; a recording made by other code is never taken for this code's)."""
    plain = OmegaConf.to_container(world_cfg, resolve=True)
    plain.pop("recall", None)
    if world_type is not None:
        plain = {**plain, "code": ctl.package_fingerprint([world_type])}
    return datasets.config_hash(plain)


def run_identity(cfg: DictConfig) -> str:
    """The hash of a run's whole config (where its plug-ins come from aside): a run folder holds
    the run of one config, and a re-run of that config reads it back instead of running again."""
    plain = OmegaConf.to_container(cfg, resolve=True)
    plain.pop("hydra", None)
    plain.pop("plugins", None)
    return datasets.config_hash(plain)


def check_run_folder(run_dir: Path, cfg: DictConfig) -> dict | None:
    """The metrics of the finished run of ``cfg`` that ``run_dir`` holds, or None where it holds
    no finished run; a :class:`ConfigError` where it holds one of another config (never mixed)."""
    done = Path(run_dir) / "metrics.json"
    if not done.is_file():
        return None
    try:
        metrics = json.loads(done.read_text())
    except (OSError, ValueError):
        return None  # an unreadable metrics file is no result: run again
    if not isinstance(metrics, dict) or not metrics.get("complete"):
        return None
    if metrics.get("config_hash") != run_identity(cfg):
        raise ConfigError(
            f"{run_dir} holds a finished run of another config; choose another folder "
            "(hydra.run.dir=...) or remove that one"
        )
    return metrics


def build_run(cfg: DictConfig, reg: plugins.Registry, progress: bool = False) -> Run:
    """The :class:`~mirrorsim.scheduler.Run` that ``cfg`` describes, its components built (the
    caller closes ``run.world``). ``progress`` draws a progress line on a terminal."""
    if cfg.get("world") is None:
        raise ConfigError(no_world_message(reg))
    world = reg.create("world", cfg.world)
    try:
        dim = world.stimulus_dim
        perception = reg.create("perception", cfg.perception, dim=dim)
        # a perception that scales per quantity reads the world's layout (optional method)
        if callable(getattr(perception, "use_layout", None)):
            perception.use_layout(dict(world.stimulus_layout))
        # the network sees what the perception gives: its declared dim, which need not be the
        # world's (a perception may keep some of the stimulus, or add to it)
        seen = getattr(perception, "dim", dim)
        if isinstance(seen, bool) or not isinstance(seen, (int, np.integer)) or seen < 1:
            raise PluginError(
                f"perception {cfg.perception.name!r} declares dim={seen!r}: it must be the "
                "length of the vectors it gives, a positive integer"
            )
        seed = int(cfg.seed)
        attention_seed = int(derive_rng(seed, "attention").integers(2**31))
        attention = reg.create("attention", cfg.attention, dim=int(seen), seed=attention_seed)
        schema = reg.create("schema", cfg.schema)
        inverse_model = reg.create("inverse_model", _inverse_model(cfg, world), world=world)
        w = world.config
        return Run(
            world,
            perception,
            attention,
            schema,
            inverse_model,
            Lengths(w.learn.episodes, w.learn.steps, w.recall.episodes, w.recall.steps),
            seed=seed,
            record_seed=int(w.record_seed),
            observers=reg.pm.hook,
            progress=RunProgress(f"{world.name} seed {seed}") if progress else None,
            mirror_activation=bool(cfg.get("mirror_activation", True)),
            compiled_recall=bool(cfg.get("compiled_recall", True)),
        )
    except BaseException:
        world.close()
        raise


def _inverse_model(cfg: DictConfig, world) -> Any:
    """The inverse model's config node, or the world's own inverse model's name for ``world``."""
    node = cfg.inverse_model
    return world.default_inverse_model if node.name == WORLD_DEFAULT else node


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
    existing = {e.name for e in run_dir.iterdir()} if run_dir.is_dir() else set()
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
    inverse_node = _inverse_model(cfg, world)
    try:
        controls = ctl.resolve(cfg.controls, world.constant_controls)
        h = world_hash(cfg.world, type(world))
        folder = Path(cfg.datasets_dir or datasets_dir or DEFAULT_DATASETS)
        path = datasets.cache_path(folder, world.name, h, int(w.record_seed))
        where.recording, where.episodes = path, int(w.learn.episodes)
        expect = {"world": world.name, "config_hash": h, "record_seed": int(w.record_seed)}
        live = w.learn.episodes * w.learn.steps
        baselines = len(world.baselines())
        if run.progress is not None:
            recalls = 1 + baselines + len(controls)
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
        shared = ctl.SharedResults(folder / "controls", shared_key(cfg, run))
        if cfg.get("render", True):
            run.frames = rendering.keeper(world)  # None where the world cannot draw here
        try:
            metrics = run.execute(recording, controls, shared)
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
            baselines=list(world.baselines()),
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
        pages.run_page(run_dir, metrics)  # lists the figures and videos written by now
        atomic.write_json(done, metrics)  # last: its presence means the run is complete
        where.stage = "its last line"
        return RunResult(metrics, run_dir)
    finally:
        world.close()


def _maybe_float(value: Any) -> float | None:
    return None if value is None else float(value)


def shared_key(cfg: DictConfig, run: Run) -> str:
    """The key of a run's per-seed shared results: everything they depend on but the network
    (the configs, the seed, and the code of the world, the inverse model and the perception)."""
    parts = {
        "world": cfg.world,
        "perception": cfg.perception,
        "inverse_model": _inverse_model(cfg, run.world),
    }
    plain = {
        k: OmegaConf.to_container(v, resolve=True) if isinstance(v, DictConfig) else v
        for k, v in parts.items()
    }
    code = [type(run.world), type(run.inverse_model), type(run.perception)]
    return ctl.controls_hash({**plain, "seed": int(cfg.seed)}, code)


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
    from mirrorsim import figures  # matplotlib is slow to import: only when drawing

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
        from mirrorsim.mirror_figure import mirror_figure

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


def no_world_message(reg: plugins.Registry) -> str:
    worlds = ", ".join(f"+world={n}" for n in reg.names("world")) or "none are installed"
    return f"no world chosen: add one of {worlds}"


def default_run_dir(world: str) -> Path:
    stamp = datetime.now().strftime("%Y-%m-%d_%H-%M-%S-%f")
    return Path("runs") / world / f"{stamp}-{os.getpid()}"


def compose(overrides: list[str], hydra: bool = False) -> DictConfig:
    """The config ``overrides`` select, composed with Hydra's compose API (``hydra``: with the
    ``hydra`` node, e.g. to read an experiment's sweep)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        return hydra_compose(
            config_name="config", overrides=list(overrides), return_hydra_config=hydra
        )


def run(overrides: list[str], run_dir: Path | None = None) -> RunResult:
    """Run ``mirrorsim <overrides>`` from Python; returns the metrics and the run folder.

    Raises :class:`~mirrorsim.errors.MirrorsimError` (one sentence) on bad input.
    """
    from mirrorsim.cli import check_overrides, name_inverse_model, summary_line

    reg = registry(*plugin_options(overrides))
    overrides = name_inverse_model(list(overrides), reg)
    cfg = check_overrides(overrides, reg)
    # absolute, as the command line prints it
    run_dir = (Path(run_dir) if run_dir else default_run_dir(cfg.world.name)).absolute()
    from mirrorsim.locations import check_folder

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
