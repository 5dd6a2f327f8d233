"""A recall episode of the paper's model in one compiled loop, bit for bit the Python loop's.

It simulates the imitator only, in its own model: the demonstrator's performance of the episode
is replayed (:mod:`.performance`, simulated once for every recall of the seed), what the imitator
sees of it read off a row a step, its part of the trace taken whole.

The scheduler's step loop (:meth:`mirrorsim.engine.scheduler.Run._episode`) calls, per step, a dozen
Python methods of the world and the components. This module runs the same step in compiled
code, in the same order, calling the same compiled functions the world's Python step calls, on
the world's own public records (changed in place), for an imitator whose components declare the
kernels it takes (:mod:`mirrorsim.kernels`, whatever their classes): the perception a
:class:`~mirrorsim.kernels.PerceptionKernel` (the ``minmax`` plug-in's), the recaller a
:class:`~mirrorsim.kernels.RecallKernel` (the learned mirror system of a network and schema
update that declare theirs, the GWR and ``single``; the ``shuffled``, ``nearest``,
``snapshot`` and constant controls), or the behaviour-cloning baselines' ``bc_knn`` and
``bc_mlp`` a :class:`~mirrorsim.cloning.drivers.ClonedTargetsKernel` (below), the inverse model
a :class:`~.inverse_model.PIDKernel` (``humanoid_pid``). A component that declares none keeps
the Python loop, and the run's log says which, once
(:meth:`~mirrorsim.engine.scheduler.Run.recall_in_python`). The recaller's state is handed over
in its kernel (:data:`mirrorsim.kernels.RECALL_STATE`), changed in place by the loop, and given
back when the episode is over (``recaller.resume(kernel, steps)``):

* what the imitator sees: the demonstrator's replayed view, or in solo recall its own, and its
  own for the mirror activation (:func:`.perception.view_entries`; MuJoCo's ``mju_quat2Vel`` and
  numpy's BLAS ``dgemv`` by address, the C functions :class:`~.perception.View` calls through the
  bindings);
* the commands (:func:`.step.act`, :func:`.step.hold` on ``world.step_state``);
* the perception: ``minmax_step`` of ``plugins/perception.py`` (the plug-in's own compiled step:
  the finite check, the scaling, the noise; the episode's noise drawn at once: the same stream);
* the recaller: the winner search and the mirror system's bookkeeping
  (:func:`mirrorsim.engine.recognition.note_winner`), the ``nearest`` control's search and memo (the
  engine's, :mod:`mirrorsim.compiled.recall_steps`), on the recall kernel's arrays and state;
* the physics: :func:`.pid.pid_step` on the imitator's ``pid.state``, then
  ``mj_step2``/``mj_step1`` of its model and data by address (:meth:`.body.Body.advance`'s
  order); the boundary conditions (:func:`.interaction.hand_step` on ``world.hand_records``); the
  trace (:func:`.step.trace_row`).

Every product sum goes through numpy's own BLAS (:mod:`mirrorsim.compiled.native`), so the traces
are those of the Python loop bit for bit (``tests/test_compiled_recall.py`` compares them, and the
records, controls and mirror activation included). The loop's own state is a record
(:data:`LOOP`), its settings another (:data:`SETTINGS`), the kernels the components declared a
:class:`RecallPlan`.

What the compiled loop does not do, it hands back: when the hand must take hold of its glass (a few
times an episode) it returns, :meth:`~.interaction.Hand.attach` runs in Python on the same MuJoCo
data, and the loop resumes where it stopped (``LOOP.stage``); so for a stimulus the ``nearest``
search finds for the first time (its command is made), and for the search's index (built when a
remembered search first fails to answer, as the Python loop builds it). A call runs at most
:data:`SLICE` steps, so Python takes a Ctrl-C within ~0.1 s. A frame kept for the video returns
too (the keeper runs in Python, with the world as the Python loop has it then). Anything else
(a component that declares no kernel: e.g. the sequence schema, the reach inverse model; observer
step hooks, the tanh encoding, a world subclass that overrides the step) keeps the Python loop:
:func:`recall_episode` answers None. ``compiled_recall=false`` turns it off.

The commands are computed by the inverse model itself (its :class:`~.inverse_model.PIDKernel`'s
``command(target)`` of each target of the recall kernel: each node's, each stimulus ``snapshot``
draws, its draws made by its kernel as the Python loop makes them, one a step, or each stimulus
``nearest`` finds, when first found): the kernel declares the command a function of the target
alone, so the compiled loop only looks them up.

The behaviour-cloning baselines' targets (a :class:`~mirrorsim.cloning.drivers.ClonedTargets`
recaller's) are each a function of the step's perception alone, and what the imitator perceives
is the demonstrator's replayed view, its noise drawn for the episode at once: so they are
predicted before the episode is stepped, in step order (:func:`_cloned_predictions`: the
perception by ``minmax_step``, the learner's own compiled prediction,
:func:`mirrorsim.cloning.predict.knn_mean` or :func:`~mirrorsim.cloning.predict.mlp_output`, on
its arrays), mapped into world units by the perception's own ``to_world`` (the recaller's call,
in Python), and the episode runs as a table of those targets (:data:`~mirrorsim.kernels.TABLE`),
each distinct one's command made by the inverse model as ever. In solo recall the imitator
perceives itself, so its targets follow its own steps: that keeps the Python loop (the log says
so, once); a per-step command from Python would cost about what the Python step does.
"""

from __future__ import annotations

import ctypes
import functools
import glob
import os
from typing import Any, NamedTuple

import mujoco
import numpy as np
from _mirrorsim_plugins import perception as minmax_plugin

from mirrorsim.cloning import predict as _predict
from mirrorsim.cloning.drivers import ClonedTargetsKernel, compiled_arrays
from mirrorsim.cloning.predict import knn_mean, mlp_output
from mirrorsim.compiled import native, njit
from mirrorsim.compiled import recall_steps as _recall_kernel
from mirrorsim.compiled.recall_steps import note_step, note_winner, recognise, remembered_or_nearest
from mirrorsim.errors import StimulusError
from mirrorsim.kernels import NEAREST, TABLE, PerceptionKernel, RecallKernel

from . import interaction, perception, step
from . import pid as pid_module
from .inverse_model import PIDKernel

# the world's step functions, compiled in place (the very objects the world's step calls)
pid_module.compiled()
perception.compiled()
step.compiled()
#: the ``minmax`` perception's step (:func:`_mirrorsim_plugins.perception.minmax_step`), compiled
#: where the perception runs it: the very function a declared :class:`~mirrorsim.kernels.
#: PerceptionKernel` stands for
minmax_step = minmax_plugin.compiled_step()
#: the files of the compiled functions the loop calls: a change in any compiles it afresh
DEPENDS = (
    minmax_plugin.__file__,
    pid_module.__file__,
    interaction.__file__,
    perception.__file__,
    step.__file__,
    _recall_kernel.__file__,
    *_recall_kernel.DEPENDS,
    _predict.__file__,
    *_predict.DEPENDS,
)

# Why the loop returned.
DONE, ATTACH, NONFINITE, NEED_COMMAND, NEED_INDEX, KEEP_FRAME = range(6)
#: Steps a call of the loop runs at most (~0.1 s): a signal (Ctrl-C) is handled between calls.
SLICE = 5000
# Where it resumes within a step (LOOP's stage).
AT_START, AFTER_HAND = range(2)
#: The addresses of MuJoCo's functions the loop calls (:func:`_mujoco_functions`), by index.
MJ_STEP1, MJ_STEP2, QUAT2VEL = range(3)
#: the loop's own state, read and written (the world's is its own records, the recaller's its
#: kernel's ``state``, :data:`mirrorsim.kernels.RECALL_STATE`): the episode's step and where
#: within it the loop resumes; the recall kernel's target whose command it needs (``nearest``)
LOOP = np.dtype([(name, np.int64) for name in ("step", "stage", "need_row")])
#: the loop's settings, fixed for the episode: what turns a perception into a command (the
#: recall kernel's mode, :data:`mirrorsim.kernels.NETWORK` ...); whether it keeps the own body's
#: view and the perception for the mirror activation; whether the perception is noisy; the
#: nearest control's memo steps and whether it records what it first finds; every how many steps
#: a video frame is kept (0: none); the novelty threshold (squared); the perception noise's sd
SETTINGS = np.dtype(
    [
        ("mode", np.int64),
        ("keep_own", np.int64),
        ("keep_seen", np.int64),
        ("noisy", np.int64),
        ("memo_steps", np.int64),
        ("record_found", np.int64),
        ("keep_every", np.int64),
        ("novel_sq", np.float64),
        ("sd", np.float64),
    ]
)


class Natives(NamedTuple):
    """What the loop calls by address: MuJoCo's functions (:data:`MJ_STEP1` ...), numpy's BLAS
    (:func:`mirrorsim.compiled.native.numpy_blas`), the imitator's model's and data's addresses."""

    fns: tuple
    blas: tuple
    ptrs: tuple


class WorldRecords(NamedTuple):
    """The world's records the loop changes in place (and reads), and the demonstrator's
    performance: :data:`.step.STEP_STATE`, :data:`.step.STEP_PARAMS`, the imitator's PID's state
    and gains (:mod:`.pid`) and its joints' angles, velocities and torques it reads and writes,
    the hands' (:data:`.interaction.HAND`) and the views' (:data:`.perception.VIEW`); what the
    imitator sees of the demonstrator after each step (:attr:`.performance.Performance.views`)."""

    step_state: np.ndarray
    step_params: np.ndarray
    pid_state: np.ndarray
    pid_gains: np.ndarray
    angles: np.ndarray
    velocities: np.ndarray
    torques: np.ndarray
    hands: np.ndarray
    views: np.ndarray
    played: np.ndarray


class MuJoCoArrays(NamedTuple):
    """The imitator's MuJoCo data's (and model's) arrays the loop reads and writes."""

    qpos: np.ndarray
    qvel: np.ndarray
    xpos: np.ndarray
    xmat: np.ndarray
    site_xpos: np.ndarray
    eq_active: np.ndarray
    body_gravcomp: np.ndarray


class RecallArrays(NamedTuple):
    """The recall's, from the kernels the components declared: the perception's scaling
    (``lo``, ``span``: its :class:`~mirrorsim.kernels.PerceptionKernel`) and its episode's
    noise; the recall kernel's network (weights, half squared norms; placeholders without one),
    coupling, a table's row of each step and its state (one record of
    :data:`mirrorsim.kernels.RECALL_STATE`, changed in place); the commands of the recall
    kernel's targets (:data:`~.inverse_model.COMMAND`, the inverse model's
    :class:`~.inverse_model.PIDKernel`'s)."""

    lo: np.ndarray
    span: np.ndarray
    noise: np.ndarray
    weights: np.ndarray
    half_sq: np.ndarray
    coupling: np.ndarray
    commands: np.ndarray
    rows: np.ndarray
    state: np.ndarray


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
    """The ``nearest`` control's (:mod:`mirrorsim.controls.nearest.step`): its search arrays, its
    memo, what its first search finds, and ``decided``: the largest squared distance it accepted and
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
    hands, views, played = world.hands, world.views, world.played
    qpos, qvel, xpos, xmat = data.qpos, data.qvel, data.xpos, data.xmat
    site_xpos, eq_active, gravcomp = data.site_xpos, data.eq_active, data.body_gravcomp
    lo, span, noise, rows = recall.lo, recall.span, recall.noise, recall.rows
    s, x, scores = scratch.stimulus, scratch.x, scratch.scores
    lp, st, ws, wp = loop[0], settings[0], step_state[0], step_params[0]
    rs = recall.state[0]
    noisy = st["noisy"] != 0
    commands = recall.commands
    postures, grasps, known = commands["posture"], commands["grasp"], commands["known"]
    desired = ws["desired"]
    while lp["step"] < stop:
        t = lp["step"]
        if lp["stage"] == AT_START:
            # observe: what the imitator sees (the demonstrator replayed, or in solo itself),
            # its own body
            if wp["perceive_self"]:
                _view(fns, blas, s, views, 1, qpos, qvel, xmat)
            else:
                s[:] = played[t]
            if st["keep_own"]:
                _view(fns, blas, trace.own[t], views, 1, qpos, qvel, xmat)
            # the imitator: perception (the minmax plug-in's own step)
            if not minmax_step(s, lo, span, noise[t if noisy else 0], st["sd"], noisy, x):
                return NONFINITE
            if st["mode"] == TABLE:  # no network: this step's row of the table
                winner = -1
                k = rows[t]
            elif st["mode"] == NEAREST:  # the nearest learnt stimulus, if not novel
                i, d2, searched = remembered_or_nearest(
                    blas, x, t, st["memo_steps"], rs["indexed"], rs["nearest_last"], search.near,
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
                    rs["searched"] += 1
                note_step(search.decided, search.found, st["record_found"], t, x, i, d2,
                          winner >= 0)  # fmt: skip
                rs["nearest_last"] = i
            else:  # GrowWhenRequired.recognise, then MirrorSystem.recall's bookkeeping
                winner = recognise(blas, recall.weights, recall.half_sq, st["novel_sq"], x, scores)
                rs["last_winner"], rs["run_length"] = note_winner(
                    rs["last_winner"], rs["run_length"], winner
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
            # HumanoidWorld.step, the imitator's body (Body.advance): the physics, then the
            # boundary conditions
            for _ in range(wp["substeps"]):
                pid_module.pid_step(pid_state, world.pid_gains, world.angles, world.velocities,
                                    world.torques)  # fmt: skip
                native.call_pp(fns[MJ_STEP2], ptrs[0], ptrs[1])
                native.call_pp(fns[MJ_STEP1], ptrs[0], ptrs[1])
            lp["stage"] = AFTER_HAND
            if interaction.hand_step(hands, 1, desired[1] != 0, eq_active, gravcomp, xpos,
                                     site_xpos):  # fmt: skip
                return ATTACH
        ws["t"] += 1
        step.trace_row(trace.records, t, 1, step_state, hands, views, xpos, site_xpos, eq_active)
        lp["step"] = t + 1
        lp["stage"] = AT_START
        if st["keep_every"] > 0 and t % st["keep_every"] == 0:
            return KEEP_FRAME  # a frame for the video, kept in Python
    return DONE


def recall_episode(
    world, run, learner, steps: int, selfrec, keep=None
) -> dict[str, np.ndarray] | None:
    """The trace of a recall episode of ``steps`` steps, just begun (``Run.begin_episode``), run
    compiled; None where its components do not all declare a kernel this loop takes
    (:mod:`mirrorsim.kernels`; the run's log then says which, once) or the episode is not one
    it reproduces (the caller then steps it in Python).

    Args:
        world: the :class:`~.world.HumanoidWorld`.
        run: the :class:`~mirrorsim.engine.scheduler.Run`.
        learner: the run's imitator, recalling.
        steps: the episode's steps.
        selfrec: the episode's :class:`~mirrorsim.engine.mirror_activation.SelfRecognition`, or
        None. keep: the episode's frame keeper (``keep(step)`` every ``keep.every`` steps), or None.
    """
    played = world.performance
    if played is None or played.steps < steps:  # (not a replayed recall)
        return None
    plan = recall_plan(world, run, learner, steps)
    if plan is None:
        return None
    imit = world.bodies[1]
    d, m, pid = imit.data, imit.model, imit.pid
    dim = world.stimulus_dim
    pk = plan.perception
    # the episode's random draws, made at once where the Python loop makes one a step
    noise_row = world.draw_observation_noise(steps)
    sd = pk.sd
    noise = learner.rng.standard_normal((steps, dim)) if sd > 0 else np.zeros((1, 1))
    if plan.cloned is not None:  # the cloned targets of the replayed view, predicted now
        plan.use(cloned_table(plan.cloned, pk, played.views, noise, steps))
    rk = plan.recall
    keep_own = selfrec is not None
    keep_seen = keep_own and selfrec.needs_seen
    own = np.empty((steps if keep_own else 1, dim))
    seen = np.empty((steps if keep_seen else 1, dim))
    records = np.empty(steps, dtype=step.TRACE)
    winners = np.empty(steps, dtype=np.int64)
    loop = np.zeros(1, dtype=LOOP)
    lp = loop[0]
    lp["stage"], lp["need_row"] = AT_START, -1
    settings = np.array(
        [(rk.mode, keep_own, keep_seen, sd > 0, rk.memo_steps, rk.record_found,
          0 if keep is None else int(keep.every), rk.novel_sq, sd)],
        dtype=SETTINGS,
    )  # fmt: skip
    natives = Natives(plan.fns, plan.blas, (m._address, d._address))
    world_records = WorldRecords(
        world.step_state, world.step_params, pid.state, pid.gains, pid.angles, pid.velocities,
        pid.torques, world.hand_records, world.view_records, played.views,
    )  # fmt: skip
    data = MuJoCoArrays(d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.eq_active, m.body_gravcomp)
    recall = RecallArrays(pk.lo, pk.span, noise, rk.weights, rk.half_sq, rk.coupling,
                          plan.commands, rk.rows, rk.state)  # fmt: skip
    trace = TraceArrays(records, winners, own, seen)
    # the last step's raw view (the run's last observation) and perception
    scratch = Scratch(np.empty(dim), np.empty(dim), np.empty(max(len(rk.weights), 1)))
    search = Search(rk.search, rk.memo, rk.found, rk.decided)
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
            plan.inverse.make(plan.commands, i, rk.target(i))
            continue  # the step again: nothing of it was changed
        if why == KEEP_FRAME:  # the world and the learner as the Python loop has them then
            t = int(lp["step"]) - 1
            learner.winner = int(winners[t])
            keep(t)
            continue
        if why == NEED_INDEX:  # a perception the remembered search does not answer
            search = search._replace(near=rk.index())  # built as the Python loop builds it
            continue
        imit.hand.attach()  # (it resumes after the hand)
    # the recaller and the learner as the Python loop leaves them: the recall kernel handed
    # back (the world's, the PID's and the hands' records are changed in place; the inverse
    # model's kernel keeps no state)
    learner.recaller.resume(rk if plan.cloned is None else plan.cloned, steps)
    learner.winner = int(winners[-1]) if steps else -1
    learner.perceived = scratch.x.copy()  # the last step's perception
    if steps:  # the last observation, as the Python loop leaves it (its state read too late)
        run.observation = world.observation_of(scratch.stimulus.copy(), noise_row, world.t - 1)
    if keep_own:
        selfrec.keep_all(own, seen if keep_seen else None)
    out: dict[str, Any] = {}
    for key in ("wrist", "glass", "mouth"):
        out[f"demo_{key}"] = played.trace[f"demo_{key}"][1 : steps + 1]  # (replayed)
        out[f"imit_{key}"] = records[key][:, 1]
    for key in ("attached", "desired", "goals"):  # (the records' 0 / 1)
        out[f"demo_{key}"] = played.trace[f"demo_{key}"][1 : steps + 1]
        out[f"imit_{key}"] = records[key][:, 1].astype(bool)
    out["winner"] = winners
    return {key: np.ascontiguousarray(value) for key, value in out.items()}


class RecallPlan:
    """The kernels the components declared for one recall episode (:mod:`mirrorsim.kernels`):
    the perception's (:class:`~mirrorsim.kernels.PerceptionKernel`), the recaller's
    (:class:`~mirrorsim.kernels.RecallKernel`: its mode, targets in world units, network arrays
    and state) and the inverse model's (:class:`~.inverse_model.PIDKernel`), with the commands
    of the recall kernel's targets (:data:`~.inverse_model.COMMAND`, by the inverse model's
    kernel: all made now, or, for the ``nearest`` control, each when first found).

    A cloned recaller's kernel (:class:`~mirrorsim.cloning.drivers.ClonedTargetsKernel`,
    :attr:`cloned`) becomes a recall kernel once the episode's noise is drawn
    (:func:`cloned_table`, :meth:`use`); until then :attr:`recall` is None."""

    def __init__(
        self,
        perception: PerceptionKernel,
        recall: RecallKernel | ClonedTargetsKernel,
        inverse: PIDKernel,
    ):
        self.blas, self.fns = native.numpy_blas(), _mujoco_functions()
        self.perception, self.inverse = perception, inverse
        self.cloned = recall if isinstance(recall, ClonedTargetsKernel) else None
        self.recall: RecallKernel | None = None
        self.commands: np.ndarray | None = None
        if self.cloned is None:
            self.use(recall)

    def use(self, recall: RecallKernel) -> None:
        """Run the episode with ``recall``: its targets' commands made (all now, or for the
        ``nearest`` control each when first found)."""
        self.recall = recall
        self.commands = self.inverse.table(recall.targets, made=recall.mode != NEAREST)


def recall_plan(world, run, learner, steps: int) -> RecallPlan | None:
    """The plan of the learner's recall for the compiled loop, or None where its components do
    not declare what the loop takes (said in the run's log, once: the first component that
    declares none) or the episode (or this platform) is not one the loop reproduces."""
    from mirrorsim.engine.agent import Imitator
    from mirrorsim.kernels import imitator_kernels

    if world.velocity_scale is not None:  # the tanh encoding: a view the loop does not compute
        return None
    if not isinstance(learner, Imitator) or type(learner).step is not Imitator.step:
        return None
    if native.numpy_blas() is None or _mujoco_functions() is None:
        return None
    dim = world.stimulus_dim

    def accept(pk: PerceptionKernel, ik: PIDKernel) -> str | None:
        if pk.dim != dim:
            return f"the perception's kernel is {pk.dim}-dimensional, the stimulus {dim}"
        return None

    kernels = imitator_kernels(
        learner, steps, PIDKernel, accept, (RecallKernel, ClonedTargetsKernel)
    )
    if isinstance(kernels, str):
        run.recall_in_python(kernels)
        return None
    pk, ik, rk = kernels
    if isinstance(rk, ClonedTargetsKernel):
        amiss = _cloned_amiss(world, rk, dim)
        if amiss is not None:
            run.recall_in_python(amiss)
            return None
    return RecallPlan(pk, rk, ik)


# -- the behaviour-cloning baselines' targets (ClonedTargets), predicted for the episode -----------


def _cloned_amiss(world, kernel: ClonedTargetsKernel, dim: int) -> str | None:
    """What keeps a cloned recaller's targets out of this loop, in words, or None."""
    if world.step_params["perceive_self"][0]:
        return (
            "the cloned baseline's targets follow the imitator's own view in solo recall: "
            "they are predicted for the compiled loop only from the demonstrator's replayed view"
        )
    learner = kernel.learner
    first = learner.arrays[0]  # (a kNN's inputs, (N, dim); an MLP's first weights, (dim, hidden))
    inputs = first.shape[1] if learner.kind == "knn" else first.shape[0]
    if inputs != dim:
        return f"the cloned baseline's learner takes {inputs}-D perceptions, the stimulus {dim}-D"
    return None


@njit(nogil=True, depends=DEPENDS)
def _cloned_predictions(is_knn, knn, mlp, seen, lo, span, noise, sd, noisy, x, out, warm):
    """The cloned learner's predictions (network units) of the perceptions of ``seen``'s rows,
    into ``out``'s, in step order, as :class:`~mirrorsim.cloning.drivers.ClonedTargets` makes
    them a step: the perception (``minmax_step``, row ``t`` of ``noise``), then the learner's
    prediction on its arrays (:func:`mirrorsim.cloning.predict.knn_mean`, its last neighbours
    bounding the next search from the second on where ``warm``, or
    :func:`~mirrorsim.cloning.predict.mlp_output`). Returns the rows predicted: all of ``out``'s,
    or fewer where the next row holds a NaN or inf (the loop raises at that step)."""
    knn_arrays, knn_scratch = knn
    (w1, b1, w2, b2), (hidden, _) = mlp
    for t in range(out.shape[0]):
        if not minmax_step(seen[t], lo, span, noise[t if noisy else 0], sd, noisy, x):
            return t
        if is_knn:
            knn_mean(knn_arrays, x, knn_scratch, out[t], warm)
            warm = True
        else:
            mlp_output(w1, b1, w2, b2, x, hidden, out[t])
    return out.shape[0]


def cloned_table(
    kernel: ClonedTargetsKernel, pk: PerceptionKernel, seen: np.ndarray, noise: np.ndarray, steps
) -> RecallKernel:
    """The recall kernel of a cloned recaller's episode of ``steps`` steps: a table
    (:data:`~mirrorsim.kernels.TABLE`) of each distinct target and each step's row. The targets:
    :func:`_cloned_predictions` of the perceptions of ``seen``'s rows (the replayed view) with
    ``noise`` (the episode's, drawn at once), each mapped by the kernel's ``to_world`` (the
    perception's, as the recaller calls it). From the first NaN or inf in the view on, a step
    gets row 0 (the loop raises at that step before it acts, as the Python loop does)."""
    learner = kernel.learner
    out = np.empty((steps, learner.out_dim))
    knn, mlp = compiled_arrays(learner, classify=False)
    x = np.empty(pk.dim)
    predicted = _cloned_predictions(learner.kind == "knn", knn, mlp, seen, pk.lo, pk.span, noise,
                                    pk.sd, pk.sd > 0, x, out, learner.warm)  # fmt: skip
    rows = np.zeros(max(steps, 1), dtype=np.int64)
    found: dict[bytes, int] = {}
    targets = []
    for t in range(predicted):
        target = np.asarray(kernel.to_world(out[t]), dtype=float)
        row = found.setdefault(target.tobytes(), len(targets))
        if row == len(targets):
            targets.append(target)
        rows[t] = row
    dim = len(targets[0]) if targets else pk.dim
    return RecallKernel(TABLE, np.array(targets).reshape(len(targets), dim), rows=rows)


# -- the demonstrator's performance (performance.perform), compiled ------------------------------


class Script(NamedTuple):
    """The demonstrator's script of an episode (:class:`~.demonstrator.Plan`): its PID targets
    and attachment wishes, a row a step."""

    targets: np.ndarray
    wishes: np.ndarray


class Performed(NamedTuple):
    """What a performance keeps after each step (:class:`~.performance.Performance`): the view
    of the demonstrator, its ``qpos``, its trace records (:data:`.step.TRACE`, body 0)."""

    seen: np.ndarray
    qpos: np.ndarray
    rows: np.ndarray


@njit(nogil=True, depends=DEPENDS)
def _perform_steps(natives, stop, loop, world, data, script, out):  # pragma: no cover - compiled
    """The demonstrator's steps of :func:`.performance.perform_steps` from ``loop.step``
    (entering it at ``loop.stage``) to ``stop``, in its order and by the same functions: the
    script's row, :func:`.step.act`, :meth:`.body.Body.advance` (the PID, ``mj_step2`` then
    ``mj_step1``, the boundary conditions), then what is kept of the step. Returns
    :data:`DONE`, or :data:`ATTACH` where the hand must take hold of its glass (in Python)."""
    fns, blas, ptrs = natives.fns, natives.blas, natives.ptrs
    step_state, step_params, pid_state = world.step_state, world.step_params, world.pid_state
    hands, views = world.hands, world.views
    qpos, qvel, xpos, xmat = data.qpos, data.qvel, data.xpos, data.xmat
    site_xpos, eq_active, gravcomp = data.site_xpos, data.eq_active, data.body_gravcomp
    lp, ws, wp = loop[0], step_state[0], step_params[0]
    desired = ws["desired"]
    n = script.targets.shape[0]
    while lp["step"] < stop:
        t = lp["step"]
        if lp["stage"] == AT_START:
            p = step.script_row(t, n)
            step.act(step_state, pid_state, 0, script.targets[p], script.wishes[p])
            for _ in range(wp["substeps"]):
                pid_module.pid_step(pid_state, world.pid_gains, world.angles, world.velocities,
                                    world.torques)  # fmt: skip
                native.call_pp(fns[MJ_STEP2], ptrs[0], ptrs[1])
                native.call_pp(fns[MJ_STEP1], ptrs[0], ptrs[1])
            lp["stage"] = AFTER_HAND
            if interaction.hand_step(hands, 0, desired[0] != 0, eq_active, gravcomp, xpos,
                                     site_xpos):  # fmt: skip
                return ATTACH
        ws["t"] += 1
        _view(fns, blas, out.seen[t + 1], views, 0, qpos, qvel, xmat)
        out.qpos[t + 1, :] = qpos
        step.trace_row(out.rows, t + 1, 0, step_state, hands, views, xpos, site_xpos, eq_active)
        lp["step"] = t + 1
        lp["stage"] = AT_START
    return DONE


def perform(world, body, plan, steps: int, state, seen, qpos, rows) -> bool:
    """:func:`.performance.perform_steps`' steps after the first row in one compiled loop, into
    ``seen``, ``qpos`` and ``rows`` (row 0 filled by the caller); False (nothing done) where it
    does not reproduce them: the tanh encoding (a view the loop does not compute), no MuJoCo or
    BLAS functions found."""
    fns, blas = _mujoco_functions(), native.numpy_blas()
    if world.velocity_scale is not None or fns is None or blas is None:
        return False
    m, d, pid = body.model, body.data, body.pid
    natives = Natives(fns, blas, (m._address, d._address))
    records = WorldRecords(
        state, world.step_params, pid.state, pid.gains, pid.angles, pid.velocities, pid.torques,
        world.hand_records, world.view_records, seen,
    )  # fmt: skip
    data = MuJoCoArrays(d.qpos, d.qvel, d.xpos, d.xmat, d.site_xpos, d.eq_active, m.body_gravcomp)
    script = Script(np.ascontiguousarray(plan.targets), plan.desired.astype(np.bool_))
    out = Performed(seen, qpos, rows)
    loop = np.zeros(1, dtype=LOOP)
    lp = loop[0]
    lp["stage"] = AT_START
    while True:
        stop = min(steps, int(lp["step"]) + SLICE)
        why = _perform_steps(natives, stop, loop, records, data, script, out)
        if why == DONE:
            if stop < steps:
                continue
            return True
        body.hand.attach()  # (it resumes after the hand)
