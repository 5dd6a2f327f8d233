"""The GWR learning loop compiled (numba): many ``learn`` steps in one call, the same rules.

:meth:`mirrorsim.gwr.GrowWhenRequired.learn_sequence` hands a whole recording to :func:`learn`,
which runs the rules of :mod:`mirrorsim.gwr` step by step on the network's own arrays, in place.
It stops early, with a code, whenever Python must act: a node was added or removed (the listener is
told at that moment, with the network exactly as the step left it), or an array is full (Python
grows it and calls again; nothing of the unfinished step has been changed).

The graph is kept here as a neighbour list per row: ``nbr[row, :deg[row]]`` holds neighbour ids in
the order the edges were made (the order of the Python network's dicts) and ``age`` their ages.

Every weight and counter update is the same IEEE operation, in the same order, as the numpy code
(``w + rate * (x - w)``, ``h * a + b``, ``h + rate * (h0 - h)``); only the distances are summed in
another order (SIMD lanes instead of BLAS's), which can change a winner only on a tie to ~1e-16.
"""

from __future__ import annotations

import numpy as np

from mirrorsim.compiled import njit

# Why a call returned.
DONE, ADDED, REMOVED, NEED_ROWS, NEED_IDS, NEED_DEGREE = range(6)

# Layout of the float and integer parameter vectors.
F_NOVEL_SQ, F_FIRING, F_EPS_B, F_EPS_N, F_HA_B, F_HB_B, F_HA_N, F_HB_N = range(8)
F_FROZEN, F_FORGET_RATE, F_H0 = range(8, 11)
I_MAX_AGE, I_FORGET_PERIOD = range(2)
# Layout of the state vector (read and written).
S_N, S_NEXT_ID, S_STEPS, S_EVENT_ROW, S_REMOVED = range(5)


@njit(nogil=True)
def _find(nbr, deg, row, node_id):
    for k in range(deg[row]):
        if nbr[row, k] == node_id:
            return k
    return -1


@njit(nogil=True)
def _drop(nbr, age, deg, row, k):
    """Remove entry ``k`` of ``row``'s list, keeping the others' order."""
    d = deg[row] - 1
    for j in range(k, d):
        nbr[row, j] = nbr[row, j + 1]
        age[row, j] = age[row, j + 1]
    deg[row] = d


@njit(nogil=True)
def _append(nbr, age, deg, row, node_id, value):
    d = deg[row]
    nbr[row, d] = node_id
    age[row, d] = value
    deg[row] = d + 1


@njit(nogil=True)
def _half_sq(w, row):
    acc = 0.0
    for d in range(w.shape[1]):
        acc += w[row, d] * w[row, d]
    return 0.5 * acc


@njit(nogil=True, fastmath={"reassoc", "contract"})
def _dot(w, row, x):
    """``w[row] . x``, summed in whatever order vectorises (it only ranks nodes)."""
    acc = 0.0
    for d in range(x.shape[0]):
        acc += w[row, d] * x[d]
    return acc


@njit(nogil=True)
def learn(X, i, w, half_sq, h, ids, index_of, nbr, age, deg, state, fp, ip, winners, removed):
    """Learn ``X[i:]``; returns ``(next i, code)``. See the module docstring."""
    T, D = X.shape
    cap = w.shape[0]
    K = nbr.shape[1]
    n = state[S_N]
    next_id = state[S_NEXT_ID]
    steps = state[S_STEPS]
    novel_sq, firing, h0 = fp[F_NOVEL_SQ], fp[F_FIRING], fp[F_H0]
    h_frozen, forget_rate = fp[F_FROZEN], fp[F_FORGET_RATE]
    max_age, period = ip[I_MAX_AGE], ip[I_FORGET_PERIOD]
    code = DONE
    n_removed = 0
    event_row = -1
    while i < T:
        if n == cap:
            code = NEED_ROWS
            break
        if next_id == index_of.shape[0]:
            code = NEED_IDS
            break
        x = X[i]
        if n < 2:  # the first two inputs become the two start nodes, unwired
            steps += 1
            for d in range(D):
                w[n, d] = x[d]
            half_sq[n] = _half_sq(w, n)
            h[n] = h0
            ids[n] = next_id
            index_of[next_id] = n
            deg[n] = 0
            winners[i] = n
            event_row = n
            n += 1
            next_id += 1
            code = ADDED
        else:
            xx = 0.0
            for d in range(D):
                xx += x[d] * x[d]
            # best and second best by 0.5 ||w||^2 - w.x; ties go to the lower row
            best = np.inf
            second = np.inf
            s = -1
            t = -1
            for r in range(n):
                sc = half_sq[r] - _dot(w, r, x)
                if sc < best:
                    second = best
                    t = s
                    best = sc
                    s = r
                elif sc < second:
                    second = sc
                    t = r
            sid = ids[s]
            tid = ids[t]
            ps = _find(nbr, deg, s, tid)
            if ps < 0 and (deg[s] == K or deg[t] == K):
                code = NEED_DEGREE  # nothing of this step is changed yet
                break
            steps += 1
            if xx + 2.0 * best > novel_sq and h[s] < firing:
                # insert r halfway between the winner and x, wired to s and t; (s, t) goes
                if ps >= 0:
                    _drop(nbr, age, deg, s, ps)
                    _drop(nbr, age, deg, t, _find(nbr, deg, t, sid))
                r = n
                for d in range(D):
                    w[r, d] = (w[s, d] + x[d]) / 2.0
                half_sq[r] = _half_sq(w, r)
                h[r] = h0
                ids[r] = next_id
                index_of[next_id] = r
                deg[r] = 0
                _append(nbr, age, deg, r, sid, 0)
                _append(nbr, age, deg, r, tid, 0)
                _append(nbr, age, deg, s, next_id, 0)
                _append(nbr, age, deg, t, next_id, 0)
                n += 1
                next_id += 1
                winners[i] = r
                event_row = r
                code = ADDED
            else:
                # adapt: refresh (s, t), move and habituate s and its neighbours, age s's edges
                if ps < 0:
                    _append(nbr, age, deg, s, tid, 0)
                    _append(nbr, age, deg, t, sid, 0)
                else:
                    age[s, ps] = 0
                    age[t, _find(nbr, deg, t, sid)] = 0
                for k in range(-1, deg[s]):
                    if k < 0:
                        row, eps, ha, hb = s, fp[F_EPS_B], fp[F_HA_B], fp[F_HB_B]
                    else:
                        row, eps, ha, hb = (
                            index_of[nbr[s, k]],
                            fp[F_EPS_N],
                            fp[F_HA_N],
                            fp[F_HB_N],
                        )
                    hr = h[row]
                    if not hr < h_frozen:  # frozen nodes keep their weights bit for bit
                        rate = hr * eps
                        for d in range(D):
                            w[row, d] = w[row, d] + rate * (x[d] - w[row, d])
                        half_sq[row] = _half_sq(w, row)
                    h[row] = hr * ha + hb
                n_dead = 0
                for k in range(deg[s]):
                    a = age[s, k] + 1
                    age[s, k] = a
                    j = nbr[s, k]
                    rj = index_of[j]
                    age[rj, _find(nbr, deg, rj, sid)] = a
                    if a > max_age:
                        removed[n_dead] = j  # dead neighbours, in list order
                        n_dead += 1
                winner = s
                if n_dead:
                    for q in range(n_dead):
                        j = removed[q]
                        rj = index_of[j]
                        _drop(nbr, age, deg, s, _find(nbr, deg, s, j))
                        _drop(nbr, age, deg, rj, _find(nbr, deg, rj, sid))
                    # nodes left without an edge go, unless frozen (marom)
                    for q in range(n_dead):
                        rj = index_of[removed[q]]
                        if deg[rj] == 0 and not h[rj] < h_frozen:
                            removed[n_removed] = removed[q]
                            n_removed += 1
                    if n_removed:
                        for q in range(n_removed):
                            index_of[removed[q]] = -1
                        m = 0
                        for r in range(n):
                            if index_of[ids[r]] < 0:
                                continue
                            if m != r:
                                for d in range(D):
                                    w[m, d] = w[r, d]
                                half_sq[m] = half_sq[r]
                                h[m] = h[r]
                                ids[m] = ids[r]
                                for k in range(deg[r]):
                                    nbr[m, k] = nbr[r, k]
                                    age[m, k] = age[r, k]
                                deg[m] = deg[r]
                            index_of[ids[m]] = m
                            m += 1
                        n = m
                        code = REMOVED
                    winner = index_of[sid]
                winners[i] = winner
        if period > 0 and steps % period == 0:
            for r in range(n):
                h[r] = h[r] + forget_rate * (h0 - h[r])
        i += 1
        if code != DONE:
            break
    state[S_N] = n
    state[S_NEXT_ID] = next_id
    state[S_STEPS] = steps
    state[S_EVENT_ROW] = event_row
    state[S_REMOVED] = n_removed
    return i, code
