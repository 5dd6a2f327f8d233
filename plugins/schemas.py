"""Built-in motor-schema update mechanisms: ``single_target`` (default) and ``sequence``."""

from __future__ import annotations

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


@dataclass
class SequenceConfig(ComponentConfig):
    """Options of the ``sequence`` schema.

    Attributes:
        length: most targets one schema holds.
        spacing: a stimulus further than this (Euclidean, network units) from the schema's last
            target starts a new target while there is room; otherwise the nearest target moves
            towards it at the node's rate.
        hold: recall steps each target is held before the next one is played.
    """

    length: int = 4
    spacing: float = 0.1
    hold: int = 5

    def __post_init__(self) -> None:
        require(self.length >= 1, "length", f"must be at least 1, got {self.length}")
        require(self.spacing > 0, "spacing", f"must be positive, got {self.spacing}")
        require(self.hold >= 1, "hold", f"must be at least 1, got {self.hold}")


class SequenceTargets:
    """A short, ordered sequence of targets per node (after Marom, Maistros & Hayes 2002).

    While a node keeps winning during learning, its stimuli move along the demonstrated trajectory;
    the heuristic keeps that order: a stimulus far enough from the last target is appended (while
    the schema has room), any other one refines the nearest target. In recall the targets are
    played in order, each for ``hold`` steps of the node winning, the last one held after that.
    """

    def __init__(self, config: SequenceConfig) -> None:
        self.config = config

    def create(self, weight: np.ndarray, x: np.ndarray) -> list[np.ndarray]:
        return [weight.copy()]

    def update(self, schema: list[np.ndarray], weight: np.ndarray, x: np.ndarray, rate: float):
        last = schema[-1]
        if len(schema) < self.config.length and np.linalg.norm(x - last) > self.config.spacing:
            schema.append(np.array(x, dtype=float))
        else:
            nearest = min(range(len(schema)), key=lambda k: float(np.sum((schema[k] - x) ** 2)))
            schema[nearest] += rate * (x - schema[nearest])
        return schema

    def target(self, schema: list[np.ndarray], step: int, weight: np.ndarray) -> np.ndarray:
        return schema[min(step // self.config.hold, len(schema) - 1)]


@hookimpl
def register_schema_updates(register):
    register("single_target", lambda config: SingleTarget())
    register("sequence", SequenceTargets, config=SequenceConfig)
