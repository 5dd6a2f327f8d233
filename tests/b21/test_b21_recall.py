"""Recall: wandering, interrupts, obstacle avoidance, and the baselines."""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21RecallConfig, B21World, RuleInverseModel
from _mirrorsim_plugins.b21.actions import ACTIONS, FORWARD

from mirrorsim.testing import rollout as run_episode


def constant(action):
    return lambda observation, rng: action


@pytest.fixture(scope="module")
def baselines():
    world = B21World(B21Config())
    out = {}
    for name, controller in world.baselines().items():
        traces = [run_episode(world, "recall", 6000, seed=s, controller=controller) for s in (3, 4)]
        out[name] = world.measure(traces)
    return out


def test_no_target_wanders_randomly_and_seeded():
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    obs = world.observe()
    model = RuleInverseModel(None, world)

    def moves(seed, n=300):
        model.reset(np.random.default_rng(seed))
        return [model.command(None, obs) for _ in range(n)]

    a, b, c = moves(5), moves(5), moves(6)
    assert a == b and a != c
    assert set(a) == set(ACTIONS)
    # each move is held for wander_min_steps .. wander_max_steps steps (a repeat may lengthen it)
    runs = np.diff(np.flatnonzero(np.diff(np.r_[-1, a, -1]) != 0))
    assert runs[:-1].min() >= world.config.wander_min_steps


def test_the_random_baseline_is_the_same_wandering():
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    obs = world.observe()
    model = RuleInverseModel(None, world)
    model.reset(np.random.default_rng(9))
    random = world.baselines()["random"]
    rng = np.random.default_rng(9)
    assert [model.command(None, obs) for _ in range(200)] == [random(obs, rng) for _ in range(200)]


def test_interrupts_fire_at_multiples_of_interrupt_every():
    config = B21Config(recall=B21RecallConfig(steps=450, interrupt_every=100))
    world = B21World(config)
    tr = run_episode(world, "recall", 450, seed=1, controller=world.baselines()["handcrafted"])
    np.testing.assert_array_equal(np.flatnonzero(tr["interrupt_onset"]), [100, 200, 300, 400])
    length = config.interrupt_turn_steps + config.interrupt_forward_steps
    active = np.flatnonzero(tr["interrupt"])
    expected = np.concatenate([np.arange(k, k + length) for k in (100, 200, 300, 400)])
    np.testing.assert_array_equal(active, expected)
    # the first part turns the robot in place, overriding the controller
    # trace row t holds the pose after step t, so step t's motion is diff index t - 1
    turn = np.diff(np.unwrap(tr["heading"]))[99 : 99 + config.interrupt_turn_steps]
    step = math.radians(config.turn_rate_deg) * config.dt
    np.testing.assert_allclose(np.abs(turn), step, rtol=1e-6)
    assert len(set(np.sign(turn))) == 1
    speed = np.hypot(np.diff(tr["x"]), np.diff(tr["y"]))[99 : 99 + config.interrupt_turn_steps]
    assert speed.max() < 1e-9


def test_an_interrupt_turns_away_from_the_wall():
    config = B21Config(recall=B21RecallConfig(steps=101, interrupt_every=100))
    world = B21World(config)
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    world.arena.place(world.arena.robot, world.config.robot_radius + 0.3, 2.5, math.pi / 2)
    world._sense()  # the left wall 0.3 m away, heading north
    world.step_state[0]["t"] = 100
    world.act_learner(FORWARD)
    world.step()
    assert world.trace()["interrupt_onset"] == 1.0
    assert world.trace()["heading"] < math.pi / 2  # turned right, away from the left wall


def test_no_interrupts_in_the_record_phase():
    config = B21Config(recall=B21RecallConfig(interrupt_every=50))
    tr = run_episode(B21World(config), "record", 400, seed=0)
    assert tr["interrupt"].sum() == 0


def test_driving_straight_at_a_wall_triggers_and_counts_avoidance():
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    world.arena.place(world.arena.robot, 2.5, 2.5, -math.pi / 2)  # facing the bottom wall
    world._sense()
    rows = []
    for _ in range(200):
        world.act_learner(FORWARD)
        world.step()
        rows.append(world.trace())
    tr = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    onsets = np.flatnonzero(tr["avoidance_onset"])
    assert len(onsets) >= 1
    assert tr["avoidance"].sum() > len(onsets)  # onsets are counted, not steps
    # it pre-empted the command: the robot never reached the wall
    rim = np.minimum(tr["x"], tr["y"]) - world.config.robot_radius
    assert rim.min() > 0.05
    m = world.measure([tr])
    assert m["avoidance_triggers"] == len(onsets)
    assert m["energy"] == m["energy_raw"] - world.config.avoidance_penalty * len(onsets)


def test_none_means_stand_still():
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    world.arena.place(world.arena.robot, 2.5, 2.5, 0.4)
    world._sense()
    for _ in range(10):
        world.act_learner(None)
        world.step()
    x, y, h = world.trace()["x"], world.trace()["y"], world.trace()["heading"]
    assert (x, y, h) == pytest.approx((2.5, 2.5, 0.4), abs=1e-12)
    world.step()  # no call at all is 'no command' too
    assert world.trace()["x"] == pytest.approx(2.5, abs=1e-12)


@pytest.mark.parametrize("bad", [3, -1, "left", 1.0])
def test_a_bad_command_is_refused(bad):
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    with pytest.raises(ValueError):
        world.act_learner(bad)


def test_the_handcrafted_follower_follows_walls(baselines):
    hand = baselines["handcrafted"]
    assert hand["energy_steps_fraction"] >= 0.70  # measured ~0.86
    assert hand["avoidance_triggers"] <= 2  # measured 0


def test_the_handcrafted_follower_beats_random_by_far(baselines):
    hand, random = baselines["handcrafted"], baselines["random"]
    assert hand["energy"] >= 5 * max(random["energy"], 1.0)  # measured ~25x
    assert random["avoidance_triggers"] > 20  # wandering keeps bumping into walls
    assert random["energy_steps_fraction"] < 0.5
