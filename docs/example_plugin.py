"""A complete mirrorsim plug-in: a world, its inverse model and a logger, in one file.

A point demonstrator draws a circle; the learner sees where it is (2-D stimulus) and, in recall,
moves its own point towards the target of the winning node. Used by the README's "Writing a
plug-in" section (the test suite runs the README's copy of this file).
"""

from dataclasses import dataclass, field

import numpy as np

import mirrorsim
from mirrorsim.config import ComponentConfig, PhaseLengths, WorldConfig, require
from mirrorsim.world import Observation, SweepFigure, World


@dataclass
class CircleConfig(WorldConfig):
    learn: PhaseLengths = field(default_factory=lambda: PhaseLengths(episodes=2, steps=400))
    recall: PhaseLengths = field(default_factory=lambda: PhaseLengths(episodes=1, steps=400))
    radius: float = 1.0
    period: int = 200  # steps per lap
    start: int = 20  # steps of each episode before the demonstrator starts to draw

    def __post_init__(self):
        require(self.radius > 0, "radius", f"must be positive, got {self.radius}")
        require(self.start >= 0, "start", f"must be non-negative, got {self.start}")


class CircleWorld(World):
    name = "circle"
    stimulus_dim = 2
    default_inverse_model = "circle_reach"
    has_demonstrator_in_recall = True
    # what `mirrorsim-report` plots against network size for a sweep of this world
    sweep_figures = {"distance": SweepFigure("distance", "distance to the demonstrator")}
    headline_measures = ("distance",)  # the run's one-line summary shows it, with its controls
    constant_controls = ("centre",)  # a control: the learner aims at one fixed target all along

    def initialize_episode(self, phase, episode, rng):
        self.t, self.rng = 0, rng
        self.demo = np.array([self.config.radius, 0.0])
        self.learner = np.zeros(2)

    def observe(self):
        seen = self.demo + 0.01 * self.rng.standard_normal(2)
        # the social context: the learner learns only from the steps in which it is True,
        # here those in which the demonstrator draws (it stands still at first)
        drawing = self.t >= self.config.start
        return Observation(seen, in_context=drawing, state={"position": self.learner.copy()})

    def demonstrator(self, phase):
        def lap(observation, rng):  # every step, after observe(): this step's command
            drawn = max(self.t + 1 - self.config.start, 0)
            angle = 2 * np.pi * drawn / self.config.period
            return self.config.radius * np.array([np.cos(angle), np.sin(angle)])

        return lap

    def act_demonstrator(self, command):
        self.demo = command

    def act_learner(self, command):
        if command is not None:  # None: no node won, stay put
            self.learner = self.learner + command

    def step(self):
        self.t += 1

    def constant_target(self, name):
        return np.zeros(2)  # "centre": the learner stays at the circle's centre

    def trace(self):
        return {"demo": self.demo.copy(), "learner": self.learner.copy()}

    def measure(self, traces):
        gaps = [np.linalg.norm(t["demo"] - t["learner"], axis=1).mean() for t in traces]
        return {"distance": float(np.mean(gaps))}


@dataclass
class ReachConfig(ComponentConfig):
    gain: float = 0.5


class Reach:
    """Moves the learner a fraction ``gain`` of the way to the target each step."""

    def __init__(self, config, world):
        self.gain = config.gain

    def reset(self, rng):
        pass

    def command(self, target, observation):
        if target is None:
            return None
        return self.gain * (target - observation.state["position"])


@mirrorsim.hookimpl
def register_worlds(register):
    register("circle", CircleWorld, config=CircleConfig)


@mirrorsim.hookimpl
def register_inverse_models(register):
    register("circle_reach", Reach, config=ReachConfig)


@mirrorsim.hookimpl
def on_node_added(run, node_id, weight):
    run.nodes_seen = getattr(run, "nodes_seen", 0) + 1
