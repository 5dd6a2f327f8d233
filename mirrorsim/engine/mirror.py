"""The mirror system: attention-network nodes hard-wired, one to one, to motor schemas.

The coupling is driven by the network's node lifecycle (the paper, section 2.1): when a node is
created a schema is created with it, when the node is updated in response to a stimulus the schema
is updated with that same stimulus, and when the node is deleted so is its schema. Schemas are keyed
by the node's stable id, so ``set(mirror.schemas) == set(network.node_ids)`` after every step.

In recall the winning node activates its schema, whose target goes to the inverse model; a novel
input wins no node (-1) and gives no target. How long a node has been winning (a schema's target
may depend on it) is kept by :func:`mirrorsim.engine.recognition.note_winner`, the function the
compiled recall loops call.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np

from mirrorsim.components import Attention, SchemaUpdate

NodeEvent = Callable[..., None]


class MirrorSystem:
    """Couples an attention network to one motor schema per node.

    Args:
        attention: the network; the mirror system becomes its ``listener``.
        schema_update: creates and updates schemas.
        on_added, on_updated, on_removed: optional observers, called after the schema changed
            (the scheduler wires the plug-in observer hooks here).
    """

    def __init__(
        self,
        attention: Attention,
        schema_update: SchemaUpdate,
        on_added: NodeEvent | None = None,
        on_updated: NodeEvent | None = None,
        on_removed: NodeEvent | None = None,
    ) -> None:
        self.attention = attention
        self.schema_update = schema_update
        self.schemas: dict[int, Any] = {}
        self._on_added, self._on_updated, self._on_removed = on_added, on_updated, on_removed
        # the recall's winner bookkeeping (mirrorsim.engine.recognition.note_winner): the last
        # winner and how long it has been winning (the compiled recall loops read and set them)
        self._last_winner = -1
        self._run_length = 0
        self._nodes: tuple[np.ndarray, np.ndarray] | None = None  # (ids, weights) for recall
        #: Whether node_updated events are needed at all: not when schemas read their node's vector
        #: and nobody observes updates (the network then skips telling; the learning hot path).
        self.wants_updates = on_updated is not None or getattr(
            schema_update, "wants_node_updates", not getattr(schema_update, "follows_node", False)
        )
        # optional parts of a schema update (``plugins/schemas.py``'s ``sequence``): told which
        # node's chunk each learning stimulus fell in, and where a demonstration episode begins
        self._observed = getattr(schema_update, "observed", None)
        self._begin = getattr(schema_update, "begin_sequence", None)
        #: whether ``target`` reads the perceived stimulus (``target(schema, step, weight, x)``)
        self._reads_perception = bool(getattr(schema_update, "reads_perception", False))
        self._removed: dict[int, Any] | None = None  # while learn_sequence tells them afterwards
        attention.listener = self
        # A network handed over with nodes already in it gets a schema per existing node.
        for node_id, weight in zip(attention.node_ids, attention.weights, strict=True):
            self.schemas[int(node_id)] = schema_update.create(weight.copy(), weight.copy())

    # -- the network's lifecycle events ------------------------------------------------------
    def node_added(self, node_id: int, weight: np.ndarray, x: np.ndarray) -> None:
        self._nodes = None
        self.schemas[node_id] = self.schema_update.create(weight, x)
        if self._on_added is not None:
            self._on_added(node_id=node_id, weight=weight)

    def node_updated(self, node_id: int, weight: np.ndarray, x: np.ndarray, rate: float) -> None:
        self.schemas[node_id] = self.schema_update.update(self.schemas[node_id], weight, x, rate)
        if self._on_updated is not None:
            self._on_updated(node_id=node_id, weight=weight)

    def node_removed(self, node_id: int) -> None:
        self._nodes = None
        schema = self.schemas.pop(node_id)
        if self._removed is not None:
            self._removed[node_id] = schema
        if self._on_removed is not None:
            self._on_removed(node_id=node_id)

    # -- learning and recall -------------------------------------------------------------------
    def begin_sequence(self) -> None:
        """A new stretch of demonstration begins (an episode): nothing before it precedes it."""
        if self._begin is not None:
            self._begin()

    def learn(self, x: np.ndarray) -> int:
        """One learning step; returns the index of the winning (or new) node."""
        self._nodes = None
        index = self.attention.learn(x)
        if self._observed is not None:  # the schema of the node whose chunk ``x`` fell in
            self._observed(self.schemas[int(self.attention.node_ids[index])], x)
        return index

    def learn_sequence(self, stimuli: np.ndarray) -> None:
        """Learn each row of ``stimuli`` in order, one stretch of demonstration (it begins a
        sequence).

        Uses the network's own ``learn_sequence`` where it has one (the GWR's is compiled). A
        schema update that observes each stimulus (``observed``) is told them in order once the
        stretch is learnt, each with the schema of the node it fell in (the network names those
        nodes by id, ``learn_sequence(stimuli, ids=True)``, where it can; else step by step)."""
        self._nodes = None
        self.begin_sequence()
        learn_sequence = getattr(self.attention, "learn_sequence", None)
        if self._observed is None:
            if learn_sequence is not None:
                learn_sequence(stimuli)
            else:
                for x in stimuli:
                    self.attention.learn(x)
            return
        if learn_sequence is None or "ids" not in inspect.signature(learn_sequence).parameters:
            for x in stimuli:
                self.learn(x)
            return
        self._removed = {}  # the schemas of nodes removed meanwhile: a row may have fallen in one
        try:
            node_ids = learn_sequence(stimuli, ids=True).tolist()
        finally:
            removed, self._removed = self._removed, None
        schemas, observed = self.schemas, self._observed
        for node_id, x in zip(node_ids, stimuli, strict=True):
            schema = schemas.get(node_id)
            observed(removed[node_id] if schema is None else schema, x)

    def reset_recall(self) -> None:
        """Forget which node won last (call at the start of each recall episode)."""
        self._last_winner, self._run_length = -1, 0

    def recall(
        self, x: np.ndarray, coupling: np.ndarray | None = None
    ) -> tuple[int, np.ndarray | None]:
        """Recognise ``x``; return the winner's index (-1 for none) and its schema's target.

        ``coupling`` (the ``shuffled`` control) rewires the nodes: node ``i`` activates the schema
        of node ``coupling[i]`` (with that node's vector). None: the hard-wired one-to-one.
        """
        winner = self.attention.recognise(x)
        self._last_winner, self._run_length = _note_winner()(
            self._last_winner, self._run_length, winner
        )
        if winner < 0:
            return -1, None
        if self._nodes is None:  # the network is fixed in recall: look its arrays up once
            self._nodes = (self.attention.node_ids, self.attention.weights)
        ids, weights = self._nodes
        k = winner if coupling is None else int(coupling[winner])
        schema = self.schemas[int(ids[k])]
        if self._reads_perception:
            return winner, self.schema_update.target(schema, self._run_length, weights[k], x)
        return winner, self.schema_update.target(schema, self._run_length, weights[k])

    # -- a compiled recall loop's (mirrorsim.kernels) ------------------------------------------
    def recall_state(self) -> tuple[int, int]:
        """The recall's winner bookkeeping: the last winner (-1: none) and how long it has been
        winning (:func:`mirrorsim.engine.recognition.note_winner`'s two)."""
        return self._last_winner, self._run_length

    def resume_recall(self, last_winner: int, run_length: int) -> None:
        """Take the winner bookkeeping that recall steps made elsewhere left (a compiled loop)."""
        self._last_winner, self._run_length = int(last_winner), int(run_length)

    def undeclared(self) -> str | None:
        """The component of this mirror system that declares no compiled kernel, in words (the
        attention network or the schema update), or None."""
        from mirrorsim.kernels import NetworkKernel, declared

        if not isinstance(declared(self.attention), NetworkKernel):
            return f"the attention network {type(self.attention).__name__!r}"
        ids, weights = self.attention.node_ids, self.attention.weights
        schemas = [self.schemas[int(i)] for i in ids]
        if self._reads_perception or declared(self.schema_update, schemas, weights) is None:
            return f"the schema update {type(self.schema_update).__name__!r}"
        return None

    def recall_kernel(self, coupling: np.ndarray | None, to_world: Callable) -> Any:
        """This mirror system's recall for a compiled loop (:class:`mirrorsim.kernels.
        RecallKernel`, :data:`~mirrorsim.kernels.NETWORK`): the network's kernel, every node's
        target in world units (``to_world`` of the schema update's ``kernel``, row by row, as
        :meth:`recall` and its recaller make them), ``coupling`` (None: one to one) and the
        winner bookkeeping as its state; None where the network or the schema update declares
        no kernel (:meth:`undeclared`)."""
        from mirrorsim.kernels import NETWORK, NetworkKernel, RecallKernel, declared

        network = self.attention
        net = declared(network)
        if not isinstance(net, NetworkKernel) or self._reads_perception:
            return None
        ids = network.node_ids
        weights = network.weights
        n, dim = len(ids), weights.shape[1]
        targets = declared(self.schema_update, [self.schemas[int(i)] for i in ids], weights)
        if targets is None:
            return None
        rows = [np.asarray(to_world(targets[k]), dtype=float) for k in range(n)]
        matrix = np.array(rows, dtype=float).reshape(n, dim)
        links = np.arange(max(n, 1), dtype=np.int64)
        if coupling is not None:
            links[:n] = np.asarray(coupling, dtype=np.int64)
        kernel = RecallKernel(NETWORK, matrix, net.novel_sq, net.weights[:n], net.half_sq[:n],
                              links)  # fmt: skip
        kernel.state[0]["last_winner"], kernel.state[0]["run_length"] = self.recall_state()
        return kernel

    def targets(self) -> np.ndarray:
        """Every node's first target, in node order (for saving next to the weights): for a
        schema that reads the perception, ``target(schema, 0, weight)`` with no perception (the
        ``sequence`` schema's: the successor of its key nearest the node's vector)."""
        ids = self.attention.node_ids
        if len(ids) == 0:
            return np.zeros((0, self.attention.weights.shape[1]))
        weights = self.attention.weights
        return np.stack(
            [
                self.schema_update.target(self.schemas[int(i)], 0, w)
                for i, w in zip(ids, weights, strict=True)
            ]
        )


def _note_winner() -> Callable[..., tuple[int, int]]:
    """:func:`mirrorsim.engine.recognition.note_winner`, the compiled recall loops' own (imported at
    the first recall: numba is not imported with this module)."""
    global _noted
    if _noted is None:
        from mirrorsim.engine.recognition import note_winner

        _noted = note_winner
    return _noted


_noted: Callable[..., tuple[int, int]] | None = None
