"""What the rules read off a sonar snapshot: the range ahead and the nearest wall on each side.

A side wall is found from three echoes: the shortest reading ``j`` in that half of the ring and its
neighbours ``j - k`` and ``j + k`` (``k`` ~ 36 degrees away). The wall's line goes through the two
neighbours' echo points; the foot of the perpendicular from the robot's centre to it gives

* ``distance``: the wall's perpendicular distance from the robot's rim;
* ``convergence``: the angle between the heading and the wall's line, positive when the robot heads
  *toward* the wall, negative *away*, 0 parallel (radians).

If the neighbours hit another wall (a corner) or hear nothing, the next pair in is tried, and last
the shortest echo alone (the wall then taken as perpendicular to that ray).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from .sonar import SonarArray

LEFT_SIDE = 1
RIGHT_SIDE = -1


class SideWall(NamedTuple):
    """A wall on one side: rim distance (m) and convergence angle (rad, + = heading toward it)."""

    distance: float
    convergence: float


def front_range(sonar: SonarArray, ranges) -> float:
    """The shortest reading within 20 degrees of ahead."""
    return min(ranges[i] for i in sonar.front)


def side_wall(sonar: SonarArray, ranges, side: int) -> SideWall | None:
    """The nearest wall on ``side`` (+1 left, -1 right), or None when that half hears no echo."""
    half = sonar.left if side > 0 else sonar.right
    limit = sonar.max_range * 0.999
    j = min(half, key=ranges.__getitem__)
    rj = ranges[j]
    if rj >= limit:
        return None
    n = sonar.count
    radius = sonar.radius
    cos, sin = sonar.cos_list, sonar.sin_list
    pj = ((radius + rj) * cos[j], (radius + rj) * sin[j])
    foot = None
    for k in dict.fromkeys((sonar.fit_offset, 1)):
        a, b = (j - k) % n, (j + k) % n
        ra, rb = ranges[a], ranges[b]
        if ra >= limit or rb >= limit:
            continue
        ax, ay = (radius + ra) * cos[a], (radius + ra) * sin[a]
        bx, by = (radius + rb) * cos[b], (radius + rb) * sin[b]
        ux, uy = bx - ax, by - ay
        length = math.hypot(ux, uy)
        if length < 1e-9:
            continue
        ux, uy = ux / length, uy / length
        # the shortest echo must lie on the same line, or the pair straddles a corner
        if abs((pj[0] - ax) * uy - (pj[1] - ay) * ux) > 0.1:
            continue
        t = -(ax * ux + ay * uy)
        foot = (ax + t * ux, ay + t * uy)
        break
    if foot is None:
        foot = pj
    gamma = math.atan2(foot[1], foot[0])
    if gamma * side <= 0:  # the fitted foot fell in the other half: trust the echo alone
        foot, gamma = pj, math.atan2(pj[1], pj[0])
    distance = math.hypot(foot[0], foot[1]) - radius
    return SideWall(distance, math.pi / 2 - side * gamma)
