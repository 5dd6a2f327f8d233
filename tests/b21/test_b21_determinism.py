"""Same seeds, same trajectories and readings, bit for bit."""

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World

from mirrorsim.testing import rollout as run_episode


def same(a, b):
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("model", ["analytic", "raycast"])
def test_record_is_reproducible(model):
    a = run_episode(B21World(B21Config(sonar_model=model)), "record", 1500, seed=5)
    b = run_episode(B21World(B21Config(sonar_model=model)), "record", 1500, seed=5)
    same(a, b)


@pytest.mark.parametrize("baseline", ["handcrafted", "random"])
def test_recall_is_reproducible(baseline):
    runs = []
    for _ in range(2):
        world = B21World(B21Config())
        runs.append(
            run_episode(world, "recall", 1500, seed=8, controller=world.baselines()[baseline])
        )
    same(*runs)


def test_a_reused_world_resets_fully():
    world = B21World(B21Config())
    first = run_episode(world, "record", 800, seed=2)
    run_episode(world, "recall", 300, seed=3, controller=world.baselines()["random"])
    again = run_episode(world, "record", 800, seed=2)
    same(first, again)


def test_a_different_seed_gives_a_different_walk():
    world = B21World(B21Config())
    a = run_episode(world, "record", 300, seed=1)
    b = run_episode(world, "record", 300, seed=2)
    assert not np.array_equal(a["stimulus"], b["stimulus"])
    assert not np.array_equal(a["x"], b["x"])
