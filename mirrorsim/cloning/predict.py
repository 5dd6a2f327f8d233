"""The cloned policies' arithmetic: a prediction of each learner, one compiled function each.

scikit-learn fits the learners (:mod:`.models`); a prediction is a few hundred operations, where
scikit-learn's ``predict`` costs ~0.5-1 ms a call in checks and conversions, so both the Python
step and a world's compiled recall loop call these instead, on the fitted arrays (the tests
check them against scikit-learn's ``predict``).
"""

from __future__ import annotations

from mirrorsim.compiled import njit


@njit()
def nearest_rows(points, x, k, best_d, best_i, warm):  # pragma: no cover - compiled
    """The ``k`` rows of ``points`` nearest to ``x`` (squared Euclidean distance) into
    ``best_i``, nearest first, their squared distances into ``best_d``; ties go to the lower
    row: what a full scan in row order finds. A row's sum stops once it is past the ``k``-th
    best so far, or (``warm``: ``best_i`` holds any ``k`` rows, the last call's) past the
    farthest of those rows from ``x``, which no row of the answer is."""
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
    m = 0
    for i in range(n):
        limit = best_d[k - 1] if m == k else bound
        s = 0.0
        for d in range(dim):
            g = points[i, d] - x[d]
            s += g * g
            if s > limit:
                break
        if s > limit or (m == k and s >= limit):
            continue  # (an equal distance: the lower row found first stays)
        p = m if m < k else k - 1
        while p > 0 and best_d[p - 1] > s:
            best_d[p] = best_d[p - 1]
            best_i[p] = best_i[p - 1]
            p -= 1
        best_d[p] = s
        best_i[p] = i
        if m < k:
            m += 1
    return m


@njit()
def knn_class(points, labels, classes, x, best_d, best_i, counts, warm):  # pragma: no cover
    """The majority class (an index into the ``classes`` classes) of the ``len(best_i)`` rows
    nearest to ``x``, ``labels`` each row's class index; a tie goes to the lower class (as
    scikit-learn's ``KNeighborsClassifier``). ``warm``: as :func:`nearest_rows`'."""
    m = nearest_rows(points, x, best_i.shape[0], best_d, best_i, warm)
    for c in range(classes):
        counts[c] = 0
    for j in range(m):
        counts[labels[best_i[j]]] += 1
    best = 0
    for c in range(1, classes):
        if counts[c] > counts[best]:
            best = c
    return best


@njit()
def knn_mean(points, targets, x, best_d, best_i, out, warm):  # pragma: no cover - compiled
    """The mean of ``targets`` over the ``len(best_i)`` rows of ``points`` nearest to ``x``,
    into ``out`` (scikit-learn's ``KNeighborsRegressor``, uniform weights)."""
    m = nearest_rows(points, x, best_i.shape[0], best_d, best_i, warm)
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
