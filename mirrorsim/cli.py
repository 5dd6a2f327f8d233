"""The ``mirrorsim`` and ``mirrorsim-plugins`` commands.

``mirrorsim`` is a Hydra app: ``mirrorsim +world=b21 attention.novelty=0.3`` runs learning then
recall; ``mirrorsim -m ... attention.novelty=0.1,0.2`` sweeps. Before Hydra takes over, the plug-ins
are loaded (they register config groups) and the first job's config is composed and checked, so a
bad world, value or plug-in ends in one line on stderr and exit status 2, not a traceback.
"""

from __future__ import annotations

import importlib.util
import logging
import sys
from itertools import islice
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mirrorsim import app, controls, interrupt, logs, plugins, stop_request
from mirrorsim.errors import ConfigError, MirrorsimError, quiet_on_closed_pipe
from mirrorsim.progress import on_terminal

log = logging.getLogger(__name__)

#: Hydra flags after which nothing is run, so nothing needs checking.
_INFO_FLAGS = {"--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "--shell-completion"}
#: Hydra's modes, of which a command may name one (Hydra would raise a traceback otherwise).
_MODES = {
    "--multirun": "--multirun",
    "-m": "--multirun",
    "--cfg": "--cfg",
    "-c": "--cfg",
    "--info": "--info",
    "-i": "--info",
    "--shell-completion": "--shell-completion",
    "-sc": "--shell-completion",
}


def _fail(message: str) -> int:
    print(f"mirrorsim: error: {message}", file=sys.stderr)
    return 2


def _first_line(exc: BaseException) -> str:
    """The gist of an exception's message: its first line, and the next if the first ends in ':'."""
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if not lines:
        return type(exc).__name__
    if lines[0].endswith(":") and len(lines) > 1:
        return f"{lines[0]} {lines[1]}"
    return lines[0]


def _check_choice(key: str, value: str, reg: plugins.Registry) -> None:
    group = key.lstrip("+~")
    if group not in plugins.KINDS or value in ("null", ""):
        return
    presets = [p.stem for p in (app.conf_dir() / group).glob("*.yaml")]
    names = sorted({*reg.names(group), *presets}) + (
        [app.WORLD_DEFAULT] if group == "inverse_model" else []
    )
    if value not in names:
        prefix = "+" if group == "world" else ""
        choices = ", ".join(f"{prefix}{group}={n}" for n in names) or "none installed"
        raise ConfigError(reg.unknown(group, value, choices))


def _sweep_plan(
    overrides: list[str], reg: plugins.Registry
) -> tuple[list[str], list[tuple[int, str, list[str]]]]:
    """The first job of a sweep, and for each other value of each swept key ``(index, value,
    that job's overrides)``.

    Every value given to a component group (``attention=...``, swept or not) is checked to name a
    registered component or a preset on the way, so a typo is named with the choices.
    """
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except OverrideParseException as exc:
        raise ConfigError(f"cannot read the overrides: {_first_line(exc)}") from None
    sweeps: dict[int, list[str]] = {}
    for i, ov in enumerate(parsed):
        if ov.is_sweep_override():
            sweeps[i] = list(islice(ov.sweep_string_iterator(), 200))
    first = [
        f"{ov.get_key_element()}={sweeps[i][0]}" if i in sweeps else overrides[i]
        for i, ov in enumerate(parsed)
    ]
    others = []
    for i, values in sweeps.items():
        for value in values[1:]:
            job = list(first)
            job[i] = f"{parsed[i].get_key_element()}={value}"
            others.append((i, value, job))
    for i, ov in enumerate(parsed):
        for value in sweeps.get(i, [ov.value()]):
            if isinstance(value, str):
                _check_choice(ov.get_key_element(), value, reg)
    return first, others


def _set_value(cfg: DictConfig, override: str) -> DictConfig:
    """``cfg`` with one plain ``key=value`` override applied; the typed nodes check the value."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    ov = OverridesParser.create().parse_override(override)
    changed = cfg.copy()
    try:
        OmegaConf.update(changed, ov.key_or_group, ov.value(), merge=True)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or ov.key_or_group
        raise ConfigError(f"{key}: {_first_line(exc)}") from None
    return changed


def _compose(job: list[str], hydra: bool = False) -> DictConfig:
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        return app.compose(job, hydra=hydra)
    except (HydraException, OmegaConfBaseException) as exc:
        cause = exc.__cause__
        message = _first_line(exc)
        if "No match in the defaults list" in message and "'world'" in message:
            choice = next((o for o in job if o.startswith("world=")), "world=<name>")
            raise ConfigError(f"select the world with a plus sign: +{choice}") from None
        if isinstance(cause, OmegaConfBaseException):
            key = getattr(cause, "full_key", None)
            detail = _first_line(cause)
            raise ConfigError(f"{key}: {detail}" if key else detail) from None
        raise ConfigError(message) from None


def name_inverse_model(overrides: list[str], reg: plugins.Registry) -> list[str]:
    """Options of the world's own inverse model work without naming it first.

    ``inverse_model: world`` stands for the world's inverse model, but its fields are only known
    once it is named: ``+world=humanoid inverse_model.hold_radius=0.03`` becomes
    ``+world=humanoid inverse_model=humanoid_pid inverse_model.hold_radius=0.03``.
    """
    keys = [o.lstrip("+~").split("=", 1)[0] for o in overrides]
    if "inverse_model" in keys or not any(k.startswith("inverse_model.") for k in keys):
        return overrides
    chosen = [o.split("=", 1)[1] for o in overrides if o.lstrip("+").startswith("world=")]
    world = chosen[0] if chosen else None
    if world is None or world not in reg.names("world"):
        return overrides
    default = reg.get("world", world).factory.default_inverse_model
    first = next(i for i, k in enumerate(keys) if k.startswith("inverse_model."))
    return [*overrides[:first], f"inverse_model={default}", *overrides[first:]]


def _hydra_node(overrides: list[str], reg: plugins.Registry) -> DictConfig | None:
    """The ``hydra`` node of the command line's first job (its sweeper's ``params``), or None
    if it does not compose."""
    try:
        # Hydra refuses to compose sweep lists: the first value of each stands for the job
        first, _ = _sweep_plan(overrides, reg)
        return _compose(first, hydra=True).hydra
    except (ConfigError, AttributeError):
        return None


def _with_sweeper_params(overrides: list[str], reg: plugins.Registry) -> list[str]:
    """The command line plus the sweep an experiment config declares (``hydra.sweeper.params``);
    the command line wins for a key both name, as in Hydra's basic sweeper."""
    node = _hydra_node(overrides, reg)
    if node is None:
        return overrides  # the plain compose below reports what is wrong
    params = node.sweeper.get("params") or {}
    given = {o.lstrip("+~").split("=", 1)[0] for o in overrides}
    return [*overrides, *(f"{k}={v}" for k, v in params.items() if k not in given)]


def _refuse_a_sweep(overrides: list[str], given: list[str], api: bool) -> None:
    """A single run given a sweep (``key=a,b``, ``range(...)``; ``-m`` from Python) is refused
    in one sentence: Hydra's own message spans five lines, and :func:`mirrorsim.run` ran only
    the first value."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    how = "call mirrorsim.run once per value, or sweep with the command `mirrorsim -m ...`"
    if api and len(given) < len(overrides):
        raise ConfigError(f"mirrorsim.run runs one job and takes no -m: {how}")
    try:
        parsed = OverridesParser.create().parse_overrides(given)
    except OverrideParseException:
        return  # the checks below say what cannot be read
    for text, ov in zip(given, parsed, strict=True):
        if ov.is_sweep_override():
            fix = how if api else "add -m to sweep over them"
            raise ConfigError(f"{text!r} gives several values to one run: {fix}")


def check_overrides(
    overrides: list[str], reg: plugins.Registry, multirun: bool | None = None
) -> DictConfig:
    """Compose the jobs ``overrides`` describe and check them; return the first job's config.

    With ``multirun`` (True / False: as the ``mirrorsim`` command runs them) the folders Hydra will
    write are checked too: the sweep's or the run's, and the recordings'. None checks the
    recordings' folder only (:func:`mirrorsim.run` checks its own run folder).

    Raises:
        ConfigError: one sentence that says which value is wrong.
    """
    given = [o for o in overrides if o not in ("-m", "--multirun")]
    if multirun is not True:
        _refuse_a_sweep(overrides, given, api=multirun is None)
    first_job, others = _sweep_plan(_with_sweeper_params(given, reg), reg)
    first = _compose(first_job)
    for cfg in _variations(first, others):
        if cfg.get("world") is None:
            raise ConfigError(app.no_world_message(reg))
        check_config(cfg, reg)
    check_locations(first, first_job, reg, multirun)
    return first


def check_locations(
    cfg: DictConfig, job: list[str], reg: plugins.Registry, multirun: bool | None
) -> None:
    """The folders a run of ``cfg`` writes can be written (:mod:`mirrorsim.locations`)."""
    from mirrorsim import datasets, locations

    if multirun is not None:
        hydra = OmegaConf.to_container(_compose(job, hydra=True).hydra, resolve=False)
        # the folder's name is known only once Hydra runs (a date, the sweep's hash): its
        # fixed part is what can be checked now
        check_launcher(hydra)
        template = str(hydra["sweep" if multirun else "run"]["dir"])
        what = "the sweep folder's location" if multirun else "the run folder's location"
        locations.check_folder(locations.static_prefix(template), what)
        if not multirun and "${" not in template:
            app.check_run_folder(Path(template), cfg)  # before Hydra writes its .hydra/ there
    folder = cfg.get("datasets_dir")
    if folder is None and multirun:
        return  # <sweep folder>/datasets: within the folder just checked
    folder = Path(folder or app.DEFAULT_DATASETS)
    locations.check_folder(folder, "the recordings' folder (datasets_dir)")
    path = datasets.cache_path(
        folder,
        cfg.world.name,
        app.world_hash(cfg.world, reg.get("world", cfg.world.name).factory),
        int(cfg.world.record_seed),
    )
    locations.check_file_slot(path, "the recording")


def check_launcher(hydra: dict) -> None:
    """The chosen launcher's optional extra is installed (``mirrorsim_ray`` imports Ray only
    once it launches: after a sweep's checks, with a traceback)."""
    launcher = hydra.get("launcher") or {}
    if not isinstance(launcher, dict):
        raise ConfigError(
            f"hydra.launcher={launcher} is no launcher config: choose a launcher with "
            "hydra/launcher=<name> (mirrorsim, basic, joblib, mirrorsim_ray), or set one of its "
            "options (hydra.launcher.n_jobs=2)"
        )
    target = str(launcher.get("_target_", ""))
    if target.startswith("hydra_plugins.mirrorsim_launcher.mirrorsim_ray_launcher."):
        if importlib.util.find_spec("ray") is None:
            raise ConfigError(
                "hydra/launcher=mirrorsim_ray needs Ray: pip install 'mirrorsim[ray]'"
            )


def _variations(first: DictConfig, others: list[tuple[int, str, list[str]]]):
    """The first job's config, then one per other swept value: a plain value is set on a copy of
    the first config (typed nodes check it, in microseconds); a group choice, an addition or a
    deletion is composed afresh (Hydra takes ~0.1 s a compose, and fig5_6 sweeps 72 values)."""
    yield first
    for i, _value, job in others:
        key = job[i].split("=", 1)[0]
        plain = "." in key and not key.startswith(("+", "~", "hydra"))
        yield _set_value(first, job[i]) if plain or key in ("seed", "figures") else _compose(job)


def check_config(cfg: DictConfig, reg: plugins.Registry) -> None:
    """Build the cheap components once, so range errors surface before anything runs."""
    for key, value in (("seed", cfg.seed), ("world.record_seed", cfg.world.get("record_seed", 0))):
        if int(value) < 0:  # numpy's generators take non-negative seeds only
            raise ConfigError(f"{key} must be a non-negative integer, got {value}")
    world_cls = reg.get("world", cfg.world.name)
    plugins.to_config_object("world", world_cls.config, cfg.world)
    controls.resolve(cfg.controls, getattr(world_cls.factory, "constant_controls", ()))
    dim = int(getattr(world_cls.factory, "stimulus_dim", 0) or 2)
    reg.create("perception", cfg.perception, dim=dim)
    reg.create("attention", cfg.attention, dim=dim, seed=0)
    reg.create("schema", cfg.schema)
    if cfg.inverse_model.name != app.WORLD_DEFAULT:
        plugins.to_config_object(
            "inverse_model",
            reg.get("inverse_model", cfg.inverse_model.name).config,
            cfg.inverse_model,
        )


def _task(cfg: DictConfig) -> dict:
    """One Hydra job. Module-level, so launchers that pickle it (joblib, submitit) can.

    Hydra has pointed logging at the job's ``mirrorsim.log`` and the console
    (``conf/hydra/job_logging/mirrorsim.yaml``): what the job says goes to both, once.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    sweep = hc.mode == RunMode.MULTIRUN
    run_dir = Path(hc.runtime.output_dir)
    try:
        # the command has said which plug-ins failed: the job's log records it, quietly
        reg = app.registry(tuple(cfg.plugins.paths), bool(cfg.plugins.strict), announce=False)
        if not (run_dir / "metrics.json").is_file():  # a finished job's log stays as it was
            for line in reg.failures:
                log.warning(line, extra=logs.FILE_ONLY)
        datasets = Path(hc.sweep.dir) / "datasets" if sweep else None
        result = app.execute(cfg, reg, run_dir, datasets, progress=not sweep and on_terminal())
    except MirrorsimError as exc:
        log.error(str(exc))
        raise SystemExit(2) from None
    except interrupt.RunInterrupted:
        raise
    except KeyboardInterrupt:  # before the run began: Hydra's record of it is all there is
        if not sweep:
            interrupt.discard_unfinished(run_dir, None)
        raise
    interrupt.run_finished(result.run_dir)
    m = result.metrics
    # on a terminal a sweep shows its progress bar instead; a job a resumed sweep had already
    # finished is counted when the sweep starts, not printed again
    shown = not (sweep and on_terminal()) and not (sweep and result.reused)
    if shown or not result.reused:
        world_cls = reg.get("world", m["world"]).factory
        line = f"{result.run_dir}: {summary_line(m, world_cls)}"
        log.info(line, extra=logs.SHOWN if shown else logs.FILE_ONLY)
    return m


def _check_first_job_only(self, batch) -> None:
    """Stand-in for Hydra's ``Sweeper.validate_batch_is_legal``.

    Hydra composes every job of a batch in the launching process before any job starts: for the
    1100 jobs of fig5_6 that is a minute with both cores idle. :func:`check_overrides` has already
    composed and checked one job per distinct swept value (command line and experiment alike), and
    every job composes its own config again where it runs, so one job per batch is enough here.
    """
    if batch:
        self.hydra_context.config_loader.load_sweep_config(
            master_config=self.config, sweep_overrides=list(batch[0])
        )


def _hydra_main():
    import hydra
    from hydra.plugins.sweeper import Sweeper

    Sweeper.validate_batch_is_legal = _check_first_job_only
    return hydra.main(config_path=str(app.conf_dir()), config_name="config", version_base=None)(
        _task
    )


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


@quiet_on_closed_pipe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``mirrorsim``."""
    with interrupt.signals():  # SIGTERM and SIGHUP end it as Ctrl-C does
        return _main(argv)


def _main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    flags = {a.split("=", 1)[0] for a in argv}
    overrides = [a for a in argv if not a.startswith("-")]
    modes = sorted({_MODES[f] for f in flags if f in _MODES})
    if len(modes) > 1:
        return _fail(f"{' and '.join(modes)} cannot be combined: give one of them")
    try:
        with logs.console():  # the plug-ins that failed, once, before Hydra takes over
            reg = app.registry(*app.plugin_options(overrides))
        named = name_inverse_model(overrides, reg)
        if named != overrides:
            i = argv.index(overrides[0])
            argv = [*argv[:i], *[a for a in argv[i:] if a.startswith("-")], *named]
            overrides = named
        if not flags & _INFO_FLAGS:
            check_overrides(overrides, reg, multirun="--multirun" in modes)
    except MirrorsimError as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:  # while the plug-ins load or the config is checked
        interrupt.say("interrupted before the run started: nothing was written")
        return interrupt.exit_status()
    sys.argv = [sys.argv[0] if sys.argv else "mirrorsim", *argv]
    if "--multirun" in modes:
        interrupt.shield_workers()
    try:
        _hydra_main()()
        stop_request.check()  # a signal taken where nothing could be raised (numba compiling)
    except KeyboardInterrupt as exc:
        interrupt.ignore_further()
        interrupt.say(interrupt.message(exc))
        return interrupt.exit_status()
    return 0


@quiet_on_closed_pipe
def plugins_main(argv: list[str] | None = None) -> int:
    """Entry point of ``mirrorsim-plugins``: what is loaded, from where, and what it provides."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        reg = app.registry(*app.plugin_options(argv), announce=False)  # FAILED lines below
    except MirrorsimError as exc:
        return _fail(str(exc))
    provided: dict[str, list[str]] = {}
    for kind, regs in reg.components.items():
        for name, r in regs.items():
            provided.setdefault(r.plugin, []).append(f"{kind}={name}")
    for name, info in sorted(reg.info.items()):
        print(f"{name}")
        print(f"  from:       {info.source}")
        print(f"  hooks:      {', '.join(info.hooks) or '-'}")
        print(f"  components: {', '.join(sorted(provided.get(name, []))) or '-'}")
    for line in reg.failures:
        print(f"FAILED {line}")
    return 1 if reg.failures else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
