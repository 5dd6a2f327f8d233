"""Wandering: the robot "moves around randomly" (paper section 5.1).

It draws a move — FORWARD with probability ``forward_prob``, else LEFT or RIGHT with equal
probability — and holds it for a uniformly drawn ``min_steps .. max_steps`` steps, then draws again.
Both the rule inverse model (when no node wins) and the ``random`` baseline wander with this class,
drawing from the generator they are given, so the two behave identically for the same draws.
"""

from __future__ import annotations

import numpy as np

from .actions import FORWARD, LEFT, RIGHT


class Wanderer:
    """Random moves held for a few steps each; ``reset()`` starts a fresh move."""

    def __init__(self, forward_prob: float, min_steps: int, max_steps: int) -> None:
        self.forward_prob = float(forward_prob)
        self.min_steps = int(min_steps)
        self.max_steps = int(max_steps)
        self.reset()

    def reset(self) -> None:
        self.action = FORWARD
        self.left = 0

    def __call__(self, rng: np.random.Generator) -> int:
        if self.left <= 0:
            u = rng.random()
            p = self.forward_prob
            self.action = FORWARD if u < p else (LEFT if u < p + (1 - p) / 2 else RIGHT)
            self.left = int(rng.integers(self.min_steps, self.max_steps + 1))
        self.left -= 1
        return self.action

    @classmethod
    def from_config(cls, config) -> Wanderer:
        return cls(config.wander_forward_prob, config.wander_min_steps, config.wander_max_steps)


class RandomWandering:
    """The ``random`` baseline: a controller that wanders with the controller's generator."""

    def __init__(self, wanderer: Wanderer) -> None:
        self.wanderer = wanderer

    def reset(self) -> None:
        self.wanderer.reset()

    def __call__(self, observation, rng: np.random.Generator) -> int:
        return self.wanderer(rng)

    def kernel(self) -> Wanderer | None:
        """What the compiled recall loop (``fused.py``) takes: its :class:`Wanderer`, whose
        ``action`` and ``left`` it reads and leaves as the calls would (drawing by it, in
        Python); None for a subclass whose ``__call__`` is its own, or another wanderer."""
        if type(self).__call__ is not RandomWandering.__call__:
            return None
        return self.wanderer if type(self.wanderer) is Wanderer else None
