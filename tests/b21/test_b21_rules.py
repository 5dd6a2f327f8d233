"""The rule inverse model's perceptual states and rules, on constructed sonar snapshots.

The rules are the same code under both readings of a target (``RulesConfig.target``): ``state``
(``b21_rules``: the target's side state, read as its canonical goal) and ``continuous``
(``b21_rules_continuous``: the target's own wall distance and angle). The tests that take
``config`` hold under both."""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import (
    B21Config,
    B21World,
    ContinuousRulesConfig,
    RuleInverseModel,
    RulesConfig,
    state_label,
)
from _mirrorsim_plugins.b21.actions import ACTIONS, FORWARD, LEFT, RIGHT
from _mirrorsim_plugins.b21.features import side_wall
from _mirrorsim_plugins.b21.rules import goal_of, state_name
from _mirrorsim_plugins.b21.world import Observation

WORLD = B21World(B21Config())
R = WORLD.config.robot_radius
NORTH, SOUTH = math.pi / 2, -math.pi / 2


def snap(x, y, heading):
    """Noise-free ranges of the robot at a pose in the empty arena."""
    return WORLD.sonar.analytic(x, y, heading, WORLD.config.arena_size)


def left_wall(d, toward_deg=0.0):
    """The wall x = 0 on the robot's left at rim distance d, heading toward_deg into it."""
    return snap(R + d, 2.5, NORTH + math.radians(toward_deg))


def right_wall(d, toward_deg=0.0):
    """The wall x = 0 on the robot's right at rim distance d."""
    return snap(R + d, 2.5, SOUTH - math.radians(toward_deg))


MIDDLE = snap(2.5, 2.5, 0.3)
FACING = snap(2.5, R + 0.3, SOUTH)  # the bottom wall 0.3 m straight ahead


STATE, CONTINUOUS = RulesConfig(), ContinuousRulesConfig()


@pytest.fixture(params=[STATE, CONTINUOUS], ids=["state", "continuous"])
def config(request):
    """The rules' config, under each reading of a target."""
    return request.param


def command(current, target, config):
    model = RuleInverseModel(config, WORLD)
    model.reset(np.random.default_rng(0))
    return model.command(target, Observation(current, True, {"ranges": current}))


@pytest.mark.parametrize("d", [0.2, 0.4, 0.9])
@pytest.mark.parametrize("toward", [-30.0, 0.0, 20.0])
def test_a_side_wall_is_read_exactly(d, toward):
    wall = side_wall(WORLD.sonar, left_wall(d, toward).tolist(), 1)
    assert wall.distance == pytest.approx(d, abs=1e-9)
    assert math.degrees(wall.convergence) == pytest.approx(toward, abs=1e-6)
    wall = side_wall(WORLD.sonar, right_wall(d, toward).tolist(), -1)
    assert wall.distance == pytest.approx(d, abs=1e-9)
    assert math.degrees(wall.convergence) == pytest.approx(toward, abs=1e-6)


def test_state_labels():
    assert state_label(left_wall(0.3)) == "wall-left"
    assert state_label(right_wall(0.3)) == "wall-right"
    assert state_label(FACING) == "wall-ahead"
    assert state_label(MIDDLE) == "no-wall"
    assert state_name(left_wall(0.05)) == "wall-left/near/parallel"
    assert state_name(left_wall(0.3, 20)) == "wall-left/good/toward"
    assert state_name(right_wall(0.9, -30)) == "wall-right/far/away"


def test_far_from_the_target_wall_distance_turn_toward_it(config):
    assert command(left_wall(0.9), left_wall(0.3), config) == LEFT
    assert command(right_wall(0.9), right_wall(0.3), config) == RIGHT


def test_already_approaching_go_forward(config):
    # wanted approach: 60 deg per metre of distance error (0.6 m here: 36 deg), capped at 40
    assert command(left_wall(0.9, 36), left_wall(0.3), config) == FORWARD
    assert command(left_wall(0.9, 45), left_wall(0.3), config) == RIGHT  # too steep


def test_too_close_turn_away(config):
    assert command(left_wall(0.05), left_wall(0.3), config) == RIGHT
    assert command(right_wall(0.05), right_wall(0.3), config) == LEFT


def test_at_the_target_keep_parallel(config):
    assert command(left_wall(0.3), left_wall(0.3), config) == FORWARD
    assert command(left_wall(0.3, 20), left_wall(0.3), config) == RIGHT  # heading into the wall
    assert command(left_wall(0.3, -20), left_wall(0.3), config) == LEFT  # drifting off it


def test_continuous_a_far_target_is_held_at_its_distance():
    """Task-blind: the set point is the target's own distance, far or not."""
    assert command(left_wall(0.9), left_wall(0.95), CONTINUOUS) == FORWARD
    assert command(left_wall(0.3), left_wall(0.9), CONTINUOUS) == RIGHT


def test_state_a_side_wall_state_is_held_at_the_rules_own_distance():
    """``state``: a wall-left target, near, good or far, toward or away, means "keep the wall on
    the left at hold_distance (0.325 m), parallel"."""
    for target in (left_wall(0.95, -30), left_wall(0.7, 15), left_wall(0.3), left_wall(0.08, 8)):
        assert state_label(target) == "wall-left"
        assert command(left_wall(0.9), target, STATE) == LEFT  # far: close in
        assert command(left_wall(0.325), target, STATE) == FORWARD  # there, parallel: keep it
        assert command(left_wall(0.05), target, STATE) == RIGHT  # too near: back off
        assert command(left_wall(0.325, 20), target, STATE) == RIGHT  # into it: parallel
    assert command(left_wall(0.9), left_wall(0.95), STATE) == LEFT  # (continuous: FORWARD)
    # a wall ahead: the goal's range ahead is hold_distance too
    far_ahead, near_ahead = snap(2.5, R + 0.45, SOUTH), snap(2.5, R + 0.2, SOUTH)
    assert command(far_ahead, near_ahead, STATE) == FORWARD  # 0.45 > 0.325 + 0.05
    assert command(far_ahead, near_ahead, CONTINUOUS) == FORWARD  # 0.45 > 0.2 + 0.05
    assert command(near_ahead, far_ahead, STATE) in (LEFT, RIGHT)  # 0.2 < 0.325 + 0.05
    mid_ahead = snap(2.5, R + 0.34, SOUTH)
    assert command(mid_ahead, far_ahead, STATE) in (LEFT, RIGHT)  # 0.34 < 0.375
    assert command(mid_ahead, near_ahead, STATE) in (LEFT, RIGHT)  # the same: one state
    assert command(mid_ahead, near_ahead, CONTINUOUS) == FORWARD  # 0.34 > 0.25


def test_a_targets_goal_is_its_states_canonical_reading(config):
    wall = goal_of(WORLD.sonar, left_wall(0.9, -25), config)
    ahead = goal_of(WORLD.sonar, FACING, config)
    assert wall[0].label == "wall-left" and wall[2] is None
    assert ahead[0].label == "wall-ahead" and ahead[1] is None
    if config.target == "state":
        assert str(wall[0]) == "wall-left/good/parallel"
        assert tuple(wall[1]) == (config.hold_distance, 0.0)
        assert ahead[2] == config.hold_distance
    else:
        assert str(wall[0]) == "wall-left/far/away"
        assert wall[1].distance == pytest.approx(0.9, abs=1e-9)
        assert math.degrees(wall[1].convergence) == pytest.approx(-25.0, abs=1e-6)
        assert ahead[2] == pytest.approx(0.3, abs=1e-9)
    assert goal_of(WORLD.sonar, MIDDLE, config)[1:] == (None, None)


def test_target_wall_on_the_other_side_swings_it_round(config):
    assert command(left_wall(0.3), right_wall(0.3), config) == RIGHT
    assert command(right_wall(0.3), left_wall(0.3), config) == LEFT


def test_a_wall_just_behind_turns_the_short_way(config):
    """Current: the wall behind on the left (heading away); target: behind on the right."""
    current = left_wall(0.3, -60)  # nearest point at bearing 150 deg
    target = right_wall(0.3, -60)  # at -150 deg: 60 deg away through the back
    assert command(current, target, config) == RIGHT


def test_wall_ahead_turn_so_it_ends_on_the_targets_side(config):
    assert command(FACING, left_wall(0.3), config) == RIGHT
    assert command(FACING, right_wall(0.3), config) == LEFT
    assert command(FACING, MIDDLE, config) in (LEFT, RIGHT)


def test_no_wall_drive_on_until_one_shows_up(config):
    for target in (left_wall(0.3), right_wall(0.3), MIDDLE, FACING):
        assert command(MIDDLE, target, config) == FORWARD


def test_no_wall_target_leave_the_wall(config):
    assert command(left_wall(0.3, 20), MIDDLE, config) == RIGHT  # heading into it: turn away
    assert command(left_wall(0.3), MIDDLE, config) == RIGHT  # parallel: turn away too
    assert command(left_wall(0.3, -45), MIDDLE, config) == FORWARD  # heading away: drive off
    assert command(right_wall(0.3), MIDDLE, config) == LEFT


def test_the_model_never_says_none(config):
    rng = np.random.default_rng(4)
    model = RuleInverseModel(config, WORLD)
    model.reset(rng)
    for _ in range(300):
        x, y = rng.uniform(R, 5 - R, 2)
        current = snap(x, y, rng.uniform(-4, 4))
        target = snap(*rng.uniform(R, 5 - R, 2), rng.uniform(-4, 4))
        current = np.clip(current + rng.normal(0, 0.02, 20), 0, 3)
        obs = Observation(current, False, {"ranges": current})
        assert model.command(target, obs) in ACTIONS
        assert model.command(None, obs) in ACTIONS


def test_the_model_reads_the_stimulus_without_a_ranges_state(config):
    model = RuleInverseModel(config, WORLD)
    current = left_wall(0.9)
    assert model.command(left_wall(0.3), Observation(current)) == LEFT


def test_a_targets_reading_is_remembered_and_gives_the_same_commands(config):
    """The rules read a target once (a node's target is the same vector every step it wins);
    the commands are those of reading it afresh every step."""
    from types import SimpleNamespace

    world = B21World(B21Config())
    fresh, remembering = RuleInverseModel(config, world), RuleInverseModel(config, world)
    rng = np.random.default_rng(3)
    targets = [rng.uniform(0.1, 3.0, 20) for _ in range(5)]
    for step in range(200):
        target = targets[step % 5]
        ranges = rng.uniform(0.1, 3.0, 20)
        obs = SimpleNamespace(state={"ranges": ranges}, stimulus=ranges)
        fresh.goal_memo.clear()
        assert remembering.command(target, obs) == fresh.command(target.copy(), obs)
    assert len(remembering.goal_memo) == 5
