"""The ``nearest`` control's search index: exact nearest-neighbour search, compiled (numba).

Every learnt stimulus is a candidate, and a recall perception often lies far from all of them,
where a k-d tree visits most of its cells. Two lower bounds on a distance prune the search
instead:

* a point's projection on the data's leading principal axes (``AXES``): projecting never
  lengthens a vector, so the projected distance is at most the true one;
* the learnt stimuli come in the order they were perceived, so runs of consecutive ones
  (*chunks* of ``CHUNK``) lie close together: the ball round a chunk's projected centre that holds
  all its projected points bounds the distance to each of them (``|x - c| - r``).

Chunks are searched nearest bound first, and the search stops at the first chunk whose bound is
past the best distance found; a point's full distance is summed only when its projected one is
below the best. The caller's starting bound (the novelty radius, or the distance to the last
step's match) prunes from the start. The answer is the point a full scan finds (ties: the lowest
row, whatever order the chunks are visited in: a point's projected distance is taken as its
lower bound with a little slack for rounding, so an exact duplicate of the best is never passed
over). Only the chunks the starting bound leaves in are sorted. (Timings: docs/results.md.)
"""

from __future__ import annotations

import numpy as np

from mirrorsim.compiled import njit

#: consecutive learnt stimuli per chunk (the fastest of 16, 32, 64 and 128 on both worlds)
CHUNK = 32
#: principal axes of the projection
AXES = 16


class Index:
    """The projection and the chunks of ``points`` (an ``(N, D)`` array, kept as given)."""

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        self.mean = self.points.mean(axis=0)
        centred = self.points - self.mean
        # the axes from a subsample: any orthonormal axes keep the bound valid
        _, _, vt = np.linalg.svd(centred[:: max(1, len(centred) // 5000)], full_matrices=False)
        self.axes = np.ascontiguousarray(vt[:AXES].T)
        self.projected = np.ascontiguousarray(centred @ self.axes)
        self.centres, self.radii = chunks(self.projected, CHUNK)

    def nearest(self, x: np.ndarray, bound_sq: float) -> tuple[int, float]:
        """Row of the point nearest to ``x`` within ``sqrt(bound_sq)``, or -1; its squared
        distance."""
        x = np.ascontiguousarray(x, dtype=float)
        xp = np.ascontiguousarray((x - self.mean) @ self.axes)
        return nearest(
            self.points, self.projected, self.centres, self.radii, CHUNK, x, xp, bound_sq
        )


def chunks(points: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """Each chunk's centre and radius (a little over, for rounding): ``(M, D)`` and ``(M,)``."""
    n = len(points)
    starts = np.arange(0, n, size)
    counts = np.diff(np.r_[starts, n])
    centres = np.add.reduceat(points, starts, axis=0) / counts[:, None]
    gaps = points - np.repeat(centres, counts, axis=0)
    radii = np.sqrt(np.maximum.reduceat((gaps * gaps).sum(axis=1), starts))
    return np.ascontiguousarray(centres), radii * (1 + 1e-9) + 1e-12


@njit(nogil=True)
def bounded_sq_distance(rows, i, x, limit):  # pragma: no cover - compiled
    """``||rows[i] - x||^2`` summed column by column, given up (and past ``limit``) as soon as
    it exceeds ``limit``: both searches' distance to a row, projected or whole."""
    s = 0.0
    for j in range(rows.shape[1]):
        t = rows[i, j] - x[j]
        s += t * t
        if s > limit:
            break
    return s


@njit(nogil=True)
def chunks_within(centres, radii, xp, bound_sq, lower, candidates):  # pragma: no cover - compiled
    """Each chunk's lower bound on the distance from projection ``xp`` to its rows into
    ``lower``; the chunks whose bound is within ``bound_sq`` (squared) into ``candidates``, in
    chunk order; returns how many those are (the radii hold the slack for rounding)."""
    count = 0
    for c in range(centres.shape[0]):
        s = 0.0
        for j in range(centres.shape[1]):
            t = centres[c, j] - xp[j]
            s += t * t
        low = max(np.sqrt(s) - radii[c], 0.0)
        lower[c] = low
        if low * low <= bound_sq:
            candidates[count] = c
            count += 1
    return count


@njit(nogil=True)
def nearest(points, projected, centres, radii, size, x, xp, bound_sq):
    n = points.shape[0]
    m = centres.shape[0]
    lower = np.empty(m)
    # only the chunks the starting bound leaves in are sorted (the order of the rest never
    # matters: the answer is the lowest-row nearest point whatever order finds it)
    candidates = np.empty(m, dtype=np.int64)
    count = chunks_within(centres, radii, xp, bound_sq, lower, candidates)
    kept = candidates[:count]
    order = kept[np.argsort(lower[kept])]
    best, arg = bound_sq, -1
    for c in order:
        if lower[c] * lower[c] > best:
            break
        for i in range(c * size, min((c + 1) * size, n)):
            # the projected distance is a lower bound up to rounding (the projections are sums
            # of their own): a little slack, or a point at exactly the best distance (a duplicate
            # of the best, whose row may be lower) could be passed over
            limit = best * (1.0 + 1e-9) + 1e-12
            if bounded_sq_distance(projected, i, xp, limit) > limit:
                continue
            s = bounded_sq_distance(points, i, x, best)
            if s < best or (s == best and (arg < 0 or i < arg)):
                best, arg = s, i
    return arg, best
