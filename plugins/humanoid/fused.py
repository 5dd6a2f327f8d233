"""A recall episode of the paper's model in one compiled loop, bit for bit the Python loop's.

The scheduler's step loop (:meth:`mirrorsim.scheduler.Run._episode`) calls, per step, a dozen
Python methods of the world and the components: about 40 us a step on this project's machines,
over twice the physics' own ~17 us. For the components of the paper's model (``minmax``
perception, a GWR network with ``single`` schemas, ``humanoid_pid``; the ``shuffled``,
``nearest``, ``snapshot`` and constant controls too), this module runs the same step in compiled
code: the same view, perception noise (the episode's draws made at once, the same stream), winner
search, command, PID, physics (``mj_step2``/``mj_step1`` of the same model and data), boundary
conditions and trace, in the same order. Every product sum goes through numpy's own BLAS
(:mod:`mirrorsim.native`), the boundary conditions are the one compiled function
:meth:`~.interaction.Hand.update` calls (:func:`~.interaction.boundary_conditions`), every other
operation is the same IEEE operation, so the traces are those of the Python loop bit for bit
(``tests/test_compiled_recall.py`` compares them, controls and mirror activation included).

What the compiled loop does not do, it hands back: when a hand must take hold of its glass (a few
times an episode) it returns, :meth:`~.interaction.Hand.attach` runs in Python on the same MuJoCo
data, and the loop resumes where it stopped; so for a stimulus the ``nearest`` search finds for
the first time (its command is made), and for the search's index (built when a remembered search
first fails to answer, as the Python loop builds it). A call runs at most :data:`SLICE` steps, so
Python takes a Ctrl-C within ~0.1 s. A frame kept for the video returns too (the keeper runs in
Python, with the world as the Python loop has it then). Anything else (another plug-in, observer
step hooks, the tanh encoding, the sequence schema, the reach inverse model) keeps the Python
loop: :func:`recall_episode` answers None. ``compiled_recall=false`` turns it off.

The commands are computed by the inverse model itself (``command(target)`` of each node's target,
of each stimulus ``snapshot`` draws, its draws made as the Python loop makes them: one call a
step, or of each stimulus ``nearest`` finds): the paper's model's command is a function of the
target alone, so the compiled loop only looks them up.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import math
import os
from typing import Any

import mujoco
import numpy as np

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

from . import interaction
from . import pid as pid_module
from .model import NJ

_pid = njit(nogil=True)(pid_module._pid_step)  # the world's PID update, inlined into the loop
_conditions = njit(nogil=True)(interaction.boundary_conditions)  # Hand.update's decision
#: the files of the compiled functions the loop inlines: a change in any compiles it afresh
DEPENDS = (
    pid_module.__file__,
    interaction.__file__,
    _recall_kernel.__file__,
    *_recall_kernel.DEPENDS,
)

# Why the loop returned.
DONE, ATTACH_DEMO, ATTACH_IMIT, NONFINITE, NEED_COMMAND, NEED_INDEX, KEEP_FRAME = range(7)
#: Steps a call of the loop runs at most (~0.1 s): a signal (Ctrl-C) is handled between calls.
SLICE = 5000
# Where it resumes within a step.
AT_START, AFTER_DEMO_HAND, AFTER_IMIT_HAND = range(3)
# flags[]: episode state, read and written
F_HOLDING, F_DESIRED0, F_DESIRED1, F_LAST_WINNER, F_RUN_LENGTH, F_T = range(6)
F_NEAR_LAST, F_SEARCHED, F_NEED_ROW = range(6, 9)  # the nearest control's
# options[]: fixed for the episode
O_SOLO, O_HOLD_CURRENT, O_MODE, O_KEEP_OWN, O_KEEP_SEEN, O_NOISY, O_SUBSTEPS = range(7)
O_DRINK_STEPS, O_MEMO_STEPS, O_RECORD, O_INDEXED, O_KEEP_EVERY, O_WORDED = range(7, 13)
# options[O_MODE]: what turns a perception into a command
NETWORK, TABLE, NEAREST = range(3)


@functools.cache
def _mujoco_functions() -> tuple[int, int, int] | None:
    """The addresses of ``mj_step1``, ``mj_step2`` and ``mju_quat2Vel`` in the MuJoCo library
    the ``mujoco`` package loaded (None where it is not found)."""
    root = os.path.dirname(mujoco.__file__)
    for pattern in ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll"):
        for path in sorted(glob.glob(os.path.join(root, pattern))):
            try:
                lib = ctypes.CDLL(path)
                fns = [lib.mj_step1, lib.mj_step2, lib.mju_quat2Vel]
            except (OSError, AttributeError):
                continue
            return tuple(ctypes.cast(f, ctypes.c_void_p).value for f in fns)
    return None


@njit(nogil=True, depends=DEPENDS)
def _view(fns, blas, x, qpos, qvel, xmat, joints, qadr, dofadr, body, base):  # pragma: no cover
    """``perception.View.__call__``: the 34-D stimulus of one body (raw velocities) into ``x``."""
    for j in range(NJ):
        x[j] = qpos[joints + j]
        x[NJ + j] = qvel[joints + j]
    for j in range(3):
        x[22 + j] = qpos[qadr + j] - base[j]
        x[28 + j] = qvel[dofadr + j]
    native.call_ppd(fns[2], x.ctypes.data + 25 * 8, qpos.ctypes.data + (qadr + 3) * 8, 1.0)
    # the body-frame angular velocity into the world frame: numpy's matmul, a dgemv
    native.call_dgemv(
        blas[1], native.ROW_MAJOR, native.NO_TRANS, 3, 3, 1.0, xmat.ctypes.data + body * 72, 3,
        qvel.ctypes.data + (dofadr + 3) * 8, 1, 0.0, x.ctypes.data + 31 * 8, 1,
    )  # fmt: skip


@njit(nogil=True, depends=DEPENDS)
def _hand(h, desired, worded, eq_active, gravcomp, xpos, site_xpos, hint, spot, table, r2, count):
    """``Hand.update`` of hand ``h``: :func:`~.interaction.boundary_conditions`, compiled as it
    calls it; True where it must take hold (Python attaches)."""
    eq, glass, wrist, mouth = hint[h, 0], hint[h, 1], hint[h, 2], hint[h, 3]
    what = _conditions(eq_active[eq] != 0, desired != 0, site_xpos[wrist], xpos[glass],
                       site_xpos[mouth], spot[h], table[h], r2, worded, count[h])  # fmt: skip
    if what == interaction.RELEASE:  # Hand.release
        eq_active[eq] = 0
        gravcomp[glass] = 0.0
    return what == interaction.ATTACH


@njit(nogil=True, depends=DEPENDS)
def _steps(fns, blas, ptrs, start, steps, options, flags, data, pid_parts, plan, views,
           percept, net, commands, hands, trace, scratch, near, memo, found,
           decided):  # fmt: skip
    """Run the recall steps from ``flags[F_T]`` (entering a step at ``start``) to ``steps``;
    return (why, the step) where it stopped. ``decided``: the nearest control's largest squared
    distance accepted and smallest rejected so far (``NearestRecall.decided``)."""
    qpos, qvel, xpos, xmat, site_xpos, eq_active, gravcomp = data
    state, gains, pq, pv, pu = pid_parts
    targets, desired_plan = plan
    vint, vbase = views
    lo, span, sd, noise = percept
    weights, half_sq, novel_sq, coupling = net
    postures, grasps, rows, known = commands
    hint, spot, table, r2, count = hands
    worded = options[O_WORDED] != 0
    wrists, glasses, mouths, attached, desired, goals, winners, own, seen = trace
    s, x, scores = scratch
    m_ptr, d_ptr = ptrs
    last = targets.shape[0] - 1
    stage = start
    while flags[F_T] < steps:
        t = flags[F_T]
        if stage == AT_START:
            # observe: what the imitator sees (the demonstrator, or in solo itself), own body
            b = 1 if options[O_SOLO] else 0
            _view(fns, blas, s, qpos, qvel, xmat, vint[b, 0], vint[b, 1], vint[b, 2], vint[b, 3],
                  vbase[b])  # fmt: skip
            if options[O_KEEP_OWN]:
                _view(fns, blas, own[t], qpos, qvel, xmat, vint[1, 0], vint[1, 1], vint[1, 2],
                      vint[1, 3], vbase[1])  # fmt: skip
            # the demonstrator's script
            p = t if t < last else last
            for j in range(NJ):
                state[0, j] = targets[p, j]
            flags[F_DESIRED0] = 1 if desired_plan[p] else 0
            # the imitator: perception (the minmax plug-in's check, scaling and noise)
            if not math.isfinite(native.dot(blas, s, s)):
                for j in range(s.shape[0]):
                    if not math.isfinite(s[j]):
                        return NONFINITE, t
            for j in range(s.shape[0]):
                v = (s[j] - lo[j]) / span[j]
                if options[O_NOISY]:
                    v = v + noise[t, j] * sd
                x[j] = v
            if options[O_MODE] == TABLE:  # no network: this step's row of the table
                winner = -1
                k = rows[t]
            elif options[O_MODE] == NEAREST:  # the nearest learnt stimulus, if not novel
                i, d2, searched = remembered_or_nearest(
                    blas,
                    x,
                    flags[F_T],
                    options[O_MEMO_STEPS],
                    options[O_INDEXED],
                    flags[F_NEAR_LAST],
                    near,
                    memo,
                )
                if i == -2:
                    return NEED_INDEX, t  # (nothing of the step is changed yet: it starts again)
                winner = i if d2 <= novel_sq else -1
                k = winner
                if k >= 0 and not known[k]:
                    flags[F_NEED_ROW] = k
                    return NEED_COMMAND, t
                if searched:
                    flags[F_SEARCHED] += 1
                note_step(decided, found, options[O_RECORD], t, x, i, d2, winner >= 0)
                flags[F_NEAR_LAST] = i
            else:  # GrowWhenRequired.recognise, then MirrorSystem.recall's bookkeeping
                winner = recognise(blas, weights, half_sq, novel_sq, x, scores)
                if winner < 0:
                    flags[F_LAST_WINNER], flags[F_RUN_LENGTH] = -1, 0
                elif winner == flags[F_LAST_WINNER]:
                    flags[F_RUN_LENGTH] += 1
                else:
                    flags[F_LAST_WINNER], flags[F_RUN_LENGTH] = winner, 0
                k = coupling[winner] if winner >= 0 else -1
            winners[t] = winner
            if options[O_KEEP_SEEN]:
                seen[t, :] = x
            if k < 0:  # no command: hold the posture (and the grip)
                if not flags[F_HOLDING] and options[O_HOLD_CURRENT]:
                    for j in range(NJ):
                        state[0, NJ + j] = qpos[NJ + j]
                flags[F_HOLDING] = 1
            else:
                for j in range(NJ):
                    state[0, NJ + j] = postures[k, j]
                flags[F_DESIRED1] = 1 if grasps[k] else 0
                flags[F_HOLDING] = 0
            # the physics, then the boundary conditions
            for _ in range(options[O_SUBSTEPS]):
                _pid(state, gains, pq, pv, pu)
                native.call_pp(fns[1], m_ptr, d_ptr)
                native.call_pp(fns[0], m_ptr, d_ptr)
            if _hand(0, flags[F_DESIRED0], worded, eq_active, gravcomp, xpos, site_xpos, hint,
                     spot, table, r2, count):  # fmt: skip
                return ATTACH_DEMO, t
            stage = AFTER_DEMO_HAND
        if stage == AFTER_DEMO_HAND:
            if _hand(1, flags[F_DESIRED1], worded, eq_active, gravcomp, xpos, site_xpos, hint,
                     spot, table, r2, count):  # fmt: skip
                return ATTACH_IMIT, t
        # HumanoidWorld.trace
        for h in range(2):
            for j in range(3):
                wrists[t, h, j] = site_xpos[hint[h, 2], j] - vbase[h, j]
                glasses[t, h, j] = xpos[hint[h, 1], j] - vbase[h, j]
                mouths[t, h, j] = site_xpos[hint[h, 3], j] - vbase[h, j]
            attached[t, h] = eq_active[hint[h, 0]] != 0
            goals[t, h, 0] = count[h, 0] != 0
            goals[t, h, 1] = count[h, 1] >= options[O_DRINK_STEPS]
            goals[t, h, 2] = count[h, 2] != 0
        desired[t, 0] = flags[F_DESIRED0] != 0
        desired[t, 1] = flags[F_DESIRED1] != 0
        flags[F_T] = t + 1
        stage = AT_START
        if options[O_KEEP_EVERY] > 0 and t % options[O_KEEP_EVERY] == 0:
            return KEEP_FRAME, t  # a frame for the video, kept in Python
    return DONE, steps


def recall_episode(
    world, run, learner, steps: int, selfrec, keep=None
) -> dict[str, np.ndarray] | None:
    """The trace of a recall episode of ``steps`` steps, just begun (``Run.begin_episode``), run
    compiled; None where its components are not the ones this loop reproduces (the caller then
    steps it in Python).

    Args:
        world: the :class:`~.world.HumanoidWorld`.
        run: the :class:`~mirrorsim.scheduler.Run`.
        learner: the run's imitator, recalling.
        steps: the episode's steps.
        selfrec: the episode's :class:`~mirrorsim.mirror_activation.SelfRecognition`, or None.
        keep: the episode's frame keeper (``keep(step)`` every ``keep.every`` steps), or None.
    """
    plan = _commands(world, learner, steps)
    if plan is None:
        return None
    cfg = world.config
    d, pid = world.data, world._pid
    # the episode's random draws, made at once where the Python loop makes one a step
    if world._noisy:
        batches = -(-steps // world._noise_rows)
        for _ in range(batches):
            world._noise = world._rng.standard_normal((world._noise_rows, 2 * NJ))
        world._draw = steps - (batches - 1) * world._noise_rows
    perception = learner.perception
    sd = float(perception.config.noise)
    noise = learner.rng.standard_normal((steps, world.stimulus_dim)) if sd > 0 else np.zeros((1, 1))
    keep_own = selfrec is not None
    keep_seen = keep_own and selfrec.needs_seen
    dim = world.stimulus_dim
    own = np.empty((steps if keep_own else 1, dim))
    seen = np.empty((steps if keep_seen else 1, dim))
    trace = (
        np.empty((steps, 2, 3)),
        np.empty((steps, 2, 3)),
        np.empty((steps, 2, 3)),
        np.empty((steps, 2), dtype=np.bool_),
        np.empty((steps, 2), dtype=np.bool_),
        np.empty((steps, 2, 3), dtype=np.bool_),
        np.empty(steps, dtype=np.int64),
        own,
        seen,
    )
    hands = world.hands
    hint = np.array([[h.eq, h.glass, h.wrist_site, h.mouth_site] for h in hands], dtype=np.int64)
    count = np.array([h.counts for h in hands], dtype=np.int64)
    views = (world._view, world._self_view)
    vint = np.array([v.layout for v in views], dtype=np.int64)
    vbase = np.array([v.base for v in views], dtype=float)
    mirror, near = run.mirror, plan.nearest
    flags = np.array(
        [
            world._holding,
            *world._desired,
            mirror._last_winner,
            mirror._run_length,
            0,
            -1 if near is None else near.last,
            0,
            -1,
        ],
        dtype=np.int64,
    )
    memo, found, memo_steps = memo_arrays(near, steps, dim)
    options = np.array(
        [
            world._perceive_self,
            cfg.hold_posture == "current",
            plan.mode,
            keep_own,
            keep_seen,
            sd > 0,
            cfg.substeps,
            cfg.drink_steps,
            memo_steps,
            near is not None and not near.memo,
            near is not None and near._index is not None,
            0 if keep is None else int(keep.every),
            hands[0].conditions == "worded",
        ],
        dtype=np.int64,
    )
    t0 = world._t
    m = world.model
    x, seen_last = np.empty(dim), np.empty(dim)  # the last step's perception and raw view
    args = [
        options,
        flags,
        (d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.eq_active, m.body_gravcomp),
        (pid._state, pid._gains, pid._q, pid._v, pid._u),
        (world.plan.targets, world.plan.desired),
        (vint, vbase),
        (perception.lo, perception.span, sd, noise),
        plan.net,
        (plan.posture, plan.grasp, plan.rows, plan.known),
        (
            hint,
            np.array([h.spot for h in hands]),
            np.array([h.table for h in hands]),
            float(hands[0].radius_sq),
            count,
        ),
        trace,
        (seen_last, x, np.empty(max(len(plan.net[0]), 1))),
        search_arrays(near, dim),
        memo,
        found,
        np.array(near.decided if near is not None else (-math.inf, math.inf)),
    ]
    search_arg = len(args) - 4  # _search's arrays, replaced once the index is built
    ptrs = (m._address, d._address)
    start = AT_START
    while True:
        # at most SLICE steps a call: Python takes a Ctrl-C only between calls
        stop = min(steps, int(flags[F_T]) + SLICE)
        why, t = _steps(plan.fns, plan.blas, ptrs, start, stop, *args)
        if why == DONE:
            if stop < steps:
                start = AT_START
                continue
            break
        if why == NONFINITE:
            raise StimulusError("stimulus holds NaN or inf")
        if why == NEED_COMMAND:  # a stimulus the nearest control found: its command, once
            i = int(flags[F_NEED_ROW])
            c = plan.command(near.to_world(near.points[i]), None)
            plan.posture[i], plan.grasp[i], plan.known[i] = c.posture, c.grasp, True
            start = AT_START  # the step again: nothing of it was changed
            continue
        if why == KEEP_FRAME:  # the world and the learner as the Python loop has them then
            world._t = t0 + t + 1
            learner.winner = int(trace[6][t])
            keep(t)
            start = AT_START
            continue
        if why == NEED_INDEX:  # a perception the remembered search does not answer
            near.index  # noqa: B018 - built on first use, as the Python loop builds it
            options[O_INDEXED] = 1
            args[search_arg] = search_arrays(near, dim)
            start = AT_START
            continue
        h = 0 if why == ATTACH_DEMO else 1
        hands[h].attach()
        start = AFTER_DEMO_HAND if h == 0 else AFTER_IMIT_HAND
    # the world, the hands, the mirror system and the control as the Python loop leaves them
    for h, hand in enumerate(hands):
        hand.counts[:] = count[h]
    world._holding = bool(flags[F_HOLDING])
    world._desired = [bool(flags[F_DESIRED0]), bool(flags[F_DESIRED1])]
    world._t = t0 + steps
    if plan.mode == NETWORK:
        mirror._last_winner = int(flags[F_LAST_WINNER])
        mirror._run_length = int(flags[F_RUN_LENGTH])
    if near is not None:
        near.kept(
            steps,
            int(flags[F_NEAR_LAST]),
            int(flags[F_SEARCHED]),
            found if options[O_RECORD] else None,
            (float(args[-1][0]), float(args[-1][1])),
        )
    learner.winner = int(trace[6][-1]) if steps else -1
    learner.perceived = x.copy()  # the last step's perception
    if steps:  # the last observation, as the Python loop leaves it (its state read too late)
        noise_row = world._noise[world._draw - 1] if world._noisy else None
        run.observation = world.observation_of(seen_last.copy(), noise_row, world._t - 1)
    if keep_own:
        selfrec.keep_all(own, seen if keep_seen else None)
    wrists, glasses, mouths, attached, desired, goals, winners = trace[:7]
    out: dict[str, Any] = {}
    for h, who in enumerate(("demo", "imit")):
        out[f"{who}_wrist"] = wrists[:, h]
        out[f"{who}_glass"] = glasses[:, h]
        out[f"{who}_mouth"] = mouths[:, h]
    for h, who in enumerate(("demo", "imit")):
        out[f"{who}_attached"] = attached[:, h]
    out["demo_desired"], out["imit_desired"] = desired[:, 0], desired[:, 1]
    out["demo_goals"], out["imit_goals"] = goals[:, 0], goals[:, 1]
    out["winner"] = winners
    return {key: np.ascontiguousarray(value) for key, value in out.items()}


class _Commands:
    """What turns a perception into a command in the compiled loop, for one recall."""

    def __init__(self, blas, fns, mode, posture, grasp, net, command, rows=None, nearest=None):
        self.blas, self.fns, self.mode, self.command = blas, fns, mode, command
        self.posture, self.grasp, self.net = posture, grasp, net
        n = len(posture)
        self.rows = np.zeros(1, dtype=np.int64) if rows is None else rows
        self.known = np.ones(n, dtype=np.bool_) if nearest is None else np.zeros(n, np.bool_)
        self.nearest = nearest


def _commands(world, learner, steps: int) -> _Commands | None:
    """The commands of the learner's recall for the compiled loop, or None where its components
    are not the paper model's (or its controls')."""
    from _mirrorsim_plugins.perception import MinMaxPerception
    from _mirrorsim_plugins.schemas import SingleTarget

    from mirrorsim import controls as ctl
    from mirrorsim.gwr import GrowWhenRequired

    from .inverse_model import PIDInverseModel

    if world.velocity_scale is not None or type(learner.perception) is not MinMaxPerception:
        return None
    if type(learner.inverse_model) is not PIDInverseModel:
        return None
    recaller = learner.recaller
    blas, fns = native.numpy_blas(), _mujoco_functions()
    if blas is None or fns is None:
        return None
    command = learner.inverse_model.command
    dim = world.stimulus_dim
    no_net = (np.zeros((0, dim)), np.zeros(0), 0.0, np.zeros(1, dtype=np.int64))
    kind = type(recaller)
    if kind is ctl.ConstantRecall:
        c = command(recaller.target, None)
        rows = np.zeros(steps, dtype=np.int64)
        posture, grasp = c.posture[None, :].copy(), np.array([c.grasp])
        return _Commands(blas, fns, TABLE, posture, grasp, no_net, command, rows)
    if kind is ctl.SnapshotRecall:
        # each step's draw, one call a step as the Python loop makes them (the same stream)
        draw, n = recaller.rng.integers, len(recaller.stimuli)
        picks = np.array([draw(n) for _ in range(steps)], dtype=np.int64)
        unique, rows = np.unique(picks, return_inverse=True)
        posture = np.empty((max(len(unique), 1), NJ))
        grasp = np.zeros(max(len(unique), 1), dtype=np.bool_)
        for k, i in enumerate(unique):  # each drawn stimulus's command, by the inverse model
            c = command(recaller.stimuli[i], None)
            posture[k], grasp[k] = c.posture, c.grasp
        rows = rows.astype(np.int64).reshape(-1)
        return _Commands(blas, fns, TABLE, posture, grasp, no_net, command, rows)
    if kind is ctl.NearestRecall:
        # a command per learnt stimulus, made the first time the search finds it
        n = len(recaller.points)
        net = (no_net[0], no_net[1], recaller.radius_sq, no_net[3])
        posture, grasp = np.zeros((n, NJ)), np.zeros(n, dtype=np.bool_)
        return _Commands(blas, fns, NEAREST, posture, grasp, net, command, nearest=recaller)
    if kind is not ctl.MirrorRecall:
        return None
    mirror = recaller.mirror
    network = mirror.attention
    if type(network) is not GrowWhenRequired or type(mirror.schema_update) is not SingleTarget:
        return None
    weights, half_sq, novel_sq = network.recognition_arrays()
    ids, schema_update = network.node_ids, mirror.schema_update
    n = len(ids)
    posture = np.empty((max(n, 1), NJ))
    grasp = np.zeros(max(n, 1), dtype=np.bool_)
    for k in range(n):  # each node's command, by the inverse model itself
        target = schema_update.target(mirror.schemas[int(ids[k])], 0, network.weights[k])
        c = command(recaller.to_world(target), None)
        posture[k], grasp[k] = c.posture, c.grasp
    coupling = np.arange(max(n, 1), dtype=np.int64)
    if recaller.coupling is not None:
        coupling[:n] = np.asarray(recaller.coupling, dtype=np.int64)
    net = (weights, half_sq, novel_sq, coupling)
    return _Commands(blas, fns, NETWORK, posture, grasp, net, command)
