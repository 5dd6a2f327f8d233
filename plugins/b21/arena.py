"""The arena: a pymunk space with four static walls, the round robot and the human.

The square ``[0, size] x [0, size]`` is bounded by zero-radius static segments on its edges, so a
wall's surface is exactly the arena's edge (what the analytic sonar assumes). Bodies are dynamic
circles of infinite moment: each control step the world sets their velocity and turn rate and pymunk
integrates them, resolving contact with the walls (a body driven into a wall slides along it).

Collision categories: walls collide with everything; the robot and the human collide with walls
only (the follower keeps its distance, so the two are not modelled touching). The sonar's filter
sees walls only, so the human is invisible to it.

A pose's heading and a drive's velocity are written once, compiled (:func:`heading_of`,
:func:`heading_velocity`): the world's Python step and the compiled recall loop (``fused.py``,
which steps the space through chipmunk's own C functions: :mod:`.chipmunk`) both call them.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from mirrorsim.compiled import njit

WALL = 0b001
ROBOT = 0b010
HUMAN = 0b100

#: The sonar (and the camera's line-of-sight test) hears walls only: not the human, not itself.
SONAR_FILTER = pymunk.ShapeFilter(mask=WALL)


class Arena:
    """A fresh space per episode (pymunk is deterministic for the same sequence of operations)."""

    def __init__(self, size: float, robot_radius: float, human_radius: float | None) -> None:
        self.size = float(size)
        space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        space.damping = 1.0
        space.collision_slop = 0.002  # pymunk's default (0.1) is in metres here: far too loose
        corners = [(0.0, 0.0), (size, 0.0), (size, size), (0.0, size)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            wall = pymunk.Segment(space.static_body, a, b, 0.0)
            wall.filter = pymunk.ShapeFilter(categories=WALL)
            wall.friction = 0.0
            wall.elasticity = 0.0
            space.add(wall)
        self.space = space
        self.robot = self._add_body(robot_radius, 100.0, ROBOT)
        self.human = None if human_radius is None else self._add_body(human_radius, 70.0, HUMAN)

    def _add_body(self, radius: float, mass: float, category: int) -> pymunk.Body:
        body = pymunk.Body(mass, math.inf)
        shape = pymunk.Circle(body, radius)
        shape.filter = pymunk.ShapeFilter(categories=category, mask=WALL)
        shape.friction = 0.0
        shape.elasticity = 0.0
        self.space.add(body, shape)
        return body

    def place(self, body: pymunk.Body, x: float, y: float, heading: float) -> None:
        """Put ``body`` at rest at a pose (and update the space's index, so queries see it)."""
        body.position = (x, y)
        body.angle = heading
        body.velocity = (0.0, 0.0)
        body.angular_velocity = 0.0
        self.space.reindex_shapes_for_body(body)

    @staticmethod
    def drive(body: pymunk.Body, speed: float, turn_rate: float) -> None:
        """Set the body's forward speed (m/s, along its heading) and turn rate (rad/s)."""
        body.velocity = heading_velocity(speed, body.angle)
        body.angular_velocity = turn_rate

    @staticmethod
    def pose(body: pymunk.Body) -> tuple[float, float, float]:
        """``(x, y, heading)``, the heading wrapped to (-pi, pi]."""
        p = body.position
        return p.x, p.y, heading_of(body.angle)

    def step(self, dt: float) -> None:
        self.space.step(dt)

    # -- stepped from compiled code (``fused.py``) ---------------------------------------------
    def native_handles(self) -> np.ndarray | None:
        """The robot's and the space's chipmunk pointers (:func:`.chipmunk.handles`), for steps
        taken by calling ``cpSpaceStep`` directly; None where such steps would not be
        ``Space.step``'s (a threaded space, post-step callbacks, the human's body)."""
        space = self.space
        if self.human is not None or space.threaded or space._post_step_callbacks:
            return None
        from .chipmunk import handles

        return handles(self.robot, space)

    def after_native_steps(self) -> None:
        """The space as ``Space.step`` leaves it, after steps taken through
        :meth:`native_handles` (its one-off check of the bodies added: done)."""
        self.space._bodies_to_check.clear()

    def line_of_sight(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Whether no wall lies between points ``a`` and ``b``."""
        return self.space.segment_query_first(a, b, 0.0, SONAR_FILTER) is None


@njit()
def heading_of(angle):  # pragma: no cover - compiled
    """A body's angle as a heading, wrapped to (-pi, pi]."""
    return math.atan2(math.sin(angle), math.cos(angle))


@njit()
def heading_velocity(speed, angle):  # pragma: no cover - compiled
    """The velocity of ``speed`` along the heading ``angle``."""
    return speed * math.cos(angle), speed * math.sin(angle)
