"""The record phase: the human walks along the walls; the robot follows it with its camera."""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World
from _mirrorsim_plugins.b21.actions import FORWARD, LEFT, RIGHT
from _mirrorsim_plugins.b21.demonstrator import COAST_STEPS, Follower
from _mirrorsim_plugins.b21.world import Observation

STEPS = 10000


@pytest.fixture(scope="module")
def walk():
    """10000 record steps (the paper's demonstration), logging the human's script modes."""
    world = B21World(B21Config())
    world.initialize_episode("record", 0, np.random.default_rng(11))
    demo, follow = world.demonstrator("record"), world.innate_behaviour("record")
    demo_rng, learner_rng = np.random.default_rng(12), np.random.default_rng(13)
    rows, modes, sides, context = [], [], [], []
    for _ in range(STEPS):
        obs = world.observe()
        context.append(obs.in_context)
        world.act_demonstrator(demo(obs, demo_rng))
        world.act_learner(follow(obs, learner_rng))
        world.before_step()
        world.step()
        world.after_step()
        rows.append(world.trace())
        modes.append(world.walker.mode)
        sides.append(world.walker.side)
    out = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    out["mode"], out["side"], out["in_context"] = (
        np.array(modes),
        np.array(sides),
        np.array(context),
    )
    out["config"] = world.config
    return out


def wall_distance(x, y, size=5.0):
    return np.minimum.reduce([x, y, size - x, size - y])


def test_the_human_stays_inside_the_arena(walk):
    d = wall_distance(walk["human_x"], walk["human_y"])
    assert d.min() >= walk["config"].human_radius - 0.01  # never through a wall


def test_the_human_stays_near_the_walls(walk):
    d = wall_distance(walk["human_x"], walk["human_y"])
    near = np.mean(d <= 1.0)
    assert near >= 0.75, f"only {near:.0%} of the walk within 1 m of a wall"  # measured ~0.85
    # mostly at its walking distance from the wall (0.55 m)
    assert np.median(d) == pytest.approx(walk["config"].wall_distance, abs=0.1)


def test_the_human_changes_direction_and_side(walk):
    modes, sides = walk["mode"], walk["side"]
    uturns = np.sum((modes[1:] == "uturn") & (modes[:-1] != "uturn"))
    crossings = np.sum((modes[1:] == "cross_turn") & (modes[:-1] != "cross_turn"))
    assert uturns >= 5 and crossings >= 2
    assert 0.2 <= np.mean(sides == 1) <= 0.8  # follows walls on the left and on the right


def test_the_follower_keeps_the_human_in_sight(walk):
    in_sight = np.mean(walk["in_context"])
    assert in_sight >= 0.85, f"human in sight {in_sight:.0%} of the record steps"  # measured ~0.95
    assert in_sight < 1.0  # the tracker does lose the human now and then


def test_the_follower_stays_behind_the_human(walk):
    gap = np.hypot(walk["x"] - walk["human_x"], walk["y"] - walk["human_y"])
    assert np.median(gap) == pytest.approx(walk["config"].follow_distance, abs=0.15)
    contact = walk["config"].robot_radius + walk["config"].human_radius
    # the bodies do not collide in pymunk; the human steers around the robot, grazing it at most
    assert np.mean(gap < contact) < 0.01
    assert gap.min() > contact - 0.12


def test_the_follower_never_needs_obstacle_avoidance(walk):
    assert walk["avoidance_onset"].sum() <= 2


def observation(in_sight, bearing=0.0, distance=2.0):
    state = {"in_sight": in_sight, "human_bearing": bearing, "human_distance": distance}
    return Observation(np.zeros(20), in_sight, state)


def test_the_follower_turns_toward_follows_and_searches():
    f = Follower(B21Config())
    rng = np.random.default_rng(0)
    assert f(observation(True, math.radians(25)), rng) == LEFT
    assert f(observation(True, math.radians(-25)), rng) == RIGHT
    assert f(observation(True, 0.0, 2.0), rng) == FORWARD
    assert f(observation(True, 0.0, 0.5), rng) is None  # close enough: wait
    f(observation(True, math.radians(-5), 2.0), rng)  # last seen on the right, going forward
    for _ in range(COAST_STEPS):
        assert f(observation(False), rng) == FORWARD  # rides out a short loss
    assert f(observation(False), rng) == RIGHT  # then searches where it last saw the human


def test_the_camera_sees_within_its_field_of_view_only():
    world = B21World(B21Config(camera_miss_prob=0.0))
    world.initialize_episode("record", 0, np.random.default_rng(0))
    arena = world.arena
    arena.place(arena.robot, 2.5, 2.5, 0.0)
    for hx, hy, seen in [(3.5, 2.5, True), (3.5, 3.0, True), (2.5, 3.5, False), (1.5, 2.5, False)]:
        arena.place(arena.human, hx, hy, 0.0)
        world._sense()
        obs = world.observe()
        assert obs.in_context is seen and obs.state["in_sight"] is seen
    assert obs.state["human_bearing"] == pytest.approx(math.pi)
