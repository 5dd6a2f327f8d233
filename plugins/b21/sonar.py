"""The B21's ring of sonars: evenly spaced rays from the robot's centre, read from its rim.

Sonar ``i`` points at bearing ``2 pi i / count`` from the heading, counter-clockwise: sonar 0 looks
straight ahead, ``count/4`` left, ``count/2`` behind, ``3 count/4`` right. A reading is the distance
from the robot's rim to the first wall along the ray, capped at ``max_range`` (no echo), plus
Gaussian noise, clipped to ``[0, max_range]``. Only walls echo: the rays use a pymunk
``ShapeFilter`` that leaves out the demonstrator (the paper's sonars "in practice are not affected
by the presence of the demonstrator") and the robot itself.

Two ways to cast the rays give the same ranges in the empty square arena (to ~1e-12 m):

* :meth:`SonarArray.analytic`: each ray against the four walls in closed form, vectorised;
* :meth:`SonarArray.raycast`: pymunk ``Space.segment_query_first``, so it also sees any shape a user
  adds to the arena.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from .arena import SONAR_FILTER


class SonarArray:
    """``count`` sonars on a round body of ``radius``; ranges from the rim, up to ``max_range``."""

    def __init__(self, count: int, radius: float, max_range: float) -> None:
        self.count = int(count)
        self.radius = float(radius)
        self.max_range = float(max_range)
        self.bearings = 2 * np.pi * np.arange(self.count) / self.count
        #: bearings wrapped to (-pi, pi], as Python floats for the scalar rule code
        self.bearing_list = [math.atan2(math.sin(b), math.cos(b)) for b in self.bearings]
        self.cos_list = [math.cos(b) for b in self.bearings]
        self.sin_list = [math.sin(b) for b in self.bearings]
        #: sonars within 20 degrees of ahead (the rules' "wall ahead") and within 36 degrees
        #: (obstacle avoidance)
        self.front = self.within(20.0)
        self.back = [
            i for i, b in enumerate(self.bearing_list) if abs(b) >= math.radians(170) - 1e-9
        ]
        self.avoid_front = self.within(36.0)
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

    def within(self, degrees: float) -> list[int]:
        """Indices of the sonars within ``degrees`` of straight ahead."""
        limit = math.radians(degrees) + 1e-9
        return [i for i, b in enumerate(self.bearing_list) if abs(b) <= limit]

    # -- casting -------------------------------------------------------------------------------
    def analytic(self, x: float, y: float, heading: float, size: float) -> np.ndarray:
        """Noise-free ranges of a body at ``(x, y, heading)`` in the empty ``size`` square."""
        angles = heading + self.bearings
        c = np.cos(angles)
        s = np.sin(angles)
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(c > 0, (size - x) / c, np.where(c < 0, -x / c, np.inf))
            ty = np.where(s > 0, (size - y) / s, np.where(s < 0, -y / s, np.inf))
        r = np.minimum(tx, ty) - self.radius
        return np.clip(r, 0.0, self.max_range)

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
        return np.clip(ranges + rng.normal(0.0, noise, self.count), 0.0, self.max_range)
