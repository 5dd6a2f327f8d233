"""Built-in motor-schema update mechanisms: ``single_target`` (default) and ``sequence``."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from mirrorsim import hookimpl
from mirrorsim.config import ComponentConfig, require


class SingleTarget:
    """One representative target per node: the node vector itself (paper, section 2.1).

    The paper found a single target sufficient for both tasks, and "such a representative is
    already available in the system through the SOFM node vector". So the schema keeps no copy of
    its own that would have to be moved in step with its node: it is created and deleted with the
    node, and its target is always the node's current vector (``follows_node``).
    """

    follows_node = True

    def create(self, weight: np.ndarray, x: np.ndarray) -> None:
        return None

    def update(self, schema: None, weight: np.ndarray, x: np.ndarray, rate: float) -> None:
        return None  # nothing to move: the target is read from the node

    def target(self, schema: None, step: int, weight: np.ndarray) -> np.ndarray:
        return weight

    def kernel(self, schemas, weights: np.ndarray) -> np.ndarray | None:
        """Every node's target for a compiled recall loop: fixed in recall, its node's vector
        (``weights``, in node order); None for a subclass whose ``target`` is its own."""
        if type(self).target is not SingleTarget.target:
            return None
        return np.asarray(weights, dtype=float)


@dataclass
class SequenceConfig(ComponentConfig):
    """Options of the ``sequence`` schema.

    Attributes:
        length: most keys one schema holds (each key a point of its node's chunk with the target
            that followed it).
        spacing: a stimulus of the node's chunk further than this (Euclidean, network units) from
            every key starts a new key while there is room; otherwise it refines the nearest key.
        lead: learning steps between a stimulus and the target that followed it (its successor):
            ``lead`` steps later in the same demonstration episode. 0: the target is the stimulus
            itself (the key's own state; in solo recall it does not move on).
        hold: in recall, while the same node keeps winning, every ``hold`` steps the target moves
            one successor further along the schema (the successor of the key nearest the last
            target): a sequence played in order, re-anchored on what is perceived whenever the
            winner changes. 0: never (the next target is always the perceived state's).
    """

    length: int = 8
    spacing: float = 0.3
    lead: int = 100
    hold: int = 50

    def __post_init__(self) -> None:
        require(self.length >= 1, "length", f"must be at least 1, got {self.length}")
        require(self.spacing > 0, "spacing", f"must be positive, got {self.spacing}")
        require(self.lead >= 0, "lead", f"must be at least 0, got {self.lead}")
        require(self.hold >= 0, "hold", f"must be at least 0, got {self.hold}")


class Successors:
    """One node's sequence schema: keys along the node's chunk, each with what followed it.

    ``keys[j]`` is the running mean of the stimuli of the node's chunk that key ``j`` stands for,
    ``targets[j]`` the running mean of the stimuli ``lead`` steps after each of them, and
    ``counts[j]`` how many there were (views of the first ``len(self)`` rows of room for
    ``length`` keys).
    """

    __slots__ = ("_keys", "_targets", "_counts", "_n")

    def __init__(self, dim: int, length: int) -> None:
        self._keys = np.zeros((length, dim))
        self._targets = np.zeros((length, dim))
        self._counts = np.zeros(length)
        self._n = 0

    def __len__(self) -> int:
        return self._n

    @property
    def keys(self) -> np.ndarray:
        return self._keys[: self._n]

    @property
    def targets(self) -> np.ndarray:
        return self._targets[: self._n]

    @property
    def counts(self) -> np.ndarray:
        return self._counts[: self._n]

    def nearest(self, x: np.ndarray) -> int:
        """The key nearest to ``x`` (squared Euclidean distance); -1 with no key yet."""
        if not self._n:
            return -1
        gap = self._keys[: self._n] - x
        return int(np.einsum("ij,ij->i", gap, gap).argmin())

    def learn(self, key: np.ndarray, target: np.ndarray, spacing: float) -> None:
        """Take in one stimulus of the chunk (``key``) and the one that followed it."""
        n = self._n
        if n:
            gap = self._keys[:n] - key
            d2 = np.einsum("ij,ij->i", gap, gap)
            j = int(d2.argmin())
            if n == len(self._counts) or d2[j] <= spacing * spacing:
                count = self._counts[j] = self._counts[j] + 1.0
                rate = 1.0 / count  # a running mean: each stimulus weighs the same
                self._keys[j] += rate * (key - self._keys[j])
                self._targets[j] += rate * (target - self._targets[j])
                return
        self._keys[n], self._targets[n], self._counts[n] = key, target, 1.0
        self._n = n + 1


class SequenceTargets:
    """Each node's schema holds the targets that followed its chunk of the demonstration.

    The paper's on-going work (section 2.1): "a sequence of motor targets in each schema with
    heuristics to update them". A node stands for a temporal chunk of the demonstration; its schema
    keeps up to ``length`` keys along that chunk, each with the running mean of the stimuli that
    came ``lead`` steps after the chunk's stimuli it stands for (:class:`Successors`).

    The heuristic, online: every learning step the mirror system tells the schema update which
    node's chunk the stimulus fell in (the node created for it, or the winner:
    :meth:`observed`); ``lead`` steps later, when the stimulus that followed it arrives, the
    schema takes the pair in: a pair whose stimulus is further than ``spacing`` from every key
    starts a new key while there is room, any other refines the nearest key. No pair spans two
    demonstration episodes (:meth:`begin_sequence`).

    In recall the schema hands the inverse model the *next* target: the successor of its key
    nearest to what is perceived now, passing over successors already reached (within half
    ``spacing`` of the perception); and while its node keeps winning, every ``hold`` steps one
    successor further (the next target after the last one, at most ``length`` hops), so a node
    whose chunk is a pause, or a state the imitator cannot leave by its own target, plays on.
    Watching the demonstrator that leads it by ``lead`` steps; perceiving only itself
    (``world.recall.mode=solo``) it is what moves the imitator on.
    """

    #: its targets are its own, not its node's vector: no node_updated events are needed
    follows_node = False
    wants_node_updates = False
    #: ``target`` reads the perceived stimulus
    reads_perception = True

    def __init__(self, config: SequenceConfig) -> None:
        self.config = config
        self._lead, self._spacing = config.lead, config.spacing
        self._pending: deque[tuple[Successors, np.ndarray]] = deque()

    def create(self, weight: np.ndarray, x: np.ndarray) -> Successors:
        return Successors(len(weight), self.config.length)

    def update(self, schema: Successors, weight, x, rate) -> Successors:
        return schema  # what it learns comes through observed(), a step at a time

    def begin_sequence(self) -> None:
        """A new demonstration episode: what is pending has no successor in it."""
        self._pending.clear()

    def observed(self, schema: Successors, x: np.ndarray) -> None:
        """This learning step's stimulus ``x`` fell in the chunk of ``schema``'s node."""
        pending = self._pending
        x = np.array(x, dtype=float)
        pending.append((schema, x))
        if len(pending) > self._lead:
            owner, key = pending.popleft()  # the stimulus ``lead`` steps ago, followed by ``x``
            owner.learn(key, x, self._spacing)

    def target(
        self, schema: Successors, step: int, weight: np.ndarray, x: np.ndarray | None = None
    ) -> np.ndarray:
        """The next target for the perceived ``x``: the successor of the key nearest to it, passing
        over keys whose successor ``x`` already is (within half ``spacing``: a target reached is
        no next target); with ``x`` None, the successor of the key nearest the node's vector. The
        node's vector itself while the schema has no key yet."""
        if x is None:
            j = schema.nearest(weight)
            return weight if j < 0 else schema.targets[j]
        if not len(schema):
            return weight
        target = self._next(schema, x)
        hops = min(step // self.config.hold, self.config.length) if self.config.hold else 0
        for _ in range(hops):  # played on: the next target after the last one
            target = self._next(schema, target)
        return target

    def _next(self, schema: Successors, x: np.ndarray) -> np.ndarray:
        """The successor of the key nearest ``x`` that ``x`` has not reached yet (further than
        half ``spacing`` from it); the nearest key's when every successor is reached."""
        gap = schema.keys - x
        order = np.argsort(np.einsum("ij,ij->i", gap, gap), kind="stable")
        ahead = schema.targets[order] - x
        far = np.einsum("ij,ij->i", ahead, ahead) > (0.5 * self.config.spacing) ** 2
        return schema.targets[order[int(far.argmax())] if far.any() else order[0]]


@hookimpl
def register_schemas(register):
    register("single_target", lambda config: SingleTarget())
    register("sequence", SequenceTargets, config=SequenceConfig)
