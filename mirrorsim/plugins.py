"""The plug-in manager: finds plug-ins, loads each on its own, and registers their components.

Plug-ins come from three places, all loaded the same way:

1. the ``mirrorsim`` entry-point group (the built-ins in ``plugins/`` are declared there too);
2. folders named in ``plugins.paths`` (or the ``MIRRORSIM_PLUGIN_PATH`` environment variable,
   ``os.pathsep``-separated): every ``*.py`` module and every package in them;
3. objects registered from code with :func:`register` (tests, notebooks).

A plug-in that fails to import, declares a hook with a wrong signature or a misspelt hook name is
skipped and named in one line of :attr:`Registry.failures` (which
:func:`mirrorsim.application.assembly.registry` logs as a warning, once); with ``strict=True`` that
is fatal (a :class:`PluginError`).
"""

from __future__ import annotations

import copy
import importlib
import importlib.metadata
import os
from collections import OrderedDict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import pluggy

from mirrorsim import hookspecs, user_plugins
from mirrorsim.config import ComponentConfig, WorldConfig
from mirrorsim.errors import ConfigError, MirrorsimError, PluginError

#: Component kind -> (registration hook, config group). The group is also the kind's name.
KINDS: dict[str, str] = {
    "world": "register_worlds",
    "perception": "register_perceptions",
    "attention": "register_attention",
    "schema": "register_schemas",
    "inverse_model": "register_inverse_models",
}
#: Old hook name -> its kind: still collected (pluggy warns a plug-in that implements one)
RENAMED_HOOKS: dict[str, str] = {"register_schema_updates": "schema"}

ENTRY_POINT_GROUP = "mirrorsim"
PATH_ENV = user_plugins.PATH_ENV


@dataclass(frozen=True)
class Registration:
    """One component a plug-in registered."""

    kind: str
    name: str
    factory: Callable[..., Any]
    config: type
    plugin: str


@dataclass
class PluginInfo:
    """Where a loaded plug-in came from and what it implements."""

    name: str
    source: str
    hooks: list[str] = field(default_factory=list)


class Registry:
    """The loaded plug-ins and every component they registered, by kind and name."""

    def __init__(self, pm: pluggy.PluginManager, info: dict[str, PluginInfo], failures: list[str]):
        self.pm = pm
        self.info = info
        self.failures = failures
        self.components: dict[str, dict[str, Registration]] = {kind: {} for kind in KINDS}
        hooks = [(kind, hook) for kind, hook in KINDS.items()] + [
            (kind, hook) for hook, kind in RENAMED_HOOKS.items()
        ]
        for kind, hook_name in hooks:
            for impl in getattr(pm.hook, hook_name).get_hookimpls():
                self._collect(kind, impl, hook_name)

    def _collect(self, kind: str, impl: pluggy.HookImpl, hook_name: str) -> None:
        def register(name: str, factory: Callable[..., Any], config: type | None = None) -> None:
            if name in self.components[kind]:
                other = self.components[kind][name].plugin
                raise PluginError(
                    f"plug-in {impl.plugin_name!r} registers {kind} {name!r}, "
                    f"which plug-in {other!r} already registered"
                )
            if config is None:
                config = WorldConfig if kind == "world" else ComponentConfig
            if not (is_dataclass(config) and hasattr(config, "__dataclass_fields__")):
                raise PluginError(
                    f"plug-in {impl.plugin_name!r} registers {kind} {name!r} with a config that "
                    "is not a dataclass"
                )
            if "name" not in config.__dataclass_fields__:
                raise PluginError(
                    f"plug-in {impl.plugin_name!r} registers {kind} {name!r} with a config "
                    "dataclass that has no 'name' field (subclass mirrorsim.config.ComponentConfig)"
                )
            self.components[kind][name] = Registration(
                kind, name, factory, config, impl.plugin_name
            )

        try:
            impl.function(register=register)
        except MirrorsimError:
            raise
        except Exception as exc:  # a plug-in's own bug: name it, in one line
            raise PluginError(
                f"plug-in {impl.plugin_name!r} failed in {hook_name}: {type(exc).__name__}: {exc}"
            ) from exc

    def names(self, kind: str) -> list[str]:
        """The registered names of one kind, sorted."""
        return sorted(self.components[kind])

    def get(self, kind: str, name: str) -> Registration:
        """The registration of ``name``; a :class:`ConfigError` naming the choices if unknown."""
        try:
            return self.components[kind][name]
        except KeyError:
            choices = ", ".join(self.names(kind)) or "none"
            raise ConfigError(self.unknown(kind, name, choices)) from None

    def unknown(self, kind: str, name: str, choices: str) -> str:
        """The sentence for an unknown component ``name``: where a plug-in of that name failed to
        load, that (the likelier cause than a typo), then the ``choices``."""
        failed = [f for f in self.failures if f.startswith(f"plug-in {name!r} ")]
        why = f" ({failed[0]})" if failed else ""
        return f"unknown {kind} {name!r}{why}; available: {choices}"

    def store_configs(self) -> None:
        """Put every component's config dataclass into Hydra's ConfigStore as ``<kind>/<name>``."""
        from hydra.core.config_store import ConfigStore

        cs = ConfigStore.instance()
        for kind, regs in self.components.items():
            for name, reg in regs.items():
                cs.store(group=kind, name=name, node=reg.config(name=name), provider=reg.plugin)

    def create(self, kind: str, node: Any, **kwargs: Any) -> Any:
        """Build a component from its config node, a dataclass instance or just its name.

        Range checks (the config's ``__post_init__``) run here and fail as one-line ``ConfigError``.
        """
        name = node if isinstance(node, str) else node.name
        reg = self.get(kind, name)
        if isinstance(node, str):
            config = reg.config(name=name)
        elif is_dataclass(node):
            config = node
        else:
            config = to_config_object(kind, reg.config, node)
        try:
            return reg.factory(config, **kwargs)
        except ConfigError as exc:
            raise ConfigError(prefix_option(kind, str(exc), reg.config)) from None
        except MirrorsimError:
            raise
        except Exception as exc:
            raise PluginError(
                f"{kind} {name!r} from plug-in {reg.plugin!r} failed to build: "
                f"{type(exc).__name__}: {exc}"
            ) from exc


def prefix_option(kind: str, message: str, config: type) -> str:
    """``"novelty must be ..."`` -> ``"attention.novelty must be ..."`` when it names a field."""
    first = message.split(" ", 1)[0]
    fields = getattr(config, "__dataclass_fields__", {})
    if first.startswith(f"{kind}."):
        return message  # already a full path
    if first.split(".", 1)[0] in fields:
        return f"{kind}.{message}"
    return f"{kind}: {message}"


#: config objects already made in this process, by (kind, schema, the node's plain values):
#: a sweep's jobs build the same world, perception and schema configs again and again (a merge
#: into the structured schema costs 1-14 ms each, ~50 ms of a fig5_6 job), and only the swept
#: values differ. Each caller gets its own copy.
_MADE: OrderedDict[tuple, Any] = OrderedDict()
_MADE_KEPT = 64


def to_config_object(kind: str, schema: type, node: Any) -> Any:
    """Turn a composed config node into its dataclass, running its ``__post_init__`` checks.

    A node equal to one made before in this process (the same kind, schema and plain values)
    gives a copy of that object, checked then; a node whose checks fail is never kept."""
    key = _plain_key(kind, schema, node)
    if key is not None and key in _MADE:
        _MADE.move_to_end(key)
        return copy.deepcopy(_MADE[key])
    made = _to_config_object(kind, schema, node)
    if key is not None:
        _MADE[key] = copy.deepcopy(made)
        while len(_MADE) > _MADE_KEPT:
            _MADE.popitem(last=False)
    return made


def _plain_key(kind: str, schema: type, node: Any) -> tuple | None:
    """What makes the config object of ``node``: its kind, its schema and its plain values, or
    None where the node does not give them plainly (an interpolation it cannot resolve alone)."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    try:
        plain = OmegaConf.to_container(node, resolve=True)
    except (OmegaConfBaseException, ValueError, TypeError):
        return None
    return kind, schema, repr(plain)


def _to_config_object(kind: str, schema: type, node: Any) -> Any:
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    merged = None
    try:
        merged = OmegaConf.merge(OmegaConf.structured(schema), node)
        return OmegaConf.to_object(merged)
    except (ConfigError, OmegaConfBaseException) as exc:
        cause = exc if isinstance(exc, ConfigError) else exc.__cause__
        if not isinstance(cause, ConfigError):
            raise ConfigError(f"{kind}: {str(exc).splitlines()[0]}") from None
        where = _failing_child(merged) if merged is not None else ""
        message = str(cause)
        if where and not message.startswith((f"{where}.", f"{kind}.")):
            message = f"{where}.{message}"  # a nested dataclass's check knows only its own field
        raise ConfigError(prefix_option(kind, message, schema)) from None


def _failing_child(node: Any, path: str = "") -> str:
    """The dotted path of the innermost nested config whose own checks fail ('' for the node)."""
    from omegaconf import DictConfig, OmegaConf

    for key in node:
        child = node._get_node(key)
        if isinstance(child, DictConfig) and child._metadata.object_type not in (None, dict):
            try:
                OmegaConf.to_object(child)
            except Exception:
                inner = f"{path}.{key}" if path else str(key)
                return _failing_child(child, inner) or inner
    return ""


# -- loading -------------------------------------------------------------------------------------
def _hook_names(pm: pluggy.PluginManager, plugin: Any) -> list[str]:
    return sorted(
        caller.name for caller in pm.get_hookcallers(plugin) or [] if caller.name != "__nothing__"
    )


def _add(
    pm: pluggy.PluginManager,
    plugin: Any,
    name: str,
    source: str,
    info: dict[str, PluginInfo],
    failures: list[str],
) -> None:
    """Register one plug-in, refusing it whole if it breaks the hook contract."""
    if pm.is_registered(plugin) or pm.has_plugin(name):
        return
    try:
        pm.register(plugin, name=name)
    except (pluggy.PluginValidationError, ValueError) as exc:
        failures.append(f"plug-in {name!r} from {source} was not loaded: {_one_line(exc)}")
        return
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        pm.unregister(plugin)
        failures.append(f"plug-in {name!r} from {source} was not loaded: {_one_line(exc)}")
        return
    info[name] = PluginInfo(name, source, _hook_names(pm, plugin))


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return (
        f"{type(exc).__name__}: {text}"
        if not isinstance(exc, pluggy.PluginValidationError)
        else text
    )


def _load_entry_points(pm, info, failures) -> None:
    for ep in sorted(
        importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name
    ):
        source = f"entry point {ep.value}"
        try:
            plugin = ep.load()
        except Exception as exc:
            failures.append(f"plug-in {ep.name!r} from {source} failed to import: {_one_line(exc)}")
            continue
        _add(pm, plugin, ep.name, source, info, failures)


def _load_folder(folder: Path, pm, info, failures) -> None:
    if not folder.is_dir():
        failures.append(f"plug-in folder {str(folder)!r} does not exist")
        return
    package = user_plugins.add_folder(folder)
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith(("_", ".")):
            continue
        if entry.is_file() and entry.suffix == ".py":
            stem = entry.stem
        elif entry.is_dir() and (entry / "__init__.py").is_file():
            stem = entry.name
        else:
            continue
        source = f"path {entry}"
        try:
            module = importlib.import_module(f"{package}.{stem}")
        except Exception as exc:
            failures.append(f"plug-in {stem!r} from {source} failed to import: {_one_line(exc)}")
            continue
        _add(pm, module, stem, source, info, failures)


#: The plug-ins added from code (:func:`register`), with their names: the process's own list,
#: which every registry loaded afterwards includes.
_from_code: list[tuple[Any, str]] = []


def register(plugin: Any, name: str | None = None) -> None:
    """Add a plug-in object from code (it joins every registry built afterwards)."""
    _from_code.append((plugin, name or getattr(plugin, "__name__", repr(plugin))))


def unregister(plugin: Any) -> None:
    """Remove a plug-in added with :func:`register`."""
    _from_code[:] = [(p, n) for p, n in _from_code if p is not plugin]


def registered() -> tuple[tuple[Any, str], ...]:
    """The plug-ins added from code (:func:`register`) and their names, in order."""
    return tuple(_from_code)


def plugin_paths(paths: Iterable[str] = ()) -> list[Path]:
    """``paths`` plus the folders in ``MIRRORSIM_PLUGIN_PATH``, each folder once (a folder
    loaded here is exported there for the sweep's workers, which are given it both ways)."""
    env = [p for p in os.environ.get(PATH_ENV, "").split(os.pathsep) if p]
    folders: dict[Path, Path] = {}
    for p in [*paths, *env]:
        folder = Path(p).expanduser()
        folders.setdefault(folder.resolve(), folder)
    return list(folders.values())


def load(paths: Iterable[str] = (), strict: bool = False) -> Registry:
    """Load every plug-in and return the registry of their components.

    Args:
        paths: extra plug-in folders (config ``plugins.paths``).
        strict: raise :class:`PluginError` on the first plug-in that fails, instead of warning.
    """
    pm = pluggy.PluginManager(hookspecs.PROJECT)
    pm.add_hookspecs(hookspecs)
    info: dict[str, PluginInfo] = {}
    failures: list[str] = []
    _load_entry_points(pm, info, failures)
    for folder in plugin_paths(paths):
        _load_folder(folder, pm, info, failures)
    for plugin, name in _from_code:
        _add(pm, plugin, name, "register()", info, failures)
    if failures and strict:
        raise PluginError(failures[0])
    # each failure is said once by whoever loads for the user
    # (mirrorsim.application.assembly.registry), not here: a sweep loads the plug-ins again in every
    # worker
    return Registry(pm, info, failures)
