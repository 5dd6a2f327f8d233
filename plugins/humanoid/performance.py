"""The demonstrator's performance of a recall episode: simulated once, in its own model, replayed.

In recall the demonstrator performs the episode's script (:func:`.demonstrator.plan`, drawn from
the episode's generator: the same for every recall of a seed, the learned one, each control's,
each threshold's) in its own model (:mod:`.body`): nothing the imitator does reaches it. So its
performance is simulated once, :func:`perform`, and every recall of the episode replays it: what
the imitator sees of the demonstrator after each step (its 34-D view), the demonstrator's part of
the trace (``demo_wrist`` ...) and its poses (for drawing both bodies in one scene).

A performance is a function of the plan, the world's config and the code, and is kept under a key
of all three (:func:`key`: the plan's bytes, the config, the source of the humanoid plug-in and of
the engine, :func:`mirrorsim.controls.package_fingerprint`): in this process (the last few,
:data:`KEPT`) and, where the run gives the world a folder (``World.share_results``), on disk
beside the per-seed controls (``demonstrator-<key>.npz``), for every run and sweep job of the seed.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections import OrderedDict
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mirrorsim import controls
from mirrorsim.errors import DatasetError

from . import step
from .perception import DIM

#: Bump when what a performance holds, or how it is simulated, changes (the code's source is in
#: the key too).
VERSION = 1
#: Performances kept in this process (a seed's recall episodes, and the next seed's).
KEPT = 6
#: The demonstrator's trace entries a performance holds (``HumanoidWorld.trace``'s ``demo_*``).
TRACE_KEYS = ("wrist", "glass", "mouth", "attached", "desired", "goals")


class Performance(NamedTuple):
    """The demonstrator's performance of an episode of ``steps`` steps, row ``t`` after ``t``
    steps (row 0: the start state)."""

    views: np.ndarray  #: (steps + 1, 34) what the imitator sees of it (``View``, encoded)
    qpos: np.ndarray  #: (steps + 1, 18) its joints and its glass's free joint (drawing)
    trace: dict[str, np.ndarray]  #: ``demo_<key>``, each (steps + 1, ...) (:data:`TRACE_KEYS`)

    @property
    def steps(self) -> int:
        return len(self.views) - 1


def perform(world, body, plan, steps: int, compiled: bool = True) -> Performance:
    """The demonstrator's ``body`` (:class:`~.body.Body`, in its start state) performing
    ``plan`` alone for ``steps`` steps in ``world`` (its hands' and views' records, body 0; its
    step settings): the world's own step, the script's row, :func:`.step.act`,
    :meth:`~.body.Body.advance`, :func:`.step.trace_row`; in one compiled loop calling the same
    functions (``fused.perform``, the same numbers) unless ``compiled`` is False or the loop does
    not reproduce this world's. Returns its :class:`Performance`."""
    state = step.initial_state()
    rows = np.empty(steps + 1, dtype=step.TRACE)
    seen = np.empty((steps + 1, DIM))
    qpos = np.empty((steps + 1, body.model.nq))
    hands, views = world.hand_records, world.view_records
    seen[0], qpos[0] = body.view(), body.data.qpos
    step.trace_row(rows, 0, 0, state, hands, views, *body.arrays)
    done = False
    if compiled:
        from . import fused  # numba: loaded by the first recall, not by every command

        done = fused.perform(world, body, plan, steps, state, seen, qpos, rows)
    if not done:
        perform_steps(body, plan, steps, int(world.step_params["substeps"][0]), state, hands,
                      views, seen, qpos, rows)  # fmt: skip
    trace = {f"demo_{k}": np.ascontiguousarray(rows[k][:, 0]) for k in TRACE_KEYS}
    for k in ("demo_attached", "demo_desired", "demo_goals"):
        trace[k] = trace[k].astype(bool)
    return Performance(seen, qpos, trace)


def perform_steps(body, plan, steps, substeps, state, hands, views, seen, qpos, rows) -> None:
    """The steps of :func:`perform` in Python, step by step, into ``seen``, ``qpos`` and ``rows``
    from row 1 on (what the compiled loop gives, bit for bit)."""
    data, pid_state, n = body.data, body.pid.state, len(plan.desired)
    targets, wishes = plan.targets, plan.desired
    s = state[0]
    for t in range(steps):
        p = step.script_row(t, n)
        step.act(state, pid_state, 0, targets[p], bool(wishes[p]))
        body.advance(substeps, bool(s["desired"][0]))
        s["t"] += 1
        seen[t + 1], qpos[t + 1] = body.view(), data.qpos
        step.trace_row(rows, t + 1, 0, state, hands, views, *body.arrays)


def key(config, plan, steps: int, world_class: type) -> str:
    """The key of the performance of ``plan`` for ``steps`` steps in a world of ``config`` (a
    dataclass) and class ``world_class``: a hash of the plan's bytes, the config, :data:`VERSION`
    and the source of the world's plug-in and the engine."""
    digest = hashlib.sha256()
    for array in (plan.targets, plan.desired):
        digest.update(np.ascontiguousarray(array).tobytes())
    from mirrorsim.store.datasets import config_hash

    parts = {
        "world": dataclasses.asdict(config),
        "steps": int(steps),
        "plan": digest.hexdigest(),
        "version": VERSION,
        "code": controls.package_fingerprint([world_class]),
    }
    return config_hash(parts)


_kept: OrderedDict[str, Performance] = OrderedDict()


def cached(key: str, folder: Path | None, simulate) -> Performance:
    """The performance of ``key``: kept in this process, else read from ``folder``, else
    ``simulate()``'d (and saved into ``folder``, where there is one)."""
    found = _kept.get(key)
    if found is None:
        shared = controls.SharedResults(folder, key)
        found = _read(shared)
        if found is None:
            found = simulate()
            shared.save_arrays("demonstrator", _arrays(found))
        _kept[key] = found
        while len(_kept) > KEPT:
            _kept.popitem(last=False)
    else:
        _kept.move_to_end(key)
    return found


def _arrays(performance: Performance) -> dict[str, np.ndarray]:
    return {"views": performance.views, "qpos": performance.qpos, **performance.trace}


def _read(shared: controls.SharedResults) -> Performance | None:
    """A saved performance, or None (none saved, or one that does not read: removed, so it is
    simulated and saved anew)."""
    arrays = shared.arrays("demonstrator")
    if arrays is None:
        return None
    try:
        trace = {f"demo_{k}": arrays[f"demo_{k}"] for k in TRACE_KEYS}
        return Performance(arrays["views"], arrays["qpos"], trace)
    except (KeyError, DatasetError):
        return None
