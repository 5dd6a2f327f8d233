"""The B21's ring of sonars: evenly spaced rays from the robot's centre, read from its rim.

Sonar ``i`` points at bearing ``2 pi i / count`` from the heading, counter-clockwise: sonar 0 looks
straight ahead, ``count/4`` left, ``count/2`` behind, ``3 count/4`` right. A reading is the distance
from the robot's rim to the first wall along the ray, capped at ``max_range`` (no echo), plus
Gaussian noise, clipped to ``[0, max_range]``. Only walls echo: the rays use a pymunk
``ShapeFilter`` that leaves out the demonstrator (the paper's sonars "in practice are not affected
by the presence of the demonstrator") and the robot itself.

Two ways to cast the rays give the same ranges in the empty square arena (to ~1e-12 m):

* :meth:`SonarArray.analytic`: each ray against the four walls in closed form
  (:func:`analytic_ranges`, compiled);
* :meth:`SonarArray.raycast`: pymunk ``Space.segment_query_first``, so it also sees any shape a user
  adds to the arena.

The ring's geometry is also kept in the form the compiled step functions take (the rules, the
wall follower, the world's motion arbitration, the compiled recall loop ``fused.py``): the
sectors' index arrays (:attr:`SonarArray.sectors`, indexed by :data:`FRONT` ...), the rays'
directions (:attr:`SonarArray.directions`, rows :data:`COS`, :data:`SIN`, :data:`BEARING`) and
the ring's numbers (:attr:`SonarArray.ring`, a record of :data:`RING`). :func:`analytic_ranges`
and :func:`clip_noise` are the one source of the sensing arithmetic: the Python step and the
compiled loop both call them.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from mirrorsim.compiled import njit, records

from .arena import SONAR_FILTER

#: :attr:`SonarArray.sectors`: within 20 degrees of ahead (the rules' "wall ahead"), the left
#: and right halves (the side-wall fits), within 36 degrees of ahead (obstacle avoidance), ahead
#: left and ahead right (the avoidance's turn), behind (within 10 degrees of straight back)
FRONT, LEFT_HALF, RIGHT_HALF, AVOID_FRONT, FRONT_LEFT, FRONT_RIGHT, BACK = range(7)
#: :attr:`SonarArray.directions`' rows: each ray's cosine, sine and bearing (radians)
COS, SIN, BEARING = range(3)
#: :attr:`SonarArray.ring`'s fields: the body's radius, the range cap, the cap below which an
#: echo counts as a wall (``0.999 max_range``), the wall fit's neighbour offset, the count
RING = np.dtype(
    [
        ("radius", np.float64),
        ("max_range", np.float64),
        ("echo_limit", np.float64),
        ("fit_offset", np.int64),
        ("count", np.int64),
    ]
)


class SonarArray:
    """``count`` sonars on a round body of ``radius``; ranges from the rim, up to ``max_range``."""

    def __init__(self, count: int, radius: float, max_range: float) -> None:
        self.count = int(count)
        self.radius = float(radius)
        self.max_range = float(max_range)
        self.bearings = 2 * np.pi * np.arange(self.count) / self.count
        #: bearings wrapped to (-pi, pi] (the sectors are chosen by them), and their cosines and
        #: sines (:attr:`directions` holds them as arrays)
        self.bearing_list = [math.atan2(math.sin(b), math.cos(b)) for b in self.bearings]
        self.cos_list = [math.cos(b) for b in self.bearings]
        self.sin_list = [math.sin(b) for b in self.bearings]
        #: sonars within 20 degrees of ahead (the rules' "wall ahead") and within 36 degrees
        #: (obstacle avoidance)
        self.front = self.sectors_within(20.0)
        self.back = [
            i for i, b in enumerate(self.bearing_list) if abs(b) >= math.radians(170) - 1e-9
        ]
        self.avoid_front = self.sectors_within(36.0)
        #: the left and right halves, for the side-wall fits (sin(bearing) beyond +-0.3)
        self.left = [i for i, s in enumerate(self.sin_list) if s > 0.3]
        self.right = [i for i, s in enumerate(self.sin_list) if s < -0.3]
        #: sonars ahead-left and ahead-right of the avoidance sector, to pick a turn direction
        self.front_left = [i for i in range(self.count) if 0 < self.bearing_list[i] <= math.pi / 2]
        self.front_right = [
            i for i in range(self.count) if -math.pi / 2 <= self.bearing_list[i] < 0
        ]
        #: index offset of the neighbours used to fit a wall's line, ~36 degrees either side
        self.fit_offset = max(1, round(self.count / 10))
        #: the sectors' indices as int64 arrays, in the order :data:`FRONT` ... :data:`BACK`
        self.sectors = tuple(
            np.array(s, dtype=np.int64)
            for s in (self.front, self.left, self.right, self.avoid_front, self.front_left,
                      self.front_right, self.back)
        )  # fmt: skip
        #: rows :data:`COS`, :data:`SIN` (of the bearings, as ``cos_list``, ``sin_list``) and
        #: :data:`BEARING`
        self.directions = np.array([self.cos_list, self.sin_list, self.bearings], dtype=float)
        #: the ring's numbers, one record of :data:`RING`
        numbers = (self.radius, self.max_range, self.max_range * 0.999, self.fit_offset, self.count)
        self.ring = records(np.array([numbers], dtype=RING))

    def sectors_within(self, degrees: float) -> list[int]:
        """Indices of the sonars within ``degrees`` of straight ahead."""
        limit = math.radians(degrees) + 1e-9
        return [i for i, b in enumerate(self.bearing_list) if abs(b) <= limit]

    # -- casting -------------------------------------------------------------------------------
    def analytic(self, x: float, y: float, heading: float, size: float) -> np.ndarray:
        """Noise-free ranges of a body at ``(x, y, heading)`` in the empty ``size`` square."""
        out = np.empty(self.count)
        analytic_ranges(x, y, heading, size, self.directions, self.ring, out)
        return out

    def raycast(self, space: pymunk.Space, x: float, y: float, heading: float) -> np.ndarray:
        """Noise-free ranges by pymunk segment queries against the walls of ``space``."""
        reach = self.radius + self.max_range
        out = np.empty(self.count)
        query = space.segment_query_first
        for i, b in enumerate(self.bearings):
            a = heading + b
            end = (x + reach * math.cos(a), y + reach * math.sin(a))
            hit = query((x, y), end, 0.0, SONAR_FILTER)
            out[i] = reach if hit is None else hit.alpha * reach
        return np.clip(out - self.radius, 0.0, self.max_range)

    def add_noise(self, ranges: np.ndarray, noise: float, rng: np.random.Generator) -> np.ndarray:
        """``ranges`` plus N(0, noise^2) per sonar, clipped to ``[0, max_range]`` (a new array)."""
        if noise <= 0:
            return ranges.copy()
        out = np.empty(self.count)
        clip_noise(ranges, rng.normal(0.0, noise, self.count), self.max_range, out)
        return out


@njit()
def analytic_ranges(x, y, heading, size, directions, ring, out):  # pragma: no cover - compiled
    """The noise-free ranges of a body at ``(x, y, heading)`` in the empty ``size`` square into
    ``out``: each ray against the four walls, from the rim, clipped to ``[0, max_range]``."""
    bearings = directions[BEARING]
    radius, top = ring[0].radius, ring[0].max_range
    for i in range(out.shape[0]):
        angle = heading + bearings[i]
        c, s = math.cos(angle), math.sin(angle)
        tx = (size - x) / c if c > 0 else (-x / c if c < 0 else math.inf)
        ty = (size - y) / s if s > 0 else (-y / s if s < 0 else math.inf)
        v = (tx if tx <= ty else ty) - radius
        out[i] = min(max(v, 0.0), top)


@njit()
def clip_noise(ranges, noise, max_range, out):  # pragma: no cover - compiled
    """``ranges + noise`` clipped to ``[0, max_range]``, into ``out`` (which may be ``ranges``)."""
    for i in range(out.shape[0]):
        out[i] = min(max(ranges[i] + noise[i], 0.0), max_range)
