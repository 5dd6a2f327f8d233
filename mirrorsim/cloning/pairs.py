"""What behaviour cloning learns from: the in-context steps the mirror system learnt, as it
perceived them, each paired with what the learner should do there.

* Where the recording holds the learner's own commands (it moved by its innate behaviour while it
  watched: the B21 follows the human), each step's command: a class (the distinct commands, the
  world's 'no command' among them).
* Otherwise, from observation only, as the paper's learner: the demonstrated state ``lead``
  steps later in the same episode (a target for the inverse model, in the network's units), for
  the steps that have one (in context too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mirrorsim.errors import StimulusError
from mirrorsim.store.datasets import Recording


@dataclass(eq=False)
class Pairs:
    """Training pairs.

    Attributes:
        inputs: ``(N, dim)``: the perceived in-context stimuli (network units).
        outputs: ``(N,)`` class indices, or ``(N, dim)`` targets (network units).
        commands: each class's command (None for the world's 'no command'); None for targets.
    """

    inputs: np.ndarray
    outputs: np.ndarray
    commands: list | None = None

    @property
    def classify(self) -> bool:
        return self.commands is not None


def training_pairs(recording: Recording, learnt: np.ndarray, lead: int) -> Pairs:
    """The pairs of ``recording``'s in-context steps, perceived as ``learnt`` (the learn phase's
    perceptions of them, in order: what the mirror system learnt from).

    Raises:
        StimulusError: where no in-context step has a state ``lead`` steps later to pair with.
    """
    context = recording.in_context
    if recording.actions is not None:
        rows = recording.actions[context]
        key = np.where(np.isnan(rows), -np.inf, rows)  # (no command: one class, sorted first)
        _, first, labels = np.unique(key, axis=0, return_index=True, return_inverse=True)
        commands = [command_of(rows[i]) for i in first]
        return Pairs(learnt, labels.reshape(-1).astype(np.int64), commands)
    steps = np.flatnonzero(context)
    later = steps + lead
    inside = later < len(context)
    steps, later = steps[inside], later[inside]
    same = (recording.episode[later] == recording.episode[steps]) & context[later]
    row = np.cumsum(context) - 1  # each in-context step's row of ``learnt``
    chosen, ahead = row[steps[same]], row[later[same]]
    if not len(chosen):
        raise StimulusError(
            f"no in-context step has one {lead} steps later in its episode to learn from"
        )
    return Pairs(learnt[chosen], learnt[ahead])


def command_of(numbers: np.ndarray):
    """A recorded command back in the world's terms: None for NaN (no command), a number's
    ``int`` where it is whole, else the numbers."""
    numbers = np.asarray(numbers, dtype=float).reshape(-1)
    if np.isnan(numbers).all():
        return None
    if len(numbers) == 1 and float(numbers[0]).is_integer():
        return int(numbers[0])
    return numbers.copy()
