"""The cloned policies' arithmetic: a prediction of each learner, one compiled function each.

scikit-learn fits the MLP (:mod:`.models`); a prediction is a few hundred operations, where
scikit-learn's ``predict`` costs ~0.5-1 ms a call in checks and conversions, so both the Python
step and a world's compiled recall loop call these instead, on the fitted arrays (the tests
check them against scikit-learn's ``predict``). The kNN's search is exact, pruned by the
``nearest`` control's index (:mod:`mirrorsim.controls.nearest.index`) and by the last answer:
on a B21 recall's perceptions ~3.5x faster than a full scan, the same rows (a test checks them
against every row's distance).
"""

from __future__ import annotations

import numpy as np

from mirrorsim.compiled import njit
from mirrorsim.controls.nearest import index as _index
from mirrorsim.controls.nearest.index import (
    CHUNK,
    bounded_sq_distance,
    chunks_within,
    column_sq_distances,
)

#: the files whose compiled code or constants (the index's :data:`CHUNK`) these functions use
DEPENDS = (_index.__file__,)


@njit(depends=DEPENDS)
def nearest_rows(arrays, x, scratch, warm):  # pragma: no cover - compiled
    """The ``k`` rows of the training inputs nearest to ``x`` (squared Euclidean distance) into
    ``best_i``, nearest first, their squared distances into ``best_d`` (``k = len(best_i)``);
    ties go to the lower row: what a full scan in row order finds. Returns how many it found.

    ``arrays``: a kNN's (:class:`~.models.Learner`): the inputs, their labels or targets and
    their search index (:class:`mirrorsim.controls.nearest.index.Index`' blocks of projected
    rows, chunks of :data:`~mirrorsim.controls.nearest.index.CHUNK`, their centres and radii, mean
    and axes); ``scratch``: ``best_d``,
    ``best_i`` and the index's working arrays. The index prunes as the ``nearest`` control's
    does: a chunk is searched only while the lower bound of its ball is within the ``k``-th best
    so far, a row's distance is summed only while its projected one is (a little slack for
    rounding, so no row at exactly the ``k``-th distance is passed over), and stops once it is
    past. ``warm`` (``best_i`` holds any ``k`` rows, the last call's): the farthest of those
    rows from ``x`` bounds the search from the start, as no row of the answer is farther."""
    points, _, blocks, centres, radii, mean, axes = arrays
    best_d, best_i, xp, lower, candidates = scratch
    k = best_i.shape[0]
    n, dim = points.shape
    bound = 1e308
    if warm:
        bound = 0.0
        for j in range(k):
            s = 0.0
            for d in range(dim):
                g = points[best_i[j], d] - x[d]
                s += g * g
            if s > bound:
                bound = s
    for a in range(axes.shape[1]):
        s = 0.0
        for d in range(dim):
            s += (x[d] - mean[d]) * axes[d, a]
        xp[a] = s
    count = chunks_within(centres, radii, xp, bound, lower, candidates)
    kept = candidates[:count]
    projected = np.empty(CHUNK)
    m = 0
    for c in kept[np.argsort(lower[kept])]:
        limit = best_d[k - 1] if m == k else bound
        if lower[c] * lower[c] > limit:
            break
        column_sq_distances(blocks[c], xp, projected)
        for r in range(min(CHUNK, n - c * CHUNK)):
            i = c * CHUNK + r
            limit = best_d[k - 1] if m == k else bound
            if projected[r] > limit * (1.0 + 1e-9) + 1e-12:
                continue
            s = bounded_sq_distance(points, i, x, limit)
            if s > limit:
                continue
            if m == k and s == limit and i > best_i[k - 1]:
                continue  # (an equal distance: the lower row stays, as a scan in order keeps it)
            p = m if m < k else k - 1
            while p > 0 and (best_d[p - 1] > s or (best_d[p - 1] == s and best_i[p - 1] > i)):
                best_d[p] = best_d[p - 1]
                best_i[p] = best_i[p - 1]
                p -= 1
            best_d[p] = s
            best_i[p] = i
            if m < k:
                m += 1
    return m


@njit(depends=DEPENDS)
def knn_class(arrays, classes, x, scratch, counts, warm):  # pragma: no cover - compiled
    """The majority class (an index into the ``classes`` classes) of the ``k`` training rows
    nearest to ``x`` (:func:`nearest_rows`), ``arrays[1]`` each row's class index; a tie goes
    to the lower class (as scikit-learn's ``KNeighborsClassifier``)."""
    m = nearest_rows(arrays, x, scratch, warm)
    labels, best_i = arrays[1], scratch[1]
    for c in range(classes):
        counts[c] = 0
    for j in range(m):
        counts[labels[best_i[j]]] += 1
    best = 0
    for c in range(1, classes):
        if counts[c] > counts[best]:
            best = c
    return best


@njit(depends=DEPENDS)
def knn_mean(arrays, x, scratch, out, warm):  # pragma: no cover - compiled
    """The mean of the targets (``arrays[1]``) of the ``k`` training rows nearest to ``x``
    (:func:`nearest_rows`), into ``out`` (scikit-learn's ``KNeighborsRegressor``, uniform
    weights)."""
    m = nearest_rows(arrays, x, scratch, warm)
    targets, best_i = arrays[1], scratch[1]
    for d in range(out.shape[0]):
        s = 0.0
        for j in range(m):
            s += targets[best_i[j], d]
        out[d] = s / m


@njit()
def mlp_output(w1, b1, w2, b2, x, hidden, out):  # pragma: no cover - compiled
    """One hidden layer of rectified units, then a linear output, into ``out``: scikit-learn's
    ``MLPRegressor`` prediction, and the logits of its ``MLPClassifier`` (before the softmax or
    the logistic, which keep the order)."""
    for h in range(hidden.shape[0]):
        s = b1[h]
        for j in range(x.shape[0]):
            s += x[j] * w1[j, h]
        hidden[h] = s if s > 0.0 else 0.0
    for o in range(out.shape[0]):
        s = b2[o]
        for h in range(hidden.shape[0]):
            s += hidden[h] * w2[h, o]
        out[o] = s


@njit()
def mlp_class(w1, b1, w2, b2, x, hidden, out):  # pragma: no cover - compiled
    """The class index :func:`mlp_output`'s logits choose: the largest (the first of equals), or
    with one logit (two classes, scikit-learn's logistic output) class 1 where it is positive."""
    mlp_output(w1, b1, w2, b2, x, hidden, out)
    if out.shape[0] == 1:
        return 1 if out[0] > 0.0 else 0
    best = 0
    for o in range(1, out.shape[0]):
        if out[o] > out[best]:
            best = o
    return best


#: the functions a compiled loop calls (their file, for its cache: ``njit(depends=...)``)
COMPILED = ("nearest_rows", "knn_class", "knn_mean", "mlp_output", "mlp_class")
