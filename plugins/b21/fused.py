"""A B21 recall episode in one compiled loop, bit for bit the Python loop's.

The scheduler's step loop (:meth:`mirrorsim.engine.scheduler.Run._episode`) calls, per recall step,
the perception, the recaller, the inverse model and :meth:`~.world.B21World.step`, each from
Python. This module runs the episode's steps in one compiled call, in the same order and calling
the same compiled functions as the Python step does, for an imitator whose components declare
the kernels it takes (:mod:`mirrorsim.kernels`, whatever their classes): the perception a
:class:`~mirrorsim.kernels.PerceptionKernel` (the ``minmax`` plug-in's), the recaller a
:class:`~mirrorsim.kernels.RecallKernel` (the learned mirror system of a network and schema
update that declare theirs, the GWR and ``single``; the ``shuffled``, ``nearest``,
``snapshot`` and constant controls), the inverse model a :class:`~.rules.RulesKernel` (the
``b21_rules``); and for the world's two baselines (``handcrafted``; ``random``: the wanderer)
and the cloned commands of the behaviour-cloning baselines (``bc_knn``, ``bc_mlp``: a
:class:`~mirrorsim.cloning.drivers.ClonedKernel`), with the analytic sonar. A component that
declares none keeps the Python loop, and the run's log says which
(:meth:`~mirrorsim.engine.scheduler.Run.recall_in_python`). Each kernel's state is handed back
when the episode is over (the recaller's ``resume(kernel, steps)``, the rules'
``resume(kernel, asked, target)``, the cloned commands' ``resume(kernel, steps)``):

* the perception (``minmax_step`` of ``plugins/perception.py``, compiled where the plug-in
  compiles it): the episode's perception noise drawn at once (``standard_normal((T, dim))`` is
  the stream of T one-step draws), the finite check, the scaling;
* the recaller (the engine's side, :mod:`mirrorsim.compiled.recall_steps`): the GWR's recognition,
  the mirror system's winner bookkeeping (:func:`mirrorsim.engine.recognition.note_winner`), the
  ``nearest`` control's search and memo;
* the rules (:func:`.rules.rule_command`; each target's goal read before the episode by
  :func:`.rules.goal_numbers`, the rules' memo of goals left as the Python loop leaves it), or
  the hand-crafted follower (:func:`.wallfollow.handcrafted_command`), or a cloned learner's
  command (the perception's step, then :func:`mirrorsim.cloning.predict.knn_class` or
  :func:`~mirrorsim.cloning.predict.mlp_class` on its fitted arrays);
* the world's step: :func:`.motion.arbitrate` on the world's own step state record
  (``world.step_state``, changed in place), the drive (:func:`.arena.heading_velocity`),
  pymunk's ``cpSpaceStep`` on the same space (:mod:`.chipmunk`), the analytic sonar and its
  noise (:mod:`.sonar`; the world generator's only draw in a recall step, drawn for the episode
  at once: ``normal(0, s, (T, n))``), the energy (:func:`.energy.step_energy`), the trace.

What it cannot do it hands back to Python and resumes: the wanderer's draws (``rng.integers`` is
not batch-equivalent: :class:`~.wander.Wanderer` itself runs, in Python, whenever it must draw)
and the ``nearest`` search's index (built when a remembered search first fails to answer). A
call runs at most :data:`SLICE` steps, so a Ctrl-C is taken within ~0.1 s. Anything else
(a component that declares no kernel, another sonar model, observer step hooks, frames kept for
a video, a baseline other than those four, a world subclass that overrides the step, a platform
whose C calling convention for chipmunk's ``cpVect`` is not checked here) keeps the Python
loop: :func:`recall_episode` answers None.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from _mirrorsim_plugins import perception as _perception

from mirrorsim.cloning import predict as _predict
from mirrorsim.cloning.predict import knn_class, mlp_class
from mirrorsim.compiled import native, njit, records
from mirrorsim.compiled import recall_steps as _recall_kernel
from mirrorsim.compiled.recall_steps import note_step, note_winner, recognise, remembered_or_nearest
from mirrorsim.errors import StimulusError
from mirrorsim.kernels import NEAREST, NETWORK, TABLE, RecallKernel, imitator_kernels

from . import arena as _arena
from . import chipmunk as _chipmunk
from . import energy as _energy
from . import motion as _motion
from . import rules as _rules
from . import sonar as _sonar
from . import wallfollow as _wallfollow
from .actions import ACTIONS, STOP
from .arena import heading_of, heading_velocity
from .chipmunk import (
    GET_ANGLE,
    GET_POSITION,
    SET_ANGULAR_VELOCITY,
    SET_VELOCITY,
    SPACE_STEP,
    call_d,
    call_pd,
    call_pv,
    call_vect,
)
from .config import RulesConfig
from .energy import step_energy
from .motion import arbitrate
from .rules import GOAL, RulesKernel, goal_numbers, rule_command, rules_record
from .sonar import analytic_ranges, clip_noise
from .wallfollow import handcrafted_command

#: the ``minmax`` perception's step (:func:`_mirrorsim_plugins.perception.minmax_step`), compiled
#: where the perception runs it: the very function a declared :class:`~mirrorsim.kernels.
#: PerceptionKernel` stands for
minmax_step = _perception.compiled_step()
#: the files of the compiled functions the loop calls: a change in any compiles it afresh
DEPENDS = (
    _perception.__file__,
    _recall_kernel.__file__,
    *_recall_kernel.DEPENDS,
    _arena.__file__,
    _chipmunk.__file__,
    _energy.__file__,
    _motion.__file__,
    _sonar.__file__,
    *_motion.DEPENDS,
    *_rules.DEPENDS,
    _rules.__file__,
    _wallfollow.__file__,
    _predict.__file__,
    *_predict.DEPENDS,
)

# Why the loop returned.
DONE, NONFINITE, NEED_WANDER, NEED_INDEX = range(4)
#: Steps a call of the loop runs at most (~0.1 s): a signal (Ctrl-C) is handled between calls.
SLICE = 5000
#: the loop's own state, read and written (the world's is its ``step_state``, the recaller's
#: its kernel's ``state``, :data:`mirrorsim.kernels.RECALL_STATE`): the episode's step; the
#: wanderer's move and the steps it holds it, and whether Python's wanderer drew this step's
#: move; the hand-crafted follower's side (0 for None); the step's winner; whether a cloned
#: kNN's last neighbours bound its next search (``Learner.warm``)
LOOP = np.dtype(
    [
        (name, np.int64)
        for name in ("step", "wander_action", "wander_left", "wandered", "hand_side", "winner",
                     "clone_warm")
    ]
)  # fmt: skip
#: the loop's settings, fixed for the episode: what drives the robot (:data:`NETWORK` ...),
#: whether the perception and the sonar are noisy, the nearest control's memo steps, whether
#: it records what it found, the novelty threshold (squared) and the perception noise's
#: deviation; a cloned learner's kind (:data:`CLONED_KNN`, :data:`CLONED_MLP`) and classes
SETTINGS = np.dtype(
    [
        ("mode", np.int64),
        ("clone_kind", np.int64),
        ("clone_classes", np.int64),
        ("perception_noisy", np.int64),
        ("sonar_noisy", np.int64),
        ("memo_steps", np.int64),
        ("record_found", np.int64),
        ("novel_sq", np.float64),
        ("perception_sd", np.float64),
        ("arena_size", np.float64),
    ]
)
# SETTINGS' mode: what turns a perception into a target (the engine's recall kernel modes,
# :data:`mirrorsim.kernels.NETWORK` ...), or the baseline that drives the robot
HANDCRAFTED, RANDOM, CLONED = NEAREST + 1, NEAREST + 2, NEAREST + 3
#: SETTINGS' clone_kind: the cloned learner's prediction
CLONED_KNN, CLONED_MLP = range(2)
#: the trace's keys, in the order ``B21World.trace`` gives them (then ``winner``)
KEYS = ("x", "y", "heading", "energy", "avoidance", "avoidance_onset", "interrupt",
        "interrupt_onset", "command", "in_sight", "human_x", "human_y")  # fmt: skip


# -- the world -----------------------------------------------------------------------------------
@njit(depends=DEPENDS)
def _sense(fns, ptrs, settings, sonar, energy, r, pose, noise_row):  # pragma: no cover - compiled
    """``B21World._sense`` (recall, the human absent): the pose, the analytic sonar plus noise
    into ``r``; the step's energy. ``sonar``: (directions, ring); ``energy``: the world's
    ``energy_params``."""
    directions, ring = sonar
    x, y = call_vect(fns[GET_POSITION], ptrs[0])
    heading = heading_of(call_d(fns[GET_ANGLE], ptrs[0]))
    pose[0], pose[1], pose[2] = x, y, heading
    analytic_ranges(x, y, heading, settings[0].arena_size, directions, ring, r)
    if settings[0].sonar_noisy:  # SonarArray.add_noise
        clip_noise(r, noise_row, ring[0].max_range, r)
    return step_energy(x, y, heading, energy[0], energy[1], energy[2], energy[3], energy[4])


# -- the imitator --------------------------------------------------------------------------------
@njit(depends=DEPENDS)
def _imitate(blas, loop, settings, sonar, rules, r, percept, recall, goals, x, near, memo, found,
             decided, scores):  # fmt: skip
    """The imitator's step ``loop.step``: the perception of the sonar ``r`` into ``x``, the
    recaller (its winner into ``loop.winner``, its state the recall kernel's), the rules or the
    wanderer: the command; -1 where the wanderer must draw, -2 where the search needs its
    index, -3 for a NaN or inf in the sonar (then nothing of the step is changed)."""
    lp, st = loop[0], settings[0]
    sectors, directions, ring = sonar
    lo, span, noise, _ = percept
    weights, half_sq, coupling, rows, state = recall
    rs = state[0]
    t = lp.step
    # the imitator: perception (the minmax plug-in's own step)
    noisy = st.perception_noisy != 0
    if not minmax_step(r, lo, span, noise[t if noisy else 0], st.perception_sd, noisy, x):
        return -3
    # the recaller: its winner and the target's row (nothing kept until the command is made)
    searched, i, d2 = False, -1, 0.0
    if st.mode == TABLE:  # a control's target of this step
        winner = -1
        k = rows[t]
    elif st.mode == NEAREST:
        i, d2, searched = remembered_or_nearest(
            blas, x, t, st.memo_steps, rs.indexed, rs.nearest_last, near, memo
        )
        if i == -2:
            return -2
        winner = i if d2 <= st.novel_sq else -1
        k = winner
    else:  # GrowWhenRequired.recognise
        winner = recognise(blas, weights, half_sq, st.novel_sq, x, scores)
        k = coupling[winner] if winner >= 0 else -1
    # the inverse model: the rules toward the target, or wandering
    if k < 0:
        if lp.wandered:  # Python's Wanderer drew this step's move
            lp.wandered = 0
        elif lp.wander_left <= 0:
            return -1
        else:
            lp.wander_left -= 1
        command = lp.wander_action
    else:
        command = rule_command(r, goals, k, sectors, directions, ring, rules)
    # the recaller's bookkeeping
    if st.mode == NEAREST:
        if searched:
            rs.searched += 1
        note_step(decided, found, st.record_found, t, x, i, d2, winner >= 0)
        rs.nearest_last = i
    elif st.mode == NETWORK:  # MirrorSystem.recall's
        rs.last_winner, rs.run_length = note_winner(rs.last_winner, rs.run_length, winner)
    lp.winner = winner
    return command


# -- a cloned learner's command -------------------------------------------------------------------
@njit(depends=DEPENDS)
def _cloned(loop, settings, percept, clone, r, x):  # pragma: no cover - compiled
    """:meth:`~mirrorsim.cloning.drivers.ClonedCommands.__call__` at step ``loop.step``: the
    perception of the sonar ``r`` into ``x`` (the minmax plug-in's own step), the learner's
    class (its own compiled prediction, on its arrays), that class's command; (False, 0) for a
    NaN or inf in the sonar (nothing changed). ``clone``: the kNN's arrays and scratch, the
    MLP's, the votes and each class's command (:func:`_clone_arrays`; the learner's own)."""
    lp, st = loop[0], settings[0]
    lo, span, noise, _ = percept
    knn, knn_scratch, mlp, mlp_scratch, counts, commands = clone
    noisy = st.perception_noisy != 0
    if not minmax_step(r, lo, span, noise[lp.step if noisy else 0], st.perception_sd, noisy, x):
        return False, 0
    if st.clone_kind == CLONED_KNN:
        c = knn_class(knn, st.clone_classes, x, knn_scratch, counts, lp.clone_warm != 0)
        lp.clone_warm = 1
    else:
        w1, b1, w2, b2 = mlp
        c = mlp_class(w1, b1, w2, b2, x, mlp_scratch[0], mlp_scratch[1])
    return True, commands[c]


# -- the episode ---------------------------------------------------------------------------------
@njit(depends=DEPENDS)
def _steps(fns, ptrs, blas, stop, loop, settings, world, sonar, rules, follow, r, prev, percept,
           recall, goals, trace, x, near, memo, found, decided, clone):  # fmt: skip
    """Run the recall steps from ``loop.step`` to ``stop``; return (why, the step) where it
    stopped. ``world``: its step state, step numbers, motion table and energy numbers;
    ``sonar``: its sectors, directions and ring; ``recall``: the recall kernel's network,
    coupling, table rows and state (:class:`mirrorsim.kernels.RecallKernel`); ``prev``: the
    observation's ranges and pose before the last step (the run's last observation), the pose,
    scratch; ``decided``: the nearest control's largest squared distance accepted and smallest
    rejected so far (``NearestRecall.decided``); ``clone``: a cloned learner's
    (:func:`_cloned`)."""
    lp, st = loop[0], settings[0]
    step_state, step_params, motion, energy = world
    sectors, directions, ring = sonar
    w_noise = percept[3]
    values, winners = trace
    pose, scores = prev[2], prev[3]
    dim = r.shape[0]
    s, dt = step_state[0], step_params[0].dt
    while lp.step < stop:
        t = lp.step
        winner = -1
        if st.mode == HANDCRAFTED:  # a baseline drives: no perception, no recaller
            command, lp.hand_side = handcrafted_command(
                r, lp.hand_side, sectors, directions, ring, follow
            )
        elif st.mode == RANDOM:
            if lp.wandered:  # Python's Wanderer drew this step's move
                lp.wandered = 0
            elif lp.wander_left <= 0:
                return NEED_WANDER, t
            else:
                lp.wander_left -= 1
            command = lp.wander_action
        elif st.mode == CLONED:
            ok, command = _cloned(loop, settings, percept, clone, r, x)
            if not ok:
                return NONFINITE, t
        else:
            command = _imitate(blas, loop, settings, sonar, rules, r, percept, recall, goals, x,
                               near, memo, found, decided, scores)  # fmt: skip
            if command < 0:  # (nothing of the step is changed yet: it starts again)
                return (NEED_WANDER, NEED_INDEX, NONFINITE)[-1 - command], t
            winner = lp.winner
        winners[t] = winner
        # act_learner, then B21World.step: the arbitration, Arena.drive, pymunk's space.step
        s.pending = command
        speed, turn = arbitrate(step_state, r, sectors, step_params, motion)
        vx, vy = heading_velocity(speed, call_d(fns[GET_ANGLE], ptrs[0]))
        call_pv(fns[SET_VELOCITY], ptrs[0], vx, vy)
        call_pd(fns[SET_ANGULAR_VELOCITY], ptrs[0], turn)
        call_pd(fns[SPACE_STEP], ptrs[1], dt)
        # the observation before this step's sensing: the run's last one, if this step is last
        for j in range(dim):
            prev[0][j] = r[j]
        for j in range(3):
            prev[1][j] = pose[j]
        e = _sense(fns, ptrs, settings, (directions, ring), energy, r, pose, w_noise[t])
        # B21World.trace
        row = values[t]
        row[0], row[1], row[2], row[3] = pose[0], pose[1], pose[2], e
        row[4] = float(s.avoiding)
        row[5] = float(s.avoid_onset)
        row[6] = float(s.interrupting)
        row[7] = float(s.interrupt_onset)
        row[8] = float(s.command)
        row[9] = 0.0
        row[10], row[11] = math.nan, math.nan
        lp.step = t + 1
    return DONE, stop


def recall_episode(world, run, learner, steps: int, selfrec, keep=None) -> dict | None:
    """The trace of a recall episode of ``steps`` steps, just begun (``Run.begin_episode``), run
    compiled; None where its components do not all declare a kernel this loop takes
    (:mod:`mirrorsim.kernels`; the run's log then says which, once) or the episode is not one
    it reproduces (the caller then steps it in Python).

    Args:
        world: the :class:`~.world.B21World` (its step methods its own: the world checks).
        run: the :class:`~mirrorsim.engine.scheduler.Run`.
        learner: the run's imitator, recalling, or a baseline's agent driving the robot.
        steps: the episode's steps.
        selfrec: the episode's self-recognition (the B21 has no self-view: None), or None.
        keep: the episode's frame keeper, or None (frames keep the Python loop).
    """
    plan = _plan(world, run, learner, steps, selfrec, keep)
    if plan is None:
        return None
    ptrs = plan.ptrs
    c, sonar = world.config, world.sonar
    dim = sonar.count
    pk, rk = plan.perception, plan.recall
    # the episode's random draws, made at once where the Python loop makes one a step
    sd = pk.sd
    noise = learner.rng.standard_normal((steps, dim)) if sd > 0 else np.zeros((1, 1))
    sonar_noisy = c.sonar_noise > 0
    w_noise = world.rng.normal(0.0, c.sonar_noise, (steps, dim)) if sonar_noisy else None
    if w_noise is None:
        w_noise = np.zeros((steps, 1))
    wander = plan.wanderer
    loop = records(np.zeros(1, dtype=LOOP))
    lp = loop[0]
    lp["wander_action"], lp["wander_left"] = wander.action, wander.left
    lp["hand_side"], lp["winner"] = plan.side(), -1
    clone, kind, classes = _clone_arrays(plan.cloned)
    lp["clone_warm"] = plan.cloned is not None and plan.cloned.learner.warm
    settings = records(np.array(
        [(plan.mode, kind, classes, sd > 0, sonar_noisy, rk.memo_steps, rk.record_found,
          rk.novel_sq, sd, c.arena_size)],
        dtype=SETTINGS,
    ))  # fmt: skip
    rules = plan.rules.rules
    follow = plan.follow_record(world)
    geometry = (sonar.sectors, sonar.directions, sonar.ring)
    goals = records(np.zeros(len(rk.targets), dtype=GOAL))
    _goals_of(rk.targets, geometry, rules, goals)
    ranges, pose0, _ = world.sensed()
    r = np.array(ranges, dtype=float)
    pose = np.array(pose0, dtype=float)
    prev = (np.empty(dim), np.empty(3), pose, np.empty(max(len(rk.weights), 1)))
    values = np.empty((steps, len(KEYS)))
    winners = np.empty(steps, dtype=np.int64)
    x = np.empty(dim)
    world_records = (
        world.step_state,
        world.step_params,
        world.motion,
        np.array(world.energy_params, dtype=float),
    )
    args = [
        loop,
        settings,
        world_records,
        geometry,
        rules,
        follow,
        r,
        prev,
        (pk.lo, pk.span, noise, w_noise),
        (rk.weights, rk.half_sq, rk.coupling, rk.rows, rk.state),
        goals,
        (values, winners),
        x,
        rk.search,
        rk.memo,
        rk.found,
        rk.decided,
        clone,
    ]
    search_arg = 13  # the nearest search's arrays, replaced once the index is built
    while True:
        # at most SLICE steps a call: Python takes a Ctrl-C only between calls
        stop = min(steps, int(lp["step"]) + SLICE)
        why, t = _steps(plan.fns, ptrs, plan.blas, stop, *args)
        if why == DONE:
            if stop < steps:
                continue
            break
        if why == NONFINITE:
            raise StimulusError("stimulus holds NaN or inf")
        if why == NEED_WANDER:  # the wanderer draws its next move, in Python (its generator)
            wander.action, wander.left = int(lp["wander_action"]), int(lp["wander_left"])
            lp["wander_action"] = wander(plan.wander_rng)
            lp["wander_left"], lp["wandered"] = wander.left, 1
            continue
        if why == NEED_INDEX:  # a perception the remembered search does not answer
            args[search_arg] = rk.index()  # built on first use, as the Python loop builds it
            continue
        raise AssertionError(why)  # pragma: no cover
    _hand_back_state(world, run, learner, steps, plan, lp, (r, pose, prev, x), (values, winners))
    out: dict[str, Any] = {key: values[:, j] for j, key in enumerate(KEYS)}
    out["winner"] = winners
    return {key: np.ascontiguousarray(value) for key, value in out.items()}


def _clone_arrays(kernel) -> tuple[tuple, int, int]:
    """The ``clone`` argument of :func:`_steps` (:func:`_cloned`'s arrays) for a cloned learner's
    :class:`~mirrorsim.cloning.drivers.ClonedKernel`, placeholders for the other kind's (or for
    no clone: None), its kind and its classes. The learner's own arrays: the loop predicts into
    them as its Python calls would."""
    from mirrorsim.cloning.drivers import compiled_arrays

    learner = None if kernel is None else kernel.learner
    knn, mlp = compiled_arrays(learner, classify=True)
    if learner is None:
        rows = np.zeros(1, dtype=np.int64)
        return (*knn, *mlp, rows, rows), 0, 0
    commands = np.array([STOP if c is None else c for c in kernel.commands], dtype=np.int64)
    kind = CLONED_KNN if learner.kind == "knn" else CLONED_MLP
    return (*knn, *mlp, learner.counts, commands), kind, int(learner.classes)


@njit(depends=DEPENDS)
def _goals_of(targets, geometry, rules, goals):  # pragma: no cover - compiled
    """:func:`.rules.goal_numbers` of every row of ``targets`` into ``goals``."""
    sectors, directions, ring = geometry
    for g in range(targets.shape[0]):
        goal_numbers(targets[g], sectors, directions, ring, rules, goals, g)


@njit(depends=DEPENDS)
def _commands(currents, geometry, rules, goals, out):  # pragma: no cover - compiled
    sectors, directions, ring = geometry
    for t in range(currents.shape[0]):
        out[t] = rule_command(currents[t], goals, t, sectors, directions, ring, rules)


def rule_commands(inverse_model, currents: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The loop's rules' command for each row of ``currents`` (the sonar) toward the same row of
    ``targets`` (world units), the targets' goals read at once as the loop reads them: what
    ``inverse_model.command(target, observation)`` answers (the tests compare them)."""
    s = inverse_model.sonar
    geometry = (s.sectors, s.directions, s.ring)
    targets = np.ascontiguousarray(targets, dtype=float)
    goals = records(np.zeros(len(targets), dtype=GOAL))
    _goals_of(targets, geometry, inverse_model.rules, goals)
    out = np.empty(len(targets), dtype=np.int64)
    _commands(np.ascontiguousarray(currents, dtype=float), geometry, inverse_model.rules, goals,
              out)  # fmt: skip
    return out


def _hand_back_state(world, run, learner, steps, plan, lp, state, trace) -> None:
    """The world, the space, the learner and the components as the Python loop leaves them: each
    component's kernel handed back (the recaller's ``resume(kernel, steps)``, the inverse
    model's ``resume(kernel, asked, target)``; the world's step state is its own record,
    changed in place)."""
    r, pose, prev, x = state
    values, winners = trace
    wander = plan.wanderer
    wander.action, wander.left = int(lp["wander_action"]), int(lp["wander_left"])
    if plan.follower is not None:
        plan.follower.side = None if lp["hand_side"] == 0 else int(lp["hand_side"])
    if plan.cloned is not None:
        learner.controller.resume(plan.cloned, steps)
    if plan.mode in (NETWORK, TABLE, NEAREST):  # an imitator's components
        learner.recaller.resume(plan.recall, steps)
        learner.inverse_model.resume(plan.rules, plan.recall.rows_asked(winners),
                                     plan.recall.target)  # fmt: skip
    world.arena.after_native_steps()
    world.set_sensed(r.copy(), tuple(float(v) for v in pose), float(values[steps - 1, 3]))
    run.observation = world.observation_of(prev[0].copy(), tuple(float(v) for v in prev[1]))
    if plan.mode in (NETWORK, TABLE, NEAREST):  # (a baseline's winner is always -1)
        learner.winner = int(winners[-1])
        learner.perceived = x.copy()


class RecallPlan:
    """What drives the robot in the compiled loop, for one recall episode: the mode (the recall
    kernel's, or a baseline's: :data:`HANDCRAFTED`, :data:`RANDOM`, :data:`CLONED`) and the
    kernels the components declared (:mod:`mirrorsim.kernels`): the perception's, the
    recaller's (its targets, one a row in world units, each one's goal read off it by
    :func:`_goals_of`), the rules' (:class:`~.rules.RulesKernel`), or the baseline's follower,
    wanderer or cloned learner (its :class:`~mirrorsim.cloning.drivers.ClonedKernel`, and its
    perception's kernel as the plan's)."""

    def __init__(
        self, mode, perception, recall, rules, wanderer, wander_rng, follower=None, cloned=None
    ):
        self.mode, self.perception, self.recall, self.rules = mode, perception, recall, rules
        self.wanderer, self.wander_rng, self.follower = wanderer, wander_rng, follower
        self.cloned = cloned  # a cloned learner's ClonedKernel
        self.blas, self.fns = native.numpy_blas(), _chipmunk.functions()
        self.ptrs: Any = None  # the robot's and the space's chipmunk pointers
        self.follow: np.ndarray | None = None  # the hand-crafted follower's numbers

    def follow_record(self, world) -> np.ndarray:
        """The hand-crafted follower's numbers (its kernel's; the world's, unused, for anything
        else)."""
        if self.follow is None:
            self.follow = world.baselines()["handcrafted"].kernel().record
        return self.follow

    def side(self) -> int:
        """The hand-crafted follower's side (0 for None)."""
        side = None if self.follower is None else self.follower.side
        return 0 if side is None else int(side)


def _clone_amiss(kernel, dim: int) -> str | None:
    """What keeps a cloned learner's commands out of this loop, in words, or None."""
    learner = kernel.learner
    if kernel.perception.dim != dim:
        return f"the cloned baseline's perception is {kernel.perception.dim}-D, the sonar {dim}-D"
    if learner.kind not in ("knn", "mlp") or learner.classes < 1:
        return f"the cloned baseline's {learner.kind!r} is no classifier this loop runs"
    if any(c is not None and (type(c) is not int or c not in ACTIONS) for c in kernel.commands):
        return "the cloned baseline's commands are not all the robot's (forward, left, right, none)"
    return None


def _plan(world, run, learner, steps: int, selfrec, keep) -> RecallPlan | None:
    """The recall's plan for the compiled loop, or None where its components do not declare
    what the loop takes (said in the run's log, once) or the episode (or this platform) is not
    one the loop reproduces."""
    from mirrorsim.engine.agent import Baseline, Imitator

    if selfrec is not None or keep is not None:
        return None
    c, arena = world.config, world.arena
    if c.sonar_model != "analytic" or world.phase != "recall" or arena is None:
        return None
    if steps < 1 or native.numpy_blas() is None or _chipmunk.functions() is None:
        return None
    ptrs = arena.native_handles()
    if ptrs is None:
        return None
    dim = world.sonar.count
    # (the agents' own step is what the loop stands for: a subclass of its own keeps Python)
    if isinstance(learner, Baseline) and type(learner).step is Baseline.step:
        plan = _baseline(world, run, learner, dim)
        if plan is not None:
            plan.ptrs = ptrs
        return plan
    if not isinstance(learner, Imitator) or type(learner).step is not Imitator.step:
        return None

    def accept(pk, ik) -> str | None:
        if pk.dim != dim:
            return f"the perception's kernel is {pk.dim}-dimensional, the sonar {dim}"
        if ik.sonar is not world.sonar:
            return "the inverse model's kernel reads another sonar than the world's"
        return None

    kernels = imitator_kernels(learner, steps, RulesKernel, accept)
    if isinstance(kernels, str):
        run.recall_in_python(kernels)
        return None
    pk, ik, rk = kernels
    plan = RecallPlan(rk.mode, pk, rk, ik, ik.wanderer, ik.rng)
    plan.ptrs = ptrs
    return plan


def _baseline(world, run, agent, dim: int) -> RecallPlan | None:
    """The plan of a baseline driving the robot, or None: its controller declares its kernel
    (``handcrafted``'s :class:`~.wallfollow.FollowerKernel`, ``random``'s wanderer, the cloned
    commands' :class:`~mirrorsim.cloning.drivers.ClonedKernel`)."""
    from mirrorsim.cloning.drivers import ClonedKernel
    from mirrorsim.kernels import PerceptionKernel, declared

    from .wallfollow import FollowerKernel
    from .wander import Wanderer

    controller = agent.controller
    kernel = declared(controller)
    none = PerceptionKernel(np.zeros(dim), np.ones(dim), 0.0)  # (unused: no perception)
    no_recall = RecallKernel(TABLE, np.zeros((0, dim)))
    rules = RulesKernel(rules_record(RulesConfig()), world.sonar, Wanderer(0.5, 1, 1), agent.rng)
    if isinstance(kernel, FollowerKernel) and kernel.sonar is world.sonar:
        # (its wanderer unused: it never wanders)
        plan = RecallPlan(HANDCRAFTED, none, no_recall, rules, rules.wanderer, None, controller)
        plan.follow = kernel.record
        return plan
    if isinstance(kernel, Wanderer):
        return RecallPlan(RANDOM, none, no_recall, rules, kernel, agent.rng)
    if isinstance(kernel, ClonedKernel):
        amiss = _clone_amiss(kernel, dim)
        if amiss is None:  # (its perception's noise is drawn from the agent's generator)
            return RecallPlan(CLONED, kernel.perception, no_recall, rules, rules.wanderer, None,
                              cloned=kernel)  # fmt: skip
        run.recall_in_python(amiss)
        return None
    name = type(controller).__name__
    run.recall_in_python(f"the baseline {name!r} declares no compiled kernel for this world")
    return None
