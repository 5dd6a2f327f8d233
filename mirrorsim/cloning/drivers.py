"""What a cloned learner drives in recall, under the same protocol as the mirror system.

* :class:`ClonedCommands` (the learner's own commands were cloned, the B21's): a baseline's
  controller; each step the stimulus goes through the run's perception (its noise drawn from the
  baseline's generator) and the learner's class is the command. It declares no compiled kernel:
  its recall runs in the Python step loop.
* :class:`ClonedTargets` (the demonstrated state ``lead`` steps ahead, the humanoid's): a
  recaller in the imitator's place of the mirror system: the perceived stimulus (the
  imitator's perception and noise) gives the target, mapped back into world units, which the
  run's inverse model turns into the command, as a node's target is.
"""

from __future__ import annotations

import numpy as np

from .models import Learner


class ClonedCommands:
    """A baseline's controller: perception, then the cloned learner's command.

    Args:
        learner: a fitted classifier (:class:`~.models.Learner`).
        commands: each class's command (None: the world's 'no command').
        perception: the run's perception (fitted on the recording).
    """

    def __init__(self, learner: Learner, commands: list, perception) -> None:
        self.learner, self.commands, self.perception = learner, commands, perception

    def reset(self) -> None:
        pass

    def __call__(self, observation, rng: np.random.Generator):
        x = self.perception(observation.stimulus, rng)
        return self.commands[self.learner.predict_class(x)]


class ClonedTargets:
    """A recaller: the cloned regressor's target for the perceived stimulus (no node: the
    winner is always -1), in world units.

    Args:
        learner: a fitted regressor (:class:`~.models.Learner`), network units to network units.
        perception: the run's perception (its ``to_world``).
    """

    def __init__(self, learner: Learner, perception) -> None:
        self.learner, self.to_world = learner, perception.to_world

    def reset(self, episode: int) -> None:
        pass

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        return -1, self.to_world(self.learner.predict(x))
