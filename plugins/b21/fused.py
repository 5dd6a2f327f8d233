"""A B21 recall episode in one compiled loop, bit for bit the Python loop's.

The scheduler's step loop (:meth:`mirrorsim.scheduler.Run._episode`) calls, per recall step, the
perception, the recaller, the rule inverse model and :meth:`~.world.B21World.step`, some 60 us of
Python a step against ~10 us of pymunk and sonar. For the paper's components (``minmax``
perception; the learned mirror system of a GWR network with ``single`` schemas, or the
``shuffled``, ``nearest``, ``snapshot`` and constant controls; the ``b21_rules`` inverse model;
the analytic sonar), and for the world's two baselines (``handcrafted``: ``follow_wall`` on the
robot's sonar; ``random``: the wanderer), this module runs the same step compiled, in the same
order and with the same IEEE operations:

* the perception: the episode's noise drawn at once (``standard_normal((T, dim))`` is the stream
  of T one-step draws), the scaling, the finite check (numpy's own BLAS ``ddot``:
  :mod:`mirrorsim.native`);
* the recaller: GWR recognition (numpy's ``dgemv``), the mirror system's winner bookkeeping, the
  ``nearest`` control's compiled exact search (:mod:`mirrorsim._nearest_kernel`) and memo;
* the rules (:mod:`.rules`): ``perceive`` of the current sonar and ``decide``; each target's
  side of it (:func:`~.rules.goal_of`: its state, wall, front range) is read before the episode
  by the same compiled ``perceive`` and the rules' own ``state_goal_numbers`` (its state's
  canonical goal under ``target=state``), every learnt stimulus at once for ``nearest``; the
  rules' memo of goals is left as the Python loop leaves it. ``math.hypot`` is CPython's own
  algorithm (not libm's ``hypot``), ported in :func:`py_hypot`; ``sum`` over a list is a
  left-to-right sum (CPython 3.11);
* the world's step: interrupts, obstacle avoidance, the motion table, ``Arena.drive``, pymunk's
  ``cpSpaceStep`` on the same space (chipmunk's C functions called by address, as the pymunk
  properties call them), the analytic sonar, the sonar noise (the world generator's only draw in
  a recall step: drawn for the episode at once, ``normal(0, s, (T, n))``), the energy, the trace.

What it cannot do it hands back to Python and resumes: the wanderer's draws (``rng.integers`` is
not batch-equivalent: :class:`~.wander.Wanderer` itself runs, in Python, whenever it must draw)
and the ``nearest`` search's index (built when a remembered search first fails to answer). A
call runs at most :data:`SLICE` steps, so a Ctrl-C is taken within ~0.1 s. Anything else
(another perception, schema, inverse model or sonar model, observer step hooks, frames kept for
a video, a baseline other than those two, a platform whose C calling convention for chipmunk's
``cpVect`` is not checked here, a Python whose ``hypot``, ``sum`` or ``%`` or a numpy whose
``cos``/``sin`` are not the ones ported) keeps the Python loop: :func:`recall_episode` answers
None.
"""

from __future__ import annotations

import functools
import math
import platform
import sys
from typing import Any

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from mirrorsim import _recall_kernel, native
from mirrorsim._recall_kernel import (
    memo_arrays,
    note_step,
    recognise,
    remembered_or_nearest,
    search_arrays,
)
from mirrorsim.compiled import njit
from mirrorsim.errors import StimulusError
from mirrorsim.world import Observation

from . import rules as _rules
from .actions import FORWARD, LEFT, RIGHT
from .rules import S_AHEAD, S_LEFT, S_NONE, S_RIGHT, state_goal_numbers

#: the files of the compiled functions the loop inlines: a change in any compiles it afresh
DEPENDS = (_recall_kernel.__file__, *_recall_kernel.DEPENDS)

# Why the loop returned.
DONE, NONFINITE, NEED_WANDER, NEED_INDEX = range(4)
#: Steps a call of the loop runs at most (~0.1 s): a signal (Ctrl-C) is handled between calls.
SLICE = 5000
# fl[]: episode state, read and written
F_T, F_WT, F_AVOIDING, F_AVOID_DIR, F_INT_TURN, F_INT_FORWARD, F_INT_DIR = range(7)
F_COMMAND, F_W_ACTION, F_W_LEFT, F_WANDERED, F_LAST_WINNER, F_RUN_LENGTH = range(7, 13)
F_NEAR_LAST, F_SEARCHED, F_HAND_SIDE, F_WINNER = range(13, 17)
# opt[]: fixed for the episode
O_MODE, O_NOISY, O_SONAR_NOISY, O_MEMO_STEPS, O_RECORD, O_INDEXED = range(6)
O_INTERRUPT_EVERY, O_TURN_STEPS, O_FORWARD_STEPS, O_FIT_OFFSET, O_READS_STATE = range(6, 11)
# opt[O_MODE]: what turns a perception into a target, or the baseline that drives the robot
NETWORK, TABLE, NEAREST, HANDCRAFTED, RANDOM = range(5)
# par[]: the world's and the rules' numbers
P_DT, P_SPIN, P_RELEASE, P_AVOID, P_SIZE, P_RADIUS, P_MAX_RANGE, P_LIMIT = range(8)
P_BAND_MIN, P_BAND_MAX, P_MAX_ANGLE, P_AHEAD, P_WALL_RANGE, P_NEAR, P_FAR = range(8, 15)
P_PAR, P_GAIN, P_LIM, P_TOL, P_AHEAD_TOL, P_HOLD = range(15, 21)
P_NOVEL_SQ, P_SD, P_FORWARD_SPEED = range(21, 24)
# the hand-crafted follower's WallFollowParams
P_H_TARGET, P_H_FRONT, P_H_LOST, P_H_GAIN, P_H_MAX, P_H_TOL = range(24, 30)
# (a perceptual state's side: rules.S_LEFT, S_RIGHT, S_AHEAD, S_NONE)
#: the trace's keys, in the order ``B21World.trace`` gives them (then ``winner``)
KEYS = ("x", "y", "heading", "energy", "avoidance", "avoidance_onset", "interrupt",
        "interrupt_onset", "command", "in_sight", "human_x", "human_y")  # fmt: skip

_I64 = ir.IntType(64)
_F64 = ir.DoubleType()


# -- chipmunk, by address ------------------------------------------------------------------------
@intrinsic
def _call_vect(typingctx, fn, p):
    """``cpVect fn(void *p)`` (``cpBodyGetPosition``): a struct of two doubles, returned in two
    registers (x86-64 SysV, AArch64: LLVM's ``{double, double}``)."""
    sig = types.UniTuple(types.float64, 2)(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.LiteralStructType([_F64, _F64]), [_I64])
        out = builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1]])
        parts = [builder.extract_value(out, 0), builder.extract_value(out, 1)]
        return context.make_tuple(builder, signature.return_type, parts)

    return sig, codegen


@intrinsic
def _call_d(typingctx, fn, p):
    """``double fn(void *p)`` (``cpBodyGetAngle``)."""
    sig = types.float64(types.int64, types.int64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(_F64, [_I64])
        return builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1]])

    return sig, codegen


@intrinsic
def _call_pd(typingctx, fn, p, a):
    """``void fn(void *p, double a)`` (``cpBodySetAngularVelocity``, ``cpSpaceStep``)."""
    sig = types.void(types.int64, types.int64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _F64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), [args[1], args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _call_pv(typingctx, fn, p, a, b):
    """``void fn(void *p, cpVect v)`` (``cpBodySetVelocity``): the struct passed by value as its
    two doubles (x86-64 SysV, AArch64)."""
    sig = types.void(types.int64, types.int64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.VoidType(), [_I64, _F64, _F64])
        builder.call(builder.inttoptr(args[0], fnty.as_pointer()), list(args[1:]))
        return context.get_dummy_value()

    return sig, codegen


def _address(cdata) -> int:
    from pymunk._chipmunk import ffi

    return int(ffi.cast("uintptr_t", cdata))


@functools.cache
def _chipmunk() -> np.ndarray | None:
    """The addresses of ``cpBodyGetPosition``, ``cpBodyGetAngle``, ``cpBodySetVelocity``,
    ``cpBodySetAngularVelocity`` and ``cpSpaceStep``, checked against pymunk's own properties on
    a scratch space; None where the platform's calling convention is not one checked here."""
    if sys.platform not in ("linux", "darwin"):
        return None
    if platform.machine().lower() not in ("x86_64", "amd64", "arm64", "aarch64"):
        return None
    try:
        import pymunk
        from pymunk._chipmunk import ffi, lib

        names = ("cpBodyGetPosition", "cpBodyGetAngle", "cpBodySetVelocity",
                 "cpBodySetAngularVelocity", "cpSpaceStep")  # fmt: skip
        fns = np.array([_address(ffi.addressof(lib, n)) for n in names], dtype=np.int64)
    except (ImportError, AttributeError):
        return None
    space = pymunk.Space()
    body = pymunk.Body(1.0, math.inf)
    space.add(body, pymunk.Circle(body, 0.5))
    body.position, body.angle = (1.25, -3.5), 0.75
    ptrs = np.array([_address(body._body), _address(space._space)], dtype=np.int64)
    got = _chipmunk_check(fns, ptrs, 0.125, -2.5, 0.375, 0.5)
    b = pymunk.Body(1.0, math.inf)
    s = pymunk.Space()
    s.add(b, pymunk.Circle(b, 0.5))
    b.position, b.angle = (1.25, -3.5), 0.75
    before = (*b.position, b.angle)
    b.velocity, b.angular_velocity = (0.125, -2.5), 0.375
    s.step(0.5)
    want = (*before, b.position.x, b.position.y, b.angle)
    return fns if tuple(got) == want and body.velocity == b.velocity else None


@njit()
def _chipmunk_check(fns, ptrs, vx, vy, w, dt):  # pragma: no cover - compiled
    x0, y0 = _call_vect(fns[0], ptrs[0])
    a0 = _call_d(fns[1], ptrs[0])
    _call_pv(fns[2], ptrs[0], vx, vy)
    _call_pd(fns[3], ptrs[0], w)
    _call_pd(fns[4], ptrs[1], dt)
    x1, y1 = _call_vect(fns[0], ptrs[0])
    return x0, y0, a0, x1, y1, _call_d(fns[1], ptrs[0])


# -- CPython's arithmetic ------------------------------------------------------------------------
@njit()
def py_hypot(a, b):  # pragma: no cover - compiled
    """``math.hypot(a, b)`` of CPython 3.11 (``Modules/mathmodule.c`` ``vector_norm``, n = 2): a
    Veltkamp split, three compensated sums and one differential correction (libm's ``hypot``
    rounds otherwise)."""
    a, b = abs(a), abs(b)
    found_nan = a != a or b != b
    mx = 0.0
    if a > mx:
        mx = a
    if b > mx:
        mx = b
    if math.isinf(mx):
        return mx
    if found_nan:
        return math.nan
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    csum, frac1, frac2, frac3 = 1.0, 0.0, 0.0, 0.0
    if max_e >= -1023:
        scale = math.ldexp(1.0, -max_e)
        for v in (a, b):
            x = v * scale
            t = x * 134217729.0
            hi = t - (t - x)
            lo = x - hi
            x = hi * hi
            old = csum
            csum += x
            frac1 += (old - csum) + x
            x = 2.0 * hi * lo
            old = csum
            csum += x
            frac2 += (old - csum) + x
            frac3 += lo * lo
        h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
        t = h * 134217729.0
        hi = t - (t - h)
        lo = h - hi
        x = -hi * hi
        old = csum
        csum += x
        frac1 += (old - csum) + x
        x = -2.0 * hi * lo
        old = csum
        csum += x
        frac2 += (old - csum) + x
        x = -lo * lo
        old = csum
        csum += x
        frac3 += (old - csum) + x
        x = csum - 1.0 + (frac1 + frac2 + frac3)
        return (h + x / (2.0 * h)) / scale
    for v in (a, b):  # a subnormal largest: divided by it instead
        x = v / mx
        x = x * x
        old = csum
        csum += x
        frac1 += (old - csum) + x
    return mx * math.sqrt(csum - 1.0 + frac1)


@njit()
def py_mod(a, b):  # pragma: no cover - compiled
    """Python's float ``a % b``: numba's ``%`` follows ``float_rem`` (``fmod``, then the sign of
    ``b``); :func:`_same_arithmetic` checks it."""
    return a % b


@functools.cache
def _same_arithmetic() -> bool:
    """Whether this interpreter's ``math.hypot``, ``sum``, ``%`` and numpy's ``cos``/``sin`` are
    the ones the compiled loop reproduces (random values and the sonar's own bearings)."""
    if sum([1e100, 1.0, -1e100]) != 0.0:  # a compensated sum (CPython 3.12+): not ported
        return False
    rng = np.random.default_rng(2002)
    values = np.concatenate(
        [rng.standard_normal(2000) * 10.0 ** rng.integers(-12, 4, 2000), [0.0, -0.0, 1e-310]]
    )
    pairs = rng.permutation(values), values
    for a, b in zip(*pairs, strict=True):
        if py_hypot(a, b) != math.hypot(a, b):
            return False
        if b != 0.0 and py_mod(a, abs(b)) != a % abs(b):
            return False
    angles = rng.uniform(-math.pi, math.pi, (64, 1)) + 2 * np.pi * np.arange(20) / 20
    flat = angles.ravel()
    mine = _cos_sin(flat)
    return np.array_equal(mine[0], np.cos(flat)) and np.array_equal(mine[1], np.sin(flat))


@njit()
def _cos_sin(a):  # pragma: no cover - compiled
    c, s = np.empty_like(a), np.empty_like(a)
    for i in range(a.shape[0]):
        c[i], s[i] = math.cos(a[i]), math.sin(a[i])
    return c, s


# -- the rules -----------------------------------------------------------------------------------
@njit()
def _min_of(r, idx):  # pragma: no cover - compiled
    """``min(ranges[i] for i in idx)``: the first of the smallest."""
    m = r[idx[0]]
    for k in range(1, idx.shape[0]):
        v = r[idx[k]]
        if v < m:
            m = v
    return m


@njit()
def _side_wall(r, half, side, geo, opt, par):  # pragma: no cover - compiled
    """``features.side_wall``: (found, distance, convergence)."""
    cos, sin = geo[0], geo[1]
    limit, radius = par[P_LIMIT], par[P_RADIUS]
    j = half[0]
    for k in range(1, half.shape[0]):
        if r[half[k]] < r[j]:
            j = half[k]
    rj = r[j]
    if rj >= limit:
        return False, 0.0, 0.0
    n = r.shape[0]
    pjx, pjy = (radius + rj) * cos[j], (radius + rj) * sin[j]
    found = False
    fx, fy = 0.0, 0.0
    offset = opt[O_FIT_OFFSET]
    for attempt in range(2):
        if attempt == 0:
            k = offset
        else:
            if offset == 1:
                break
            k = 1
        a, b = (j - k) % n, (j + k) % n
        ra, rb = r[a], r[b]
        if ra >= limit or rb >= limit:
            continue
        ax, ay = (radius + ra) * cos[a], (radius + ra) * sin[a]
        bx, by = (radius + rb) * cos[b], (radius + rb) * sin[b]
        ux, uy = bx - ax, by - ay
        length = py_hypot(ux, uy)
        if length < 1e-9:
            continue
        ux, uy = ux / length, uy / length
        if abs((pjx - ax) * uy - (pjy - ay) * ux) > 0.1:
            continue
        t = -(ax * ux + ay * uy)
        fx, fy = ax + t * ux, ay + t * uy
        found = True
        break
    if not found:
        fx, fy = pjx, pjy
    gamma = math.atan2(fy, fx)
    if gamma * side <= 0:
        fx, fy = pjx, pjy
        gamma = math.atan2(pjy, pjx)
    distance = py_hypot(fx, fy) - radius
    return True, distance, math.pi / 2 - side * gamma


@njit()
def _perceive(r, idx, geo, opt, par):  # pragma: no cover - compiled
    """``rules.perceive``: (side, dist, orient, the wall's distance, its convergence)."""
    if _min_of(r, idx[0]) < par[P_AHEAD]:
        return S_AHEAD, -1, -1, 0.0, 0.0
    best = -1
    bd, bc = 0.0, 0.0
    for which in range(2):
        side = 1 if which == 0 else -1
        ok, d, c = _side_wall(r, idx[1 + which], side, geo, opt, par)
        if ok and d < par[P_WALL_RANGE]:
            if best < 0 or d < bd:
                best, bd, bc = which, d, c
    if best < 0:
        return S_NONE, -1, -1, 0.0, 0.0
    dist = 0 if bd < par[P_NEAR] else (2 if bd > par[P_FAR] else 1)
    p = par[P_PAR]
    orient = 2 if bc > p else (0 if bc < -p else 1)
    return (S_LEFT if best == 0 else S_RIGHT), dist, orient, bd, bc


@njit()
def _toward(s):  # pragma: no cover - compiled
    return LEFT if s > 0 else RIGHT


@njit()
def _away(s):  # pragma: no cover - compiled
    return RIGHT if s > 0 else LEFT


@njit()
def _open_side(r, idx):  # pragma: no cover - compiled
    """``rules._open_side``: CPython 3.11's ``sum`` over a list, left to right from 0."""
    left, right = 0.0, 0.0
    for k in range(idx[1].shape[0]):
        left += r[idx[1][k]]
    for k in range(idx[2].shape[0]):
        right += r[idx[2][k]]
    return 1 if left >= right else -1


@njit()
def _decide(r, idx, geo, opt, par, goals, g):  # pragma: no cover - compiled
    """``RuleInverseModel.command`` toward goal ``g``: ``perceive`` of the sonar, ``decide``."""
    side, _, orient, d, c = _perceive(r, idx, geo, opt, par)
    g_side = goals[0][g, 0]
    g_d, g_c, g_front = goals[1][g, 0], goals[1][g, 1], goals[1][g, 2]
    limit, tol = par[P_LIM], par[P_TOL]
    if side == S_AHEAD:
        if g_side == S_LEFT:
            return RIGHT
        if g_side == S_RIGHT:
            return LEFT
        if g_side == S_AHEAD and goals[0][g, 1]:
            if _min_of(r, idx[0]) > g_front + par[P_AHEAD_TOL]:
                return FORWARD
        return _toward(_open_side(r, idx))
    if side == S_NONE:
        return FORWARD
    s = 1 if side == S_LEFT else -1
    if g_side == S_NONE:
        return _away(s) if c > tol - limit else FORWARD
    if g_side == S_AHEAD:
        return FORWARD if orient == 2 else _toward(s)
    if g_side != side:
        t = 1 if g_side == S_LEFT else -1
        turn = s * (math.pi / 2 - c) - t * (math.pi / 2 - g_c)
        turn = math.atan2(math.sin(turn), math.cos(turn))
        if abs(abs(turn) - math.pi) < 1e-9:
            return _away(s)
        return LEFT if turn > 0 else RIGHT
    want = par[P_GAIN] * (d - g_d)
    want = want if want < limit else limit  # Python's min(limit, want)
    want = want if want > -limit else -limit  # Python's max(-limit, want)
    if c < want - tol:
        return _toward(s)
    if c > want + tol:
        return _away(s)
    return FORWARD


@njit(depends=(_rules.__file__,))
def _goals_of(targets, idx, geo, opt, par, sides, numbers):  # pragma: no cover - compiled
    """``rules.goal_of`` of every row of ``targets``: its side and whether it has a front range
    into ``sides``, its goal's wall distance and convergence and its front range into
    ``numbers`` (NaN where None): ``rules.state_goal_numbers`` of what ``perceive`` reads, the
    rules' reading of a target (``opt[O_READS_STATE]``: ``target=state``)."""
    reads_state = opt[O_READS_STATE] != 0
    for g in range(targets.shape[0]):
        row = targets[g]
        side, _, _, d, c = _perceive(row, idx, geo, opt, par)
        wall = side == S_LEFT or side == S_RIGHT
        d = d if wall else math.nan
        c = c if wall else math.nan
        front = _min_of(row, idx[0]) if side == S_AHEAD else math.nan
        d, c, front = state_goal_numbers(side, d, c, front, par[P_HOLD], reads_state)
        sides[g, 0], sides[g, 1] = side, side == S_AHEAD
        numbers[g, 0], numbers[g, 1], numbers[g, 2] = d, c, front


@njit()
def _seen(r, idx, side, geo, opt, par):  # pragma: no cover - compiled
    """``HandcraftedFollower._seen``: the side wall's distance, or inf (none, or lost)."""
    ok, d, _ = _side_wall(r, idx[1] if side > 0 else idx[2], side, geo, opt, par)
    return d if ok and not d > par[P_H_LOST] else math.inf


@njit()
def _follow(r, idx, fl, geo, opt, par):  # pragma: no cover - compiled
    """``HandcraftedFollower.__call__`` (``fl[F_HAND_SIDE]``: its side, 0 for None), then
    ``wallfollow.follow_wall``."""
    side = fl[F_HAND_SIDE]
    if side == 0 or _seen(r, idx, side, geo, opt, par) == math.inf:
        left, right = _seen(r, idx, 1, geo, opt, par), _seen(r, idx, -1, geo, opt, par)
        if (right if right < left else left) < math.inf:
            side = 1 if left <= right else -1
            fl[F_HAND_SIDE] = side
    if side == 0:
        if _min_of(r, idx[0]) < par[P_H_FRONT]:
            side = -1 if _open_side(r, idx) > 0 else 1  # turn toward the open side
            fl[F_HAND_SIDE] = side
            return _away(side)
        return FORWARD
    if _min_of(r, idx[0]) < par[P_H_FRONT]:
        return _away(side)
    ok, d, c = _side_wall(r, idx[1] if side > 0 else idx[2], side, geo, opt, par)
    if not ok or d > par[P_H_LOST]:
        return FORWARD
    limit, tol = par[P_H_MAX], par[P_H_TOL]
    want = par[P_H_GAIN] * (d - par[P_H_TARGET])
    want = want if want < limit else limit  # max(-limit, min(limit, want))
    want = want if want > -limit else -limit
    if c < want - tol:
        return _toward(side)
    if c > want + tol:
        return _away(side)
    return FORWARD


# -- the recallers -------------------------------------------------------------------------------
# -- the world -----------------------------------------------------------------------------------
@njit()
def _sense(fns, ptrs, geo, par, opt, r, pose, noise_row):  # pragma: no cover - compiled
    """``B21World._sense`` (recall, the human absent): the pose, the analytic sonar plus noise
    into ``r``; the step's energy."""
    x, y = _call_vect(fns[0], ptrs[0])
    a = _call_d(fns[1], ptrs[0])
    heading = math.atan2(math.sin(a), math.cos(a))
    pose[0], pose[1], pose[2] = x, y, heading
    bearings = geo[2]
    size, radius, top = par[P_SIZE], par[P_RADIUS], par[P_MAX_RANGE]
    for i in range(r.shape[0]):  # SonarArray.analytic: np.where, np.minimum, np.clip
        angle = heading + bearings[i]
        c, s = math.cos(angle), math.sin(angle)
        tx = (size - x) / c if c > 0 else (-x / c if c < 0 else math.inf)
        ty = (size - y) / s if s > 0 else (-y / s if s < 0 else math.inf)
        v = (tx if tx <= ty else ty) - radius
        v = min(max(v, 0.0), top)
        if opt[O_SONAR_NOISY]:  # SonarArray.add_noise
            v = min(max(v + noise_row[i], 0.0), top)
        r[i] = v
    # energy.step_energy
    h = py_mod(heading, math.pi)
    off_h = h if not (math.pi - h < h) else math.pi - h
    off_v = abs(h - math.pi / 2)
    lo, hi, most = par[P_BAND_MIN], par[P_BAND_MAX], par[P_MAX_ANGLE]
    for w in range(4):
        if w == 0:
            d, off = y - radius, off_h
        elif w == 1:
            d, off = size - y - radius, off_h
        elif w == 2:
            d, off = x - radius, off_v
        else:
            d, off = size - x - radius, off_v
        if lo <= d <= hi and off <= most:
            return 1.0
    return 0.0


@njit(depends=DEPENDS)
def _imitate(blas, fl, opt, par, idx, geo, r, percept, net, goals, x, near, memo, found,
             decided, scores):  # fmt: skip
    """The imitator's step ``fl[F_T]``: the perception of the sonar ``r`` into ``x``, the
    recaller (its winner into ``fl[F_WINNER]``), the rules or the wanderer: the command; -1
    where the wanderer must draw, -2 where the search needs its index, -3 for a NaN or inf in
    the sonar (then nothing of the step is changed)."""
    lo, span, noise, _ = percept
    weights, half_sq, coupling, rows = net
    dim = r.shape[0]
    t = fl[F_T]
    # the imitator: perception (the minmax plug-in's check, scaling and noise)
    if not math.isfinite(native.dot(blas, r, r)):
        for j in range(dim):
            if not math.isfinite(r[j]):
                return -3
    for j in range(dim):
        v = (r[j] - lo[j]) / span[j]
        if opt[O_NOISY]:
            v = v + noise[t, j] * par[P_SD]
        x[j] = v
    # the recaller: its winner and the target's row (nothing kept until the command is made)
    searched, i, d2 = False, -1, 0.0
    if opt[O_MODE] == TABLE:  # a control's target of this step
        winner = -1
        k = rows[t]
    elif opt[O_MODE] == NEAREST:
        i, d2, searched = remembered_or_nearest(
            blas,
            x,
            fl[F_T],
            opt[O_MEMO_STEPS],
            opt[O_INDEXED],
            fl[F_NEAR_LAST],
            near,
            memo,
        )
        if i == -2:
            return -2
        winner = i if d2 <= par[P_NOVEL_SQ] else -1
        k = winner
    else:  # GrowWhenRequired.recognise
        winner = recognise(blas, weights, half_sq, par[P_NOVEL_SQ], x, scores)
        k = coupling[winner] if winner >= 0 else -1
    # the inverse model: the rules toward the target, or wandering
    if k < 0:
        if fl[F_WANDERED]:  # Python's Wanderer drew this step's move
            fl[F_WANDERED] = 0
        elif fl[F_W_LEFT] <= 0:
            return -1
        else:
            fl[F_W_LEFT] -= 1
        command = fl[F_W_ACTION]
    else:
        command = _decide(r, idx, geo, opt, par, goals, k)
    # the recaller's bookkeeping
    if opt[O_MODE] == NEAREST:
        if searched:
            fl[F_SEARCHED] += 1
        note_step(decided, found, opt[O_RECORD], t, x, i, d2, winner >= 0)
        fl[F_NEAR_LAST] = i
    elif opt[O_MODE] == NETWORK:  # MirrorSystem.recall's
        if winner < 0:
            fl[F_LAST_WINNER], fl[F_RUN_LENGTH] = -1, 0
        elif winner == fl[F_LAST_WINNER]:
            fl[F_RUN_LENGTH] += 1
        else:
            fl[F_LAST_WINNER], fl[F_RUN_LENGTH] = winner, 0
    fl[F_WINNER] = winner
    return command


@njit(depends=DEPENDS)
def _steps(fns, ptrs, blas, stop, fl, opt, par, idx, geo, motion, r, prev, percept, net,
           goals, trace, x, near, memo, found, decided):  # fmt: skip
    """Run the recall steps from ``fl[F_T]`` to ``stop``; return (why, the step) where it
    stopped. ``prev``: the observation's ranges and pose before the last step (the run's last
    observation); ``decided``: the nearest control's largest squared distance accepted and
    smallest rejected so far (``NearestRecall.decided``)."""
    w_noise = percept[3]
    values, winners = trace
    pose, scores = prev[2], prev[3]
    dim = r.shape[0]
    left, right, avoid_front, front_left, front_right = idx[1], idx[2], idx[3], idx[4], idx[5]
    spin = par[P_SPIN]
    while fl[F_T] < stop:
        t = fl[F_T]
        winner = -1
        if opt[O_MODE] == HANDCRAFTED:  # a baseline drives: no perception, no recaller
            command = _follow(r, idx, fl, geo, opt, par)
        elif opt[O_MODE] == RANDOM:
            if fl[F_WANDERED]:  # Python's Wanderer drew this step's move
                fl[F_WANDERED] = 0
            elif fl[F_W_LEFT] <= 0:
                return NEED_WANDER, t
            else:
                fl[F_W_LEFT] -= 1
            command = fl[F_W_ACTION]
        else:
            command = _imitate(blas, fl, opt, par, idx, geo, r, percept, net, goals, x, near,
                               memo, found, decided, scores)  # fmt: skip
            if command < 0:  # (nothing of the step is changed yet: it starts again)
                return (NEED_WANDER, NEED_INDEX, NONFINITE)[-1 - command], t
            winner = fl[F_WINNER]
        winners[t] = winner
        # B21World.step: the interrupt, the avoidance, the command
        fl[F_COMMAND] = command
        avoid_onset = interrupt_onset = False
        speed, turn = motion[command, 0], motion[command, 1]
        override = False
        if fl[F_WT] > 0 and fl[F_WT] % opt[O_INTERRUPT_EVERY] == 0:
            interrupt_onset = True
            fl[F_INT_DIR] = -1 if _min_of(r, left) <= _min_of(r, right) else 1
            fl[F_INT_TURN] = opt[O_TURN_STEPS]
            fl[F_INT_FORWARD] = opt[O_FORWARD_STEPS]
        interrupting = fl[F_INT_TURN] > 0 or fl[F_INT_FORWARD] > 0
        if interrupting:
            fl[F_AVOIDING] = 0
            override = True
            if fl[F_INT_TURN] > 0:
                fl[F_INT_TURN] -= 1
                speed, turn = 0.0, fl[F_INT_DIR] * spin
            else:
                fl[F_INT_FORWARD] -= 1
                if _min_of(r, avoid_front) > par[P_RELEASE]:
                    speed, turn = par[P_FORWARD_SPEED], 0.0
                else:
                    speed, turn = 0.0, fl[F_INT_DIR] * spin
        else:
            ahead = _min_of(r, avoid_front)
            if fl[F_AVOIDING] and ahead > par[P_RELEASE]:
                fl[F_AVOIDING] = 0
            if not fl[F_AVOIDING] and ahead < par[P_AVOID]:
                fl[F_AVOIDING] = 1
                avoid_onset = True
                room_left = _min_of(r, front_left)
                room_right = _min_of(r, front_right)
                fl[F_AVOID_DIR] = 1 if room_left >= room_right else -1
            if fl[F_AVOIDING]:
                override = True
                speed, turn = 0.0, fl[F_AVOID_DIR] * spin
        if not override:
            speed, turn = motion[command, 0], motion[command, 1]
        # Arena.drive, then pymunk's space.step
        a = _call_d(fns[1], ptrs[0])
        _call_pv(fns[2], ptrs[0], speed * math.cos(a), speed * math.sin(a))
        _call_pd(fns[3], ptrs[0], turn)
        _call_pd(fns[4], ptrs[1], par[P_DT])
        fl[F_WT] += 1
        # the observation before this step's sensing: the run's last one, if this step is last
        for j in range(dim):
            prev[0][j] = r[j]
        for j in range(3):
            prev[1][j] = pose[j]
        energy = _sense(fns, ptrs, geo, par, opt, r, pose, w_noise[t])
        # B21World.trace
        row = values[t]
        row[0], row[1], row[2], row[3] = pose[0], pose[1], pose[2], energy
        row[4] = 1.0 if fl[F_AVOIDING] else 0.0
        row[5] = 1.0 if avoid_onset else 0.0
        row[6] = 1.0 if interrupting else 0.0
        row[7] = 1.0 if interrupt_onset else 0.0
        row[8] = float(command)
        row[9] = 0.0
        row[10], row[11] = math.nan, math.nan
        fl[F_T] = t + 1
    return DONE, stop


# -- the episode ---------------------------------------------------------------------------------
def recall_episode(world, run, learner, steps: int, selfrec, keep=None) -> dict | None:
    """The trace of a recall episode of ``steps`` steps, just begun (``Run.begin_episode``), run
    compiled; None where its components are not the ones this loop reproduces (the caller then
    steps it in Python).

    Args:
        world: the :class:`~.world.B21World`.
        run: the :class:`~mirrorsim.scheduler.Run`.
        learner: the run's imitator, recalling, or a baseline's agent driving the robot.
        steps: the episode's steps.
        selfrec: the episode's self-recognition (the B21 has no self-view: None), or None.
        keep: the episode's frame keeper, or None (frames keep the Python loop).
    """
    plan = _plan(world, learner, steps, selfrec, keep)
    if plan is None:
        return None
    c = world.config
    arena, sonar = world.arena, world.sonar
    dim = sonar.count
    # the episode's random draws, made at once where the Python loop makes one a step
    sd = plan.sd
    noise = learner.rng.standard_normal((steps, dim)) if sd > 0 else np.zeros((1, 1))
    sonar_noisy = c.sonar_noise > 0
    w_noise = world.rng.normal(0.0, c.sonar_noise, (steps, dim)) if sonar_noisy else None
    if w_noise is None:
        w_noise = np.zeros((steps, 1))
    near = plan.nearest
    mirror = run.mirror
    wander = plan.wanderer
    fl = np.array(
        [0, world.t, world._avoiding, world._avoid_dir, world._int_turn, world._int_forward,
         world._int_dir, -1, wander.action, wander.left, 0, mirror._last_winner,
         mirror._run_length, -1 if near is None else near.last, 0, plan.side(), -1],
        dtype=np.int64,
    )  # fmt: skip
    memo, found, memo_steps = memo_arrays(near, steps, dim)
    par, idx, geo = _geometry(world, plan.rules, plan.follower)
    par[P_NOVEL_SQ], par[P_SD] = plan.novel_sq, sd
    opt = np.array(
        [plan.mode, sd > 0, sonar_noisy, memo_steps, near is not None and not near.memo,
         near is not None and near._index is not None, c.recall.interrupt_every,
         c.interrupt_turn_steps, c.interrupt_forward_steps, sonar.fit_offset,
         _reads_state(plan.rules)],
        dtype=np.int64,
    )  # fmt: skip
    assert len(opt) == O_READS_STATE + 1
    motion = np.array([world._robot_motion[k] for k in (FORWARD, LEFT, RIGHT)], dtype=float)
    goals = (np.zeros((len(plan.matrix), 2), dtype=np.int64), np.zeros((len(plan.matrix), 3)))
    _goals_of(plan.matrix, idx, geo, opt, par, *goals)
    r = np.array(world._ranges_list, dtype=float)
    pose = np.array(world._pose, dtype=float)
    prev = (np.empty(dim), np.empty(3), pose, np.empty(max(len(plan.net[0]), 1)))
    values = np.empty((steps, len(KEYS)))
    winners = np.empty(steps, dtype=np.int64)
    x = np.empty(dim)
    ptrs = np.array([_address(arena.robot._body), _address(arena.space._space)], dtype=np.int64)
    args = [
        fl,
        opt,
        par,
        idx,
        geo,
        motion,
        r,
        prev,
        (*plan.scaling, noise, w_noise),
        plan.net,
        goals,
        (values, winners),
        x,
        search_arrays(near, dim),
        memo,
        found,
        np.array(near.decided if near is not None else (-math.inf, math.inf)),
    ]
    search_arg = 13  # _search's arrays, replaced once the index is built
    while True:
        # at most SLICE steps a call: Python takes a Ctrl-C only between calls
        stop = min(steps, int(fl[F_T]) + SLICE)
        why, t = _steps(plan.fns, ptrs, plan.blas, stop, *args)
        if why == DONE:
            if stop < steps:
                continue
            break
        if why == NONFINITE:
            raise StimulusError("stimulus holds NaN or inf")
        if why == NEED_WANDER:  # the wanderer draws its next move, in Python (its generator)
            wander.action, wander.left = int(fl[F_W_ACTION]), int(fl[F_W_LEFT])  # (0: it draws)
            fl[F_W_ACTION] = wander(plan.wander_rng)
            fl[F_W_LEFT], fl[F_WANDERED] = wander.left, 1
            continue
        if why == NEED_INDEX:  # a perception the remembered search does not answer
            near.index  # noqa: B018 - built on first use, as the Python loop builds it
            opt[O_INDEXED] = 1
            args[search_arg] = search_arrays(near, dim)
            continue
        raise AssertionError(why)  # pragma: no cover
    _leave(world, run, learner, steps, plan, fl, (r, pose, prev, x), (values, winners), found,
           args[-1])  # fmt: skip
    out: dict[str, Any] = {key: values[:, j] for j, key in enumerate(KEYS)}
    out["winner"] = winners
    return {key: np.ascontiguousarray(value) for key, value in out.items()}


def _geometry(world, rules, follower=None) -> tuple[np.ndarray, tuple, tuple]:
    """The world's, the rules' (None: the defaults) and the hand-crafted follower's (None: its
    world's) numbers (``par``; the threshold and the noise left 0), the sonar's index lists
    (``idx``) and its cosines, sines and bearings (``geo``)."""
    from .config import RulesConfig

    c, sonar = world.config, world.sonar
    rules = RulesConfig() if rules is None else rules
    h = (follower or world._baselines["handcrafted"]).params
    hand = (h.target, h.front_turn, h.lost, h.gain, h.max_approach, h.tolerance)
    par = np.array(
        [c.dt, world._spin, c.avoid_release, c.avoid_distance, c.arena_size, sonar.radius,
         sonar.max_range, sonar.max_range * 0.999, *world._energy_args[2:], rules.ahead,
         rules.wall_range, rules.near, rules.far, math.radians(rules.parallel_deg),
         math.radians(rules.approach_gain_deg), math.radians(rules.max_approach_deg),
         math.radians(rules.tolerance_deg), rules.ahead_tolerance, rules.hold_distance, 0.0, 0.0,
         c.forward_speed, *hand],
        dtype=float,
    )  # fmt: skip
    assert len(par) == P_H_TOL + 1 and par[P_HOLD] == rules.hold_distance
    ix = lambda a: np.asarray(a, dtype=np.int64)  # noqa: E731
    idx = (ix(sonar.front), ix(sonar.left), ix(sonar.right), ix(sonar.avoid_front),
           ix(sonar.front_left), ix(sonar.front_right))  # fmt: skip
    geo = (np.array(sonar.cos_list), np.array(sonar.sin_list), np.asarray(sonar.bearings, float))
    return par, idx, geo


def _reads_state(rules) -> bool:
    """``opt[O_READS_STATE]``: whether the rules (None: the defaults) read a target's state."""
    from .config import RulesConfig

    return (RulesConfig() if rules is None else rules).target == "state"


@njit()
def _decide_all(currents, rows, idx, geo, opt, par, goals, out):  # pragma: no cover - compiled
    for t in range(currents.shape[0]):
        out[t] = _decide(currents[t], idx, geo, opt, par, goals, rows[t])


def rule_commands(world, inverse_model, currents: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The compiled rules' command for each row of ``currents`` (the sonar) toward the same row
    of ``targets`` (world units): what ``inverse_model.command(target, observation)`` answers
    (the tests compare them)."""
    par, idx, geo = _geometry(world, inverse_model.config)
    opt = np.zeros(O_READS_STATE + 1, dtype=np.int64)
    opt[O_FIT_OFFSET] = world.sonar.fit_offset
    opt[O_READS_STATE] = _reads_state(inverse_model.config)
    targets = np.ascontiguousarray(targets, dtype=float)
    goals = (np.zeros((len(targets), 2), dtype=np.int64), np.zeros((len(targets), 3)))
    _goals_of(targets, idx, geo, opt, par, *goals)
    out = np.empty(len(targets), dtype=np.int64)
    rows = np.arange(len(targets), dtype=np.int64)
    _decide_all(np.ascontiguousarray(currents, dtype=float), rows, idx, geo, opt, par, goals, out)
    return out


def _leave(world, run, learner, steps, plan, fl, state, trace, found, decided) -> None:
    """The world, the space, the learner, the mirror system, the control and the inverse model
    as the Python loop leaves them."""
    r, pose, prev, x = state
    values, winners = trace
    near, im = plan.nearest, plan.inverse_model
    wander = plan.wanderer
    wander.action, wander.left = int(fl[F_W_ACTION]), int(fl[F_W_LEFT])
    if plan.follower is not None:
        plan.follower.side = None if fl[F_HAND_SIDE] == 0 else int(fl[F_HAND_SIDE])
    if plan.mode == NETWORK:
        run.mirror._last_winner = int(fl[F_LAST_WINNER])
        run.mirror._run_length = int(fl[F_RUN_LENGTH])
    if near is not None:
        near.kept(
            steps,
            int(fl[F_NEAR_LAST]),
            int(fl[F_SEARCHED]),
            found if not near.memo else None,
            (float(decided[0]), float(decided[1])),
        )
    if im is not None:
        plan.remember_goals(im, winners)
    world.arena.space._bodies_to_check.clear()  # (Space.step's check of the bodies added)
    world.t = int(fl[F_WT])
    world._pending = None
    world._command = int(fl[F_COMMAND])
    world._avoiding = bool(fl[F_AVOIDING])
    world._avoid_dir, world._int_dir = int(fl[F_AVOID_DIR]), int(fl[F_INT_DIR])
    world._int_turn, world._int_forward = int(fl[F_INT_TURN]), int(fl[F_INT_FORWARD])
    last = values[steps - 1]
    world._flags = tuple(float(v) for v in last[4:8])
    world._ranges_list = r.tolist()
    world._pose = tuple(float(v) for v in pose)
    world._energy = float(last[3])
    world._observation = _observation(r.copy(), world._pose)
    run.observation = _observation(prev[0].copy(), tuple(float(v) for v in prev[1]))
    if plan.mode in (NETWORK, TABLE, NEAREST):  # (a baseline's winner is always -1)
        learner.winner = int(winners[-1])
        learner.perceived = x.copy()


def _observation(ranges: np.ndarray, pose: tuple) -> Observation:
    """``B21World._sense``'s observation in recall (the human absent)."""
    return Observation(
        stimulus=ranges,
        in_context=False,
        state={
            "ranges": ranges,
            "pose": pose,
            "in_sight": False,
            "human_bearing": math.nan,
            "human_distance": math.nan,
        },
    )


class _Plan:
    """What turns a perception into a command in the compiled loop, for one recall: the mode,
    the network (or the table of a control's targets, by row), and the targets: ``matrix``,
    one a row in world units (each one's goal is read off it by the compiled ``perceive``),
    and ``target(k)``, the very array the Python loop hands the rules (for their memo)."""

    def __init__(self, mode, matrix, target, net, novel_sq, nearest=None) -> None:
        self.mode, self.matrix, self.target, self.net = mode, matrix, target, net
        self.novel_sq, self.nearest = novel_sq, nearest
        self.blas, self.fns = native.numpy_blas(), _chipmunk()
        # the imitator's (set by _plan) or the baseline's
        self.inverse_model = self.rules = self.follower = None
        dim = matrix.shape[1]
        self.sd, self.scaling = 0.0, (np.zeros(dim), np.ones(dim))
        self.wanderer, self.wander_rng = None, None

    def side(self) -> int:
        """The hand-crafted follower's side (0 for None)."""
        side = None if self.follower is None else self.follower.side
        return 0 if side is None else int(side)

    def remember_goals(self, im, winners: np.ndarray) -> None:
        """The rules' memo of goals (by the target's bytes) as the episode's commands leave it:
        each target asked for, in the order the steps first asked (every step's, in order,
        where the memo might fill up and be cleared on the way)."""
        if self.mode == TABLE:
            ks = self.net[3][: len(winners)]
        else:
            ks = winners[winners >= 0]
            if self.mode == NETWORK:
                ks = self.net[2][ks]
        if len(ks) == 0:
            return
        unique, first = np.unique(ks, return_index=True)
        order = unique[np.argsort(first, kind="stable")]
        asked = order if len(im._goals) + len(order) < 4096 else ks
        targets: dict[int, np.ndarray] = {}
        for k in asked.tolist():
            if k not in targets:
                targets[k] = self.target(k)
            im.goal(targets[k])  # (each known already, or read as the Python loop reads it)


def _plan(world, learner, steps: int, selfrec, keep) -> _Plan | None:
    """The recall's plan for the compiled loop, or None where its components (or this platform)
    are not the ones the loop reproduces."""
    from _mirrorsim_plugins.perception import MinMaxPerception

    from mirrorsim.agent import Baseline, Imitator

    from .rules import RuleInverseModel
    from .wander import Wanderer
    from .world import B21World

    if selfrec is not None or keep is not None:
        return None
    c, arena = world.config, world.arena
    if c.sonar_model != "analytic" or world.phase != "recall" or arena is None:
        return None
    if arena.human is not None or arena.space.threaded or arena.space._post_step_callbacks:
        return None
    for name in ("step", "_sense", "observe", "before_step", "after_step", "trace",
                 "act_learner"):  # fmt: skip
        if getattr(type(world), name) is not getattr(B21World, name):
            return None
    if steps < 1 or native.numpy_blas() is None or _chipmunk() is None:
        return None
    if not _same_arithmetic():
        return None
    dim = world.sonar.count
    if type(learner) is Baseline:
        return _baseline(world, learner, dim)
    if type(learner) is not Imitator:
        return None
    perception, im = learner.perception, learner.inverse_model
    if type(perception) is not MinMaxPerception or type(im) is not RuleInverseModel:
        return None
    if type(im.wander) is not Wanderer or im.sonar is not world.sonar:
        return None
    if perception.dim != dim:
        return None
    plan = _recall_plan(learner, steps, dim)
    if plan is not None:
        plan.inverse_model, plan.rules = im, im.config
        plan.sd, plan.scaling = float(perception.config.noise), (perception.lo, perception.span)
        plan.wanderer, plan.wander_rng = im.wander, im.rng
    return plan


def _baseline(world, agent, dim: int) -> _Plan | None:
    """The plan of a baseline driving the robot (``handcrafted``, ``random``), or None."""
    from .wallfollow import HandcraftedFollower
    from .wander import RandomWandering, Wanderer

    controller = agent.controller
    net = (np.zeros((1, dim)), np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros(1, np.int64))
    if type(controller) is HandcraftedFollower and controller.sonar is world.sonar:
        plan = _Plan(HANDCRAFTED, np.zeros((0, dim)), None, net, 0.0)
        plan.follower = controller
        plan.wanderer = Wanderer(0.5, 1, 1)  # (unused: it never wanders)
        return plan
    if type(controller) is RandomWandering and type(controller.wanderer) is Wanderer:
        plan = _Plan(RANDOM, np.zeros((0, dim)), None, net, 0.0)
        plan.wanderer, plan.wander_rng = controller.wanderer, agent.rng
        return plan
    return None


def _recall_plan(learner, steps: int, dim: int) -> _Plan | None:
    """The plan of the imitator's recall (its recaller's), or None."""
    from _mirrorsim_plugins.schemas import SingleTarget

    from mirrorsim import controls as ctl
    from mirrorsim.gwr import GrowWhenRequired

    recaller = learner.recaller
    kind = type(recaller)
    no_net = (np.zeros((1, dim)), np.zeros(1), np.zeros(1, dtype=np.int64))
    if kind is ctl.ConstantRecall:
        rows = np.zeros(steps, dtype=np.int64)
        target = recaller.target
        matrix = np.array([target], dtype=float)
        return _Plan(TABLE, matrix, lambda k: target, (*no_net, rows), 0.0)
    if kind is ctl.SnapshotRecall:
        # each step's draw, one call a step as the Python loop makes them (the same stream)
        draw, n = recaller.rng.integers, len(recaller.stimuli)
        picks = np.array([draw(n) for _ in range(steps)], dtype=np.int64)
        unique, rows = np.unique(picks, return_inverse=True)
        stimuli = recaller.stimuli
        matrix = np.ascontiguousarray(stimuli[unique], dtype=float)
        rows = rows.astype(np.int64).reshape(-1)
        return _Plan(TABLE, matrix, lambda k: stimuli[unique[k]], (*no_net, rows), 0.0)
    if kind is ctl.NearestRecall:
        points, to_world = recaller.points, recaller.to_world
        # to_world of every learnt stimulus at once: the same elementwise operations, row by row
        matrix = np.ascontiguousarray(to_world(points), dtype=float)
        net = (*no_net, np.zeros(1, dtype=np.int64))
        target = lambda k: to_world(points[k])  # noqa: E731
        return _Plan(NEAREST, matrix, target, net, recaller.radius_sq, nearest=recaller)
    if kind is not ctl.MirrorRecall:
        return None
    mirror = recaller.mirror
    network = mirror.attention
    if type(network) is not GrowWhenRequired or type(mirror.schema_update) is not SingleTarget:
        return None
    if mirror._reads_perception:
        return None
    weights, half_sq, novel_sq = network.recognition_arrays()
    ids, schema_update = network.node_ids, mirror.schema_update
    n = len(ids)
    targets = []
    for k in range(n):  # each node's target, as MirrorSystem.recall and MirrorRecall make it
        target = schema_update.target(mirror.schemas[int(ids[k])], 0, network.weights[k])
        targets.append(recaller.to_world(target))
    coupling = np.arange(max(n, 1), dtype=np.int64)
    if recaller.coupling is not None:
        coupling[:n] = np.asarray(recaller.coupling, dtype=np.int64)
    if n == 0:
        weights, half_sq = no_net[0][:0], no_net[1][:0]
    net = (np.ascontiguousarray(weights), np.ascontiguousarray(half_sq), coupling, no_net[2])
    matrix = np.array(targets, dtype=float).reshape(n, dim)
    return _Plan(NETWORK, matrix, targets.__getitem__, net, novel_sq)
