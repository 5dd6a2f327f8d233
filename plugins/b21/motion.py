"""The B21 world's step arbitration: what drives the robot this step (``B21World.step``, 1).

An **interrupt** (recall only, at steps ``k * interrupt_every``, k >= 1) turns the robot in place
away from its nearest side wall for ``interrupt_turn_steps``, then drives it forward
``interrupt_forward_steps`` (turning on instead while something is within ``avoid_release``
ahead); otherwise the built-in **obstacle avoidance** pre-empts the command when a sonar within 36
degrees of ahead reads below ``avoid_distance`` and turns in place toward the more open front
quarter until all of them read above ``avoid_release``; otherwise the step's command drives it
(the motion table; no command: stand still).

The world's state between steps is one record of :data:`STEP_STATE` (``B21World.step_state``),
its numbers one of :data:`STEP_PARAMS` (``B21World.step_params``) and the motion table a
``(4, 2)`` array of (speed, turn rate) by command (``B21World.motion``; row :data:`STOP_ROW` for
no command). :func:`arbitrate` is the one source of the arbitration: the world's Python step and
the compiled recall loop (``fused.py``) both call it.
"""

from __future__ import annotations

import numpy as np

from mirrorsim.compiled import njit, records

from . import features as _features
from . import sonar as _sonar
from .actions import STOP
from .features import nearest_in
from .sonar import AVOID_FRONT, FRONT_LEFT, FRONT_RIGHT, LEFT_HALF, RIGHT_HALF

#: the files of the compiled functions :func:`arbitrate` calls
DEPENDS = (_features.__file__, _sonar.__file__)

#: the world's step state: the steps taken this episode; the command given for the next step
#: and the last step's (``actions.STOP``: none); whether the avoidance holds and its turn
#: (+1 left, -1 right); an interrupt's turning and forward steps left and its turn; the last
#: step's avoidance onset, whether an interrupt drove it, and an interrupt's onset (0 / 1)
STEP_STATE = np.dtype(
    [
        (name, np.int64)
        for name in ("t", "pending", "command", "avoiding", "avoid_dir", "int_turn",
                     "int_forward", "int_dir", "avoid_onset", "interrupting", "interrupt_onset")
    ]
)  # fmt: skip
#: the world's step numbers: the time step (s), the robot's turn rate in place (rad/s), its
#: forward speed (m/s), the avoidance's trigger and release ranges (m), and the interrupts'
#: period (0: none, the record phase), turning steps and forward steps
STEP_PARAMS = np.dtype(
    [
        ("dt", np.float64),
        ("spin", np.float64),
        ("forward_speed", np.float64),
        ("avoid_distance", np.float64),
        ("avoid_release", np.float64),
        ("interrupt_every", np.int64),
        ("interrupt_turn_steps", np.int64),
        ("interrupt_forward_steps", np.int64),
    ]
)
#: the motion table's row for no command (after FORWARD, LEFT, RIGHT)
STOP_ROW = 3


def initial_state() -> np.ndarray:
    """An episode's first step state: no command, no avoidance, no interrupt."""
    state = records(np.zeros(1, dtype=STEP_STATE))
    s = state[0]
    s["pending"] = s["command"] = STOP
    s["avoid_dir"] = s["int_dir"] = 1
    return state


@njit(depends=DEPENDS)
def arbitrate(state, ranges, sectors, params, motion):  # pragma: no cover - compiled
    """The step's motion, ``(speed, turn rate)``, from the step state ``state`` (a record of
    :data:`STEP_STATE`: its pending command taken, its modes and flags updated, the step
    counted) and the sonar ``ranges`` sensed after the last step (module docstring)."""
    s, p = state[0], params[0]
    command = s.pending
    s.pending = STOP
    s.command = command
    avoid_onset = interrupt_onset = 0
    overridden = False
    speed, turn = 0.0, 0.0
    if p.interrupt_every > 0 and s.t > 0 and s.t % p.interrupt_every == 0:
        interrupt_onset = 1
        left = nearest_in(ranges, sectors[LEFT_HALF])
        right = nearest_in(ranges, sectors[RIGHT_HALF])
        s.int_dir = -1 if left <= right else 1  # turn away from the nearer side wall
        s.int_turn = p.interrupt_turn_steps
        s.int_forward = p.interrupt_forward_steps
    interrupting = s.int_turn > 0 or s.int_forward > 0
    if interrupting:
        s.avoiding = 0
        overridden = True
        if s.int_turn > 0:
            s.int_turn -= 1
            speed, turn = 0.0, s.int_dir * p.spin
        else:
            s.int_forward -= 1
            if nearest_in(ranges, sectors[AVOID_FRONT]) > p.avoid_release:
                speed, turn = p.forward_speed, 0.0
            else:
                speed, turn = 0.0, s.int_dir * p.spin
    else:
        front = nearest_in(ranges, sectors[AVOID_FRONT])
        if s.avoiding and front > p.avoid_release:
            s.avoiding = 0
        if not s.avoiding and front < p.avoid_distance:
            s.avoiding = 1
            avoid_onset = 1
            room_left = nearest_in(ranges, sectors[FRONT_LEFT])
            room_right = nearest_in(ranges, sectors[FRONT_RIGHT])
            s.avoid_dir = 1 if room_left >= room_right else -1
        if s.avoiding:
            overridden = True
            speed, turn = 0.0, s.avoid_dir * p.spin
    if not overridden:
        row = STOP_ROW if command == STOP else command
        speed, turn = motion[row, 0], motion[row, 1]
    s.avoid_onset = avoid_onset
    s.interrupting = 1 if interrupting else 0
    s.interrupt_onset = interrupt_onset
    s.t += 1
    return speed, turn
