"""The B21 world's options (``+world=b21 world.<field>=<value>``) and the rule inverse model's.

Every length is in metres, every time in seconds, every angle in degrees, unless the name says
otherwise. ``__post_init__`` checks ranges, so a bad value fails with one sentence naming the option
(by its field name: the plug-in registry prefixes ``world.`` / ``inverse_model.``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from mirrorsim.config import (
    ComponentConfig,
    PhaseLengths,
    RecallLengths,
    WorldConfig,
    require,
    require_at_least,
    require_choice,
    require_positive,
)

#: The sonar models: ``analytic`` intersects each ray with the four walls of the empty square arena
#: in closed form (about 3x faster); ``raycast`` asks pymunk (``Space.segment_query_first``), so it
#: also sees any shape a user adds to the arena. Both give the same ranges in the empty arena.
SONAR_MODELS = ("analytic", "raycast")

#: How the rule inverse model reads a target (:attr:`RulesConfig.target`).
RULE_TARGETS = ("state", "continuous")


@dataclass
class B21RecallConfig(RecallLengths):
    """Recall: ``episodes`` x ``steps`` alone in the arena, an interrupt every ``interrupt_every``.

    The interrupt fires at steps ``k * interrupt_every`` (k = 1, 2, ...; step 0 never). The
    human is absent in the paper's recall, so ``mode`` changes nothing here: the robot perceives
    its own sonar in both (``solo`` is the paper's protocol for this world).
    """

    episodes: int = 1
    steps: int = 6000
    interrupt_every: int = 1000

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.interrupt_every >= 1,
            "recall.interrupt_every",
            f"must be at least 1, got {self.interrupt_every}",
        )


def _learn_default() -> PhaseLengths:
    return PhaseLengths(episodes=1, steps=10000)


@dataclass
class B21Config(WorldConfig):
    """The wall-following experiment (paper section 5) in a pymunk arena.

    Attributes:
        learn: the demonstration: the robot follows the human for 10000 steps (~40 min).
        recall: 6000 steps (~24 min) alone, interrupted every 1000 steps.
        arena_size: side of the square arena.
        robot_radius: the B21's radius (it is ~0.52 m across).
        human_radius: the demonstrator's body, a circle the sonar cannot see.
        dt: seconds per control step (10000 steps ~ 40 minutes).
        forward_speed: the robot's speed on FORWARD.
        turn_rate_deg: the robot's turn rate on LEFT / RIGHT, degrees per second.
        turn_forward_speed: the slight forward speed while turning LEFT / RIGHT.
        sonar_count: sonars evenly around the robot, the first straight ahead, counter-clockwise.
        sonar_max_range: a sonar that hears no echo within this reads this (from the robot's rim).
        sonar_noise: standard deviation of the Gaussian noise on each reading.
        sonar_model: ``analytic`` (closed-form rays against the four walls) or ``raycast`` (pymunk).
        camera_fov_deg: the camera's horizontal field of view; the human is in sight (the social
            context) when inside it, within ``camera_range`` and not occluded by a wall.
        camera_range: how far the colour tracker finds the human's shirt.
        camera_miss_prob: the colour tracker misses a visible human in a frame with this
            probability (drawn from the episode's generator), so the human is not in sight then.
        follow_distance: the follower stops when the human is this close (centre to centre).
        human_speed: the demonstrator's walking speed.
        human_turn_rate_deg: the demonstrator's turn rate while walking (degrees per second).
        wall_distance: the distance from a wall's line to the body's centre that the demonstrator
            keeps, and with it the hand-crafted wall follower.
        human_change_min_steps, human_change_max_steps: the demonstrator changes direction
            after a uniformly drawn number of steps in this range: it turns around (a U-turn away
            from its wall, then follows the same wall the other way) ...
        human_cross_prob: ... or, with this probability, crosses the arena to the wall opposite.
        avoid_distance: obstacle avoidance fires when a sonar within 36 degrees of ahead reads
            less than this; it turns in place until they all read more than ``avoid_release``.
        avoid_release: see ``avoid_distance``.
        interrupt_turn_steps: an interrupt turns the robot in place, away from its nearest side
            wall, for this many steps ...
        interrupt_forward_steps: ... then drives it forward for this many steps (turning instead
            while something is within ``avoid_release`` ahead).
        energy_band_min, energy_band_max: a step earns one unit of energy when a wall's distance
            from the robot's rim lies in this band ...
        energy_angle_deg: ... and the heading is within this angle of parallel to that wall.
        avoidance_penalty: energy units subtracted per obstacle-avoidance trigger (onset).
        wander_forward_prob: wandering draws FORWARD with this probability, else LEFT or RIGHT
            with equal probability ...
        wander_min_steps, wander_max_steps: ... and holds it for a uniformly drawn number of
            steps in this range.
    """

    learn: PhaseLengths = field(default_factory=_learn_default)
    recall: B21RecallConfig = field(default_factory=B21RecallConfig)
    arena_size: float = 5.0
    robot_radius: float = 0.26
    human_radius: float = 0.2
    dt: float = 0.24
    forward_speed: float = 0.25
    turn_rate_deg: float = 35.0
    turn_forward_speed: float = 0.05
    sonar_count: int = 20
    sonar_max_range: float = 3.0
    sonar_noise: float = 0.02
    sonar_model: str = "analytic"
    camera_fov_deg: float = 60.0
    camera_range: float = 5.0
    camera_miss_prob: float = 0.05
    follow_distance: float = 1.0
    human_speed: float = 0.2
    human_turn_rate_deg: float = 30.0
    wall_distance: float = 0.55
    human_change_min_steps: int = 150
    human_change_max_steps: int = 450
    human_cross_prob: float = 0.3
    avoid_distance: float = 0.25
    avoid_release: float = 0.4
    interrupt_turn_steps: int = 11
    interrupt_forward_steps: int = 8
    energy_band_min: float = 0.1
    energy_band_max: float = 0.6
    energy_angle_deg: float = 20.0
    avoidance_penalty: float = 10.0
    wander_forward_prob: float = 0.5
    wander_min_steps: int = 3
    wander_max_steps: int = 15

    def __post_init__(self) -> None:
        require_positive(
            self,
            "arena_size",
            "robot_radius",
            "human_radius",
            "dt",
            "forward_speed",
            "turn_rate_deg",
            "sonar_max_range",
            "camera_range",
            "follow_distance",
            "human_speed",
            "human_turn_rate_deg",
            "avoid_distance",
        )
        require_at_least(
            self,
            0,
            "turn_forward_speed",
            "sonar_noise",
            "avoidance_penalty",
            "energy_band_min",
            "interrupt_turn_steps",
            "interrupt_forward_steps",
        )
        require_at_least(self, 1, "human_change_min_steps", "wander_min_steps")
        require_at_least(self, 8, "sonar_count")
        require(
            self.sonar_count <= 360, "sonar_count", f"must be at most 360, got {self.sonar_count}"
        )
        require_choice(self, "sonar_model", SONAR_MODELS)
        require(
            self.arena_size > 4 * (self.robot_radius + self.wall_distance),
            "arena_size",
            f"must exceed 4 x (robot_radius + wall_distance), got {self.arena_size}",
        )
        require(
            self.wall_distance > max(self.robot_radius, self.human_radius),
            "wall_distance",
            f"must exceed the robot's and the human's radius, got {self.wall_distance}",
        )
        require(
            self.turn_forward_speed <= self.forward_speed,
            "turn_forward_speed",
            f"must not exceed forward_speed, got {self.turn_forward_speed}",
        )
        require(
            0 < self.camera_fov_deg <= 360,
            "camera_fov_deg",
            f"must lie in (0, 360], got {self.camera_fov_deg}",
        )
        require(
            self.avoid_release > self.avoid_distance,
            "avoid_release",
            f"must exceed avoid_distance ({self.avoid_distance}), got {self.avoid_release}",
        )
        require(
            self.energy_band_max > self.energy_band_min,
            "energy_band_max",
            f"must exceed energy_band_min ({self.energy_band_min}), got {self.energy_band_max}",
        )
        require(
            0 < self.energy_angle_deg <= 90,
            "energy_angle_deg",
            f"must lie in (0, 90], got {self.energy_angle_deg}",
        )
        require(
            0 <= self.camera_miss_prob < 1,
            "camera_miss_prob",
            f"must lie in [0, 1), got {self.camera_miss_prob}",
        )
        require(
            0 <= self.wander_forward_prob <= 1,
            "wander_forward_prob",
            f"must lie in [0, 1], got {self.wander_forward_prob}",
        )
        require(
            self.human_change_max_steps >= self.human_change_min_steps,
            "human_change_max_steps",
            f"must be at least human_change_min_steps ({self.human_change_min_steps}), "
            f"got {self.human_change_max_steps}",
        )
        require(
            0 <= self.human_cross_prob <= 1,
            "human_cross_prob",
            f"must lie in [0, 1], got {self.human_cross_prob}",
        )
        require(
            self.wander_max_steps >= self.wander_min_steps,
            "wander_max_steps",
            f"must be at least wander_min_steps ({self.wander_min_steps}), "
            f"got {self.wander_max_steps}",
        )


@dataclass
class RulesConfig(ComponentConfig):
    """Thresholds of the rule inverse model's perceptual states (rim distances, in metres).

    Attributes:
        wall_range: a side wall nearer than this is seen (``wall-left`` / ``wall-right``); else
            the state is ``no-wall``.
        ahead: a sonar within 20 degrees of ahead reading less than this makes ``wall-ahead``.
        near: a seen side wall nearer than this is ``near`` ...
        far: ... farther than this ``far``, in between ``good``.
        parallel_deg: the heading within this angle of the wall's line is ``parallel``; else it
            is ``toward`` or ``away`` from the wall.
        approach_gain_deg: with the wall on the target's side, the robot steers for a
            convergence of this many degrees per metre that it is farther from the wall than the
            target (negative: nearer) ...
        max_approach_deg: ... capped at +- this (a no-wall target: it leaves the wall at this
            angle) ...
        tolerance_deg: ... and goes forward while within this of it, else turns.
        ahead_tolerance: with a wall ahead and a wall-ahead target, drive on while the range
            ahead exceeds the target's by more than this, else turn toward the open side.
        target: how the rules read a target (:func:`~.rules.goal_of`). ``state`` (the paper's
            rules on "a small set of states"): only its side state counts (``wall-left``,
            ``wall-right``, ``wall-ahead``, ``no-wall``), each read as its canonical goal, a
            side wall at ``hold_distance``, parallel, or a wall ahead at ``hold_distance``: the
            rules' own fine-tuning maintains the state. ``continuous`` (``b21_rules_continuous``):
            the target's own wall distance and convergence and its range ahead.
        hold_distance: under ``target=state``, the rim distance a side-wall state is held at
            (and a ``wall-ahead`` state's range ahead); the default 0.325 is the middle of the
            default ``good`` band (``near`` 0.15 to ``far`` 0.5); it must lie inside the band.
    """

    wall_range: float = 1.2
    ahead: float = 0.5
    near: float = 0.15
    far: float = 0.5
    parallel_deg: float = 10.0
    approach_gain_deg: float = 60.0
    max_approach_deg: float = 40.0
    tolerance_deg: float = 5.0
    ahead_tolerance: float = 0.05
    target: str = "state"
    hold_distance: float = 0.325

    def __post_init__(self) -> None:
        for name in (
            "wall_range",
            "ahead",
            "near",
            "parallel_deg",
            "approach_gain_deg",
            "max_approach_deg",
            "tolerance_deg",
            "ahead_tolerance",
        ):
            value = getattr(self, name)
            require(value > 0, name, f"must be positive, got {value}")
        require(
            self.near < self.far < self.wall_range,
            "far",
            f"must lie between near ({self.near}) and wall_range ({self.wall_range}), "
            f"got {self.far}",
        )
        require(
            self.parallel_deg < 90,
            "parallel_deg",
            f"must be below 90, got {self.parallel_deg}",
        )
        require_choice(self, "target", RULE_TARGETS)
        require(  # (read under target=state only)
            self.target != "state" or self.near < self.hold_distance < self.far,
            "hold_distance",
            f"must lie between near ({self.near}) and far ({self.far}), got {self.hold_distance}",
        )


@dataclass
class ContinuousRulesConfig(RulesConfig):
    """``b21_rules_continuous``: the rules of :class:`RulesConfig` reading a target's own wall
    distance and convergence and its range ahead (``target=continuous``)."""

    target: str = "continuous"
