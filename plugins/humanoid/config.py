"""The humanoid world's and its inverse models' options (structured configs).

``+world=humanoid world.posture_noise=0.05`` sets a field; ranges are checked in ``__post_init__``
with one sentence naming the option.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mirrorsim.config import ComponentConfig, PhaseLengths, RecallLengths, WorldConfig, require

from .pid import PIDGains


@dataclass
class HumanoidConfig(WorldConfig):
    """The object-interactions world (paper section 4).

    Attributes:
        learn: the demonstration: 20 episodes of 3000 steps (the paper's).
        recall: 3 episodes of 3000 steps, the demonstrator performing again; ``recall.mode=solo``
            (beyond the paper): the imitator perceives only itself, and the demonstrator performs
            unseen, as the yardstick of the measures (its body touches nothing the imitator's does).
        timestep: physics time step, s.
        substeps: physics steps (each with a PID update) per world step. With the defaults one
            world step is 2 ms and an episode of 3000 steps is 6 s of motion.
        posture_noise: std of the Gaussian noise on each joint of each of the demonstrator's via
            points, rad, drawn per episode (0: the demonstrator always succeeds).
        timing_noise: std of the log-normal factor on each segment's duration of the script.
        proprio_noise: std of the noise on the imitator's perceived joint angles, rad.
        proprio_vel_noise: std of the noise on its perceived joint velocities, rad/s.
        radius: the boundary conditions' radius round the glass, the mouth and the table, m (the
            paper's ~4 cm).
        conditions: how the boundary conditions read (the same for both humanoids; see
            ``interaction.py``): ``worded`` (the paper's words: a drink while the wrist or the
            glass is within ``radius`` of the mouth; put down wherever over the table the glass
            centre comes within ``radius`` of its resting height; picked up once carried more
            than ``radius`` above it) or ``sphere`` (spheres of ``radius``: a drink only with the
            glass centre at the mouth, put down only at the glass's own table spot, picked up
            once carried out of the spot's sphere).
        grip: how the attach boundary condition puts the glass in the hand (the same for both
            humanoids; see ``interaction.py``): ``where`` (welded in its current pose relative to
            the forearm, wherever in the 4 cm sphere the wrist is) or ``hand`` (snapped into one
            fixed grip, the pose the demonstrator's noise-free scripted grasp gives: the glass
            upright, its centre ~1 cm in front of the wrist).
        drink_steps: steps in all with the held glass at the mouth that count as a drink (goal B).
        bonus: points for achieving all three goals, on top of one point for each.
        distance_window: W, the short-term memory window of ``wrist_distance_window``, steps.
        hold_posture: what the imitator holds when it gets no command: ``current`` (the posture
            it is in at that step; the paper's "maintains its current posture") or ``target``
            (the last target it was given).
        velocity_encoding: how the stimulus holds the velocities (see ``perception.py``):
            ``raw`` (rad/s, m/s: the paper's input; the default) or ``tanh`` (``tanh(v / scale)``,
            a direction-of-motion percept, beyond the paper).
        joint_velocity_scale: the tanh encoding's scale for the demonstrator's joint velocities,
            rad/s.
        glass_velocity_scale: the same for its glass's linear velocity, m/s.
        glass_angular_velocity_scale: the same for its glass's angular velocity, rad/s.
        pid: PID gains of the joint controllers of both humanoids.
    """

    name: str = "humanoid"
    learn: PhaseLengths = field(default_factory=lambda: PhaseLengths(episodes=20, steps=3000))
    recall: RecallLengths = field(default_factory=lambda: RecallLengths(episodes=3, steps=3000))
    timestep: float = 0.002
    substeps: int = 1
    posture_noise: float = 0.02
    timing_noise: float = 0.1
    proprio_noise: float = 0.005
    proprio_vel_noise: float = 0.02
    radius: float = 0.04
    conditions: str = "worded"
    grip: str = "where"
    drink_steps: int = 20
    bonus: float = 1.0
    distance_window: int = 100
    hold_posture: str = "current"
    velocity_encoding: str = "raw"
    joint_velocity_scale: float = 0.1
    glass_velocity_scale: float = 0.03
    glass_angular_velocity_scale: float = 0.2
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
            self.conditions in ("worded", "sphere"),
            "world.conditions",
            f"must be 'worded' or 'sphere', got {self.conditions!r}",
        )
        require(
            self.grip in ("hand", "where"),
            "world.grip",
            f"must be 'hand' or 'where', got {self.grip!r}",
        )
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
        require(
            self.velocity_encoding in ("tanh", "raw"),
            "world.velocity_encoding",
            f"must be 'tanh' or 'raw', got {self.velocity_encoding!r}",
        )
        for option in (
            "joint_velocity_scale",
            "glass_velocity_scale",
            "glass_angular_velocity_scale",
        ):
            value = getattr(self, option)
            require(value > 0, f"world.{option}", f"must be positive, got {value}")


@dataclass
class PIDConfig(ComponentConfig):
    """The paper's inverse model (``humanoid_pid``): PID posture control plus the attachment wish.

    Innate and task-blind: the posture targets are the target's joint angles, and attachment is
    desired exactly while the target shows the demonstrator's hand at its glass; the world's
    boundary conditions (``world.radius``) decide whether the glass attaches and where it releases.
    See ``inverse_model.py``.

    Attributes:
        hold_radius: a target shows the demonstrator's hand *at its glass* when the right wrist of
            the target's posture (forward kinematics) is within this of the target's glass
            centre, m.
    """

    name: str = "humanoid_pid"
    hold_radius: float = 0.04

    def __post_init__(self) -> None:
        for option in ("hold_radius",):
            value = getattr(self, option)
            require(
                0 < value < 0.5, f"inverse_model.{option}", f"must be in (0, 0.5) m, got {value}"
            )


@dataclass
class ReachConfig(PIDConfig):
    """``humanoid_reach``: the paper's model plus a reach and grasp rules (beyond the paper).

    See ``inverse_model.ReachInverseModel``.

    Attributes:
        grasp_distance: the imitator closes its hand on its glass (wishes attachment) once its own
            wrist is within this of its glass centre, m (the world attaches within ``radius``).
        rearm_distance: after a release the imitator grasps again only once its wrist has been
            this far from its glass, m.
        carry: (off by default) while the imitator holds its glass and the target shows the hand
            at the glass, correct the right-arm angles so its glass goes where the target's glass
            is, whatever the grip.
    """

    name: str = "humanoid_reach"
    grasp_distance: float = 0.02
    rearm_distance: float = 0.08
    carry: bool = False

    def __post_init__(self) -> None:
        for option in ("hold_radius", "grasp_distance", "rearm_distance"):
            value = getattr(self, option)
            require(
                0 < value < 0.5, f"inverse_model.{option}", f"must be in (0, 0.5) m, got {value}"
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
