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

Both are written once, compiled (:func:`follow_wall_command`, :func:`handcrafted_command`): the
Python controllers here and the compiled recall loop (``fused.py``) call them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from mirrorsim.compiled import njit, records

from . import actions as _actions
from . import features as _features
from . import rules as _rules
from . import sonar as _sonar
from .actions import FORWARD, away, toward
from .features import as_ranges, nearest_in, side_wall_fit
from .rules import open_side
from .sonar import FRONT, SonarArray

#: the files of the compiled functions this module's compiled functions call
DEPENDS = (_actions.__file__, _features.__file__, _rules.__file__, _sonar.__file__)
#: :attr:`WallFollowParams.record`'s fields: :class:`WallFollowParams`' own
FOLLOW = np.dtype(
    [
        ("target", np.float64),
        ("front_turn", np.float64),
        ("lost", np.float64),
        ("gain", np.float64),
        ("max_approach", np.float64),
        ("tolerance", np.float64),
    ]
)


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

    @functools.cached_property
    def record(self) -> np.ndarray:
        """The parameters as the compiled functions take them: one record of :data:`FOLLOW`."""
        out = records(np.array(
            [(self.target, self.front_turn, self.lost, self.gain, self.max_approach,
              self.tolerance)],
            dtype=FOLLOW,
        ))  # fmt: skip
        out.flags.writeable = False
        return out


def follow_wall(sonar: SonarArray, ranges, side: int, params: WallFollowParams) -> int:
    """The action that follows the wall on ``side`` (+1 left, -1 right)."""
    return follow_wall_command(
        as_ranges(ranges), side, sonar.sectors, sonar.directions, sonar.ring, params.record
    )


class HandcraftedFollower:
    """The ``handcrafted`` baseline: :func:`follow_wall` on the robot's sonar.

    It follows the side where it last had a wall; with none yet, the nearer side wall in sight;
    with no wall in sight it drives forward, and at a wall ahead turns toward the more open side,
    leaving that wall on the other side to follow. Its state is :attr:`side`.
    """

    def __init__(self, sonar: SonarArray, params: WallFollowParams) -> None:
        self.sonar = sonar
        self.params = params
        self.reset()

    def reset(self) -> None:
        #: the side it follows (+1 left, -1 right), None before it has seen a wall
        self.side: int | None = None

    def __call__(self, observation, rng) -> int:
        s = self.sonar
        command, side = handcrafted_command(
            as_ranges(observation.stimulus), 0 if self.side is None else self.side,
            s.sectors, s.directions, s.ring, self.params.record,
        )  # fmt: skip
        self.side = None if side == 0 else int(side)
        return int(command)

    def kernel(self) -> FollowerKernel | None:
        """What the compiled recall loop (``fused.py``) computes with: its numbers and sonar;
        its state is :attr:`side`, read and left by the loop as the calls would. None for a
        subclass whose ``__call__`` is its own."""
        if type(self).__call__ is not HandcraftedFollower.__call__:
            return None
        return FollowerKernel(self.params.record, self.sonar)


class FollowerKernel(NamedTuple):
    """The hand-crafted follower's kernel: its numbers (``WallFollowParams.record``) and the
    sonar it reads."""

    record: np.ndarray
    sonar: SonarArray


# -- the compiled functions: the one source of the wall following ------------------------------
@njit(depends=DEPENDS)
def follow_wall_command(ranges, side, sectors, directions, ring, params):  # pragma: no cover
    """:func:`follow_wall`: the action that follows the wall on ``side`` (+1 left, -1 right)."""
    p = params[0]
    if nearest_in(ranges, sectors[FRONT]) < p.front_turn:
        return away(side)
    found, d, c = side_wall_fit(ranges, side, sectors, directions, ring)
    if not found or d > p.lost:
        return FORWARD
    limit = p.max_approach
    want = p.gain * (d - p.target)
    want = want if want < limit else limit  # clipped to +-max_approach
    want = want if want > -limit else -limit
    if c < want - p.tolerance:
        return toward(side)
    if c > want + p.tolerance:
        return away(side)
    return FORWARD


@njit(depends=DEPENDS)
def _seen(ranges, side, sectors, directions, ring, params):  # pragma: no cover - compiled
    """The wall on ``side``'s distance, or inf (none, or farther than ``lost``)."""
    found, d, _ = side_wall_fit(ranges, side, sectors, directions, ring)
    return d if found and not d > params[0].lost else math.inf


@njit(depends=DEPENDS)
def handcrafted_command(ranges, side, sectors, directions, ring, params):  # pragma: no cover
    """:class:`HandcraftedFollower`'s step: ``(the action, the side it follows now)``, a side
    0 for None (no wall seen yet)."""
    if side == 0 or _seen(ranges, side, sectors, directions, ring, params) == math.inf:
        left = _seen(ranges, 1, sectors, directions, ring, params)
        right = _seen(ranges, -1, sectors, directions, ring, params)
        if min(left, right) < math.inf:
            side = 1 if left <= right else -1
    if side == 0:
        if nearest_in(ranges, sectors[FRONT]) < params[0].front_turn:
            side = -1 if open_side(ranges, sectors) > 0 else 1  # turn toward the open side
            return away(side), side
        return FORWARD, side
    return follow_wall_command(ranges, side, sectors, directions, ring, params), side
