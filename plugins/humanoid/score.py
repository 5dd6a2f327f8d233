"""The paper's measures of the recalled behaviour (section 4.2), from stacked per-step traces.

Each recall episode's trace holds (per step, see ``HumanoidWorld.trace``) ``demo_wrist`` and
``imit_wrist`` (each right wrist in its own torso frame, m), ``demo_goals`` and ``imit_goals``
(the goals reached so far: A picked up, B drunk, C put down), and ``winner``.

* ``wrist_distance``: the Euclidean distance between the two wrists at each step, averaged over the
  steps of each episode and then over the episodes, m.
* ``wrist_distance_window``: the same with a short-term memory window of W steps: at each step the
  imitator's wrist is compared with the closest of the demonstrator's last W positions (the
  current one included), which forgives the imitator's lag.
* ``score`` / ``demonstrator_score``: per episode one point for each goal reached (A, B, C) plus
  ``bonus`` when all three are, averaged over the episodes (so 0 .. 3 + bonus).
* ``scaled_score``: ``score / demonstrator_score``; 0 when the demonstrator scored nothing (there
  was nothing to imitate). It can exceed 1 when the demonstrator fails where the imitator does not.
* ``goal_a``, ``goal_b``, ``goal_c``: the imitator's share of episodes reaching each goal.
* ``no_winner_fraction``: the share of recall steps with no winning node (``winner == -1``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view


def distances(demo: np.ndarray, imit: np.ndarray) -> np.ndarray:
    """Per-step distance between two (T, 3) trajectories."""
    return np.linalg.norm(np.asarray(imit, float) - np.asarray(demo, float), axis=-1)


def windowed_distances(demo: np.ndarray, imit: np.ndarray, window: int) -> np.ndarray:
    """Per-step distance from ``imit[t]`` to the nearest of ``demo[t - window + 1 .. t]``
    (before the first step: the first).

    The squared distances are summed x, y, z in that order as ``np.linalg.norm`` sums them, and
    the square root is taken of the smallest (a square root is monotonic and correctly rounded:
    the smallest root is the root of the smallest), so the values are the norms' bit for bit.
    Compiled (:func:`_windowed`): the numpy way (``_windowed_numpy``, the reference) made three
    ``(T, window)`` arrays, ~15 ms a recall of 9000 steps, measured for every control.
    """
    demo = np.ascontiguousarray(demo, dtype=float)
    imit = np.ascontiguousarray(imit, dtype=float)
    if demo.shape != imit.shape or demo.ndim != 2 or demo.shape[1] != 3 or window < 1:
        return _windowed_numpy(demo, imit, window)
    return _windowed()(demo, imit, int(window))


def _windowed_numpy(demo: np.ndarray, imit: np.ndarray, window: int) -> np.ndarray:
    padded = np.concatenate([np.repeat(demo[:1], window - 1, axis=0), demo])
    windows = sliding_window_view(padded, window, axis=0)  # (T, 3, W), a view
    squared = None
    for k in range(3):
        gap = windows[:, k, :] - imit[:, k, None]
        gap *= gap
        squared = gap if squared is None else np.add(squared, gap, out=squared)
    return np.sqrt(squared.min(axis=1))


@functools.cache
def _windowed():
    from mirrorsim.compiled import njit

    @njit(nogil=True)
    def windowed(demo, imit, window):  # pragma: no cover - compiled
        n = demo.shape[0]
        out = np.empty(n)
        for t in range(n):
            best = np.inf
            for w in range(window):
                j = max(t - window + 1 + w, 0)
                dx = demo[j, 0] - imit[t, 0]
                dy = demo[j, 1] - imit[t, 1]
                dz = demo[j, 2] - imit[t, 2]
                s = dx * dx + dy * dy + dz * dz
                if s < best:
                    best = s
            out[t] = math.sqrt(best)
        return out

    return windowed


def episode_score(goals: np.ndarray, bonus: float = 1.0) -> float:
    """Points for one episode from its goal flags, (T, 3) per step or (3,) final."""
    reached = np.asarray(goals, bool).reshape(-1, 3).any(axis=0)
    return float(reached.sum() + (bonus if reached.all() else 0.0))


def measure(
    traces: list[Mapping[str, np.ndarray]], window: int = 100, bonus: float = 1.0
) -> dict[str, float]:
    """The humanoid world's measures over recall episodes (see the module docstring)."""
    if not traces:
        return {}
    dist = [distances(t["demo_wrist"], t["imit_wrist"]).mean() for t in traces]
    dist_w = [windowed_distances(t["demo_wrist"], t["imit_wrist"], window).mean() for t in traces]
    imit = np.array([episode_score(t["imit_goals"], bonus) for t in traces])
    demo = np.array([episode_score(t["demo_goals"], bonus) for t in traces])
    reached = np.array([np.asarray(t["imit_goals"], bool).reshape(-1, 3).any(0) for t in traces])
    score, demonstrator_score = float(imit.mean()), float(demo.mean())
    out = {
        "wrist_distance": float(np.mean(dist)),
        "wrist_distance_window": float(np.mean(dist_w)),
        "score": score,
        "demonstrator_score": demonstrator_score,
        "scaled_score": score / demonstrator_score if demonstrator_score > 0 else 0.0,
        "goal_a": float(reached[:, 0].mean()),
        "goal_b": float(reached[:, 1].mean()),
        "goal_c": float(reached[:, 2].mean()),
    }
    if all("winner" in t for t in traces):
        winners = np.concatenate([np.asarray(t["winner"]).ravel() for t in traces])
        out["no_winner_fraction"] = float(np.mean(winners == -1)) if winners.size else 0.0
    return out
