"""Exact nearest-neighbour search for the ``nearest`` control, compiled (numba).

Every learnt stimulus is a candidate (60000 of them in 34 dimensions for the humanoid), and a
recall perception often lies far from all of them, where a k-d tree visits most of its cells
(~300 us a query). The learnt stimuli come in the order they were perceived, so runs of
consecutive ones (*chunks*) lie close together: each chunk keeps its centre and the radius of the
ball round it that holds all its points, which bounds the distance from any query to any of them
from below (``|x - c| - r``). Chunks are searched nearest bound first, and the search stops at
the first chunk whose bound is past the best distance found. The answer is the point a full scan
finds (ties: the lowest row).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: consecutive learnt stimuli per chunk
CHUNK = 32


def chunks(points: np.ndarray, size: int = CHUNK) -> tuple[np.ndarray, np.ndarray]:
    """Each chunk's centre and radius (a little over, for rounding): ``(M, D)`` and ``(M,)``."""
    n = len(points)
    starts = np.arange(0, n, size)
    centres = np.add.reduceat(points, starts, axis=0) / np.diff(np.r_[starts, n])[:, None]
    gaps = points - np.repeat(centres, np.diff(np.r_[starts, n]), axis=0)
    radii = np.sqrt(np.maximum.reduceat((gaps * gaps).sum(axis=1), starts))
    return np.ascontiguousarray(centres), radii * (1 + 1e-9) + 1e-12


@njit(cache=True, nogil=True)
def nearest(points, centres, radii, size, x, bound_sq):
    """Row of the point nearest to ``x`` with squared distance <= ``bound_sq``, or -1; and its
    squared distance."""
    n, d = points.shape
    m = centres.shape[0]
    lower = np.empty(m)
    for c in range(m):
        s = 0.0
        for j in range(d):
            t = centres[c, j] - x[j]
            s += t * t
        lower[c] = max(np.sqrt(s) - radii[c], 0.0)
    order = np.argsort(lower)
    best, arg = bound_sq, -1
    for c in order:
        if lower[c] * lower[c] > best:
            break
        for i in range(c * size, min((c + 1) * size, n)):
            s = 0.0
            for j in range(d):
                t = points[i, j] - x[j]
                s += t * t
                if s > best:
                    break
            if s < best or (s == best and (arg < 0 or i < arg)):
                best, arg = s, i
    return arg, best
