"""The two scripted behaviours of the record phase.

**The human** (:class:`HumanWalker`, ``demonstrator("record")``) walks along the walls with the same
rules as the hand-crafted follower (:func:`~.wallfollow.follow_wall`) on its own noise-free "senses"
(the arena's geometry seen from its body, sonar-like), keeping its centre ``wall_distance`` from the
wall, with the wall on its left or on its right. Every uniformly drawn ``human_change_min_steps ..
human_change_max_steps`` steps it changes direction:

* a **U-turn** (probability ``1 - human_cross_prob``): it turns around away from the wall, on its
  walking arc (~0.8 m across), and follows the same wall the other way, now on its other side. A
  U-turn waits for room ahead (no wall within 1.0 m) and behind (none within 2.0 m, where it will
  walk back to), so it never starts near a corner;
* a **crossing** (probability ``human_cross_prob``): it turns 90 degrees away from the wall, walks
  straight across the arena to the wall ahead and follows that one, on a side drawn at random
  (this gives the no-wall snapshots of the paper's Fig. 8a). It waits for 1.0 m of room ahead.

It keeps clear of the robot, as a person would: when the robot is within ``KEEP_CLEAR`` (centre to
centre) and within 70 degrees of its heading, it turns away from it (unless a wall ahead needs the
turn first), and rejoins its wall once past. All its random draws come from the generator its
controller is called with.
**The robot's innate behaviour** (:class:`Follower`, ``innate_behaviour("record")``) follows the
human with its camera (the paper's colour tracker): with the human in sight it turns toward it when
it is more than 10 degrees off the camera's axis, drives forward while it is farther than
``follow_distance``, and else waits (the world's 'no command'). With the human out of sight it
keeps its last command for up to ``COAST_STEPS`` frames (riding out the tracker's misses), then
searches: it turns toward the side where it last saw the human until it finds it again.
"""

from __future__ import annotations

import math

from .actions import FORWARD, LEFT, RIGHT, away
from .features import front_range, nearest_in
from .sonar import BACK
from .wallfollow import follow_wall

#: a U-turn starts only with this much room ahead and behind (rim distances, metres)
UTURN_ROOM_AHEAD = 1.0
UTURN_ROOM_BEHIND = 2.0
#: the human steers around the robot when it is this close (centre to centre, metres) ...
KEEP_CLEAR = 1.0
#: ... and within this angle of the human's heading
KEEP_CLEAR_ANGLE = math.radians(70.0)
#: the follower turns toward the human when it is more than this off the camera's axis
AIM_TOLERANCE = math.radians(10.0)
#: frames the follower carries on as before after losing the human, before it searches
COAST_STEPS = 3


class HumanWalker:
    """The human's script; the world resets it at each episode."""

    def __init__(self, world) -> None:
        self.world = world
        c = world.config
        rate = math.radians(c.human_turn_rate_deg) * c.dt
        self.uturn_steps = max(1, math.ceil(math.pi / rate))
        self.quarter_steps = max(1, math.ceil(math.pi / 2 / rate))
        self.reset(1)

    def reset(self, side: int) -> None:
        """Start following the wall on ``side`` (+1 left, -1 right)."""
        self.side = side
        self.timer: int | None = None
        self.mode = "follow"  # follow | uturn | cross_turn | cross
        self.turning = 0

    def _draw(self, rng) -> int:
        c = self.world.config
        return int(rng.integers(c.human_change_min_steps, c.human_change_max_steps + 1))

    def __call__(self, observation, rng) -> int:
        world = self.world
        sonar = world.human_sonar
        if self.timer is None:
            self.timer = self._draw(rng)
        if self.mode in ("uturn", "cross_turn"):
            return self._turn(rng)
        ranges = world.human_ranges()
        dodge = self._dodge(sonar, ranges)
        if dodge is not None:
            return dodge
        if self.mode == "cross":
            if front_range(sonar, ranges) >= world.human_params.front_turn:
                return FORWARD
            self.mode = "follow"  # at the far wall: follow it, on the side drawn
        else:
            self.timer -= 1
            if self.timer <= 0:
                ahead = front_range(sonar, ranges)
                behind = nearest_in(ranges, sonar.sectors[BACK])
                cross = rng.random() < world.config.human_cross_prob
                if cross and ahead > UTURN_ROOM_AHEAD:
                    self.mode, self.turning = "cross_turn", self.quarter_steps
                elif not cross and ahead > UTURN_ROOM_AHEAD and behind > UTURN_ROOM_BEHIND:
                    self.mode, self.turning = "uturn", self.uturn_steps
                else:  # no room now: try again next step
                    self.timer = 1
                if self.mode != "follow":
                    self.timer = self._draw(rng)
                    return self._turn(rng)
        return follow_wall(sonar, ranges, self.side, world.human_params)

    def _dodge(self, sonar, ranges) -> int | None:
        """The turn away from the robot when it is close ahead, else None."""
        if front_range(sonar, ranges) < self.world.human_params.front_turn:
            return None  # the wall ahead comes first
        arena = self.world.arena
        hx, hy, heading = arena.pose(arena.human)
        rx, ry, _ = arena.pose(arena.robot)
        dx, dy = rx - hx, ry - hy
        if dx * dx + dy * dy > KEEP_CLEAR * KEEP_CLEAR:
            return None
        a = math.atan2(dy, dx) - heading
        bearing = math.atan2(math.sin(a), math.cos(a))
        if abs(bearing) > KEEP_CLEAR_ANGLE:
            return None
        return RIGHT if bearing > 0 else LEFT

    def _turn(self, rng) -> int:
        action = away(self.side)
        self.turning -= 1
        if self.turning == 0:
            if self.mode == "uturn":
                self.side, self.mode = -self.side, "follow"
            else:
                self.side = 1 if rng.random() < 0.5 else -1
                self.mode = "cross"
        return action


class Follower:
    """The robot follows the human it sees; searches when it has lost it."""

    def __init__(self, config) -> None:
        self.follow_distance = config.follow_distance
        self.reset()

    def reset(self) -> None:
        self.last_side = 1
        self.last_command: int | None = None
        self.lost = 0

    def __call__(self, observation, rng) -> int | None:
        state = observation.state
        if state.get("in_sight"):
            self.lost = 0
            bearing = state["human_bearing"]
            self.last_side = 1 if bearing >= 0 else -1
            if abs(bearing) > AIM_TOLERANCE:
                command = LEFT if bearing > 0 else RIGHT
            elif state["human_distance"] > self.follow_distance:
                command = FORWARD
            else:
                command = None
            self.last_command = command
            return command
        self.lost += 1
        if self.lost <= COAST_STEPS:
            return self.last_command
        return LEFT if self.last_side > 0 else RIGHT
