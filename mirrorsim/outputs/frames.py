"""Frames kept while a phase runs, for drawing it afterwards (:mod:`mirrorsim.outputs.render`).

Rendering never happens inside the step loop: every ``every``-th step of the episodes it is asked
for, the scheduler hands the world a chance to copy what a picture of that moment needs
(:meth:`~mirrorsim.world.World.render_state`), and the world's renderer draws the kept frames once
the run is done. A run without a keeper (``render=false``) pays one ``is None`` test per episode.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any


class EnoughFrames(Exception):
    """Raised out of the step loop by a keeper that has kept all it was asked for (``until``):
    the episode stepped only for its pictures stops there."""


@dataclass(frozen=True)
class Frame:
    """One kept moment of an episode.

    Attributes:
        phase: ``record`` or ``recall``.
        episode: the episode's index.
        step: the step's index in the episode (the state is the one after its physics).
        winner: the learner's winning node at that step (-1: none, or no network yet).
        state: what the world's :meth:`~mirrorsim.world.World.render_state` copied.
    """

    phase: str
    episode: int
    step: int
    winner: int
    state: Mapping[str, Any]


@dataclass
class FrameKeeper:
    """Keeps every ``every[phase]``-th step of the chosen episodes of a run.

    Args:
        every: steps between kept frames, per phase (a phase not named is not kept).
        episodes: per phase, the episodes to keep (absent: all of them).
        driver: keep recalls driven by this only (``mirror``: the learned mirror system, not
            the controls or baselines that recall under the same protocol).
        until: per phase, stop the episode (:class:`EnoughFrames`) at this step: only for an
            episode stepped for its pictures alone.
    """

    every: Mapping[str, int]
    episodes: Mapping[str, tuple[int, ...]] = field(default_factory=dict)
    until: Mapping[str, int] = field(default_factory=dict)
    driver: str = "mirror"
    frames: list[Frame] = field(default_factory=list)

    def keeper(self, run: Any, phase: str, episode: int, learner: Any) -> _Keep | None:
        """The per-step callable for this episode of ``run``, or None when it is not kept."""
        every = self.every.get(phase)
        if every is None or (phase == "recall" and run.driver != self.driver):
            return None
        chosen = self.episodes.get(phase)
        if chosen is not None and episode not in chosen:
            return None
        until = self.until.get(phase)
        state = run.world.render_state
        return _Keep(int(every), phase, episode, state, learner, self.frames, until)

    def of(self, phase: str) -> list[Frame]:
        """The kept frames of ``phase``, in the order they were kept."""
        return [f for f in self.frames if f.phase == phase]


@dataclass
class _Keep:
    every: int
    phase: str
    episode: int
    state: Callable[[], Mapping[str, Any]]
    learner: Any
    out: list[Frame]
    until: int | None = None

    def __call__(self, step: int) -> None:
        if self.until is not None and step >= self.until:
            raise EnoughFrames(self.phase)
        winner = getattr(self.learner, "winner", -1)
        self.out.append(Frame(self.phase, self.episode, step, int(winner), self.state()))


@dataclass
class Rendering:
    """Everything a world's renderer (:meth:`~mirrorsim.world.World.render`) draws from.

    Attributes:
        demonstration: frames of the demonstration's first episode (phase ``record``).
        demonstration_stimuli: that episode's stimuli, one row per step (world units).
        recall: frames of the mirror system's recall, every episode.
        traces: the recall's stacked per-step traces, one dict per episode (with ``winner``).
        metrics: the run's metrics.
        node_labels: the world's state name per node (:meth:`~mirrorsim.world.World.node_labels`),
            or None.
    """

    demonstration: list[Frame]
    demonstration_stimuli: Any
    recall: list[Frame]
    traces: list[Mapping[str, Any]]
    metrics: Mapping[str, Any]
    node_labels: list[str] | None = None
