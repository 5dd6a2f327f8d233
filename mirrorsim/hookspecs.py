"""The plug-in contract: one hookspec per component kind, plus observer hooks.

A plug-in is a module (or an object) with functions marked ``@mirrorsim.hookimpl`` whose names are
the hooks below. Component hooks receive a ``register`` callable::

    register(name, factory, config=None)

``name`` is what a user types (``+world=<name>``, ``attention=<name>``); ``factory(config, **kw)``
builds the component from its config node; ``config`` is a dataclass whose fields are the
component's options and defaults. It is stored in Hydra's ConfigStore under the hook's group, so
``+world=<name> world.<field>=<value>`` works without any YAML file.

Observer hooks are called in the order plug-ins were registered; their return values are ignored.
Each gets the :class:`~mirrorsim.engine.scheduler.Run` being stepped as ``run``.
"""

from __future__ import annotations

from typing import Any

import pluggy

PROJECT = "mirrorsim"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


# -- components ----------------------------------------------------------------------------------
@hookspec
def register_worlds(register):
    """Register worlds (config group ``world``).

    Called once when plug-ins are loaded. ``factory(config)`` returns a
    :class:`mirrorsim.world.World`.
    """


@hookspec
def register_perceptions(register):
    """Register perception components (config group ``perception``).

    Called once when plug-ins are loaded. ``factory(config, dim)`` returns a
    :class:`mirrorsim.components.Perception` for stimuli of length ``dim``.
    """


@hookspec
def register_attention(register):
    """Register attention networks (config group ``attention``).

    Called once when plug-ins are loaded. ``factory(config, dim, seed)`` returns a
    :class:`mirrorsim.components.Attention` for vectors of length ``dim``.
    """


@hookspec
def register_schemas(register):
    """Register motor-schema update mechanisms (config group ``schema``).

    Called once when plug-ins are loaded. ``factory(config)`` returns a
    :class:`mirrorsim.components.SchemaUpdate`.
    """


@hookspec(
    warn_on_impl=DeprecationWarning(
        "the hook register_schema_updates is now register_schemas, after its config group schema"
    )
)
def register_schema_updates(register):
    """The old name of :func:`register_schemas`: still called, with a DeprecationWarning."""


@hookspec
def register_inverse_models(register):
    """Register inverse models (config group ``inverse_model``).

    Called once when plug-ins are loaded. ``factory(config, world)`` returns a
    :class:`mirrorsim.components.InverseModel` for that world instance.
    """


# -- observers -----------------------------------------------------------------------------------
@hookspec
def on_step_end(run: Any, phase: str, episode: int, step: int) -> None:
    """After every step of the record, learn and recall phases (and each control's and each
    baseline's recall: ``run.driver`` says what drives the learner's body, ``mirror`` for the
    learned mirror system, else the control's or baseline's name).

    Only called when some plug-in implements it, so an unobserved run pays nothing for it.
    """


@hookspec
def on_episode_end(run: Any, phase: str, episode: int) -> None:
    """After the last step of each episode of each phase."""


@hookspec
def on_run_end(run: Any, metrics: dict) -> None:
    """Once per run of the ``mirrorsim`` command (or :func:`mirrorsim.run`), after recall,
    evaluation and the run's figures, with its whole record just before ``metrics.json`` is
    written.

    ``metrics`` is what ``metrics.json`` will hold: the world's measures (each control's and
    baseline's as ``<measure>_<name>``), the network's counts (``nodes``, ``edges``,
    ``*_steps``), the run's identity (``world``, ``seed``, ``novelty``, ``attention``, ...), its
    timings (``*_s``, ``duration_s``), ``config_hash`` and ``complete``. A key added here is
    written with the rest (docs/plugins.md).
    """


@hookspec
def on_node_added(run: Any, node_id: int, weight: Any) -> None:
    """When the attention network adds a node (and the mirror system its schema)."""


@hookspec
def on_node_updated(run: Any, node_id: int, weight: Any) -> None:
    """When a node (and so its schema) is moved towards a stimulus."""


@hookspec
def on_node_removed(run: Any, node_id: int) -> None:
    """When a node (and so its schema) is deleted."""
