"""The B21 wall-following world (paper section 5) on pymunk.

Each step (``step()``) the world

1. arbitrates the robot's motion: an **interrupt** (recall only, at steps ``k * interrupt_every``,
   k >= 1) turns it in place away from its nearest side wall for ``interrupt_turn_steps``, then
   drives it forward ``interrupt_forward_steps`` (turning on instead while something is within
   ``avoid_release`` ahead); otherwise the built-in **obstacle avoidance** pre-empts the command
   when a sonar within 36 degrees of ahead reads below ``avoid_distance`` and turns in place toward
   the more open front quarter until all of them read above ``avoid_release``; otherwise the
   command given to ``act_learner`` this step (FORWARD / LEFT / RIGHT; None or no call: stand
   still) drives it. The interrupt suspends the avoidance, so the world never penalises its own
   interrupt. Avoidance acts in every phase; its onsets are penalised in recall's evaluation;
2. drives the human (record phase only) with the command given to ``act_demonstrator``;
3. steps pymunk by ``dt``;
4. senses: the sonar ring (noise from the episode's generator), the camera (the human in sight:
   within the field of view and the range, with a clear line of sight, unless the colour tracker
   misses it this frame, with ``camera_miss_prob``) and the step's energy.

``observe()`` then returns the readings as ``Observation(stimulus=ranges, in_context=human in sight,
state={"ranges", "pose", "in_sight", "human_bearing", "human_distance"})``.

The step's arithmetic is written once, compiled, in the modules that own it: the arbitration
(:func:`.motion.arbitrate`, the state between steps a record: :attr:`B21World.step_state`), the
drive and the heading (:mod:`.arena`), the analytic sonar and its noise (:mod:`.sonar`), the
energy (:mod:`.energy`). This class calls them step by step; the compiled recall loop
(``fused.py``) calls the same functions for a whole recall episode at once
(:meth:`B21World.compiled_recall_episode`), taking the world's state records and handing them
back (:meth:`B21World.sensed`, :meth:`B21World.set_sensed`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from mirrorsim.compiled import records
from mirrorsim.world import Controller, Observation, Phase, SweepFigure, World

from . import render as drawing
from .actions import ACTIONS, FORWARD, LEFT, RIGHT, STOP
from .arena import Arena
from .config import B21Config
from .demonstrator import Follower, HumanWalker
from .energy import evaluate, step_energy
from .motion import STEP_PARAMS, arbitrate, initial_state
from .rules import state_label
from .sonar import SonarArray
from .wallfollow import HandcraftedFollower, WallFollowParams
from .wander import RandomWandering, Wanderer

_NAN = float("nan")
#: the methods the compiled recall loop stands in for: a subclass overriding any keeps the
#: Python loop
COMPILED_METHODS = ("step", "_sense", "observe", "before_step", "after_step", "trace",
                    "act_learner")  # fmt: skip


class B21World(World):
    """A 5 m x 5 m arena, a B21 with 20 sonars and a camera, and a human walking along the walls."""

    name = "b21"
    stimulus_dim = 20
    default_inverse_model = "b21_rules"
    has_demonstrator_in_recall = False
    headline_measures = ("energy",)
    #: the keys of :meth:`baselines`, said without building the world (``baselines=[...]``)
    baseline_names = ("handcrafted", "random")
    #: ``nowall``: every sonar hears nothing; ``wallleft``: a wall on the left at the
    #: demonstrator's distance, the robot parallel to it (noise-free sonar)
    constant_controls = ("nowall", "wallleft")
    figure_names = {
        "network": "fig8a_network",
        "activation": "fig8b_activation",
        "pair": "b21_trajectory_pair",
    }
    #: the sweep's good and poor trajectory: by energy, then by fewer avoidance triggers
    pair_ranking = (("energy", True), ("avoidance_triggers", False))
    sweep_figures = {
        "fig9_energy": SweepFigure(
            "energy",
            "energy acquired in recall (units, after the avoidance penalty)",
            title="Fig 9: wall following, recalled energy against network size",
            references=(
                ("energy_handcrafted", "hand-crafted wall follower"),
                ("energy_random", "random wandering"),
            ),
            from_zero=True,
        )
    }

    render_every = drawing.RENDER_EVERY  # the frames kept for rendering (``render.py``)
    render_record_steps = drawing.RECORD_STEPS

    def __init__(self, config: B21Config | None = None) -> None:
        super().__init__(config if config is not None else B21Config())
        c = self.config
        self.stimulus_dim = c.sonar_count
        self.sonar = SonarArray(c.sonar_count, c.robot_radius, c.sonar_max_range)
        self.human_sonar = SonarArray(c.sonar_count, c.human_radius, c.sonar_max_range)
        turn = math.radians(c.turn_rate_deg)
        human_turn = math.radians(c.human_turn_rate_deg)
        #: the robot's (speed, turn rate) by command: rows FORWARD, LEFT, RIGHT, then no
        #: command (``motion.STOP_ROW``)
        self.motion = np.array(
            [(c.forward_speed, 0.0), (c.turn_forward_speed, turn),
             (c.turn_forward_speed, -turn), (0.0, 0.0)]
        )  # fmt: skip
        #: the step's numbers (a record of :data:`.motion.STEP_PARAMS`); the interrupts' period
        #: is set for each episode's phase
        self.step_params = records(np.array(
            [(c.dt, turn, c.forward_speed, c.avoid_distance, c.avoid_release, 0,
              c.interrupt_turn_steps, c.interrupt_forward_steps)],
            dtype=STEP_PARAMS,
        ))  # fmt: skip
        #: the state between steps (a record of :data:`.motion.STEP_STATE`)
        self.step_state = initial_state()
        hs = c.human_speed
        self._human_motion = {
            FORWARD: (hs, 0.0),
            LEFT: (hs, human_turn),
            RIGHT: (hs, -human_turn),
            None: (0.0, 0.0),
        }
        self.robot_params = WallFollowParams.for_body(
            c.wall_distance, c.robot_radius, c.turn_forward_speed, turn
        )
        self.human_params = WallFollowParams.for_body(
            c.wall_distance, c.human_radius, c.human_speed, human_turn
        )
        self._half_fov = math.radians(c.camera_fov_deg) / 2
        #: :func:`.energy.step_energy`'s arguments after the pose
        self.energy_params = (
            c.arena_size,
            c.robot_radius,
            c.energy_band_min,
            c.energy_band_max,
            math.radians(c.energy_angle_deg),
        )
        self.walker = HumanWalker(self)
        self.follower = Follower(c)
        handcrafted = HandcraftedFollower(self.sonar, self.robot_params)
        wandering = RandomWandering(Wanderer.from_config(c))
        self._baselines: dict[str, Any] = dict(
            zip(self.baseline_names, (handcrafted, wandering), strict=True)
        )
        self.arena: Arena | None = None
        self.phase: Phase = "record"
        self.rng = np.random.default_rng(0)

    @property
    def t(self) -> int:
        """The steps taken this episode."""
        return int(self.step_state[0]["t"])

    # -- lifecycle -----------------------------------------------------------------------------
    def initialize_episode(self, phase: Phase, episode: int, rng: np.random.Generator) -> None:
        c = self.config
        size = c.arena_size
        self.phase = phase
        self.rng = rng
        self.step_state = initial_state()
        self.step_params[0]["interrupt_every"] = (
            c.recall.interrupt_every if phase == "recall" else 0
        )
        self.arena = arena = Arena(
            size, c.robot_radius, None if phase == "recall" else c.human_radius
        )
        if phase == "recall":
            x, y = rng.uniform(1.0, size - 1.0, 2)
            arena.place(arena.robot, float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        else:
            self._place_pair(rng)
        self._pending_human: Any = None
        self.follower.reset()
        for baseline in self._baselines.values():
            baseline.reset()
        self._sense()

    def _place_pair(self, rng: np.random.Generator) -> None:
        """The human near a random wall, walking along it; the robot behind it, same heading."""
        c = self.config
        size, d = c.arena_size, c.wall_distance
        gap = c.follow_distance + 0.1
        lo = min(size / 2, d + gap + 0.1)
        wall = int(rng.integers(4))
        along = float(rng.uniform(lo, size - lo))
        sign = 1.0 if rng.random() < 0.5 else -1.0
        # (position, tangent, inward normal) for the bottom, right, top and left walls
        pos, tangent, normal = [
            ((along, d), (sign, 0.0), (0.0, 1.0)),
            ((size - d, along), (0.0, sign), (-1.0, 0.0)),
            ((along, size - d), (sign, 0.0), (0.0, -1.0)),
            ((d, along), (0.0, sign), (1.0, 0.0)),
        ][wall]
        heading = math.atan2(tangent[1], tangent[0])
        # the wall lies along -normal: on the left when tangent x (-normal) > 0
        side = 1 if tangent[0] * -normal[1] - tangent[1] * -normal[0] > 0 else -1
        arena = self.arena
        arena.place(arena.human, pos[0], pos[1], heading)
        arena.place(arena.robot, pos[0] - gap * tangent[0], pos[1] - gap * tangent[1], heading)
        self.walker.reset(side)

    def step(self) -> None:
        c = self.config
        arena = self.arena
        if arena is None:
            raise RuntimeError("B21World.step() before initialize_episode()")
        speed, turn = arbitrate(
            self.step_state, self._ranges, self.sonar.sectors, self.step_params, self.motion
        )
        arena.drive(arena.robot, speed, turn)
        if arena.human is not None:
            arena.drive(arena.human, *self._human_motion[self._pending_human])
            self._pending_human = None
        arena.step(c.dt)
        self._sense()

    def _sense(self) -> None:
        c = self.config
        arena = self.arena
        x, y, heading = arena.pose(arena.robot)
        if c.sonar_model == "analytic":
            clean = self.sonar.analytic(x, y, heading, c.arena_size)
        else:
            clean = self.sonar.raycast(arena.space, x, y, heading)
        ranges = self.sonar.add_noise(clean, c.sonar_noise, self.rng)
        self._ranges = ranges
        self._pose = (x, y, heading)
        in_sight, bearing, distance = False, _NAN, _NAN
        self._human = (_NAN, _NAN)
        if arena.human is not None:
            hx, hy, _ = arena.pose(arena.human)
            self._human = (hx, hy)
            dx, dy = hx - x, hy - y
            distance = math.hypot(dx, dy)
            a = math.atan2(dy, dx) - heading
            bearing = math.atan2(math.sin(a), math.cos(a))
            in_sight = (
                abs(bearing) <= self._half_fov
                and distance <= c.camera_range
                and arena.line_of_sight((x, y), (hx, hy))
            )
            if in_sight and c.camera_miss_prob > 0 and self.rng.random() < c.camera_miss_prob:
                in_sight = False
        self._in_sight = in_sight
        self._energy = float(step_energy(x, y, heading, *self.energy_params))
        self._observation = self.observation_of(ranges, self._pose, in_sight, bearing, distance)

    @staticmethod
    def observation_of(
        ranges: np.ndarray,
        pose: tuple[float, float, float],
        in_sight: bool = False,
        bearing: float = _NAN,
        distance: float = _NAN,
    ) -> Observation:
        """The observation of a step's readings (the defaults: the human out of sight)."""
        return Observation(
            stimulus=ranges,
            in_context=in_sight,
            state={
                "ranges": ranges,
                "pose": pose,
                "in_sight": in_sight,
                "human_bearing": bearing,
                "human_distance": distance,
            },
        )

    def sensed(self) -> tuple[np.ndarray, tuple[float, float, float], float]:
        """The last step's sensing: the sonar ranges (the observation's own array), the pose
        ``(x, y, heading)`` and the energy."""
        return self._ranges, self._pose, self._energy

    def set_sensed(
        self, ranges: np.ndarray, pose: tuple[float, float, float], energy: float
    ) -> None:
        """Take a recall step's sensing made elsewhere (the compiled recall loop), the human
        absent: what :meth:`observe` and :meth:`trace` then answer."""
        self._ranges = ranges
        self._pose = pose
        self._energy = energy
        self._in_sight, self._human = False, (_NAN, _NAN)
        self._observation = self.observation_of(ranges, pose)

    def compiled_recall_episode(self, run, learner, steps, selfrec, keep=None):
        """The recall episode of the paper's components in one compiled loop, bit for bit the
        Python loop's (``fused.py``); None for anything else (a subclass overriding one of
        :data:`COMPILED_METHODS` included)."""
        for name in COMPILED_METHODS:
            if getattr(type(self), name) is not getattr(B21World, name):
                return None
        from . import fused  # (imported by the first recall)

        return fused.recall_episode(self, run, learner, steps, selfrec, keep)

    def human_ranges(self) -> np.ndarray:
        """The human's noise-free view of the walls (what its scripted wall following reads)."""
        c = self.config
        arena = self.arena
        x, y, heading = arena.pose(arena.human)
        if c.sonar_model == "analytic":
            return self.human_sonar.analytic(x, y, heading, c.arena_size)
        return self.human_sonar.raycast(arena.space, x, y, heading)

    # -- agents --------------------------------------------------------------------------------
    def observe(self) -> Observation:
        return self._observation

    def demonstrator(self, phase: Phase) -> Controller | None:
        return self.walker if phase == "record" else None

    def innate_behaviour(self, phase: Phase) -> Controller | None:
        return self.follower if phase == "record" else None

    @staticmethod
    def _check(command: Any) -> Any:
        if command is None:
            return None
        if isinstance(command, (int, np.integer)) and int(command) in ACTIONS:
            return int(command)
        raise ValueError(
            f"a B21 command is 0 (forward), 1 (left), 2 (right) or None (stop), got {command!r}"
        )

    def act_demonstrator(self, command: Any) -> None:
        self._pending_human = self._check(command)

    def act_learner(self, command: Any) -> None:
        """Command the robot for this step: FORWARD, LEFT, RIGHT, or None (stand still).

        Interrupts and obstacle avoidance may override it (module docstring).
        """
        command = self._check(command)
        self.step_state[0]["pending"] = STOP if command is None else command

    def baselines(self) -> dict[str, Controller]:
        """``handcrafted``: the demonstrator's wall-following rules on the robot's sonar;
        ``random``: the wandering the rule inverse model falls back on."""
        return dict(self._baselines)

    def constant_target(self, name: str) -> np.ndarray:
        c = self.config
        if name == "nowall":
            return np.full(c.sonar_count, float(c.sonar_max_range))
        if name == "wallleft":
            # mid-way along the top wall, heading east: the wall on the left, parallel
            x, y = c.arena_size / 2, c.arena_size - c.wall_distance
            return self.sonar.analytic(x, y, 0.0, c.arena_size)
        return super().constant_target(name)

    # -- evaluation ----------------------------------------------------------------------------
    def trace(self) -> dict[str, float]:
        x, y, heading = self._pose
        s = self.step_state[0]
        return {
            "x": x,
            "y": y,
            "heading": heading,
            "energy": self._energy,
            "avoidance": float(s["avoiding"]),
            "avoidance_onset": float(s["avoid_onset"]),
            "interrupt": float(s["interrupting"]),
            "interrupt_onset": float(s["interrupt_onset"]),
            "command": float(s["command"]),
            "in_sight": float(self._in_sight),
            "human_x": self._human[0],
            "human_y": self._human[1],
        }

    def measure(self, traces: list[dict[str, np.ndarray]]) -> dict[str, float]:
        """``energy`` (units minus ``avoidance_penalty`` per trigger), ``avoidance_triggers``,
        ``energy_raw``, ``energy_steps_fraction``, ``interrupts``; means over episodes."""
        return evaluate(traces, self.config.avoidance_penalty)

    def node_labels(self, vectors: np.ndarray) -> list[str]:
        """The perceptual state each node stands for (wall-left / wall-right / no-wall ...)."""
        return [state_label(v, self.sonar) for v in vectors]

    def figures(self, out_dir: Path, network: Any, traces, metrics) -> list[Path]:
        from .figures import trajectory_figure

        path = Path(out_dir) / "b21_trajectory.png"
        return [trajectory_figure(path, traces, self.config, metrics)]

    # -- rendering (``render.py``) ---------------------------------------------------------------
    def render_state(self) -> dict[str, Any]:
        arena = self.arena
        human = None if arena.human is None else arena.pose(arena.human)
        return {
            "pose": self._pose,
            "ranges": self._ranges.copy(),
            "human": human,
            "in_sight": self._in_sight,
        }

    def render(self, out_dir: Path, rendering) -> list[Path]:
        return drawing.render(out_dir, rendering, self.config)

    @classmethod
    def pair_figure(cls, path: Path, runs) -> Path | None:
        from .figures import trajectory_pair

        runs = [r for r in runs if r.traces]
        if not runs:
            return None
        return trajectory_pair(
            path, [(r.role, r.metrics, r.traces[0]) for r in runs], runs[0].config
        )

    def close(self) -> None:
        self.arena = None
