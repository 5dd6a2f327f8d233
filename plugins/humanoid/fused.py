"""A recall episode of the paper's model in one compiled loop, bit for bit the Python loop's.

The scheduler's step loop (:meth:`mirrorsim.scheduler.Run._episode`) calls, per step, a dozen
Python methods of the world and the components. For the components of the paper's model
(``minmax`` perception, a GWR network with ``single`` schemas, ``humanoid_pid``; the
``shuffled``, ``nearest``, ``snapshot`` and constant controls too), this module runs the same
step in compiled code, in the same order, calling the same compiled functions the world's Python
step calls, on the world's own public records (changed in place):

* the view (:func:`.perception.view_entries`; MuJoCo's ``mju_quat2Vel`` and numpy's BLAS
  ``dgemv`` by address, the C functions :class:`~.perception.View` calls through the bindings);
* the demonstrator's script and the commands (:func:`.step.script_row`, :func:`.step.act`,
  :func:`.step.hold` on ``world.step_state``);
* the perception (the episode's noise drawn at once: the same stream), the winner search and its
  bookkeeping, the ``nearest`` control's search (the engine's, :mod:`mirrorsim._recall_kernel`);
* the physics: :func:`.pid.pid_step` on ``world.pid.state``, then ``mj_step2``/``mj_step1`` of
  the same model and data by address; the boundary conditions (:func:`.interaction.hand_step`
  on ``world.hand_records``); the trace (:func:`.step.trace_row`).

Every product sum goes through numpy's own BLAS (:mod:`mirrorsim.native`), so the traces are
those of the Python loop bit for bit (``tests/test_compiled_recall.py`` compares them, and the
records, controls and mirror activation included). The loop's own state is a record
(:data:`LOOP`), its settings another (:data:`SETTINGS`), what turns a perception into a command
a :class:`RecallPlan`.

What the compiled loop does not do, it hands back: when a hand must take hold of its glass (a few
times an episode) it returns, :meth:`~.interaction.Hand.attach` runs in Python on the same MuJoCo
data, and the loop resumes where it stopped (``LOOP.stage``); so for a stimulus the ``nearest``
search finds for the first time (its command is made), and for the search's index (built when a
remembered search first fails to answer, as the Python loop builds it). A call runs at most
:data:`SLICE` steps, so Python takes a Ctrl-C within ~0.1 s. A frame kept for the video returns
too (the keeper runs in Python, with the world as the Python loop has it then). Anything else
(another plug-in, observer step hooks, the tanh encoding, the sequence schema, the reach inverse
model) keeps the Python loop: :func:`recall_episode` answers None. ``compiled_recall=false``
turns it off.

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
from typing import Any, NamedTuple

import mujoco
import numpy as np

from mirrorsim import _recall_kernel, native
from mirrorsim._recall_kernel import (
    memo_arrays,
    note_step,
    note_winner,
    recognise,
    remembered_or_nearest,
    search_arrays,
)
from mirrorsim.compiled import njit
from mirrorsim.errors import StimulusError

from . import interaction, perception, step
from . import pid as pid_module
from .model import NJ

# the world's step functions, compiled in place (the very objects the world's step calls)
pid_module.compiled()
perception.compiled()
step.compiled()
#: the files of the compiled functions the loop calls: a change in any compiles it afresh
DEPENDS = (
    pid_module.__file__,
    interaction.__file__,
    perception.__file__,
    step.__file__,
    _recall_kernel.__file__,
    *_recall_kernel.DEPENDS,
)

# Why the loop returned.
DONE, ATTACH_DEMO, ATTACH_IMIT, NONFINITE, NEED_COMMAND, NEED_INDEX, KEEP_FRAME = range(7)
#: Steps a call of the loop runs at most (~0.1 s): a signal (Ctrl-C) is handled between calls.
SLICE = 5000
# Where it resumes within a step (LOOP's stage).
AT_START, AFTER_DEMO_HAND, AFTER_IMIT_HAND = range(3)
# What turns a perception into a command (SETTINGS' mode).
NETWORK, TABLE, NEAREST = range(3)
#: The addresses of MuJoCo's functions the loop calls (:func:`_mujoco_functions`), by index.
MJ_STEP1, MJ_STEP2, QUAT2VEL = range(3)
#: the loop's own state, read and written (the world's is its own records): the episode's step
#: and where within it the loop resumes; the mirror system's last winner and run length; the
#: nearest control's last match and searches, and the learnt stimulus whose command it needs
LOOP = np.dtype(
    [
        (name, np.int64)
        for name in ("step", "stage", "last_winner", "run_length", "nearest_last", "searched",
                     "need_row")
    ]
)  # fmt: skip
#: the loop's settings, fixed for the episode: what turns a perception into a command
#: (:data:`NETWORK` ...); whether it keeps the own body's view and the perception for the
#: mirror activation; whether the perception is noisy; the nearest control's memo steps,
#: whether it records what it first finds and whether its index is built; every how many steps
#: a video frame is kept (0: none); the novelty threshold (squared); the perception noise's sd
SETTINGS = np.dtype(
    [
        ("mode", np.int64),
        ("keep_own", np.int64),
        ("keep_seen", np.int64),
        ("noisy", np.int64),
        ("memo_steps", np.int64),
        ("record_found", np.int64),
        ("indexed", np.int64),
        ("keep_every", np.int64),
        ("novel_sq", np.float64),
        ("sd", np.float64),
    ]
)
#: a recall's command for a learnt stimulus (a node's target, a control's stimulus): the 11 PID
#: targets, the grasp wish, and whether it is made yet (the nearest control's: made when first
#: found)
COMMAND = np.dtype(
    [("posture", np.float64, (NJ,)), ("grasp", np.bool_), ("known", np.bool_)], align=True
)


class Natives(NamedTuple):
    """What the loop calls by address: MuJoCo's functions (:data:`MJ_STEP1` ...), numpy's BLAS
    (:func:`mirrorsim.native.numpy_blas`), the model's and the data's addresses."""

    fns: tuple
    blas: tuple
    ptrs: tuple


class WorldRecords(NamedTuple):
    """The world's records the loop changes in place (and reads), and the demonstrator's
    script: :data:`.step.STEP_STATE`, :data:`.step.STEP_PARAMS`, the PID's state and gains
    (:mod:`.pid`) and the joints' angles, velocities and torques it reads and writes, the hands'
    (:data:`.interaction.HAND`) and the views' (:data:`.perception.VIEW`); the script's targets
    and attachment wishes, a row a step."""

    step_state: np.ndarray
    step_params: np.ndarray
    pid_state: np.ndarray
    pid_gains: np.ndarray
    angles: np.ndarray
    velocities: np.ndarray
    torques: np.ndarray
    hands: np.ndarray
    views: np.ndarray
    targets: np.ndarray
    wishes: np.ndarray


class MuJoCoArrays(NamedTuple):
    """The MuJoCo data's (and model's) arrays the loop reads and writes."""

    qpos: np.ndarray
    qvel: np.ndarray
    xpos: np.ndarray
    xmat: np.ndarray
    site_xpos: np.ndarray
    eq_active: np.ndarray
    body_gravcomp: np.ndarray


class RecallArrays(NamedTuple):
    """The recall's: the perception's scaling (``lo``, ``span``) and its episode's noise; the
    network's weights, half squared norms and coupling (placeholders without one); the commands
    (:data:`COMMAND`) and a control's row of each step (:class:`RecallPlan`)."""

    lo: np.ndarray
    span: np.ndarray
    noise: np.ndarray
    weights: np.ndarray
    half_sq: np.ndarray
    coupling: np.ndarray
    commands: np.ndarray
    rows: np.ndarray


class TraceArrays(NamedTuple):
    """What the loop records: the trace (:data:`.step.TRACE`, a record a step) and the winners;
    for the mirror activation the own body's view and the perception, a row a step (one row
    where not kept)."""

    records: np.ndarray
    winners: np.ndarray
    own: np.ndarray
    seen: np.ndarray


class Scratch(NamedTuple):
    """The step's raw view (the run's last observation, after the last step), its perception,
    and the winner search's scores."""

    stimulus: np.ndarray
    x: np.ndarray
    scores: np.ndarray


class Search(NamedTuple):
    """The ``nearest`` control's (:mod:`mirrorsim.nearest.step`): its search arrays, its memo,
    what its first search finds, and ``decided``: the largest squared distance it accepted and
    the smallest it rejected so far (``NearestRecall.decided``)."""

    near: tuple
    memo: tuple
    found: tuple
    decided: np.ndarray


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
def _view(fns, blas, x, views, b, qpos, qvel, xmat):  # pragma: no cover - compiled
    """``perception.View.__call__`` of view ``b`` (raw velocities) into ``x``: its entries by
    :func:`.perception.view_entries`, the glass's rotation vector by MuJoCo's ``mju_quat2Vel``
    and its angular velocity into the world frame by numpy's BLAS (``np.matmul``: a dgemv), as
    the view calls them, here by address."""
    perception.view_entries(x, views, b, qpos, qvel)
    v = views[b]
    q, dof, glass = v["qpos_adr"], v["dof_adr"], v["glass"]
    native.call_ppd(fns[QUAT2VEL], x.ctypes.data + 25 * 8, qpos.ctypes.data + (q + 3) * 8, 1.0)
    native.call_dgemv(
        blas[1], native.ROW_MAJOR, native.NO_TRANS, 3, 3, 1.0, xmat.ctypes.data + glass * 72, 3,
        qvel.ctypes.data + (dof + 3) * 8, 1, 0.0, x.ctypes.data + 31 * 8, 1,
    )  # fmt: skip


@njit(nogil=True, depends=DEPENDS)
def _steps(natives, stop, loop, settings, world, data, recall, trace, scratch, search):
    """Run the recall steps from ``loop.step`` (entering it at ``loop.stage``) to ``stop``;
    return why it stopped (:data:`DONE` ...). ``loop``: a record of :data:`LOOP`; ``settings``:
    of :data:`SETTINGS`; the others: :class:`Natives`, :class:`WorldRecords`,
    :class:`MuJoCoArrays`, :class:`RecallArrays`, :class:`TraceArrays`, :class:`Scratch`,
    :class:`Search`."""
    fns, blas, ptrs = natives.fns, natives.blas, natives.ptrs
    step_state, step_params, pid_state = world.step_state, world.step_params, world.pid_state
    hands, views, targets, wishes = world.hands, world.views, world.targets, world.wishes
    qpos, qvel, xpos, xmat = data.qpos, data.qvel, data.xpos, data.xmat
    site_xpos, eq_active, gravcomp = data.site_xpos, data.eq_active, data.body_gravcomp
    lo, span, noise, rows = recall.lo, recall.span, recall.noise, recall.rows
    s, x, scores = scratch.stimulus, scratch.x, scratch.scores
    lp, st, ws, wp = loop[0], settings[0], step_state[0], step_params[0]
    commands = recall.commands
    postures, grasps, known = commands["posture"], commands["grasp"], commands["known"]
    desired = ws["desired"]
    while lp["step"] < stop:
        t = lp["step"]
        if lp["stage"] == AT_START:
            # observe: what the imitator sees (the demonstrator, or in solo itself), own body
            _view(fns, blas, s, views, 1 if wp["perceive_self"] else 0, qpos, qvel, xmat)
            if st["keep_own"]:
                _view(fns, blas, trace.own[t], views, 1, qpos, qvel, xmat)
            # the demonstrator's script
            p = step.script_row(ws["t"], targets.shape[0])
            step.act(step_state, pid_state, 0, targets[p], wishes[p])
            # the imitator: perception (the minmax plug-in's check, scaling and noise)
            if not math.isfinite(native.dot(blas, s, s)):
                for j in range(s.shape[0]):
                    if not math.isfinite(s[j]):
                        return NONFINITE
            for j in range(s.shape[0]):
                v = (s[j] - lo[j]) / span[j]
                if st["noisy"]:
                    v = v + noise[t, j] * st["sd"]
                x[j] = v
            if st["mode"] == TABLE:  # no network: this step's row of the table
                winner = -1
                k = rows[t]
            elif st["mode"] == NEAREST:  # the nearest learnt stimulus, if not novel
                i, d2, searched = remembered_or_nearest(
                    blas, x, t, st["memo_steps"], st["indexed"], lp["nearest_last"], search.near,
                    search.memo,
                )  # fmt: skip
                if i == -2:
                    return NEED_INDEX  # (nothing of the step is changed yet: it starts again)
                winner = i if d2 <= st["novel_sq"] else -1
                k = winner
                if k >= 0 and not known[k]:
                    lp["need_row"] = k
                    return NEED_COMMAND
                if searched:
                    lp["searched"] += 1
                note_step(search.decided, search.found, st["record_found"], t, x, i, d2,
                          winner >= 0)  # fmt: skip
                lp["nearest_last"] = i
            else:  # GrowWhenRequired.recognise, then MirrorSystem.recall's bookkeeping
                winner = recognise(blas, recall.weights, recall.half_sq, st["novel_sq"], x, scores)
                lp["last_winner"], lp["run_length"] = note_winner(
                    lp["last_winner"], lp["run_length"], winner
                )
                k = recall.coupling[winner] if winner >= 0 else -1
            trace.winners[t] = winner
            if st["keep_seen"]:
                trace.seen[t, :] = x
            # act_learner: no command holds the posture (and the wish)
            if k < 0:
                step.hold(step_state, step_params, pid_state, qpos)
            else:
                step.act(step_state, pid_state, 1, postures[k], grasps[k])
            # HumanoidWorld.step: the physics, then the boundary conditions
            for _ in range(wp["substeps"]):
                pid_module.pid_step(pid_state, world.pid_gains, world.angles, world.velocities,
                                    world.torques)  # fmt: skip
                native.call_pp(fns[MJ_STEP2], ptrs[0], ptrs[1])
                native.call_pp(fns[MJ_STEP1], ptrs[0], ptrs[1])
            lp["stage"] = AFTER_DEMO_HAND
            if interaction.hand_step(hands, 0, desired[0] != 0, eq_active, gravcomp, xpos,
                                     site_xpos):  # fmt: skip
                return ATTACH_DEMO
        if lp["stage"] == AFTER_DEMO_HAND:
            lp["stage"] = AFTER_IMIT_HAND
            if interaction.hand_step(hands, 1, desired[1] != 0, eq_active, gravcomp, xpos,
                                     site_xpos):  # fmt: skip
                return ATTACH_IMIT
        ws["t"] += 1
        step.trace_row(trace.records, t, step_state, hands, views, xpos, site_xpos, eq_active)
        lp["step"] = t + 1
        lp["stage"] = AT_START
        if st["keep_every"] > 0 and t % st["keep_every"] == 0:
            return KEEP_FRAME  # a frame for the video, kept in Python
    return DONE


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
    plan = recall_plan(world, learner, steps)
    if plan is None:
        return None
    d, m, pid = world.data, world.model, world.pid
    dim = world.stimulus_dim
    # the episode's random draws, made at once where the Python loop makes one a step
    noise_row = world.draw_observation_noise(steps)
    perception_ = learner.perception
    sd = float(perception_.config.noise)
    noise = learner.rng.standard_normal((steps, dim)) if sd > 0 else np.zeros((1, 1))
    keep_own = selfrec is not None
    keep_seen = keep_own and selfrec.needs_seen
    own = np.empty((steps if keep_own else 1, dim))
    seen = np.empty((steps if keep_seen else 1, dim))
    records = np.empty(steps, dtype=step.TRACE)
    winners = np.empty(steps, dtype=np.int64)
    mirror, near = run.mirror, plan.nearest
    loop = np.zeros(1, dtype=LOOP)
    lp = loop[0]
    lp["stage"] = AT_START
    lp["last_winner"], lp["run_length"] = mirror._last_winner, mirror._run_length
    lp["nearest_last"], lp["need_row"] = -1 if near is None else near.last, -1
    memo, found, memo_steps = memo_arrays(near, steps, dim)
    settings = np.array(
        [(plan.mode, keep_own, keep_seen, sd > 0, memo_steps, near is not None and not near.memo,
          near is not None and near._index is not None, 0 if keep is None else int(keep.every),
          plan.novel_sq, sd)],
        dtype=SETTINGS,
    )  # fmt: skip
    natives = Natives(plan.fns, plan.blas, (m._address, d._address))
    world_records = WorldRecords(
        world.step_state, world.step_params, pid.state, pid.gains, pid.angles, pid.velocities,
        pid.torques, world.hand_records, world.view_records, world.plan.targets,
        world.plan.desired,
    )  # fmt: skip
    data = MuJoCoArrays(d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.eq_active, m.body_gravcomp)
    recall = RecallArrays(perception_.lo, perception_.span, noise, *plan.net, plan.commands,
                          plan.rows)  # fmt: skip
    trace = TraceArrays(records, winners, own, seen)
    # the last step's raw view (the run's last observation) and perception
    scratch = Scratch(np.empty(dim), np.empty(dim), np.empty(max(len(plan.net[0]), 1)))
    decided = np.array(near.decided if near is not None else (-math.inf, math.inf))
    search = Search(search_arrays(near, dim), memo, found, decided)
    while True:
        # at most SLICE steps a call: Python takes a Ctrl-C only between calls
        stop = min(steps, int(lp["step"]) + SLICE)
        why = _steps(natives, stop, loop, settings, world_records, data, recall, trace, scratch,
                     search)  # fmt: skip
        if why == DONE:
            if stop < steps:
                continue
            break
        if why == NONFINITE:
            raise StimulusError("stimulus holds NaN or inf")
        if why == NEED_COMMAND:  # a stimulus the nearest control found: its command, once
            i = int(lp["need_row"])
            c = plan.command(near.to_world(near.points[i]), None)
            plan.commands[i] = (c.posture, c.grasp, True)
            continue  # the step again: nothing of it was changed
        if why == KEEP_FRAME:  # the world and the learner as the Python loop has them then
            t = int(lp["step"]) - 1
            learner.winner = int(winners[t])
            keep(t)
            continue
        if why == NEED_INDEX:  # a perception the remembered search does not answer
            near.index  # noqa: B018 - built on first use, as the Python loop builds it
            settings[0]["indexed"] = 1
            search = search._replace(near=search_arrays(near, dim))
            continue
        world.hands[0 if why == ATTACH_DEMO else 1].attach()  # (it resumes after that hand)
    # the mirror system, the control and the learner as the Python loop leaves them (the
    # world's, the PID's and the hands' records are changed in place)
    if plan.mode == NETWORK:
        mirror._last_winner = int(lp["last_winner"])
        mirror._run_length = int(lp["run_length"])
    if near is not None:
        near.kept(
            steps,
            int(lp["nearest_last"]),
            int(lp["searched"]),
            found if settings[0]["record_found"] else None,
            (float(decided[0]), float(decided[1])),
        )
    learner.winner = int(winners[-1]) if steps else -1
    learner.perceived = scratch.x.copy()  # the last step's perception
    if steps:  # the last observation, as the Python loop leaves it (its state read too late)
        run.observation = world.observation_of(scratch.stimulus.copy(), noise_row, world.t - 1)
    if keep_own:
        selfrec.keep_all(own, seen if keep_seen else None)
    out: dict[str, Any] = {}
    for h, who in enumerate(("demo", "imit")):
        out[f"{who}_wrist"] = records["wrist"][:, h]
        out[f"{who}_glass"] = records["glass"][:, h]
        out[f"{who}_mouth"] = records["mouth"][:, h]
    for key in ("attached", "desired", "goals"):  # (the records' 0 / 1)
        for h, who in enumerate(("demo", "imit")):
            out[f"{who}_{key}"] = records[key][:, h].astype(bool)
    out["winner"] = winners
    return {key: np.ascontiguousarray(value) for key, value in out.items()}


class RecallPlan:
    """What turns a perception into a command in the compiled loop, for one recall: the mode
    (:data:`NETWORK`, :data:`TABLE`, :data:`NEAREST`), the commands (:data:`COMMAND`, one a
    node's target or a control's stimulus, made by the inverse model), the table's row of each
    step (a control's), the network (weights, half squared norms, coupling) and its novelty
    threshold (squared), the inverse model's ``command`` and the ``nearest`` control."""

    def __init__(self, mode, commands, net, novel_sq, command, rows=None, nearest=None):
        self.blas, self.fns = native.numpy_blas(), _mujoco_functions()
        self.mode, self.commands, self.net, self.novel_sq = mode, commands, net, novel_sq
        self.command, self.nearest = command, nearest
        self.rows = np.zeros(1, dtype=np.int64) if rows is None else rows


def _commands_of(command, targets) -> np.ndarray:
    """The commands (:data:`COMMAND`) of the inverse model's ``command`` of each target (at
    least one row)."""
    out = np.zeros(max(len(targets), 1), dtype=COMMAND)
    for k, target in enumerate(targets):
        c = command(target, None)
        out[k] = (c.posture, c.grasp, True)
    return out


def recall_plan(world, learner, steps: int) -> RecallPlan | None:
    """The plan of the learner's recall for the compiled loop, or None where its components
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
    if native.numpy_blas() is None or _mujoco_functions() is None:
        return None
    recaller = learner.recaller
    command = learner.inverse_model.command
    dim = world.stimulus_dim
    no_net = (np.zeros((0, dim)), np.zeros(0), np.zeros(1, dtype=np.int64))
    kind = type(recaller)
    if kind is ctl.ConstantRecall:
        rows = np.zeros(steps, dtype=np.int64)
        return RecallPlan(TABLE, _commands_of(command, [recaller.target]), no_net, 0.0, command,
                          rows)  # fmt: skip
    if kind is ctl.SnapshotRecall:
        # each step's draw, one call a step as the Python loop makes them (the same stream)
        draw, n = recaller.rng.integers, len(recaller.stimuli)
        picks = np.array([draw(n) for _ in range(steps)], dtype=np.int64)
        unique, rows = np.unique(picks, return_inverse=True)
        commands = _commands_of(command, [recaller.stimuli[i] for i in unique])
        rows = rows.astype(np.int64).reshape(-1)
        return RecallPlan(TABLE, commands, no_net, 0.0, command, rows)
    if kind is ctl.NearestRecall:
        # a command per learnt stimulus, made the first time the search finds it
        commands = np.zeros(len(recaller.points), dtype=COMMAND)
        return RecallPlan(NEAREST, commands, no_net, recaller.radius_sq, command,
                          nearest=recaller)  # fmt: skip
    if kind is not ctl.MirrorRecall:
        return None
    mirror = recaller.mirror
    network = mirror.attention
    if type(network) is not GrowWhenRequired or type(mirror.schema_update) is not SingleTarget:
        return None
    weights, half_sq, novel_sq = network.recognition_arrays()
    ids, schema_update = network.node_ids, mirror.schema_update
    n = len(ids)
    # each node's command, by the inverse model itself
    targets = [
        recaller.to_world(schema_update.target(mirror.schemas[int(ids[k])], 0, network.weights[k]))
        for k in range(n)
    ]
    coupling = np.arange(max(n, 1), dtype=np.int64)
    if recaller.coupling is not None:
        coupling[:n] = np.asarray(recaller.coupling, dtype=np.int64)
    net = (weights, half_sq, coupling)
    return RecallPlan(NETWORK, _commands_of(command, targets), net, novel_sq, command)
