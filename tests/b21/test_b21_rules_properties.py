"""Properties of the rule inverse model over (current state, target state) pairs.

The rules are innate and task-blind: each moves the current perceptual state toward the target's
and knows nothing of wall following. The snapshots are noise-free sonar readings of the robot at
poses beside the wall x = 0 (its middle, so the other walls are far), in the arena's middle
(``no-wall``), or facing a wall (``wall-ahead``); hypothesis draws the distances and angles.
Each property holds under both readings of a target (``RulesConfig.target``; hypothesis draws
it): ``state`` (``b21_rules``), where a side-wall target is its state's canonical goal, the wall
at ``hold_distance``, parallel, and ``continuous`` (``b21_rules_continuous``), the target's own
distance and angle. Under ``state``, any two targets of one side state give the same command.
"""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import (
    B21Config,
    B21World,
    ContinuousRulesConfig,
    RuleInverseModel,
    RulesConfig,
)
from _mirrorsim_plugins.b21.actions import FORWARD, LEFT, RIGHT, away, toward
from _mirrorsim_plugins.b21.rules import classify
from _mirrorsim_plugins.b21.world import Observation
from hypothesis import assume, given, settings
from hypothesis import strategies as st

WORLD = B21World(B21Config())
CONFIG = RulesConfig()
R = WORLD.config.robot_radius
NORTH = math.pi / 2
CONFIGS = {"state": CONFIG, "continuous": ContinuousRulesConfig()}
MODELS = {reading: RuleInverseModel(config, WORLD) for reading, config in CONFIGS.items()}
readings = st.sampled_from(list(CONFIGS))
HOLD = CONFIG.hold_distance
SIDES = (1, -1)  # +1: the wall on the robot's left, -1: on its right
TOL = math.radians(CONFIG.tolerance_deg)
LIMIT = math.radians(CONFIG.max_approach_deg)

#: rim distances and convergence angles (deg) of a clearly read side wall
distances = st.floats(0.08, 1.05)
angles = st.floats(-60.0, 60.0)


def snap(x, y, heading):
    return WORLD.sonar.analytic(x, y, heading, WORLD.config.arena_size)


def wall(side, d, toward_deg):
    """The wall x = 0 on ``side`` at rim distance ``d``, the heading ``toward_deg`` into it."""
    c = math.radians(toward_deg)
    return snap(R + d, 2.5, NORTH + c if side > 0 else -NORTH - c)


NO_WALL = [snap(2.5, 2.5, h) for h in np.linspace(-math.pi, math.pi, 7)]
AHEAD = [snap(2.5, R + d, -NORTH + math.radians(a)) for d in (0.15, 0.3, 0.45) for a in (-8, 0, 8)]


def label(ranges):
    return classify(WORLD.sonar, ranges.tolist(), CONFIG).label


def side_wall_snapshot(side, d, a):
    """:func:`wall`, or nothing (hypothesis draws again) where a steep heading makes the wall
    read as ahead."""
    x = wall(side, d, a)
    assume(label(x) == ("wall-left" if side > 0 else "wall-right"))
    return x


def command(current, target, reading="state"):
    return MODELS[reading].command(target, Observation(current, True, {"ranges": current}))


def mirror(ranges):
    """The snapshot seen in a mirror: sonar i (counter-clockwise) swaps with sonar -i."""
    return ranges[(-np.arange(len(ranges))) % len(ranges)]


MIRRORED = {FORWARD: FORWARD, LEFT: RIGHT, RIGHT: LEFT}


def test_the_snapshots_are_the_states_they_stand_for():
    for side, name in ((1, "wall-left"), (-1, "wall-right")):
        for d in (0.08, 0.3, 0.7, 1.05):
            for a in (-60, -20, 0):
                assert label(wall(side, d, a)) == name
    assert all(label(x) == "no-wall" for x in NO_WALL)
    assert all(label(x) == "wall-ahead" for x in AHEAD)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, st.integers(0, len(NO_WALL) - 1), readings)
def test_a_no_wall_target_never_turns_toward_a_wall_and_leaves_it(side, d, a, k, reading):
    action = command(side_wall_snapshot(side, d, a), NO_WALL[k], reading)
    assert action != toward(side)
    if math.radians(a) > TOL - LIMIT:  # not yet heading away at max_approach: turn away
        assert action == away(side)
    else:
        assert action == FORWARD


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, distances, st.floats(-40.0, 40.0), readings)
def test_a_wall_on_the_other_side_turns_so_the_wall_comes_round(side, d, a, dt, at, reading):
    """The wall's nearest point turns the short way round from its bearing to the target's
    (``state``: the target's wall parallel, at +-90 deg)."""
    action = command(side_wall_snapshot(side, d, a), side_wall_snapshot(-side, dt, at), reading)
    if reading == "state":
        at = 0.0
    bearing = side * (90.0 - a)  # of the current wall's nearest point, degrees
    goal = -side * (90.0 - at)
    gap = (bearing - goal + 180.0) % 360.0 - 180.0  # turning left lowers every bearing
    if abs(abs(gap) - 180.0) < 1.0:
        assert action in (LEFT, RIGHT)
    else:
        assert action == (LEFT if gap > 0 else RIGHT)


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, distances, angles, readings)
def test_a_same_side_target_keeps_the_side_and_steers_to_its_distance(side, d, a, dt, at, reading):
    """... its own distance (``continuous``) or the rules' ``hold_distance`` (``state``)."""
    action = command(side_wall_snapshot(side, d, a), side_wall_snapshot(side, dt, at), reading)
    if reading == "state":
        dt = HOLD
    c = math.radians(a)
    if c > LIMIT + TOL:  # heading into the wall steeper than any approach: turn away
        assert action == away(side)
    elif c < -LIMIT - TOL:  # heading off it steeper than any departure: turn back
        assert action == toward(side)
    elif d > dt + 0.1 and c < 0:  # too far and not closing in
        assert action == toward(side)
    elif d < dt - 0.1 and c > 0:  # too near and closing in
        assert action == away(side)
    elif abs(d - dt) < 0.01 and abs(c) > TOL + math.radians(1.0):  # there: turn parallel
        assert action == (away(side) if c > 0 else toward(side))


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, readings)
def test_a_wall_ahead_turns_so_it_ends_on_the_targets_side(side, dt, at, reading):
    for current in AHEAD:
        assert command(current, side_wall_snapshot(side, dt, at), reading) == away(side)
    for current in AHEAD:
        assert command(current, NO_WALL[0], reading) in (LEFT, RIGHT)


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, readings)
def test_with_no_wall_in_sight_drive_on(side, dt, at, reading):
    for current in NO_WALL:
        for target in (side_wall_snapshot(side, dt, at), NO_WALL[1], AHEAD[0]):
            assert command(current, target, reading) == FORWARD


@settings(max_examples=100, deadline=None)
@given(st.sampled_from(SIDES), distances, angles, readings)
def test_a_wall_ahead_target_turns_to_face_the_wall(side, d, a, reading):
    current = side_wall_snapshot(side, d, a)
    action = command(current, AHEAD[4], reading)
    state = classify(WORLD.sonar, current.tolist(), CONFIG)
    assert action == (FORWARD if state.orient == 2 else toward(side))


def _random_snapshot(rng):
    kind = rng.integers(4)
    if kind == 0:
        return NO_WALL[rng.integers(len(NO_WALL))]
    if kind == 1:
        return AHEAD[rng.integers(len(AHEAD))]
    return wall(1 if kind == 2 else -1, rng.uniform(0.08, 1.05), rng.uniform(-60, 60))


@pytest.mark.parametrize("reading", list(CONFIGS))
def test_the_rules_have_no_favourite_side(reading):
    """Mirror both snapshots left-right and the action mirrors (ties at the open side aside)."""
    rng = np.random.default_rng(3)
    for _ in range(400):
        current, target = _random_snapshot(rng), _random_snapshot(rng)
        if any(current is x for x in AHEAD):
            continue  # 'the more open half' ties in a symmetric corner
        mirrored = command(mirror(current), mirror(target), reading)
        assert mirrored == MIRRORED[command(current, target, reading)]


@pytest.mark.parametrize("reading", list(CONFIGS))
def test_every_pair_of_states_is_answered(reading):
    """Exhaustive over the 20 x 20 state pairs that the poses reach: an action, never None."""
    seen = set()
    rng = np.random.default_rng(0)
    for _ in range(3000):
        current, target = _random_snapshot(rng), _random_snapshot(rng)
        pair = tuple(str(classify(WORLD.sonar, x.tolist(), CONFIG)) for x in (current, target))
        seen.add(pair)
        assert command(current, target, reading) in (FORWARD, LEFT, RIGHT)
    assert len(seen) > 200


# -- state: the command depends on the target only through its side state -----------------------
TOP = WORLD.config.sonar_max_range
HALVES = [*WORLD.sonar.left, *WORLD.sonar.right]
#: any sonar snapshot: 20 ranges in [0, max range]
snapshots = st.lists(st.floats(0.0, TOP), min_size=20, max_size=20).map(np.array)


def _off_ahead(r):
    """The snapshot with its ranges ahead raised to at least ``ahead``: not ``wall-ahead``."""
    r[WORLD.sonar.front] = np.maximum(r[WORLD.sonar.front], CONFIG.ahead)
    return r


#: current percepts: any snapshot (mostly wall-ahead), or one of a side wall (mostly)
percepts = st.one_of(snapshots, snapshots.map(_off_ahead))


@st.composite
def same_state_targets(draw):
    """A side state and two snapshots of it, each drawn as 20 ranges in [0, max range] and made
    that state: a range ahead below ``ahead`` (``wall-ahead``); else the ranges ahead raised to
    at least ``ahead`` and the snapshot mirrored when its wall is on the other side (``wall-left``
    / ``wall-right``), or the side readings below 2 m raised to the max range (``no-wall``)."""
    state = draw(st.sampled_from(("wall-left", "wall-right", "wall-ahead", "no-wall")))

    def one():
        r = draw(snapshots)
        if state == "wall-ahead":
            r[draw(st.sampled_from(WORLD.sonar.front))] = draw(st.floats(0.0, 0.99 * CONFIG.ahead))
            return r
        r = _off_ahead(r)
        if state == "no-wall":
            r[HALVES] = np.where(r[HALVES] < 2.0, TOP, r[HALVES])
        elif label(r) != state:
            r = mirror(r)
        return r

    a, b = one(), one()
    assume(label(a) == state and label(b) == state)
    return state, a, b


@settings(max_examples=500, deadline=None)
@given(percepts, same_state_targets())
def test_under_state_two_targets_of_one_state_give_the_same_command(current, targets):
    """``state`` (the default): the target counts only through its side state, read as the
    state's canonical goal; for every current percept, any two targets of one state (whatever
    their wall's distance and angle, or range ahead) give the same command."""
    _, a, b = targets
    assert command(current, a, "state") == command(current, b, "state")
