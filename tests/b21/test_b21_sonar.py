"""Sonar geometry: known poses read known ranges; the human is invisible to the sonar."""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World
from _mirrorsim_plugins.b21.sonar import SonarArray

R = 0.26
L = 5.0


def expected(x, y, heading, radius=R, size=L, max_range=3.0):
    """Ranges from first principles: distance along each ray to the square's edge, minus radius."""
    out = []
    for i in range(20):
        a = heading + 2 * math.pi * i / 20
        c, s = math.cos(a), math.sin(a)
        t = []
        if c > 1e-12:
            t.append((size - x) / c)
        if c < -1e-12:
            t.append(-x / c)
        if s > 1e-12:
            t.append((size - y) / s)
        if s < -1e-12:
            t.append(-y / s)
        out.append(min(max(min(t) - radius, 0.0), max_range))
    return np.array(out)


def world_at(x, y, heading, model="raycast", human=None, noise=0.0):
    world = B21World(B21Config(sonar_model=model, sonar_noise=noise))
    world.initialize_episode("record", 0, np.random.default_rng(0))
    arena = world.arena
    arena.place(arena.robot, x, y, heading)
    if human is not None:
        arena.place(arena.human, *human, 0.0)
    world._sense()
    return world


def test_robot_at_the_centre_reads_the_square():
    world = world_at(2.5, 2.5, 0.0)
    r = world.observe().stimulus
    assert r.shape == (20,) and r.dtype == np.float64
    for i in (0, 5, 10, 15):  # ahead, left, behind, right: 2.5 m to the wall, minus the radius
        assert r[i] == pytest.approx(2.5 - R, abs=1e-9)
    # sonar 2 (36 deg) hits the wall ahead at 2.5 / cos(36 deg)
    assert r[2] == pytest.approx(2.5 / math.cos(math.radians(36)) - R, abs=1e-9)
    np.testing.assert_allclose(r, expected(2.5, 2.5, 0.0), atol=1e-9)


@pytest.mark.parametrize("model", ["analytic", "raycast"])
@pytest.mark.parametrize(
    "pose", [(1.0, 2.5, math.pi), (0.6, 0.6, 0.3), (4.2, 1.3, -2.0), (2.0, 4.5, 1.0)]
)
def test_known_poses_read_known_ranges(model, pose):
    world = world_at(*pose, model=model)
    np.testing.assert_allclose(world.observe().stimulus, expected(*pose), atol=1e-9)


def test_facing_a_wall_one_metre_away():
    world = world_at(1.0, 2.5, math.pi)  # facing the left wall x = 0
    r = world.observe().stimulus
    assert r[0] == pytest.approx(1.0 - R)
    assert r[10] == pytest.approx(3.0)  # 4 m behind: beyond the 3 m range, reads max range


def test_the_two_sonar_models_agree_at_random_poses():
    world = world_at(2.5, 2.5, 0.0)
    rng = np.random.default_rng(7)
    sonar, space = world.sonar, world.arena.space
    for _ in range(200):
        x, y = rng.uniform(R, L - R, 2)
        h = rng.uniform(-math.pi, math.pi)
        np.testing.assert_allclose(
            sonar.analytic(x, y, h, L), sonar.raycast(space, x, y, h), atol=1e-9
        )


@pytest.mark.parametrize("model", ["analytic", "raycast"])
def test_the_human_between_robot_and_wall_is_invisible(model):
    alone = world_at(1.5, 2.5, math.pi, model=model).observe().stimulus
    blocked = world_at(1.5, 2.5, math.pi, model=model, human=(0.8, 2.5)).observe().stimulus
    assert blocked[0] == pytest.approx(1.5 - R)  # straight through the human to the wall
    np.testing.assert_array_equal(alone, blocked)


def test_the_human_would_block_a_ray_that_sees_everything():
    """Control for the test above: a filter that hears the human does hit it."""
    import pymunk

    world = world_at(1.5, 2.5, math.pi, human=(0.8, 2.5))
    everything = pymunk.ShapeFilter()  # starts just outside the robot's rim
    hit = world.arena.space.segment_query_first((1.2, 2.5), (0.0, 2.5), 0.0, everything)
    assert hit is not None and hit.shape.body is world.arena.human


def test_noise_is_seeded_gaussian_and_clipped():
    sonar = SonarArray(20, R, 3.0)
    clean = np.full(20, 1.0)
    a = sonar.add_noise(clean, 0.05, np.random.default_rng(3))
    b = sonar.add_noise(clean, 0.05, np.random.default_rng(3))
    np.testing.assert_array_equal(a, b)
    draws = np.array([sonar.add_noise(clean, 0.05, np.random.default_rng(s)) for s in range(500)])
    assert draws.std() == pytest.approx(0.05, rel=0.1)
    edge = sonar.add_noise(np.array([0.0] * 10 + [3.0] * 10), 0.5, np.random.default_rng(1))
    assert edge.min() >= 0.0 and edge.max() <= 3.0
