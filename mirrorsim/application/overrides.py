"""A command's overrides, composed and checked before anything runs.

The ``mirrorsim`` command checks the jobs its overrides describe before Hydra takes over, and
:func:`mirrorsim.run` and the Gymnasium environments check theirs the same way: each value given
to a component group names a registered component or a preset, one config per distinct swept
value is composed and its components' options checked, and the folders the run will write are
writable. Whatever is wrong ends in one sentence (a :class:`~mirrorsim.errors.ConfigError`), not
Hydra's traceback.
"""

from __future__ import annotations

import importlib.util
from itertools import islice
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mirrorsim import cloning, controls, plugins
from mirrorsim.application import assembly, plain_values
from mirrorsim.errors import ConfigError
from mirrorsim.store import datasets, locations


def first_line(exc: BaseException) -> str:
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
    presets = [p.stem for p in (assembly.conf_dir() / group).glob("*.yaml")]
    names = sorted({*reg.names(group), *presets}) + (
        [assembly.WORLD_DEFAULT] if group == "inverse_model" else []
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
        raise ConfigError(f"cannot read the overrides: {first_line(exc)}") from None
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


def _set_value(cfg: DictConfig, ov) -> DictConfig:
    """``cfg`` with one plain ``key=value`` override (parsed) applied; the typed nodes check the
    value."""
    from omegaconf.errors import OmegaConfBaseException

    changed = cfg.copy()
    try:
        plain_values.set_value(changed, ov)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or ov.key_or_group
        raise ConfigError(f"{key}: {first_line(exc)}") from None
    return changed


def compose(job: list[str], hydra: bool = False) -> DictConfig:
    """The config of the job ``job`` (:func:`mirrorsim.application.assembly.compose`); what Hydra or
    OmegaConf refuses ends in one sentence (a :class:`ConfigError`)."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    try:
        return assembly.compose(job, hydra=hydra)
    except (HydraException, OmegaConfBaseException) as exc:
        cause = exc.__cause__
        message = first_line(exc)
        if "No match in the defaults list" in message and "'world'" in message:
            choice = next((o for o in job if o.startswith("world=")), "world=<name>")
            raise ConfigError(f"select the world with a plus sign: +{choice}") from None
        if isinstance(cause, OmegaConfBaseException):
            key = getattr(cause, "full_key", None)
            detail = first_line(cause)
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
        return compose(first, hydra=True).hydra
    except (ConfigError, AttributeError):
        return None


def _with_sweeper_params(overrides: list[str], node: DictConfig | None) -> list[str]:
    """The command line plus the sweep an experiment config declares (``hydra.sweeper.params``
    of its first job's ``hydra`` node, ``node``); the command line wins for a key both name, as
    in Hydra's basic sweeper."""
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
    node = _hydra_node(given, reg)
    first_job, others = _sweep_plan(_with_sweeper_params(given, node), reg)
    first = compose(first_job)
    groups = set(node.runtime.choices) if node is not None else set()
    for cfg in _variations(first, others, groups):
        if cfg.get("world") is None:
            raise ConfigError(assembly.no_world_message(reg))
        check_config(cfg, reg)
    check_locations(first, first_job, reg, multirun)
    return first


def check_locations(
    cfg: DictConfig, job: list[str], reg: plugins.Registry, multirun: bool | None
) -> None:
    """The folders a run of ``cfg`` writes can be written (:mod:`mirrorsim.store.locations`)."""
    if multirun is not None:
        hydra = OmegaConf.to_container(compose(job, hydra=True).hydra, resolve=False)
        # the folder's name is known only once Hydra runs (a date, the sweep's hash): its
        # fixed part is what can be checked now
        check_launcher(hydra)
        template = str(hydra["sweep" if multirun else "run"]["dir"])
        what = "the sweep folder's location" if multirun else "the run folder's location"
        locations.check_folder(locations.static_prefix(template), what)
        if not multirun and "${" not in template:
            assembly.check_run_folder(Path(template), cfg)  # before Hydra writes its .hydra/ there
    folder = cfg.get("datasets_dir")
    if folder is None and multirun:
        return  # <sweep folder>/datasets: within the folder just checked
    folder = Path(folder or assembly.DEFAULT_DATASETS)
    locations.check_folder(folder, "the recordings' folder (datasets_dir)")
    path = datasets.cache_path(
        folder,
        cfg.world.name,
        assembly.world_hash(cfg.world, reg.get("world", cfg.world.name).factory),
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


def _variations(first: DictConfig, others: list[tuple[int, str, list[str]]], groups: set[str]):
    """The first job's config, then one per other swept value: a plain value is set on a copy of
    the first config (the typed nodes check it), anything else is composed afresh; which is
    which is :func:`mirrorsim.application.plain_values.sets_plain_value`'s to say (``groups``: the
    config groups the first job chose)."""
    yield first
    for i, _value, job in others:
        if sets_in_place(first, job[i], groups):
            yield _set_value(first, parse_one(job[i]))
        else:
            yield compose(job)


def sets_in_place(first: DictConfig, override: str, groups: set[str]) -> bool:
    """Whether the job that differs from ``first``'s in ``override`` alone gets its config by
    setting it on ``first``'s (:func:`mirrorsim.application.plain_values.sets_plain_value`)."""
    return plain_values.sets_plain_value(parse_one(override), first, groups)


def parse_one(override: str):
    """One override, parsed by Hydra's parser (a :class:`ConfigError` where it does not read)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import OverrideParseException

    try:
        return OverridesParser.create().parse_override(override)
    except OverrideParseException as exc:
        raise ConfigError(f"cannot read the override {override!r}: {first_line(exc)}") from None


def check_config(cfg: DictConfig, reg: plugins.Registry) -> None:
    """Build the cheap components once, so range errors surface before anything runs."""
    for key, value in (("seed", cfg.seed), ("world.record_seed", cfg.world.get("record_seed", 0))):
        if int(value) < 0:  # numpy's generators take non-negative seeds only
            raise ConfigError(f"{key} must be a non-negative integer, got {value}")
    world_cls = reg.get("world", cfg.world.name)
    plugins.to_config_object("world", world_cls.config, cfg.world)
    controls.resolve(cfg.controls, getattr(world_cls.factory, "constant_controls", ()))
    own = cloning.declared_names(world_cls.factory)  # (else said once the world is built)
    if own is not None and "baselines" in cfg:
        cloning.resolve(cfg.baselines, own)
    cloning.options(cfg.get("cloning"))  # its ranges
    dim = int(getattr(world_cls.factory, "stimulus_dim", 0) or 2)
    reg.create("perception", cfg.perception, dim=dim)
    reg.create("attention", cfg.attention, dim=dim, seed=0)
    reg.create("schema", cfg.schema)
    if cfg.inverse_model.name != assembly.WORLD_DEFAULT:
        plugins.to_config_object(
            "inverse_model",
            reg.get("inverse_model", cfg.inverse_model.name).config,
            cfg.inverse_model,
        )
