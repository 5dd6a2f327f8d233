"""From a config to a built run: the plug-ins loaded for Hydra, the config composed, the run's
components built, and the hashes that say which run and which recording a config makes.

Everything that needs a run built from a config starts here: a run of the command
(:mod:`mirrorsim.application.execute`), the checks before it
(:mod:`mirrorsim.application.overrides`), drawing a finished run again
(:mod:`mirrorsim.outputs.render`), the sweep report (:mod:`mirrorsim.outputs.report`) and the
Gymnasium environments (:mod:`mirrorsim.envs`). It imports none of them, so none of them imports
another to get it.
"""

from __future__ import annotations

import importlib.util
import logging
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from mirrorsim import controls, plugins
from mirrorsim.config import ComponentConfig, RunConfig
from mirrorsim.engine.scheduler import Lengths, Run, derive_rng
from mirrorsim.errors import ConfigError, MirrorsimError, PluginError
from mirrorsim.outputs.progress import RunProgress
from mirrorsim.store import datasets, finished

log = logging.getLogger(__name__)

#: Name of the ``inverse_model`` option that means "the world's own inverse model".
WORLD_DEFAULT = "world"
SCHEMA_NAME = "mirrorsim_schema"
DEFAULT_DATASETS = Path("runs") / "datasets"


def sweep_name(task_overrides: list[str] | None = None) -> str:
    """A sweep folder's name, the same for the same sweep command: ``<experiment or world>-<hash>``.

    Re-running a sweep therefore finds its earlier jobs and skips the complete ones. Launcher
    choices and plug-in paths do not change the name (they do not change the results). Without an
    argument it reads the command line: Hydra resolves ``hydra.sweep.dir`` once per job, from the
    job's own overrides, but caches this resolver's value from the sweep's master config.
    """
    items = [o for o in (sys.argv[1:] if task_overrides is None else task_overrides)]
    relevant = sorted(
        o
        for o in items
        if not o.startswith("-")
        and not o.lstrip("+~").startswith(("hydra/launcher", "hydra.", "plugins."))
    )
    named = {o.lstrip("+~").split("=", 1)[0]: o.split("=", 1)[1] for o in relevant if "=" in o}
    label = named.get("experiment") or named.get("world") or "sweep"
    return f"{label}-{datasets.config_hash(relevant)[:8]}"


# ``hydra.sweep.dir`` in conf/config.yaml names the folder with it: registered wherever a config
# can be composed
OmegaConf.register_new_resolver(
    "mirrorsim_sweep", lambda: sweep_name(), use_cache=True, replace=True
)


def conf_dir() -> Path:
    """The folder of ``conf/`` as installed: the repository's in an editable install, else the
    copy inside site-packages (it ships as the private package ``_mirrorsim_conf``)."""
    spec = importlib.util.find_spec("_mirrorsim_conf")
    if spec is None or not spec.submodule_search_locations:
        raise MirrorsimError("mirrorsim's config folder is missing: reinstall mirrorsim")
    return Path(next(iter(spec.submodule_search_locations)))


@dataclass
class _LoadedPlugins:
    """A cache of :func:`plugins.load`: the registry last loaded in this process and what it was
    loaded from (its paths, strictness and the plug-ins registered from code). Loading is done
    again only when those change; a sweep's worker loads once for all its jobs."""

    key: tuple | None = None
    registry: plugins.Registry | None = None


_loaded = _LoadedPlugins()


def loaded_registry() -> plugins.Registry:
    """The registry this process loaded last (a page written mid-run reads the run's own), or
    the installed plug-ins' when none is loaded yet."""
    return _loaded.registry or registry(announce=False)


def registry(
    paths: tuple[str, ...] = (), strict: bool = False, announce: bool = True
) -> plugins.Registry:
    """Load plug-ins (once per distinct ``paths``/``strict``) and store their configs for Hydra.

    ``announce``: log each plug-in that failed as a warning when they are loaded (a sweep job
    does not: the command has said it once already).
    """
    key = (tuple(paths), strict, tuple(id(p) for p, _ in plugins.registered()))
    if _loaded.registry is None or key != _loaded.key:
        from hydra.core.config_store import ConfigStore

        reg = plugins.load(paths, strict)
        for line in reg.failures if announce else ():
            log.warning(line)
        _loaded.key, _loaded.registry = key, reg
        cs = ConfigStore.instance()
        cs.store(name=SCHEMA_NAME, node=RunConfig)
        cs.store(
            group="inverse_model", name=WORLD_DEFAULT, node=ComponentConfig(name=WORLD_DEFAULT)
        )
        reg.store_configs()
        _register_launchers()
    return _loaded.registry


def _register_launchers() -> None:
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


def compose(overrides: list[str], hydra: bool = False) -> DictConfig:
    """The config ``overrides`` select, composed with Hydra's compose API (``hydra``: with the
    ``hydra`` node, e.g. to read an experiment's sweep)."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir

    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        return hydra_compose(
            config_name="config", overrides=list(overrides), return_hydra_config=hydra
        )


def world_hash(world_cfg: DictConfig, world_type: type | None = None) -> str:
    """Hash of everything that shapes the recording (not the recall): the world config and the
    source of the world's plug-in package and of the engine's recording step (``world_type``:
    the world's class; a recording made by other code is never taken for this code's)."""
    plain = OmegaConf.to_container(world_cfg, resolve=True)
    plain.pop("recall", None)
    if world_type is not None:
        plain = {**plain, "code": controls.package_fingerprint([world_type])}
    return datasets.config_hash(plain)


def recording_slot(cfg: DictConfig, world, folder: Path) -> tuple[Path, dict[str, Any]]:
    """Where in ``folder`` the recording of ``cfg``'s demonstration lives (``world``: the built
    world), and the header values a file there must have to be it."""
    h = world_hash(cfg.world, type(world))
    record_seed = int(world.config.record_seed)
    path = datasets.cache_path(Path(folder), world.name, h, record_seed)
    return path, {"world": world.name, "config_hash": h, "record_seed": record_seed}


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
    metrics = finished.read_complete(run_dir)  # an unreadable metrics file is no result
    if metrics is None:
        return None
    if metrics.get("config_hash") != run_identity(cfg):
        raise ConfigError(
            f"{run_dir} holds a finished run of another config; choose another folder "
            "(hydra.run.dir=...) or remove that one"
        )
    return metrics


def no_world_message(reg: plugins.Registry) -> str:
    worlds = ", ".join(f"+world={n}" for n in reg.names("world")) or "none are installed"
    return f"no world chosen: add one of {worlds}"


def inverse_model_node(cfg: DictConfig, world) -> Any:
    """The inverse model's config node, or the world's own inverse model's name for ``world``."""
    node = cfg.inverse_model
    return world.default_inverse_model if node.name == WORLD_DEFAULT else node


def build_run(cfg: DictConfig, reg: plugins.Registry, progress: bool = False) -> Run:
    """The :class:`~mirrorsim.engine.scheduler.Run` that ``cfg`` describes, its components built
    (the caller closes ``run.world``). ``progress`` draws a progress line on a terminal."""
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
        inverse_model = reg.create("inverse_model", inverse_model_node(cfg, world), world=world)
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


def shared_key(cfg: DictConfig, run: Run) -> str:
    """The key of a run's per-seed shared results: everything they depend on but the network
    (the configs, the seed, and the code of the world, the inverse model and the perception)."""
    parts = {
        "world": cfg.world,
        "perception": cfg.perception,
        "inverse_model": inverse_model_node(cfg, run.world),
    }
    plain = {
        k: OmegaConf.to_container(v, resolve=True) if isinstance(v, DictConfig) else v
        for k, v in parts.items()
    }
    code = [type(run.world), type(run.inverse_model), type(run.perception)]
    return controls.controls_hash({**plain, "seed": int(cfg.seed)}, code)
