"""The humanoid world's state between steps, and the arithmetic of a step around the physics.

The world owns its state as public records the compiled recall loop (``fused.py``) changes in
place, instead of attributes of its own: :data:`STEP_STATE` (``HumanoidWorld.step_state``: the
steps taken, each humanoid's attachment wish, whether the imitator holds its posture),
:data:`STEP_PARAMS` (``HumanoidWorld.step_params``: the episode's settings), and the records of
its PID, hands and views (:mod:`.pid`, :mod:`.interaction`, :mod:`.perception`). A step's trace
is one record of :data:`TRACE`.

What the world does to them between the physics steps is written once here: :func:`act` (a
command into a humanoid's PID targets and its wish), :func:`hold` (no command: the imitator
holds), :func:`script_row` (the demonstrator's script's row of a step) and :func:`trace_row`
(the trace). :class:`~.world.HumanoidWorld` calls them step by step, the compiled recall loop
for a whole episode; both call them compiled.
"""

from __future__ import annotations

import numpy as np

from . import interaction
from .jit import compile_in_place
from .model import NJ

#: the world's state between steps: the steps taken this episode; each humanoid's attachment
#: wish (demonstrator, imitator: 0 / 1); whether the imitator holds its posture (no command)
STEP_STATE = np.dtype([("t", np.int64), ("desired", np.int64, (2,)), ("holding", np.int64)])
#: the world's step settings: physics steps a world step; whether a holding imitator holds its
#: current posture (``hold_posture=current``: 1) or its last target (0); whether the imitator
#: perceives itself this episode (solo recall: 1)
STEP_PARAMS = np.dtype(
    [("substeps", np.int64), ("hold_current", np.int64), ("perceive_self", np.int64)]
)
#: one step's trace (``HumanoidWorld.trace``), each row demonstrator then imitator: the right
#: wrist, the glass centre and the mouth, each in its own torso frame (m); whether the glass is
#: held; whether attachment is desired; the goals reached so far (A, B, C); the flags 0 / 1
#: (numba's records hold no arrays of booleans)
TRACE = np.dtype(
    [
        ("wrist", np.float64, (2, 3)),
        ("glass", np.float64, (2, 3)),
        ("mouth", np.float64, (2, 3)),
        ("attached", np.uint8, (2,)),
        ("desired", np.uint8, (2,)),
        ("goals", np.uint8, (2, 3)),
    ],
    align=True,
)


def initial_state() -> np.ndarray:
    """An episode's first step state: no step taken, no wish, not holding."""
    return np.zeros(1, dtype=STEP_STATE)


def act(state, pid_state, body, posture, grasp):  # pragma: no cover - compiled
    """Humanoid ``body``'s command (0: the demonstrator, 1: the imitator): the 11 targets of its
    PID (``pid_state``: its own) ``posture`` and its attachment wish ``grasp``; the imitator no
    longer holds."""
    target = pid_state[0]["target"]
    for j in range(NJ):
        target[j] = posture[j]
    s = state[0]
    s["desired"][body] = 1 if grasp else 0
    if body == 1:
        s["holding"] = 0


def hold(state, params, pid_state, qpos):  # pragma: no cover - compiled
    """No command for the imitator: it holds its posture (``hold_posture=current``: the one it
    has when it starts holding; else its last target) and its wish; ``pid_state`` and ``qpos``
    its PID's and its own model's."""
    s = state[0]
    if s["holding"] == 0 and params[0]["hold_current"] != 0:
        target = pid_state[0]["target"]
        for j in range(NJ):
            target[j] = qpos[j]
    s["holding"] = 1


def script_row(t, n):  # pragma: no cover - compiled
    """The row of a script of ``n`` rows the demonstrator performs at step ``t`` (its last
    after the end)."""
    return t if t < n - 1 else n - 1


def trace_row(rows, t, h, state, hands, views, xpos, site_xpos, eq_active):  # pragma: no cover
    """Humanoid ``h``'s part of row ``t`` of the trace records ``rows`` (:data:`TRACE`) from
    its own model's MuJoCo arrays, the hands' records (:data:`.interaction.HAND`), the views'
    (:data:`.perception.VIEW`, for the torso frames) and the step state."""
    r = rows[t]
    wrist, glass, mouth = r["wrist"], r["glass"], r["mouth"]
    base, hand = views[h]["base"], hands[h]
    for j in range(3):
        wrist[h, j] = site_xpos[hand["wrist"], j] - base[j]
        glass[h, j] = xpos[hand["glass"], j] - base[j]
        mouth[h, j] = site_xpos[hand["mouth"], j] - base[j]
    r["attached"][h] = eq_active[hand["eq"]] != 0
    r["desired"][h] = state[0]["desired"][h] != 0
    interaction.goal_flags(hands, h, r["goals"][h])


#: this module's compiled functions (:func:`.jit.compile_in_place`)
COMPILED = ("act", "hold", "script_row", "trace_row")
#: the files of the compiled functions they call
DEPENDS = (interaction.__file__,)


def compiled() -> None:
    """Compile :data:`COMPILED` in place (once; at the first world made)."""
    interaction.compiled()
    compile_in_place(globals(), COMPILED, DEPENDS)
