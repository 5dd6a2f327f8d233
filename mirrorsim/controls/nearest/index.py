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
over). Only the chunks the starting bound leaves in are sorted.

The bounds are summed many at once, which the compiler vectorises: the chunks' (their centres
kept axis by axis, ``(AXES, M)``) and the rows' of a chunk (kept as a block of the chunk's
projections, axis by axis: ``(M, AXES, CHUNK)``), each sum over the axes in order as a row's
own would be. A chunk's rows then cost a few operations each, so the projection keeps up to
``AXES`` axes (all of the humanoid's 34-D stimuli but two), and few rows besides the answer need
their full distance. (Timings: docs/results.md, ``benchmarks/bench_nearest.py``.)
"""

from __future__ import annotations

import numpy as np

from mirrorsim.compiled import njit

#: consecutive learnt stimuli per chunk
CHUNK = 32
#: principal axes of the projection (at most the stimuli's dimension)
AXES = 32


class Index:
    """The projection and the chunks of ``points`` (an ``(N, D)`` array, kept as given).

    Attributes:
        points: the points, ``(N, D)``.
        mean, axes: the projection, ``(x - mean) @ axes`` (``axes``: ``(D, A)``, orthonormal).
        blocks: each chunk's projected points, axis by axis, ``(M, A, CHUNK)`` (the last chunk
            padded with inf: never nearer than anything).
        centres, radii: each chunk's ball round its projected points: centres axis by axis,
            ``(A, M)``; radii ``(M,)``, a little over for rounding.
    """

    def __init__(self, points: np.ndarray) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        self.mean = self.points.mean(axis=0)
        centred = self.points - self.mean
        # the axes from a subsample: any orthonormal axes keep the bound valid
        _, _, vt = np.linalg.svd(centred[:: max(1, len(centred) // 5000)], full_matrices=False)
        self.axes = np.ascontiguousarray(vt[:AXES].T)
        projected = centred @ self.axes
        self.blocks = blocks(projected, CHUNK)
        centres, self.radii = chunks(projected, CHUNK)
        self.centres = np.ascontiguousarray(centres.T)

    def nearest(self, x: np.ndarray, bound_sq: float) -> tuple[int, float]:
        """Row of the point nearest to ``x`` within ``sqrt(bound_sq)``, or -1; its squared
        distance."""
        x = np.ascontiguousarray(x, dtype=float)
        xp = np.ascontiguousarray((x - self.mean) @ self.axes)
        return nearest(self.points, self.blocks, self.centres, self.radii, CHUNK, x, xp, bound_sq)


def blocks(projected: np.ndarray, size: int) -> np.ndarray:
    """Chunks of ``size`` consecutive rows of ``projected`` (``(N, A)``), each axis by axis:
    ``(M, A, size)``, the last chunk padded with inf."""
    n, a = projected.shape
    m = -(-n // size)
    padded = np.full((m * size, a), np.inf)
    padded[:n] = projected
    return np.ascontiguousarray(padded.reshape(m, size, a).transpose(0, 2, 1))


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
    chunk order; returns how many those are (the radii hold the slack for rounding).
    ``centres``: axis by axis, ``(A, M)``: each chunk's squared distance is summed over the axes
    in order, all chunks at once."""
    column_sq_distances(centres, xp, lower)
    count = 0
    for c in range(centres.shape[1]):
        low = max(np.sqrt(lower[c]) - radii[c], 0.0)
        lower[c] = low
        if low * low <= bound_sq:
            candidates[count] = c
            count += 1
    return count


@njit(nogil=True)
def column_sq_distances(table, xp, out):  # pragma: no cover - compiled
    """``out[k]``: the squared distance from projection ``xp`` to column ``k`` of ``table``
    (``(A, K)``, axis by axis: the chunks' centres, or a chunk's block of rows, :func:`blocks`),
    summed over the axes in order, every column at once (the loop runs across columns, which
    numba vectorises; a padding row of a block: inf)."""
    k = table.shape[1]
    for c in range(k):
        out[c] = 0.0
    for j in range(table.shape[0]):
        v = xp[j]
        for c in range(k):
            t = table[j, c] - v
            out[c] += t * t


@njit(nogil=True)
def nearest(points, blocks, centres, radii, size, x, xp, bound_sq):
    n = points.shape[0]
    m = centres.shape[1]
    lower = np.empty(m)
    # only the chunks the starting bound leaves in are sorted (the order of the rest never
    # matters: the answer is the lowest-row nearest point whatever order finds it)
    candidates = np.empty(m, dtype=np.int64)
    count = chunks_within(centres, radii, xp, bound_sq, lower, candidates)
    kept = candidates[:count]
    order = kept[np.argsort(lower[kept])]
    projected = np.empty(size)
    best, arg = bound_sq, -1
    for c in order:
        if lower[c] * lower[c] > best:
            break
        column_sq_distances(blocks[c], xp, projected)
        for r in range(min(size, n - c * size)):
            # the projected distance is a lower bound up to rounding (the projections are sums
            # of their own): a little slack, or a point at exactly the best distance (a duplicate
            # of the best, whose row may be lower) could be passed over
            if projected[r] > best * (1.0 + 1e-9) + 1e-12:
                continue
            i = c * size + r
            s = bounded_sq_distance(points, i, x, best)
            if s < best or (s == best and (arg < 0 or i < arg)):
                best, arg = s, i
    return arg, best
