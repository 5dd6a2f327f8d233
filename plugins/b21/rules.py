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

The rules' arithmetic is written once, compiled (:func:`perceive_numbers`,
:func:`decide_numbers`, :func:`rule_command`, :func:`goal_numbers`, on the numbers of
:func:`rules_record`): :class:`RuleInverseModel`, :func:`perceive`, :func:`decide`,
:func:`goal_of` and the compiled recall loop (``fused.py``) all call it.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from mirrorsim.compiled import njit, records

from . import actions as _actions
from . import features as _features
from . import sonar as _sonar
from .actions import FORWARD, LEFT, RIGHT, away, toward
from .config import B21Config, RulesConfig
from .features import SideWall, as_ranges, nearest_in, side_wall_fit
from .sonar import FRONT, LEFT_HALF, RIGHT_HALF, SonarArray
from .wander import Wanderer

#: the files of the compiled functions this module's compiled functions call
DEPENDS = (_actions.__file__, _features.__file__, _sonar.__file__)

DISTANCES = ("near", "good", "far")
ORIENTATIONS = ("away", "parallel", "toward")
#: a state's side as a number (the compiled functions, :data:`GOAL`)
S_LEFT, S_RIGHT, S_AHEAD, S_NONE = range(4)
SIDES = {"left": S_LEFT, "right": S_RIGHT, "ahead": S_AHEAD, "none": S_NONE}
SIDE_NAMES = {v: k for k, v in SIDES.items()}
#: the rules' numbers (:func:`rules_record` of a :class:`~.config.RulesConfig`; angles in radians)
RULES = np.dtype(
    [
        ("ahead", np.float64),
        ("wall_range", np.float64),
        ("near", np.float64),
        ("far", np.float64),
        ("parallel", np.float64),
        ("gain", np.float64),
        ("max_approach", np.float64),
        ("tolerance", np.float64),
        ("ahead_tolerance", np.float64),
        ("hold_distance", np.float64),
        ("reads_state", np.int64),
    ]
)
#: a target's goal as the rules read it (:func:`goal_numbers`): its side (:data:`S_LEFT` ...),
#: whether it has a range ahead (``wall-ahead``), its side wall's distance and convergence (NaN
#: without one) and its range ahead (NaN without one)
GOAL = np.dtype(
    [
        ("side", np.int64),
        ("has_front", np.int64),
        ("distance", np.float64),
        ("convergence", np.float64),
        ("front", np.float64),
    ]
)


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


def rules_record(config: RulesConfig) -> np.ndarray:
    """The rules' numbers, one record of :data:`RULES` (kept per distinct configuration)."""
    return _rules_record(
        (config.ahead, config.wall_range, config.near, config.far,
         math.radians(config.parallel_deg), math.radians(config.approach_gain_deg),
         math.radians(config.max_approach_deg), math.radians(config.tolerance_deg),
         config.ahead_tolerance, float(config.hold_distance), int(config.target == "state"))
    )  # fmt: skip


@functools.lru_cache(maxsize=64)
def _rules_record(numbers: tuple) -> np.ndarray:
    record = records(np.array([numbers], dtype=RULES))
    record.flags.writeable = False
    return record


def perceive(sonar: SonarArray, ranges, config: RulesConfig) -> tuple[State, SideWall | None]:
    """The perceptual state of a sonar snapshot (a sequence of ``sonar.count`` ranges, metres),
    and the side wall it was read from (None for ``ahead`` / ``none``)."""
    side, dist, orient, d, c = perceive_numbers(
        as_ranges(ranges), sonar.sectors, sonar.directions, sonar.ring, rules_record(config)
    )
    if side == S_LEFT or side == S_RIGHT:
        return State(SIDE_NAMES[side], dist, orient), SideWall(d, c)
    return State(SIDE_NAMES[side]), None


def classify(sonar: SonarArray, ranges, config: RulesConfig) -> State:
    """The perceptual state of a sonar snapshot."""
    return perceive(sonar, ranges, config)[0]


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
    """The rules table (module docstring): the action that takes ``current`` toward ``target``
    (:func:`decide_numbers`).

    ``current_wall`` / ``target_wall`` are the side walls behind ``current`` / ``target``;
    ``target_front`` is the target's range ahead (for a ``wall-ahead`` target): the target's goal
    as :func:`goal_of` reads it (``target=state``: its state's canonical goal)."""
    d, c = (math.nan, math.nan) if current_wall is None else current_wall
    g_d, g_c = (math.nan, math.nan) if target_wall is None else target_wall
    return decide_numbers(
        as_ranges(ranges), SIDES[current.side], current.orient, d, c, SIDES[target.side],
        target_front is not None, g_d, g_c, math.nan if target_front is None else target_front,
        sonar.sectors, rules_record(config),
    )  # fmt: skip


@functools.lru_cache(maxsize=8)
def _default_sonar(count: int) -> SonarArray:
    c = B21Config()
    return SonarArray(count, c.robot_radius, c.sonar_max_range)


def state_label(ranges, sonar: SonarArray | None = None, config: RulesConfig | None = None) -> str:
    """``wall-left``, ``wall-right``, ``wall-ahead`` or ``no-wall`` for a snapshot in metres
    (default geometry: the default B21 with ``len(ranges)`` sonars)."""
    ranges = np.asarray(ranges, dtype=float)
    sonar = sonar or _default_sonar(len(ranges))
    return classify(sonar, ranges, config or RulesConfig()).label


def state_name(ranges, sonar: SonarArray | None = None, config: RulesConfig | None = None) -> str:
    """The full state, e.g. ``wall-left/good/parallel``."""
    ranges = np.asarray(ranges, dtype=float)
    sonar = sonar or _default_sonar(len(ranges))
    return str(classify(sonar, ranges, config or RulesConfig()))


class RulesKernel(NamedTuple):
    """What the compiled recall loop (``fused.py``) takes of an inverse model that declares it
    (``kernel()``): the rules' numbers (:data:`RULES`), the sonar it reads (the world's own), and
    the wanderer it turns to where no target is given, with its generator. The wanderer is the
    component's own, its ``action`` and ``left`` read and left by the loop as its calls would
    (``rng.integers``, not batch-equivalent, drawn by the wanderer itself, in Python); the memo
    of goals is given back by ``resume(kernel, asked, target)``."""

    rules: np.ndarray
    sonar: SonarArray
    wanderer: Wanderer
    rng: np.random.Generator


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
        #: the rules' numbers (:data:`RULES`)
        self.rules = rules_record(config)
        self.sonar: SonarArray = world.sonar
        self.wander = Wanderer.from_config(world.config)
        self.rng = np.random.default_rng(0)
        #: each target's goal (a one-record array of :data:`GOAL`) by the target's (dtype,
        #: bytes): a node's target is the same vector every step it wins, and reading it is half
        #: a step. The compiled recall loop (``fused.py``) leaves it as the Python loop does.
        self.goal_memo: dict[tuple[str, bytes], np.ndarray] = {}

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.wander.reset()

    def command(self, target, observation) -> int:
        if target is None:
            return self.wander(self.rng)
        ranges = as_ranges(observation.state.get("ranges", observation.stimulus))
        s = self.sonar
        return rule_command(
            ranges, self.goal_numbers(target), 0, s.sectors, s.directions, s.ring, self.rules
        )

    def kernel(self) -> RulesKernel | None:
        """What the compiled recall loop computes with (:class:`RulesKernel`); None for a
        subclass whose ``command`` is its own, or a wanderer that is not a :class:`Wanderer`."""
        if type(self).command is not RuleInverseModel.command or type(self.wander) is not Wanderer:
            return None
        return RulesKernel(self.rules, self.sonar, self.wander, self.rng)

    def resume(self, kernel: RulesKernel, asked: np.ndarray, target) -> None:
        """The memo of goals (:attr:`goal_memo`) as a compiled loop's steps leave it: ``asked``
        the target rows its steps asked for, in step order, ``target(k)`` row ``k``'s target.
        Each is read in the order the steps first asked (every step's, in order, where the memo
        might fill up and be cleared on the way), as the calls read them."""
        if len(asked) == 0:
            return
        unique, first = np.unique(asked, return_index=True)
        order = unique[np.argsort(first, kind="stable")]
        ks = order if len(self.goal_memo) + len(order) < 4096 else asked
        targets: dict[int, np.ndarray] = {}
        for k in ks.tolist():
            if k not in targets:
                targets[k] = target(k)
            self.goal_numbers(targets[k])  # (each known already, or read as the calls read it)

    def goal_numbers(self, target) -> np.ndarray:
        """What ``target`` shows, as the rules read it (:func:`goal_numbers`): a one-record array
        of :data:`GOAL`, remembered by the target's bytes in :attr:`goal_memo`."""
        key = (target.dtype.str, target.tobytes()) if isinstance(target, np.ndarray) else None
        known = self.goal_memo.get(key) if key is not None else None
        if known is None:
            known = _goal_record(self.sonar, target, self.rules)
            if key is not None:
                if len(self.goal_memo) >= 4096:  # random targets (a control): keep it small
                    self.goal_memo.clear()
                self.goal_memo[key] = known
        return known

    def goal(self, target) -> tuple[State, SideWall | None, float | None]:
        """What ``target`` shows (:func:`goal_of`): its state, its side wall and (``ahead``) its
        front range (remembered: :meth:`goal_numbers`)."""
        return _goal_of_record(self.goal_numbers(target)[0], self.rules)


def _goal_record(sonar: SonarArray, target, rules: np.ndarray) -> np.ndarray:
    goal = records(np.zeros(1, dtype=GOAL))
    row = as_ranges(target)
    goal_numbers(row, sonar.sectors, sonar.directions, sonar.ring, rules, goal, 0)
    return goal


def _goal_of_record(goal, rules: np.ndarray) -> tuple[State, SideWall | None, float | None]:
    side = int(goal["side"])
    front = float(goal["front"]) if goal["has_front"] else None
    if side == S_LEFT or side == S_RIGHT:
        d, c = float(goal["distance"]), float(goal["convergence"])
        return State(SIDE_NAMES[side], *grades(d, c, rules)), SideWall(d, c), front
    return State(SIDE_NAMES[side]), None, front


def goal_of(sonar: SonarArray, target, config: RulesConfig) -> tuple:
    """A target's (state, side wall, front range or None): what the rules read off it, under
    ``config.target`` (:func:`state_goal_numbers`; ``state``: its side state's canonical goal)."""
    rules = rules_record(config)
    return _goal_of_record(_goal_record(sonar, target, rules)[0], rules)


# -- the compiled functions: the one source of the rules' arithmetic --------------------------
@njit()
def grades(d, c, rules):  # pragma: no cover - compiled
    """A side wall's ``dist`` and ``orient`` (indices into :data:`DISTANCES`,
    :data:`ORIENTATIONS`) from its distance and convergence."""
    r = rules[0]
    dist = 0 if d < r.near else (2 if d > r.far else 1)
    orient = 2 if c > r.parallel else (0 if c < -r.parallel else 1)
    return dist, orient


@njit(depends=DEPENDS)
def perceive_numbers(ranges, sectors, directions, ring, rules):  # pragma: no cover - compiled
    """The perceptual state of a snapshot: ``(side, dist, orient, d, c)``: its side
    (:data:`S_LEFT` ...), for a side wall its grades (:func:`grades`) and its distance and
    convergence (else -1, -1, 0, 0)."""
    if nearest_in(ranges, sectors[FRONT]) < rules[0].ahead:
        return S_AHEAD, -1, -1, 0.0, 0.0
    best = -1
    bd, bc = 0.0, 0.0
    for which in range(2):  # left, then right: the nearer one (the left on a tie)
        ok, d, c = side_wall_fit(ranges, 1 if which == 0 else -1, sectors, directions, ring)
        if ok and d < rules[0].wall_range:
            if best < 0 or d < bd:
                best, bd, bc = which, d, c
    if best < 0:
        return S_NONE, -1, -1, 0.0, 0.0
    dist, orient = grades(bd, bc, rules)
    return (S_LEFT if best == 0 else S_RIGHT), dist, orient, bd, bc


@njit()
def open_side(ranges, sectors):  # pragma: no cover - compiled
    """+1 when the left half hears more room than the right (the sums, left to right), else
    -1."""
    left, right = 0.0, 0.0
    for i in sectors[LEFT_HALF]:
        left += ranges[i]
    for i in sectors[RIGHT_HALF]:
        right += ranges[i]
    return 1 if left >= right else -1


@njit(depends=DEPENDS)
def decide_numbers(ranges, side, orient, d, c, g_side, g_has_front, g_d, g_c, g_front, sectors,
                   rules):  # fmt: skip  # pragma: no cover - compiled
    """The rules table (module docstring): the action that takes the current state (``side``,
    ``orient``, its wall's ``d`` and ``c``) toward the goal (``g_side``, whether it has a range
    ahead, its wall's ``g_d`` and ``g_c``, its range ahead ``g_front``)."""
    r = rules[0]
    limit, tol = r.max_approach, r.tolerance
    if side == S_AHEAD:
        if g_side == S_LEFT:
            return RIGHT
        if g_side == S_RIGHT:
            return LEFT
        if g_side == S_AHEAD and g_has_front:
            if nearest_in(ranges, sectors[FRONT]) > g_front + r.ahead_tolerance:
                return FORWARD
        return toward(open_side(ranges, sectors))
    if side == S_NONE:
        return FORWARD
    s = 1 if side == S_LEFT else -1
    if g_side == S_NONE:
        # leave: head away from the wall at max_approach, never turn toward it
        return away(s) if c > tol - limit else FORWARD
    if g_side == S_AHEAD:
        return FORWARD if orient == 2 else toward(s)
    if g_side != side:
        # rotate the wall round to the target's side, the short way: the bearing of the wall's
        # nearest point goes from current to target (turning left lowers every bearing)
        t = 1 if g_side == S_LEFT else -1
        turn = s * (math.pi / 2 - c) - t * (math.pi / 2 - g_c)
        turn = math.atan2(math.sin(turn), math.cos(turn))
        if abs(abs(turn) - math.pi) < 1e-9:
            return away(s)
        return LEFT if turn > 0 else RIGHT
    # same side: keep the side, steer to the target's distance, clipped to +-max_approach
    want = r.gain * (d - g_d)
    want = want if want < limit else limit
    want = want if want > -limit else -limit
    if c < want - tol:
        return toward(s)
    if c > want + tol:
        return away(s)
    return FORWARD


@njit(depends=DEPENDS)
def rule_command(ranges, goals, g, sectors, directions, ring, rules):  # pragma: no cover - compiled
    """:meth:`RuleInverseModel.command` toward goal ``goals[g]`` (:data:`GOAL`): ``perceive`` of
    the snapshot ``ranges``, then ``decide``."""
    side, _, orient, d, c = perceive_numbers(ranges, sectors, directions, ring, rules)
    goal = goals[g]
    return decide_numbers(ranges, side, orient, d, c, goal.side, goal.has_front,
                          goal.distance, goal.convergence, goal.front, sectors,
                          rules)  # fmt: skip


@njit(depends=DEPENDS)
def goal_numbers(target, sectors, directions, ring, rules, goals, g):  # pragma: no cover
    """What the rules read off ``target`` (a snapshot in metres), into ``goals[g]``
    (:data:`GOAL`): ``perceive`` of it, its range ahead (``wall-ahead``), read as
    :func:`state_goal_numbers` says."""
    side, _, _, d, c = perceive_numbers(target, sectors, directions, ring, rules)
    wall = side == S_LEFT or side == S_RIGHT
    d = d if wall else math.nan
    c = c if wall else math.nan
    front = nearest_in(target, sectors[FRONT]) if side == S_AHEAD else math.nan
    d, c, front = state_goal_numbers(
        side, d, c, front, rules[0].hold_distance, rules[0].reads_state != 0
    )
    goal = goals[g]
    goal.side, goal.has_front = side, 1 if side == S_AHEAD else 0
    goal.distance, goal.convergence, goal.front = d, c, front


@njit()
def state_goal_numbers(side, d, c, front, hold, reads_state):  # pragma: no cover - compiled
    """A target's goal numbers, ``(d, c, front)``, as the rules read them: its side wall's
    distance ``d`` and convergence ``c`` (NaN without one) and its range ahead ``front`` (NaN
    unless ``wall-ahead``), as they are (``reads_state`` false: ``target=continuous``), or its
    side state's canonical goal (``target=state``): a side wall (``side`` :data:`S_LEFT` /
    :data:`S_RIGHT`) at ``hold``, parallel; a wall ahead (:data:`S_AHEAD`) at ``hold``."""
    if not reads_state:
        return d, c, front
    if side == S_LEFT or side == S_RIGHT:
        return hold, 0.0, front
    if side == S_AHEAD:
        return d, c, hold
    return d, c, front
