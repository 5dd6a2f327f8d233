"""What a cloned learner drives in recall, under the same protocol as the mirror system.

* :class:`ClonedCommands` (the learner's own commands were cloned, the B21's): a baseline's
  controller; each step the stimulus goes through the run's perception (its noise drawn from the
  baseline's generator) and the learner's class is the command. It declares its kernel
  (:class:`ClonedKernel`), which a world's compiled recall loop computes the same steps with
  (the B21's, ``plugins/b21/fused.py``), calling the same compiled prediction.
* :class:`ClonedTargets` (the demonstrated state ``lead`` steps ahead, the humanoid's): a
  recaller in the imitator's place of the mirror system: the perceived stimulus (the
  imitator's perception and noise) gives the target, mapped back into world units, which the
  run's inverse model turns into the command, as a node's target is. It declares its kernel
  (:class:`ClonedTargetsKernel`), which a world's compiled recall loop computes the targets
  with (the humanoid's, ``plugins/humanoid/fused.py``), calling the same compiled prediction
  and the same ``to_world``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mirrorsim.kernels import PerceptionKernel, declared

from .models import Learner


def compiled_arrays(learner: Learner | None, classify: bool) -> tuple[tuple, tuple]:
    """``(knn, mlp)``: each kind's ``(arrays, scratch)`` as the compiled predictions
    (:mod:`.predict`) take them: ``learner``'s own for its kind (a loop predicts into them as its
    Python calls would), placeholders of the same types for the other kind (or both, for no
    learner), so a world's loop compiles once for either. ``classify``: a classifier's (its
    labels a row of class indices) or a regressor's (a table of targets)."""
    table, vector, rows = np.zeros((1, 1)), np.zeros(1), np.zeros(1, dtype=np.int64)
    labels = rows if classify else table
    knn = (
        (table, labels, np.zeros((1, 1, 1)), table, vector, vector, table),
        (vector, rows, vector, vector, rows),
    )
    mlp = ((table, vector, table, vector), (vector, vector))
    if learner is None:
        return knn, mlp
    if learner.kind == "knn":
        return (learner.arrays, learner.scratch), mlp
    return knn, (learner.arrays, learner.scratch)


@dataclass(eq=False)
class ClonedKernel:
    """What a world's compiled recall loop computes a cloned command with: the perception's
    kernel (:class:`~mirrorsim.kernels.PerceptionKernel`, its noise one
    ``standard_normal(dim)`` of the baseline's generator a step), then the learner's prediction
    on its fitted arrays (:func:`.predict.knn_class` for a ``knn``, :func:`.predict.mlp_class`
    for an ``mlp``: ``learner.kind``) and that class's command.

    Its state is the learner's: the arrays it predicts into (``learner.scratch``,
    ``learner.counts``, changed in place by the loop) and ``learner.warm``, handed back when the
    episode is over (:meth:`ClonedCommands.resume`).

    Attributes:
        perception: the run's perception's kernel.
        learner: the fitted classifier.
        commands: each class's command (None: the world's 'no command').
    """

    perception: PerceptionKernel
    learner: Learner
    commands: list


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

    def kernel(self) -> ClonedKernel | None:
        """What a compiled recall loop computes the calls with (:class:`ClonedKernel`); None
        where the perception declares no kernel, or for a subclass whose ``__call__`` is its
        own."""
        if type(self).__call__ is not ClonedCommands.__call__:
            return None
        pk = declared(self.perception)
        if not isinstance(pk, PerceptionKernel):
            return None
        return ClonedKernel(pk, self.learner, self.commands)

    def resume(self, kernel: ClonedKernel, steps: int) -> None:
        """Take back the state ``steps`` steps of the compiled loop leave (``kernel``'s, from
        :meth:`kernel`): the learner's arrays are its own, changed in place; a kNN's last
        neighbours now bound its next search, as its own predictions would have left it."""
        _predicted(kernel.learner, steps)


def _predicted(learner: Learner, steps: int) -> None:
    """The learner as ``steps`` of its own predictions leave it (its arrays are changed in place
    already): a kNN's last neighbours bound its next search."""
    if steps > 0 and learner.kind == "knn":
        learner.warm = True


@dataclass(eq=False)
class ClonedTargetsKernel:
    """What a world's compiled recall loop computes a cloned target with (a
    :class:`ClonedTargets` recaller's): the learner's prediction of the perception on its
    fitted arrays (:func:`.predict.knn_mean` for a ``knn``, :func:`.predict.mlp_output` for an
    ``mlp``: ``learner.kind``; what :meth:`~.models.Learner.predict` calls), then ``to_world``
    of it (the perception's, in Python: the recaller's own call).

    A step's target is a function of its perception alone (a kNN's last neighbours change how
    fast its search finds the answer, not the answer), so where what the imitator perceives does
    not follow its own body (the demonstrator's replayed view) a loop may predict an episode's
    perceptions before it steps them, in step order (so the learner's arrays and ``warm`` end as
    the steps' own predictions leave them), and hand the targets to the inverse model as a table.

    Its state is the learner's, as :class:`ClonedKernel`'s: ``learner.scratch`` changed in place,
    ``learner.warm`` handed back when the episode is over (:meth:`ClonedTargets.resume`).

    Attributes:
        learner: the fitted regressor (network units to network units).
        to_world: the perception's ``to_world`` (network units to world units).
    """

    learner: Learner
    to_world: Callable[[np.ndarray], np.ndarray]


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

    def kernel(self, steps: int) -> ClonedTargetsKernel | None:
        """What a compiled recall loop computes the calls with (:class:`ClonedTargetsKernel`);
        None for a subclass whose ``__call__`` is its own, or a learner that is no regressor
        (``knn`` or ``mlp``) :meth:`~.models.Learner.predict` runs (or predicts its own way)."""
        learner = self.learner
        if type(self).__call__ is not ClonedTargets.__call__:
            return None
        if type(learner).predict is not Learner.predict:
            return None
        if learner.kind not in ("knn", "mlp") or learner.classes != 0:
            return None
        return ClonedTargetsKernel(learner, self.to_world)

    def resume(self, kernel: ClonedTargetsKernel, steps: int) -> None:
        """Take back the state ``steps`` steps of the compiled loop leave (``kernel``'s, from
        :meth:`kernel`), as :meth:`ClonedCommands.resume` does."""
        _predicted(kernel.learner, steps)
