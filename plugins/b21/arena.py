"""The arena: a pymunk space with four static walls, the round robot and the human.

The square ``[0, size] x [0, size]`` is bounded by zero-radius static segments on its edges, so a
wall's surface is exactly the arena's edge (what the analytic sonar assumes). Bodies are dynamic
circles of infinite moment: each control step the world sets their velocity and turn rate and pymunk
integrates them, resolving contact with the walls (a body driven into a wall slides along it).

Collision categories: walls collide with everything; the robot and the human collide with walls
only (the follower keeps its distance, so the two are not modelled touching). The sonar's filter
sees walls only, so the human is invisible to it.
"""

from __future__ import annotations

import math

import pymunk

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
        a = body.angle
        body.velocity = (speed * math.cos(a), speed * math.sin(a))
        body.angular_velocity = turn_rate

    @staticmethod
    def pose(body: pymunk.Body) -> tuple[float, float, float]:
        """``(x, y, heading)``, the heading wrapped to (-pi, pi]."""
        p = body.position
        a = body.angle
        return p.x, p.y, math.atan2(math.sin(a), math.cos(a))

    def step(self, dt: float) -> None:
        self.space.step(dt)

    def line_of_sight(self, a: tuple[float, float], b: tuple[float, float]) -> bool:
        """Whether no wall lies between points ``a`` and ``b``."""
        return self.space.segment_query_first(a, b, 0.0, SONAR_FILTER) is None
