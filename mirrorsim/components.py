"""The component contracts the mirror system is assembled from.

Each component kind is supplied by plug-ins (see :mod:`mirrorsim.hookspecs`) and configured by its
own Hydra group. These protocols say what the scheduler and the mirror system call.

Any component may also declare a compiled kernel, by an optional ``kernel`` method (not part of
the protocols: a component without one is still one): the record a world's compiled recall loop
computes with (:mod:`mirrorsim.kernels`). A recall whose components all declare one may run
compiled; any other runs in the Python step loop, as the run's log says once.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from mirrorsim.world import Observation


@runtime_checkable
class Perception(Protocol):
    """Turns the world's raw stimulus into the vector the attention network sees.

    ``fit`` is called once with the recorded, in-context stimuli, before learning. ``__call__`` must
    be deterministic for a given generator state; noise is drawn from ``rng`` only. ``to_world``
    maps a vector back into the world's raw units, so a node vector can serve as a motor target.

    Optional: ``kernel() -> PerceptionKernel | None`` (:class:`mirrorsim.kernels.
    PerceptionKernel`): the scaling and noise a compiled recall loop applies for it, exactly
    what ``__call__`` computes (the ``minmax`` perception's).
    """

    dim: int

    def fit(self, stimuli: np.ndarray) -> None: ...

    def __call__(self, stimulus: np.ndarray, rng: np.random.Generator) -> np.ndarray: ...

    def to_world(self, vector: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class Attention(Protocol):
    """A growing network that categorises stimuli into nodes (``mirrorsim.gwr`` is the reference).

    Nodes carry stable ids (``node_ids``); a listener, if set, is told of every node added, moved
    or removed, which is how motor schemas follow their nodes.

    Optional: ``learn_sequence(stimuli) -> winners`` learns the rows of a ``(T, dim)`` array in
    order, as ``learn`` on each would (the learning phase uses it when present: one call instead
    of T; the GWR runs it compiled).

    Optional: ``kernel() -> NetworkKernel | None`` (:class:`mirrorsim.kernels.NetworkKernel`):
    the arrays its ``recognise`` is :func:`mirrorsim.engine.recognition.recognise` of (the GWR's).
    """

    weights: np.ndarray
    node_ids: np.ndarray
    listener: Any

    def learn(self, x: np.ndarray) -> int: ...

    def recognise(self, x: np.ndarray) -> int: ...

    def __len__(self) -> int: ...


class NodeListener(Protocol):
    """Told by the attention network of each change to a node (ids are stable, indices shift)."""

    def node_added(self, node_id: int, weight: np.ndarray, x: np.ndarray) -> None: ...

    def node_updated(
        self, node_id: int, weight: np.ndarray, x: np.ndarray, rate: float
    ) -> None: ...

    def node_removed(self, node_id: int) -> None: ...


@runtime_checkable
class SchemaUpdate(Protocol):
    """Creates and updates the motor schema hard-wired to each node.

    A schema is any object; ``target(schema, step, weight)`` returns the motor target it holds, as a
    vector in the attention network's space. ``weight`` is its node's current vector; ``step``
    counts the consecutive steps the same node has won, so sequence schemas can play their targets
    in order. A schema update whose target *is* the node vector sets ``follows_node = True``: its
    schemas then need no ``update`` call when their node moves (they read the node instead).

    Optional parts (``plugins/schemas.py``'s ``sequence`` has them all): ``wants_node_updates``
    (False: no ``update`` calls needed, whatever ``follows_node`` says); ``observed(schema, x)``,
    told after every learning step the schema of the node whose chunk ``x`` fell in (the node
    created for it or the winner); ``begin_sequence()``, told where a demonstration episode
    begins; and ``reads_perception = True``, for a ``target(schema, step, weight, x)`` that reads
    the perceived stimulus ``x``; ``kernel(schemas, weights) -> (N, dim) array | None``: every
    node's target (``schemas`` and ``weights`` in node order), where each is fixed in recall
    (read of neither the step nor the perception: ``single_target``'s, the node vectors), for a
    compiled recall loop.
    """

    def create(self, weight: np.ndarray, x: np.ndarray) -> Any: ...

    def update(self, schema: Any, weight: np.ndarray, x: np.ndarray, rate: float) -> Any: ...

    def target(self, schema: Any, step: int, weight: np.ndarray) -> np.ndarray: ...


@runtime_checkable
class InverseModel(Protocol):
    """Turns a motor target plus the current state into a motor command.

    ``target`` is in the world's raw stimulus units (``Perception.to_world`` of the schema target),
    or ``None`` when no node won (the world's 'no command' behaviour: hold posture, wander).
    It may also have ``prepare(folder)``, called once by the run before recall with the folder the
    recording is cached in (``docs/plugins.md``); it is optional, so not part of the protocol.
    Optional too: ``kernel()``, the record a world's compiled recall loop takes for it (each
    world its own: the B21's ``rules.RulesKernel``), and ``resume(kernel, ...)``, which takes the
    state the loop leaves in it back.
    """

    def reset(self, rng: np.random.Generator) -> None: ...

    def command(self, target: np.ndarray | None, observation: Observation) -> Any: ...
