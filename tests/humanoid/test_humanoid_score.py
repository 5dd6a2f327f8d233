"""The measures on constructed episodes."""

import numpy as np
import pytest
from _mirrorsim_plugins.humanoid import score


def _episode(demo_goals, imit_goals, steps=10, offset=(0.0, 0.0, 0.0)):
    demo = np.zeros((steps, 3))
    demo[:, 0] = np.arange(steps) * 0.01
    goals = lambda g: np.tile(np.array(g, bool), (steps, 1))  # noqa: E731
    return {
        "demo_wrist": demo,
        "imit_wrist": demo + offset,
        "demo_goals": goals(demo_goals),
        "imit_goals": goals(imit_goals),
        "winner": np.zeros(steps, int),
    }


def test_points_and_bonus():
    assert score.episode_score([True, True, True]) == 4.0
    assert score.episode_score([True, False, True]) == 2.0
    assert score.episode_score([False, False, False]) == 0.0
    assert score.episode_score([True, True, True], bonus=2.0) == 5.0
    # per-step flags: a goal reached at any step counts
    steps = np.zeros((5, 3), bool)
    steps[2, 0] = steps[4, 1] = True
    assert score.episode_score(steps) == 2.0


def test_scores_averaged_and_scaled():
    traces = [
        _episode([1, 1, 1], [1, 1, 1]),
        _episode([1, 1, 1], [1, 0, 0]),
        _episode([1, 1, 0], [1, 1, 0]),
    ]
    m = score.measure(traces)
    assert m["score"] == pytest.approx((4 + 1 + 2) / 3)
    assert m["demonstrator_score"] == pytest.approx((4 + 4 + 2) / 3)
    assert m["scaled_score"] == pytest.approx(7 / 10)
    assert (m["goal_a"], m["goal_b"], m["goal_c"]) == (
        1.0,
        pytest.approx(2 / 3),
        pytest.approx(1 / 3),
    )
    assert m["no_winner_fraction"] == 0.0


def test_scaled_score_when_the_demonstrator_fails():
    m = score.measure([_episode([0, 0, 0], [0, 0, 0])])
    assert m["demonstrator_score"] == 0.0 and m["scaled_score"] == 0.0


def test_wrist_distances():
    trace = _episode([1, 1, 1], [1, 1, 1], offset=(0.0, 0.03, 0.04))
    m = score.measure([trace])
    assert m["wrist_distance"] == pytest.approx(0.05)
    # a lag: the imitator repeats the demonstrator 3 steps late
    lagged = dict(trace, imit_wrist=np.concatenate([np.zeros((3, 3)), trace["demo_wrist"][:-3]]))
    plain = score.measure([lagged], window=1)
    assert plain["wrist_distance"] == pytest.approx(0.03 * 7 / 10 + np.mean([0, 0.01, 0.02]) * 0.3)
    assert plain["wrist_distance_window"] == pytest.approx(plain["wrist_distance"])
    windowed = score.measure([lagged], window=4)
    assert windowed["wrist_distance_window"] == pytest.approx(0.0)
    d = score.windowed_distances(trace["demo_wrist"], trace["demo_wrist"][::-1], 2)
    assert d.shape == (10,)


def test_no_winner_fraction():
    trace = _episode([1, 1, 1], [0, 0, 0])
    trace["winner"][:4] = -1
    assert score.measure([trace])["no_winner_fraction"] == pytest.approx(0.4)
    assert score.measure([]) == {}


def test_windowed_distances_are_the_norms_of_every_window_bit_for_bit():
    from _mirrorsim_plugins.humanoid.score import windowed_distances
    from numpy.lib.stride_tricks import sliding_window_view

    rng = np.random.default_rng(5)
    demo = np.cumsum(rng.normal(scale=0.01, size=(700, 3)), axis=0)
    imit = demo[::-1] + rng.normal(scale=0.05, size=(700, 3))
    for window in (1, 7, 100):
        padded = np.concatenate([np.repeat(demo[:1], window - 1, axis=0), demo])
        windows = sliding_window_view(padded, window, axis=0)
        norms = np.linalg.norm(windows - imit[:, :, None], axis=1).min(axis=1)
        assert np.array_equal(windowed_distances(demo, imit, window), norms)
