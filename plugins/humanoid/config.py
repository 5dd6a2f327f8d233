"""The humanoid world's and the PID inverse model's options (structured configs).

``+world=humanoid world.posture_noise=0.05`` sets a field; ranges are checked in ``__post_init__``
with one sentence naming the option.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mirrorsim.config import ComponentConfig, PhaseLengths, WorldConfig, require

from .pid import PIDGains


@dataclass
class HumanoidConfig(WorldConfig):
    """The object-interactions world (paper section 4).

    Attributes:
        learn: the demonstration: 20 episodes of 3000 steps (the paper's).
        recall: 3 episodes of 3000 steps, the demonstrator performing again.
        timestep: physics time step, s.
        substeps: physics steps (each with a PID update) per world step. With the defaults one
            world step is 2 ms and an episode of 3000 steps is 6 s of motion.
        posture_noise: std of the Gaussian noise on each joint of each of the demonstrator's via
            points, rad, drawn per episode (0: the demonstrator always succeeds).
        timing_noise: std of the log-normal factor on each segment's duration of the script.
        proprio_noise: std of the noise on the imitator's perceived joint angles, rad.
        proprio_vel_noise: std of the noise on its perceived joint velocities, rad/s.
        radius: the boundary conditions: radius of the spheres round the glass, the mouth and the
            table spot, m (the paper's ~4 cm).
        drink_steps: steps in all with the held glass at the mouth that count as a drink (goal B).
        bonus: points for achieving all three goals, on top of one point for each.
        distance_window: W, the short-term memory window of ``wrist_distance_window``, steps.
        hold_posture: what the imitator holds when it gets no command: ``current`` (the posture
            it is in at that step; the paper's "maintains its current posture") or ``target``
            (the last target it was given).
        pid: PID gains of the joint controllers of both humanoids.
    """

    name: str = "humanoid"
    learn: PhaseLengths = field(default_factory=lambda: PhaseLengths(episodes=20, steps=3000))
    recall: PhaseLengths = field(default_factory=lambda: PhaseLengths(episodes=3, steps=3000))
    timestep: float = 0.002
    substeps: int = 1
    posture_noise: float = 0.02
    timing_noise: float = 0.1
    proprio_noise: float = 0.005
    proprio_vel_noise: float = 0.02
    radius: float = 0.04
    drink_steps: int = 20
    bonus: float = 1.0
    distance_window: int = 100
    hold_posture: str = "current"
    pid: PIDGains = field(default_factory=PIDGains)

    def __post_init__(self) -> None:
        require(
            0.0001 <= self.timestep <= 0.01,
            "world.timestep",
            f"must be between 0.0001 and 0.01 s, got {self.timestep}",
        )
        require(self.substeps >= 1, "world.substeps", f"must be at least 1, got {self.substeps}")
        for option in ("posture_noise", "timing_noise", "proprio_noise", "proprio_vel_noise"):
            value = getattr(self, option)
            require(value >= 0, f"world.{option}", f"must be non-negative, got {value}")
        require(0 < self.radius <= 0.5, "world.radius", f"must be in (0, 0.5] m, got {self.radius}")
        require(
            self.drink_steps >= 1,
            "world.drink_steps",
            f"must be at least 1, got {self.drink_steps}",
        )
        require(self.bonus >= 0, "world.bonus", f"must be non-negative, got {self.bonus}")
        require(
            self.distance_window >= 1,
            "world.distance_window",
            f"must be at least 1, got {self.distance_window}",
        )
        require(
            self.hold_posture in ("current", "target"),
            "world.hold_posture",
            f"must be 'current' or 'target', got {self.hold_posture!r}",
        )


@dataclass
class PIDConfig(ComponentConfig):
    """The humanoid's inverse model: PID posture control plus the object boundary conditions.

    Attributes:
        lift_threshold: attachment is desired when the target's glass centre is this far above
            its resting height (i.e. the demonstrator was holding its glass up), m.
    """

    name: str = "humanoid_pid"
    lift_threshold: float = 0.015

    def __post_init__(self) -> None:
        require(
            0 < self.lift_threshold < 0.5,
            "inverse_model.lift_threshold",
            f"must be in (0, 0.5) m, got {self.lift_threshold}",
        )


def as_config(config, cls):
    """``config`` as a ``cls`` instance: a dataclass passes through; a Hydra/OmegaConf node or a
    mapping is converted (which also runs the range checks); None gives the defaults."""
    if config is None:
        return cls()
    if isinstance(config, cls):
        return config
    from omegaconf import DictConfig, OmegaConf

    if isinstance(config, DictConfig):
        merged = OmegaConf.merge(OmegaConf.structured(cls), config)
        return OmegaConf.to_object(merged)
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(cls), dict(config)))
