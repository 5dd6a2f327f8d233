"""The imitator's inverse model: PID posture control plus boundary conditions (paper section 4).

``command(target, observation)`` turns a 34-D target in raw stimulus units (a node vector mapped
back by the perception) into a :class:`~.pid.PostureCommand` for ``HumanoidWorld.act_learner``:

* **posture**: the target's joint angles (entries 0:11, the demonstrator's posture the node stands
  for), clipped to the joint ranges, become the imitator's PID targets; the world's PID turns them
  into torques with the imitator's joint feedback.
* **attachment desired**: the target's glass centre height (entry 24, in the demonstrator's torso
  frame) is more than ``lift_threshold`` above the resting height of a glass on the table, i.e.
  the demonstrator was holding its glass up in the perceptual state the node stands for. The world's
  boundary conditions then attach the imitator's glass if its wrist is within ~4 cm of it, and
  release it (once attachment is no longer desired) only within ~4 cm of the table spot.

A ``None`` target (no node won) gives ``None``: the world's 'no command', under which the imitator
holds its posture and its grip.
"""

from __future__ import annotations

import numpy as np

from mirrorsim.world import Observation

from . import model, perception
from .config import PIDConfig, as_config
from .pid import PostureCommand


class PIDInverseModel:
    """PID posture targets and the grasp wish from a 34-D target.

    Args:
        config: its options (:class:`~.config.PIDConfig`).
        world: the :class:`~.world.HumanoidWorld` it serves (for the joint ranges).
    """

    def __init__(self, config: PIDConfig | None = None, world=None) -> None:
        self.config = as_config(config, PIDConfig)
        if world is not None:
            ranges = world.model.jnt_range[model.NJ : 2 * model.NJ]
            self._lo, self._hi = ranges[:, 0].copy(), ranges[:, 1].copy()
        else:
            self._lo = self._hi = None
        self._grasp_height = model.GLASS_HALF_HEIGHT + self.config.lift_threshold

    def reset(self, rng: np.random.Generator) -> None:
        """Nothing to reset: the command depends on the target alone."""

    def attachment_desired(self, target: np.ndarray) -> bool:
        """Whether ``target`` shows the glass held above the table."""
        return bool(target[perception.GLASS_HEIGHT] > self._grasp_height)

    def command(self, target: np.ndarray | None, observation: Observation) -> PostureCommand | None:
        if target is None:
            return None
        posture = np.array(target[perception.JOINT_ANGLES], dtype=float)
        if self._lo is not None:
            np.clip(posture, self._lo, self._hi, out=posture)
        return PostureCommand(posture, self.attachment_desired(target))
