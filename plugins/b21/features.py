"""What the rules read off a sonar snapshot: the range ahead and the nearest wall on each side.

A side wall is found from three echoes: the shortest reading ``j`` in that half of the ring and its
neighbours ``j - k`` and ``j + k`` (``k`` ~ 36 degrees away). The wall's line goes through the two
neighbours' echo points; the foot of the perpendicular from the robot's centre to it gives

* ``distance``: the wall's perpendicular distance from the robot's rim;
* ``convergence``: the angle between the heading and the wall's line, positive when the robot heads
  *toward* the wall, negative *away*, 0 parallel (radians).

If the neighbours hit another wall (a corner) or hear nothing, the next pair in is tried, and last
the shortest echo alone (the wall then taken as perpendicular to that ray).

The arithmetic is written once, compiled (:func:`side_wall_fit`, :func:`nearest_in`): the
Python functions here, the rules, the wall follower and the compiled recall loop (``fused.py``)
all call it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mirrorsim.compiled import njit

from .sonar import COS, FRONT, LEFT_HALF, RIGHT_HALF, SIN, SonarArray

LEFT_SIDE = 1
RIGHT_SIDE = -1


class SideWall(NamedTuple):
    """A wall on one side: rim distance (m) and convergence angle (rad, + = heading toward it)."""

    distance: float
    convergence: float


def as_ranges(ranges) -> np.ndarray:
    """A sonar snapshot (any sequence of floats) as the contiguous float64 array the compiled
    functions take (the array itself where it is one)."""
    if type(ranges) is np.ndarray and ranges.dtype == np.float64 and ranges.flags.c_contiguous:
        return ranges
    return np.ascontiguousarray(ranges, dtype=np.float64)


def front_range(sonar: SonarArray, ranges) -> float:
    """The shortest reading within 20 degrees of ahead."""
    return nearest_in(as_ranges(ranges), sonar.sectors[FRONT])


def side_wall(sonar: SonarArray, ranges, side: int) -> SideWall | None:
    """The nearest wall on ``side`` (+1 left, -1 right), or None when that half hears no echo."""
    found, distance, convergence = side_wall_fit(
        as_ranges(ranges), side, sonar.sectors, sonar.directions, sonar.ring
    )
    return SideWall(distance, convergence) if found else None


@njit()
def nearest_in(ranges, sector):  # pragma: no cover - compiled
    """The shortest of ``ranges[i]`` for ``i`` in ``sector`` (the first of the smallest)."""
    m = ranges[sector[0]]
    for k in range(1, sector.shape[0]):
        v = ranges[sector[k]]
        if v < m:
            m = v
    return m


@njit()
def side_wall_fit(ranges, side, sectors, directions, ring):  # pragma: no cover - compiled
    """The nearest wall on ``side`` (+1 left, -1 right): ``(found, distance, convergence)``;
    ``found`` false (and the numbers 0) when that half hears no echo (module docstring)."""
    half = sectors[LEFT_HALF] if side > 0 else sectors[RIGHT_HALF]
    cos, sin = directions[COS], directions[SIN]
    limit, radius = ring[0].echo_limit, ring[0].radius
    j = half[0]
    for k in range(1, half.shape[0]):
        if ranges[half[k]] < ranges[j]:
            j = half[k]
    rj = ranges[j]
    if rj >= limit:
        return False, 0.0, 0.0
    n = ranges.shape[0]
    pjx, pjy = (radius + rj) * cos[j], (radius + rj) * sin[j]
    found = False
    fx, fy = 0.0, 0.0
    offset = ring[0].fit_offset
    for attempt in range(2):  # the neighbours fit_offset away, then (if not 1 already) 1 away
        if attempt == 0:
            k = offset
        elif offset == 1:
            break
        else:
            k = 1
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
        if abs((pjx - ax) * uy - (pjy - ay) * ux) > 0.1:
            continue
        t = -(ax * ux + ay * uy)
        fx, fy = ax + t * ux, ay + t * uy
        found = True
        break
    if not found:
        fx, fy = pjx, pjy
    gamma = math.atan2(fy, fx)
    if gamma * side <= 0:  # the fitted foot fell in the other half: trust the echo alone
        fx, fy = pjx, pjy
        gamma = math.atan2(pjy, pjx)
    distance = math.hypot(fx, fy) - radius
    return True, distance, math.pi / 2 - side * gamma
