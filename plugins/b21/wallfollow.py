"""The demonstrator's wall-following rules, and the hand-crafted baseline that drives the robot
with the very same rules on its own (noisy) sonar.

:func:`follow_wall` keeps a wall on ``side`` at a target rim distance, steering for an approach
angle proportional to the distance error:

1. something within ``front_turn`` ahead (a corner) -> turn away from the side;
2. no wall on that side within ``lost`` -> forward (until a wall shows up);
3. else ``want = clip(gain * (distance - target), +-max_approach)``; convergence below
   ``want - tolerance`` -> turn toward the wall, above ``want + tolerance`` -> turn away, else
   forward.

The thresholds scale with the body (:meth:`WallFollowParams.for_body`): a walker that turns on a
wider arc has to start turning at a corner from farther off.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .actions import FORWARD, away, toward
from .features import front_range, side_wall
from .sonar import SonarArray


@dataclass(frozen=True)
class WallFollowParams:
    """Rim distances in metres, angles in radians."""

    target: float
    front_turn: float
    lost: float = 1.6
    gain: float = math.radians(60.0)
    max_approach: float = math.radians(40.0)
    tolerance: float = math.radians(5.0)

    @classmethod
    def for_body(
        cls, wall_distance: float, radius: float, turn_speed: float, turn_rate: float
    ) -> WallFollowParams:
        """For a body of ``radius`` keeping its centre ``wall_distance`` from the wall, that turns
        at ``turn_rate`` (rad/s) while moving at ``turn_speed`` (m/s)."""
        turn_radius = turn_speed / turn_rate
        return cls(
            target=wall_distance - radius,
            front_turn=wall_distance + turn_radius - radius + 0.1,
        )


def follow_wall(sonar: SonarArray, ranges, side: int, params: WallFollowParams) -> int:
    """The action that follows the wall on ``side`` (+1 left, -1 right)."""
    if front_range(sonar, ranges) < params.front_turn:
        return away(side)
    wall = side_wall(sonar, ranges, side)
    if wall is None or wall.distance > params.lost:
        return FORWARD
    want = params.gain * (wall.distance - params.target)
    want = max(-params.max_approach, min(params.max_approach, want))
    if wall.convergence < want - params.tolerance:
        return toward(side)
    if wall.convergence > want + params.tolerance:
        return away(side)
    return FORWARD


class HandcraftedFollower:
    """The ``handcrafted`` baseline: :func:`follow_wall` on the robot's sonar.

    It follows the side where it last had a wall; with none yet, the nearer side wall in sight;
    with no wall in sight it drives forward, and at a wall ahead turns toward the more open side,
    leaving that wall on the other side to follow.
    """

    def __init__(self, sonar: SonarArray, params: WallFollowParams) -> None:
        self.sonar = sonar
        self.params = params
        self.reset()

    def reset(self) -> None:
        self.side: int | None = None

    def _seen(self, ranges, side: int) -> float:
        wall = side_wall(self.sonar, ranges, side)
        if wall is None or wall.distance > self.params.lost:
            return math.inf
        return wall.distance

    def __call__(self, observation, rng) -> int:
        ranges = observation.stimulus.tolist()
        if self.side is None or self._seen(ranges, self.side) == math.inf:
            left, right = self._seen(ranges, 1), self._seen(ranges, -1)
            if min(left, right) < math.inf:
                self.side = 1 if left <= right else -1
        if self.side is None:
            if front_range(self.sonar, ranges) < self.params.front_turn:
                s = self.sonar
                open_left = sum(ranges[i] for i in s.left) >= sum(ranges[i] for i in s.right)
                self.side = -1 if open_left else 1  # turn toward the open side
                return away(self.side)
            return FORWARD
        return follow_wall(self.sonar, ranges, self.side, self.params)
