"""The energy definition, on constructed trajectories, and the evaluation's arithmetic."""

import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World
from _mirrorsim_plugins.b21.energy import evaluate, pose_energy, step_energy

C = B21Config()
R, L = C.robot_radius, C.arena_size
ARGS = (L, R, C.energy_band_min, C.energy_band_max, math.radians(C.energy_angle_deg))


def energy(x, y, heading):
    return float(pose_energy(x, y, heading, *ARGS))


@pytest.mark.parametrize("heading", [0.0, math.pi, -math.pi, 2 * math.pi])
def test_parallel_to_a_wall_in_the_band_earns(heading):
    assert energy(2.5, R + 0.3, heading) == 1.0  # bottom wall, either direction of travel


@pytest.mark.parametrize(
    "x, y, heading",
    [
        (L - R - 0.3, 2.5, math.pi / 2),  # right wall, heading north
        (R + 0.3, 2.5, -math.pi / 2),  # left wall, heading south
        (2.5, L - R - 0.15, 0.2),  # top wall, 11 deg off parallel
    ],
)
def test_every_wall_counts(x, y, heading):
    assert energy(x, y, heading) == 1.0


def test_perpendicular_to_the_wall_earns_nothing():
    assert energy(2.5, R + 0.3, math.pi / 2) == 0.0
    assert energy(2.5, R + 0.3, -math.pi / 2) == 0.0


def test_the_angle_limit():
    limit = math.radians(C.energy_angle_deg)
    assert energy(2.5, R + 0.3, limit - 0.01) == 1.0
    assert energy(2.5, R + 0.3, limit + 0.01) == 0.0
    assert energy(2.5, R + 0.3, math.pi - limit - 0.01) == 0.0
    assert energy(2.5, R + 0.3, math.pi - limit + 0.01) == 1.0


def test_too_far_or_too_close_earns_nothing():
    assert energy(2.5, R + C.energy_band_max + 0.01, 0.0) == 0.0
    assert energy(2.5, R + 1.0, 0.0) == 0.0
    assert energy(2.5, R + C.energy_band_min - 0.01, 0.0) == 0.0  # scraping along the wall
    assert energy(2.5, 2.5, 0.0) == 0.0  # the middle of the arena


def test_a_constructed_walk_along_a_wall_and_away():
    """Ten steps along the bottom wall, then ten heading away from it: 10 units."""
    x = np.concatenate([np.linspace(1, 2, 10), np.full(10, 2.0)])
    y = np.concatenate([np.full(10, R + 0.3), R + 0.3 + np.linspace(0.05, 1.5, 10)])
    h = np.concatenate([np.zeros(10), np.full(10, math.pi / 2)])
    assert pose_energy(x, y, h, *ARGS).sum() == 10.0


def test_scalar_and_vector_forms_agree():
    rng = np.random.default_rng(0)
    x, y = rng.uniform(R, L - R, (2, 2000))
    h = rng.uniform(-4, 4, 2000)
    vec = pose_energy(x, y, h, *ARGS)
    assert vec.sum() > 50  # the sample does hit the band
    np.testing.assert_array_equal(vec, [step_energy(*p, *ARGS) for p in zip(x, y, h, strict=True)])


def trace(units, onsets, interrupt):
    n = len(units)
    return {
        "energy": np.asarray(units, dtype=float),
        "avoidance_onset": np.asarray(onsets, dtype=float),
        "interrupt": np.asarray(interrupt, dtype=float),
        "interrupt_onset": np.r_[0.0, np.diff(np.asarray(interrupt, dtype=float)) > 0][:n],
    }


def test_evaluate_penalises_each_avoidance_onset_and_averages_episodes():
    a = trace([1, 1, 1, 1, 0, 0, 1, 1], [0, 0, 0, 1, 0, 0, 0, 0], [0, 0, 0, 0, 1, 1, 0, 0])
    b = trace([0] * 8, [1, 0, 1, 0, 0, 0, 0, 0], [0] * 8)
    m = evaluate([a, b], penalty=10.0)
    assert m["energy_raw"] == pytest.approx((6 + 0) / 2)
    assert m["avoidance_triggers"] == pytest.approx((1 + 2) / 2)
    assert m["energy"] == pytest.approx(((6 - 10) + (0 - 20)) / 2)
    assert m["energy_steps_fraction"] == pytest.approx((6 / 6 + 0 / 8) / 2)  # interrupts left out
    assert m["interrupts"] == pytest.approx(0.5)


def test_evaluate_needs_an_episode():
    with pytest.raises(ValueError):
        evaluate([], penalty=1.0)


def test_the_world_measures_with_its_configured_penalty():
    world = B21World(B21Config(avoidance_penalty=3.0))
    t = trace([1, 1, 0], [0, 1, 0], [0, 0, 0])
    assert world.measure([t])["energy"] == pytest.approx(2 - 3.0)
