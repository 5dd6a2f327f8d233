"""Agent entities: the scripted demonstrator and the imitator with its mirror and motor systems.

Agents follow Mesa's shape: each has a ``unique_id``, a reference to the ``model`` (the
:class:`~mirrorsim.engine.scheduler.Run`) and a ``step()`` that the scheduler calls once per step,
after the run has taken this step's observation (``model.observation``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mirrorsim.components import InverseModel, Perception
from mirrorsim.engine.mirror import MirrorSystem
from mirrorsim.world import Controller


class Agent:
    """Base agent: identity, model and a per-agent random generator."""

    def __init__(self, unique_id: str, model: Any, rng: np.random.Generator) -> None:
        self.unique_id = unique_id
        self.model = model
        self.rng = rng

    def step(self) -> None:
        raise NotImplementedError


class Demonstrator(Agent):
    """Drives the demonstrator's body with the world's scripted controller."""

    def __init__(self, unique_id, model, rng, controller: Controller) -> None:
        super().__init__(unique_id, model, rng)
        self.controller = controller

    def step(self) -> None:
        world = self.model.world
        world.act_demonstrator(self.controller(self.model.observation, self.rng))


class Imitator(Agent):
    """The learner: perception -> mirror system -> inverse model -> the world.

    While ``watching`` (the record phase) it keeps what it perceives, with the social-context flag
    and its own command, and lets its innate behaviour (if the world has one: the B21 follows the
    human) move its body.
    Otherwise it imitates: its ``recaller`` (the mirror system, or a control standing in for it:
    :mod:`mirrorsim.controls`) turns the perceived stimulus into the winning node and a target in
    world units, which goes to the inverse model; no winner gives the inverse model ``None``.
    """

    def __init__(
        self,
        unique_id,
        model,
        rng,
        perception: Perception,
        mirror: MirrorSystem,
        inverse_model: InverseModel,
    ) -> None:
        super().__init__(unique_id, model, rng)
        self.perception = perception
        self.mirror = mirror
        self.inverse_model = inverse_model
        self.watching = True
        self.innate: Controller | None = None
        self.recorded: list[tuple[np.ndarray, bool, Any]] = []
        self.winner = -1
        self.perceived: np.ndarray | None = None  # this recall step's perceived stimulus
        self.recaller: Any = None  # set by the run for each recall

    def step(self) -> None:
        obs = self.model.observation
        world = self.model.world
        if self.watching:
            command = None
            if self.innate is not None:
                command = self.innate(obs, self.rng)
                world.act_learner(command)
            # the learner's own command is kept too (what behaviour cloning learns from)
            self.recorded.append(
                (np.array(obs.stimulus, dtype=float), bool(obs.in_context), command)
            )
            return
        x = self.perceived = self.perception(obs.stimulus, self.rng)
        self.winner, goal = self.recaller(x)
        world.act_learner(self.inverse_model.command(goal, obs))


class Baseline(Agent):
    """A reference behaviour (hand-crafted, random) driving the learner's body in recall."""

    winner = -1

    def __init__(self, unique_id, model, rng, controller: Controller) -> None:
        super().__init__(unique_id, model, rng)
        self.controller = controller

    def step(self) -> None:
        self.model.world.act_learner(self.controller(self.model.observation, self.rng))
