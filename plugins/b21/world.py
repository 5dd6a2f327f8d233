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
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from mirrorsim.world import Controller, Observation, Phase, SweepFigure, World

from . import render as drawing
from .actions import ACTIONS, FORWARD, LEFT, RIGHT
from .arena import Arena
from .config import B21Config
from .demonstrator import Follower, HumanWalker
from .energy import evaluate, step_energy
from .rules import state_label
from .sonar import SonarArray
from .wallfollow import HandcraftedFollower, WallFollowParams
from .wander import RandomWandering, Wanderer

_NAN = float("nan")


class B21World(World):
    """A 5 m x 5 m arena, a B21 with 20 sonars and a camera, and a human walking along the walls."""

    name = "b21"
    stimulus_dim = 20
    default_inverse_model = "b21_rules"
    has_demonstrator_in_recall = False
    headline_measures = ("energy",)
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
        self._spin = turn
        self._robot_motion = {
            FORWARD: (c.forward_speed, 0.0),
            LEFT: (c.turn_forward_speed, turn),
            RIGHT: (c.turn_forward_speed, -turn),
            None: (0.0, 0.0),
        }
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
        self._energy_args = (
            c.arena_size,
            c.robot_radius,
            c.energy_band_min,
            c.energy_band_max,
            math.radians(c.energy_angle_deg),
        )
        self.walker = HumanWalker(self)
        self.follower = Follower(c)
        self._baselines: dict[str, Any] = {
            "handcrafted": HandcraftedFollower(self.sonar, self.robot_params),
            "random": RandomWandering(Wanderer.from_config(c)),
        }
        self.arena: Arena | None = None
        self.phase: Phase = "record"
        self.rng = np.random.default_rng(0)
        self.t = 0

    # -- lifecycle -----------------------------------------------------------------------------
    def initialize_episode(self, phase: Phase, episode: int, rng: np.random.Generator) -> None:
        c = self.config
        size = c.arena_size
        self.phase = phase
        self.rng = rng
        self.t = 0
        self.arena = arena = Arena(
            size, c.robot_radius, None if phase == "recall" else c.human_radius
        )
        if phase == "recall":
            x, y = rng.uniform(1.0, size - 1.0, 2)
            arena.place(arena.robot, float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        else:
            self._place_pair(rng)
        self._pending: Any = None
        self._pending_human: Any = None
        self._avoiding = False
        self._avoid_dir = 1
        self._int_turn = 0
        self._int_forward = 0
        self._int_dir = 1
        self._command = None
        self._flags = (0.0, 0.0, 0.0, 0.0)  # avoidance, its onset, interrupt, its onset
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
        command, self._pending = self._pending, None
        self._command = command
        avoid_onset = interrupt_onset = False
        ranges = self._ranges_list
        sonar = self.sonar
        motion = None
        if self.phase == "recall" and self.t > 0 and self.t % c.recall.interrupt_every == 0:
            interrupt_onset = True
            left = min(ranges[i] for i in sonar.left)
            right = min(ranges[i] for i in sonar.right)
            self._int_dir = -1 if left <= right else 1  # turn away from the nearer side wall
            self._int_turn = c.interrupt_turn_steps
            self._int_forward = c.interrupt_forward_steps
        interrupting = self._int_turn > 0 or self._int_forward > 0
        if interrupting:
            self._avoiding = False
            if self._int_turn > 0:
                self._int_turn -= 1
                motion = (0.0, self._int_dir * self._spin)
            else:
                self._int_forward -= 1
                front = min(ranges[i] for i in sonar.avoid_front)
                if front > c.avoid_release:
                    motion = (c.forward_speed, 0.0)
                else:
                    motion = (0.0, self._int_dir * self._spin)
        else:
            front = min(ranges[i] for i in sonar.avoid_front)
            if self._avoiding and front > c.avoid_release:
                self._avoiding = False
            if not self._avoiding and front < c.avoid_distance:
                self._avoiding = avoid_onset = True
                room_left = min(ranges[i] for i in sonar.front_left)
                room_right = min(ranges[i] for i in sonar.front_right)
                self._avoid_dir = 1 if room_left >= room_right else -1
            if self._avoiding:
                motion = (0.0, self._avoid_dir * self._spin)
        if motion is None:
            motion = self._robot_motion[command]
        arena.drive(arena.robot, *motion)
        if arena.human is not None:
            arena.drive(arena.human, *self._human_motion[self._pending_human])
            self._pending_human = None
        arena.step(c.dt)
        self.t += 1
        self._flags = (
            float(self._avoiding),
            float(avoid_onset),
            float(interrupting),
            float(interrupt_onset),
        )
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
        self._ranges_list = ranges.tolist()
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
        self._energy = step_energy(x, y, heading, *self._energy_args)
        self._observation = Observation(
            stimulus=ranges,
            in_context=in_sight,
            state={
                "ranges": ranges,
                "pose": self._pose,
                "in_sight": in_sight,
                "human_bearing": bearing,
                "human_distance": distance,
            },
        )

    def compiled_recall_episode(self, run, learner, steps, selfrec, keep=None):
        """The recall episode of the paper's components in one compiled loop, bit for bit the
        Python loop's (``fused.py``); None for anything else."""
        from . import fused  # numba: loaded by the first recall, not by every command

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
        self._pending = self._check(command)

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
        avoidance, avoid_onset, interrupt, interrupt_onset = self._flags
        return {
            "x": x,
            "y": y,
            "heading": heading,
            "energy": self._energy,
            "avoidance": avoidance,
            "avoidance_onset": avoid_onset,
            "interrupt": interrupt,
            "interrupt_onset": interrupt_onset,
            "command": -1.0 if self._command is None else float(self._command),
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
            "ranges": np.array(self._ranges_list),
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
