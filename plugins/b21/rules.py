"""The rule inverse model: hand-crafted rules over a small set of perceptual states.

The paper (section 5) "hand-craft[ed] a set of rules that operate on a small set of states which
reliably generalise the robot's state space, and with which the robot can decide how to get from one
perceptual state to another"; a node cluster "corresponds to being in a particular perceptual
'state', and the motor skills are responsible for *maintaining* that state (for example,
fine-tuning to stay next to a wall on the left)" (5.1). Both the current sonar snapshot and the
target (the winning node's vector, in metres) are mapped to a state; the rules pick FORWARD, LEFT
or RIGHT to get from the current state to the target's. No winner (``target is None``) ->
wandering (:class:`~.wander.Wanderer`, the same as the ``random`` baseline). The model never
returns None.

**States** (rim distances; thresholds are :class:`~.config.RulesConfig` fields, defaults shown).
``side``: ``wall-ahead`` if a sonar within 20 deg of ahead reads < ``ahead`` (0.5 m); else the
nearer of the left / right side walls (:func:`~.features.side_wall`: rim distance ``d`` and
convergence ``c``, the heading's angle into the wall) if ``d`` < ``wall_range`` (1.2 m); else
``no-wall``. A side wall also has ``dist``: near (d < ``near``, 0.15 m) / good / far (d > ``far``,
0.5 m) and ``orient``: toward (c > ``parallel_deg``, 10 deg) / parallel / away (c < -10 deg).
2 sides x 3 x 3 + wall-ahead + no-wall = 20 states; :func:`state_label` gives the side only.

**The target's reading** (``RulesConfig.target``, :func:`goal_of`). ``state`` (``b21_rules``,
the default): the target counts only through its side state, ``wall-left``, ``wall-right``,
``wall-ahead`` or ``no-wall``, each read as its canonical goal (:func:`state_goal_numbers`): a
side wall at ``d_t`` = ``hold_distance`` (0.325 m, the middle of the ``good`` band), parallel
(``c_t`` = 0); a wall ahead at a range ahead of ``hold_distance``. Any two targets of one side
state give the same command; "keep a wall on the left" is kept at the rules' own distance, their
innate fine-tuning. ``continuous`` (``b21_rules_continuous``): the target's own fitted ``d_t``,
``c_t`` and range ahead. The rules below are the same code for both.

**Rules**: innate and task-blind. Each takes the current state toward the target's state and
nothing else: the rules know how to reach a wall state (turn to face the wall, turn parallel to
it, keep parallel at a distance, swing it round to the other side) and how to leave one, but not
that walls are to be followed. Driven by a constant no-wall target the robot keeps away from the
walls; by a constant wall-on-the-left target it keeps a wall on its left. ``s``: the current
wall's side; *toward s* is LEFT for a left wall and RIGHT for a right one, *away from s* the other
turn; ``d`` / ``c``: the current wall's distance and convergence, ``d_t`` / ``c_t`` the target's
goal (as read above).

| current | target | action |
|---|---|---|
| wall-ahead | wall-left / wall-right | RIGHT / LEFT (the wall ends on the target's side) |
| wall-ahead | wall-ahead | (c) |
| wall-ahead | no-wall | turn toward the more open half of the sonar ring |
| no-wall | any | FORWARD (stay in no-wall; or drive on until a wall shows up) |
| wall-s | no-wall | (d): leave the wall, never turn toward it |
| wall-s | wall-ahead | turn to face the wall: FORWARD if orient is toward, else turn toward s |
| wall-s | wall on the other side | (a) |
| wall-s | wall-s | (b) |

(a) Swing the wall round: turn the short way that brings the bearing of the wall's nearest point
(``s (90 deg - c)``) round to the target's (``t (90 deg - c_t)``; LEFT lowers every bearing);
exactly opposite: turn away from s. Under ``state`` the target's wall is parallel: its bearing
is ``t 90 deg``.

(b) Keep the side, steer to the goal's distance: ``want = clip(gain * (d - d_t),
+-max_approach)``; turn toward s if ``c < want - tol``, away from s if ``c > want + tol``, else
FORWARD (at ``d = d_t``: keep parallel). Under ``state``, ``d_t`` = ``hold_distance``: the wall
is kept at 0.325 m, parallel, whatever distance the target's own wall was at (the state's
maintenance). Under ``continuous`` any ``d_t`` is held, far or near: no distance is preferred.

(c) FORWARD while the range ahead exceeds the goal's (``state``: ``hold_distance``) by more than
``ahead_tolerance`` (0.05 m), else as for a no-wall target.

(d) Turn away from s until heading away at ``max_approach`` (``c <= tol - max_approach``), then
FORWARD: the robot leaves at 35-45 deg, so it crosses the energy band's +-20 deg only while
turning.

``gain`` = ``approach_gain_deg`` (60 deg per metre), ``max_approach_deg`` (40), ``tol`` =
``tolerance_deg`` (5). The target's convergence ``c_t`` is used only to swing a wall round (a):
steering for it on the same side made the blurred vectors of small networks (that read as walls
heading away at 0.6-1 m) push the robot off the wall (README, "what the controls showed").
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from mirrorsim.compiled import njit

from .actions import FORWARD, LEFT, RIGHT, away, toward
from .config import B21Config, RulesConfig
from .features import SideWall, front_range, side_wall
from .sonar import SonarArray
from .wander import Wanderer

DISTANCES = ("near", "good", "far")
ORIENTATIONS = ("away", "parallel", "toward")
#: a state's side as a number (:func:`state_goal_numbers`, the compiled loop's ``fused.py``)
S_LEFT, S_RIGHT, S_AHEAD, S_NONE = range(4)
SIDES = {"left": S_LEFT, "right": S_RIGHT, "ahead": S_AHEAD, "none": S_NONE}


class State(NamedTuple):
    """A perceptual state: ``side`` in left / right / ahead / none; ``dist`` and ``orient`` are
    indices into :data:`DISTANCES` and :data:`ORIENTATIONS` for a side wall, else -1."""

    side: str
    dist: int = -1
    orient: int = -1

    @property
    def label(self) -> str:
        return "no-wall" if self.side == "none" else f"wall-{self.side}"

    def __str__(self) -> str:
        if self.dist < 0:
            return self.label
        return f"{self.label}/{DISTANCES[self.dist]}/{ORIENTATIONS[self.orient]}"


def perceive(sonar: SonarArray, ranges, config: RulesConfig) -> tuple[State, SideWall | None]:
    """The perceptual state of a sonar snapshot (a sequence of ``sonar.count`` ranges, metres),
    and the side wall it was read from (None for ``ahead`` / ``none``)."""
    if front_range(sonar, ranges) < config.ahead:
        return State("ahead"), None
    best = None
    for side, name in ((1, "left"), (-1, "right")):
        wall = side_wall(sonar, ranges, side)
        if wall is not None and wall.distance < config.wall_range:
            if best is None or wall.distance < best[1].distance:
                best = (name, wall)
    if best is None:
        return State("none"), None
    name, wall = best
    return State(name, *_grades(wall.distance, wall.convergence, config)), wall


def _grades(d: float, c: float, config: RulesConfig) -> tuple[int, int]:
    """A side wall's ``dist`` and ``orient`` (indices into :data:`DISTANCES`,
    :data:`ORIENTATIONS`) from its distance and convergence."""
    dist = 0 if d < config.near else (2 if d > config.far else 1)
    par = math.radians(config.parallel_deg)
    orient = 2 if c > par else (0 if c < -par else 1)
    return dist, orient


def classify(sonar: SonarArray, ranges, config: RulesConfig) -> State:
    """The perceptual state of a sonar snapshot."""
    return perceive(sonar, ranges, config)[0]


def _open_side(sonar: SonarArray, ranges) -> int:
    """+1 when the left half hears more room than the right, else -1."""
    return 1 if sum(ranges[i] for i in sonar.left) >= sum(ranges[i] for i in sonar.right) else -1


def _steer(c: float, want: float, s: int, tol: float) -> int:
    """Turn toward the wall on ``s`` if the convergence ``c`` is below ``want - tol``, away if
    above ``want + tol``, else FORWARD."""
    if c < want - tol:
        return toward(s)
    if c > want + tol:
        return away(s)
    return FORWARD


def decide(
    current: State,
    target: State,
    sonar: SonarArray,
    ranges,
    config: RulesConfig,
    current_wall: SideWall | None = None,
    target_wall: SideWall | None = None,
    target_front: float | None = None,
) -> int:
    """The rules table (module docstring): the action that takes ``current`` toward ``target``.

    ``current_wall`` / ``target_wall`` are the side walls behind ``current`` / ``target``;
    ``target_front`` is the target's range ahead (for a ``wall-ahead`` target): the target's goal
    as :func:`goal_of` reads it (``target=state``: its state's canonical goal)."""
    gain = math.radians(config.approach_gain_deg)
    limit = math.radians(config.max_approach_deg)
    tol = math.radians(config.tolerance_deg)
    if current.side == "ahead":
        if target.side == "left":
            return RIGHT
        if target.side == "right":
            return LEFT
        if target.side == "ahead" and target_front is not None:
            if front_range(sonar, ranges) > target_front + config.ahead_tolerance:
                return FORWARD
        return toward(_open_side(sonar, ranges))
    if current.side == "none":
        return FORWARD
    s = 1 if current.side == "left" else -1
    d, c = current_wall.distance, current_wall.convergence
    if target.side == "none":
        # leave: head away from the wall at max_approach, never turn toward it
        return away(s) if c > tol - limit else FORWARD
    if target.side == "ahead":
        return FORWARD if current.orient == 2 else toward(s)
    if target.side != current.side:
        # rotate the wall round to the target's side, the short way: the bearing of the wall's
        # nearest point goes from current to target (turning left lowers every bearing)
        t = 1 if target.side == "left" else -1
        turn = s * (math.pi / 2 - c) - t * (math.pi / 2 - target_wall.convergence)
        turn = math.atan2(math.sin(turn), math.cos(turn))
        if abs(abs(turn) - math.pi) < 1e-9:
            return away(s)
        return LEFT if turn > 0 else RIGHT
    # same side: keep the side, steer to the target's distance
    want = gain * (d - target_wall.distance)
    want = max(-limit, min(limit, want))
    return _steer(c, want, s, tol)


@functools.lru_cache(maxsize=8)
def _default_sonar(count: int) -> SonarArray:
    c = B21Config()
    return SonarArray(count, c.robot_radius, c.sonar_max_range)


def state_label(ranges, sonar: SonarArray | None = None, config: RulesConfig | None = None) -> str:
    """``wall-left``, ``wall-right``, ``wall-ahead`` or ``no-wall`` for a snapshot in metres
    (default geometry: the default B21 with ``len(ranges)`` sonars)."""
    ranges = np.asarray(ranges, dtype=float)
    sonar = sonar or _default_sonar(len(ranges))
    return classify(sonar, ranges.tolist(), config or RulesConfig()).label


def state_name(ranges, sonar: SonarArray | None = None, config: RulesConfig | None = None) -> str:
    """The full state, e.g. ``wall-left/good/parallel``."""
    ranges = np.asarray(ranges, dtype=float)
    sonar = sonar or _default_sonar(len(ranges))
    return str(classify(sonar, ranges.tolist(), config or RulesConfig()))


class RuleInverseModel:
    """``b21_rules`` (and ``b21_rules_continuous``): target sonar snapshot + current snapshot
    -> FORWARD / LEFT / RIGHT; the target read as ``config.target`` says (:func:`goal_of`).

    Args:
        config: the :class:`RulesConfig` (None: the defaults).
        world: the :class:`~.world.B21World` it drives (its sonar geometry and wandering).
    """

    def __init__(self, config: RulesConfig | None, world) -> None:
        if config is None:
            config = RulesConfig()
        elif not isinstance(config, RulesConfig):  # a plain mapping of options
            config = RulesConfig(**{k: v for k, v in dict(config).items()})
        self.config = config
        self.sonar: SonarArray = world.sonar
        self.wander = Wanderer.from_config(world.config)
        self.rng = np.random.default_rng(0)
        # what a target shows (its state, its wall, its front range), by the target's bytes: a
        # node's target is the same vector every step it wins, and reading it is half a step
        self._goals: dict[tuple[str, bytes], tuple] = {}

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.wander.reset()

    def command(self, target, observation) -> int:
        if target is None:
            return self.wander(self.rng)
        ranges = observation.state.get("ranges", observation.stimulus)
        ranges = ranges.tolist() if hasattr(ranges, "tolist") else list(ranges)
        current, current_wall = perceive(self.sonar, ranges, self.config)
        goal, goal_wall, front = self.goal(target)
        return decide(
            current, goal, self.sonar, ranges, self.config, current_wall, goal_wall, front
        )

    def goal(self, target) -> tuple[State, SideWall | None, float | None]:
        """What ``target`` shows (:func:`goal_of`): its state, its side wall and (``ahead``) its
        front range, remembered by the target's bytes (the compiled recall loop asks it too:
        ``fused.py``)."""
        key = (target.dtype.str, target.tobytes()) if isinstance(target, np.ndarray) else None
        known = self._goals.get(key) if key is not None else None
        if known is None:
            known = goal_of(self.sonar, target, self.config)
            if key is not None:
                if len(self._goals) >= 4096:  # random targets (a control): keep it small
                    self._goals.clear()
                self._goals[key] = known
        return known


def goal_of(sonar: SonarArray, target, config: RulesConfig) -> tuple:
    """A target's (state, side wall, front range or None): what the rules read off it, under
    ``config.target`` (:func:`state_goal_numbers`; ``state``: its side state's canonical goal)."""
    target = target.tolist() if hasattr(target, "tolist") else list(target)
    goal, wall = perceive(sonar, target, config)
    front = front_range(sonar, target) if goal.side == "ahead" else None
    d, c = (math.nan, math.nan) if wall is None else wall
    d, c, f = state_goal_numbers(
        SIDES[goal.side],
        d,
        c,
        math.nan if front is None else front,
        float(config.hold_distance),
        config.target == "state",
    )
    if wall is not None:
        wall = SideWall(d, c)
        goal = State(goal.side, *_grades(d, c, config))
    return goal, wall, (None if front is None else f)


@njit()
def state_goal_numbers(side, d, c, front, hold, reads_state):  # pragma: no cover - compiled
    """A target's goal numbers, ``(d, c, front)``, as the rules read them: its side wall's
    distance ``d`` and convergence ``c`` (NaN without one) and its range ahead ``front`` (NaN
    unless ``wall-ahead``), as they are (``reads_state`` false: ``target=continuous``), or its
    side state's canonical goal (``target=state``): a side wall (``side`` :data:`S_LEFT` /
    :data:`S_RIGHT`) at ``hold``, parallel; a wall ahead (:data:`S_AHEAD`) at ``hold``.

    The one source of it: :func:`goal_of` calls it, and so does the compiled recall loop
    (``fused._goals_of``)."""
    if not reads_state:
        return d, c, front
    if side == S_LEFT or side == S_RIGHT:
        return hold, 0.0, front
    if side == S_AHEAD:
        return d, c, hold
    return d, c, front
