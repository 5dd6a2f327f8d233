"""The ``nearest`` control's recall step as the worlds' compiled recall loops take it.

:func:`remembered_or_nearest` is the step of
:meth:`~mirrorsim.controls.nearest.recaller.NearestRecall. __call__` (the remembered answer where
the perception is the remembered one bit for bit, else the exact search of
:mod:`mirrorsim.controls.nearest.index` from the last step's match) and :func:`note_step` what the
recaller keeps of it, with the arrays a loop gets from :func:`search_arrays` and
:func:`memo_arrays`; each is bit for bit the Python recaller's.
"""

from __future__ import annotations

import math

import numpy as np

from mirrorsim.compiled import native, njit
from mirrorsim.controls.nearest import index as index_module
from mirrorsim.controls.nearest.index import CHUNK, nearest

#: the files of the compiled functions this module inlines; a loop that calls them names these
#: and this file in its own ``njit(depends=...)``
DEPENDS = (index_module.__file__, native.__file__)


@njit(nogil=True, depends=DEPENDS)
def remembered_or_nearest(blas, x, t, memo_steps, indexed, last, near, memo):  # pragma: no cover
    """``NearestRecall.__call__``'s row and squared distance for perception ``x`` at step ``t``,
    and whether it searched; row -2 where it must search and the index is not built yet
    (``indexed`` false). ``last``: the last step's match (-1: none); ``near``:
    :func:`search_arrays`; ``memo``: :func:`memo_arrays`' first, covering ``memo_steps``."""
    points, blocks, centres, radii, mean, axes, chunk, gap, xc, xp = near
    memo_x, memo_i, memo_d = memo
    if t < memo_steps:
        same = True
        for j in range(x.shape[0]):
            if memo_x[t, j] != x[j]:
                same = False
                break
        if same:
            return memo_i[t], memo_d[t], False
    if not indexed:
        return -2, 0.0, False
    bound = math.inf
    if last >= 0:  # no nearer point lies beyond the last step's match: a tight start
        for j in range(x.shape[0]):
            gap[j] = points[last, j] - x[j]
        bound = native.dot(blas, gap, gap) * (1 + 1e-9)
    for j in range(x.shape[0]):  # Index.nearest's projection, (x - mean) @ axes: numpy's dgemv
        xc[j] = x[j] - mean[j]
    d, k = axes.shape
    native.call_dgemv(
        blas[1], native.ROW_MAJOR, native.TRANS, d, k, 1.0, axes.ctypes.data, k,
        xc.ctypes.data, 1, 0.0, xp.ctypes.data, 1,
    )  # fmt: skip
    i, d2 = nearest(points, blocks, centres, radii, chunk, x, xp, bound)
    return i, d2, True


def search_arrays(near, dim: int) -> tuple:
    """The nearest control's search arrays (its index's, once built; placeholders before),
    then its scratch: the gap to the last match, the centred and the projected perception."""
    index = None if near is None else near._index
    if index is None:
        empty3, empty2, empty1 = np.zeros((1, 1, 1)), np.zeros((1, 1)), np.zeros(1)
        parts = (empty2, empty3, empty2, empty1, empty1, empty2, 1)
        projected = np.empty(dim)
    else:
        parts = (index.points, index.blocks, index.centres, index.radii, index.mean,
                 index.axes, CHUNK)  # fmt: skip
        projected = np.empty(index.axes.shape[1])
    return (*parts, np.empty(dim), np.empty(dim), projected)


def memo_arrays(near, steps: int, dim: int) -> tuple[tuple, tuple, int]:
    """(the remembered search of this episode, the arrays a first search fills, how many steps
    the memo covers) of the nearest control (placeholders for the others)."""
    found = (np.empty((1, dim)), np.zeros(1, dtype=np.int64), np.zeros(1))
    memo = (np.zeros((1, dim)), np.zeros(1, dtype=np.int64), np.zeros(1))
    if near is None:
        return memo, found, 0
    xs, rows, dists = near._seen
    covered = 0
    if xs is not None:
        memo = (np.ascontiguousarray(xs, dtype=float), np.asarray(rows, dtype=np.int64),
                np.asarray(dists, dtype=float))  # fmt: skip
        covered = len(xs)
    if not near.memo:
        found = (np.empty((steps, dim)), np.empty(steps, dtype=np.int64), np.empty(steps))
    return memo, found, covered


@njit(nogil=True)
def note_step(decided, found, record, t, x, i, d2, accepted):  # pragma: no cover - compiled
    """What ``NearestRecall`` keeps of step ``t`` (perception ``x``, nearest row ``i`` at squared
    distance ``d2``, taken or not): the largest distance taken and the smallest refused
    (``decided``), and where it records (``record``) its first search, ``found``."""
    if accepted:
        decided[0] = max(decided[0], d2)
    else:
        decided[1] = min(decided[1], d2)
    if record:
        found[0][t, :] = x
        found[1][t] = i
        found[2][t] = d2
