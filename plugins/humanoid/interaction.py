"""Attaching a glass to a right wrist and releasing it: the paper's crude 'grasp'.

Each humanoid's right forearm has a weld equality constraint to its own glass, inactive in the
model. At grasp time the glass's current pose relative to the forearm is written into the weld
(``model.eq_data[i, 3:10]``: the glass position in the forearm frame, then the quaternion
``q_forearm^-1 * q_glass``; the anchor ``eq_data[i, 0:3]`` stays 0) and the weld is switched on with
``data.eq_active[i] = 1``; ``model.body_gravcomp[glass] = 1`` makes the glass weightless while it is
held. Releasing switches both off, and the glass falls on to the table.

Which relative pose the weld gets is ``grip`` (``world.grip``), a world mechanic the same for both
humanoids:

* ``where``: the glass is welded where it is, in its pose relative to the forearm at the step the
  boundary condition fires (at the 4 cm edge, the glass may hang 3-4 cm off the wrist);
* ``hand``: the glass *snaps into the hand*: the weld gets one fixed grip pose, :func:`grip_pose`
  (the pose the demonstrator's noise-free scripted grasp gives: the forearm at the ``grasp`` via
  point, the glass upright on its spot, its centre ~1 cm in front of the wrist site), and the glass
  is put there at once (its free joint's position, and the forearm's velocity at that point), so it
  does not fly in under the weld's pull. Nothing steers the arm: the wrist still has to come within
  ``radius`` while attachment is desired.

The boundary conditions (paper section 4: "when the wrist is close enough to pick up the glass,
when the wrist/glass is close enough to the mouth to 'drink', and when the wrist/glass is close
enough to the table to put down the glass", a radius of ~4 cm) are read one of two ways,
``conditions`` (``world.conditions``), the same for both humanoids:

* ``worded`` (the default, the paper's words):

  * **attach** when attachment is desired, the glass is not held and the wrist is within
    ``radius`` of the glass centre;
  * **drink** is counted on every step the glass is held and the wrist *or* the glass centre is
    within ``radius`` of the mouth;
  * **release** (put down) when attachment is no longer desired, the glass is held and its centre
    is within ``radius`` of the table, wherever on the table: over the table top (any x, y of it)
    and within ``radius`` of its resting height (the height of its table spot); a glass held
    elsewhere stays in the hand;
  * goal A (picked up) is a held glass carried off the table: its centre more than ``radius``
    above its resting height.

* ``sphere`` (this module's reading before; spheres of ``radius`` round the glass, the mouth and
  the table spot where the glass first rests): attach as above; **drink** only with the glass
  centre within ``radius`` of the mouth; **release** only with the glass centre within ``radius``
  of its table spot; goal A: a held glass carried out of the spot's sphere.

:class:`Hand` also keeps the goals of the paper's score, cumulative over the episode: A picked up
(as above: a glass grasped and let go where it stood was not picked up), B drunk (a drink counted
on at least ``drink_steps`` steps in all), C put down (released on the table after a pick-up).

A hand's numbers and its goal counts are one public record (:data:`HAND`, :attr:`Hand.record`;
the world keeps both hands' in one array, ``HumanoidWorld.hand_records``). The step's arithmetic
is written once, in functions both recall loops call compiled: :meth:`Hand.update` and the
compiled recall loop (``fused.py``) call :func:`hand_step` (the decision,
:func:`boundary_conditions`, and a release, :func:`let_go`), :meth:`Hand.goals` and the world's
trace call :func:`goal_flags`. Taking hold of the glass (:meth:`Hand.attach`: the weld's pose,
the grip's snap) stays in Python: the compiled loop hands it back.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

from .jit import compile_in_place

GRIPS = ("hand", "where")
CONDITIONS = ("worded", "sphere")
#: what :func:`boundary_conditions` returns: nothing to do, take hold of the glass, let it go
NOTHING, ATTACH, RELEASE = range(3)


@functools.cache
def grip_pose() -> tuple[np.ndarray, np.ndarray]:
    """The fixed grip of ``grip=hand``: (glass centre in the forearm frame, m; glass orientation
    relative to the forearm, quaternion ``q_forearm^-1 * q_glass``).

    The demonstrator's noise-free scripted grasp: its arm at the ``grasp`` via point, its glass
    upright on its table spot. Both humanoids are the same model moved along y, so it is the same
    for both.
    """
    from . import model as M
    from .demonstrator import via_points

    physics = M.physics()
    m = physics.model.ptr
    d = mujoco.MjData(m)
    d.qpos[: M.NJ] = via_points()["grasp"]
    mujoco.mj_kinematics(m, d)
    forearm = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "demo/r_forearm")
    glass = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "demo_glass")
    return _relative(d, forearm, glass)


def _relative(d, body1: int, body2: int) -> tuple[np.ndarray, np.ndarray]:
    """body2's pose in body1's frame: (position, quaternion)."""
    rel_pos = d.xmat[body1].reshape(3, 3).T @ (d.xpos[body2] - d.xpos[body1])
    q_inv = np.empty(4)
    mujoco.mju_negQuat(q_inv, d.xquat[body1])
    rel_quat = np.empty(4)
    mujoco.mju_mulQuat(rel_quat, q_inv, d.xquat[body2])
    return rel_pos, rel_quat


def boundary_conditions(held, desired, wrist, glass, mouth, spot, table, r2, worded, goals):
    """One hand's boundary conditions for one step (the module docstring's): what the caller does
    to the weld, :data:`NOTHING`, :data:`ATTACH` or :data:`RELEASE`; the goals updated in place.

    The one source of this arithmetic (:func:`hand_step` calls it). Squared distances are summed
    x, y, z in that order, no fused multiply-adds.

    Args:
        held: the glass is attached to the wrist.
        desired: attachment is desired.
        wrist, glass, mouth: the wrist site, the glass centre and the mouth site, world frame, m.
        spot: where the glass rests on the table (its centre), world frame, m.
        table: the table top's extent, ``(x_lo, x_hi, y_lo, y_hi)``, world frame, m.
        r2: the boundary conditions' radius, squared, m^2.
        worded: the ``worded`` conditions (else ``sphere``).
        goals: ``[A picked up (0/1), drink steps counted, C put down (0/1)]``, int64.
    """
    if not held:
        if not desired:
            return NOTHING
        e0, e1, e2 = wrist[0] - glass[0], wrist[1] - glass[1], wrist[2] - glass[2]
        return ATTACH if e0 * e0 + e1 * e1 + e2 * e2 <= r2 else NOTHING
    e0, e1, e2 = glass[0] - mouth[0], glass[1] - mouth[1], glass[2] - mouth[2]
    drink = e0 * e0 + e1 * e1 + e2 * e2 <= r2
    if worded:
        if not drink:
            e0, e1, e2 = wrist[0] - mouth[0], wrist[1] - mouth[1], wrist[2] - mouth[2]
            drink = e0 * e0 + e1 * e1 + e2 * e2 <= r2
        up = glass[2] - spot[2]  # above the resting height
        lifted = up > 0.0 and up * up > r2
        over = table[0] <= glass[0] <= table[1] and table[2] <= glass[1] <= table[3]
        at_table = over and up * up <= r2
    else:
        e0, e1, e2 = glass[0] - spot[0], glass[1] - spot[1], glass[2] - spot[2]
        at_table = e0 * e0 + e1 * e1 + e2 * e2 <= r2
        lifted = not at_table
    if drink:
        goals[1] += 1
    if lifted:
        goals[0] = 1  # carried off the table: goal A
    if not desired and at_table:
        if goals[0]:
            goals[2] = 1  # goal C needs a glass that was picked up first
        return RELEASE
    return NOTHING


#: one hand's record: its weld, glass body, wrist site and mouth site ids; where its glass rests
#: (world frame, m); the table top's extent ``(x_lo, x_hi, y_lo, y_hi)``; the boundary
#: conditions' radius squared (m^2); the ``worded`` conditions (1) or ``sphere`` (0); the steps
#: at the mouth that count as a drink; and its goal counts (:func:`boundary_conditions`' goals)
HAND = np.dtype(
    [
        ("eq", np.int64),
        ("glass", np.int64),
        ("wrist", np.int64),
        ("mouth", np.int64),
        ("spot", np.float64, (3,)),
        ("table", np.float64, (4,)),
        ("r2", np.float64),
        ("worded", np.int64),
        ("drink_steps", np.int64),
        ("counts", np.int64, (3,)),
    ]
)


def let_go(hands, h, eq_active, body_gravcomp):  # pragma: no cover - compiled
    """Hand ``h`` of the records ``hands`` lets go of its glass: the weld off, the glass's
    weight back."""
    eq_active[hands[h]["eq"]] = 0
    body_gravcomp[hands[h]["glass"]] = 0.0


def hand_step(hands, h, desired, eq_active, body_gravcomp, xpos, site_xpos):  # pragma: no cover
    """The boundary conditions of hand ``h`` of the records ``hands`` (:data:`HAND`) for one
    step, ``desired`` whether attachment is desired (the MuJoCo arrays' positions current): its
    goal counts updated, the glass let go of where it must be; True where the hand must take
    hold of it (:meth:`Hand.attach`, in Python)."""
    r = hands[h]
    what = boundary_conditions(eq_active[r["eq"]] != 0, desired, site_xpos[r["wrist"]],
                               xpos[r["glass"]], site_xpos[r["mouth"]], r["spot"], r["table"],
                               r["r2"], r["worded"] != 0, r["counts"])  # fmt: skip
    if what == RELEASE:
        let_go(hands, h, eq_active, body_gravcomp)
    return what == ATTACH


def goal_flags(hands, h, out):  # pragma: no cover - compiled
    """The goals hand ``h`` of the records ``hands`` reached so far into ``out``: A picked up,
    B drunk (a drink counted on at least ``drink_steps`` steps), C put down."""
    counts = hands[h]["counts"]
    out[0] = counts[0] != 0
    out[1] = counts[1] >= hands[h]["drink_steps"]
    out[2] = counts[2] != 0


#: this module's compiled functions, callees first (:func:`.jit.compile_in_place`)
COMPILED = ("boundary_conditions", "let_go", "hand_step", "goal_flags")


def compiled() -> None:
    """Compile :data:`COMPILED` in place (once; at the first :class:`Hand` made: loading the
    plug-in stays free of numba)."""
    compile_in_place(globals(), COMPILED)


class Hand:
    """One humanoid's right hand, its glass and its goals.

    Args:
        model, data: the compiled MuJoCo model and its data.
        agent: ``"demo"`` or ``"imit"``.
        radius: the boundary-condition radius, m.
        drink_steps: steps at the mouth that count as a drink.
        grip: ``"where"`` (weld the glass in its current pose relative to the forearm) or
            ``"hand"`` (snap it into the fixed grip :func:`grip_pose`).
        conditions: ``"worded"`` (the paper's words) or ``"sphere"`` (spheres round the mouth
            and the table spot); see the module docstring.
        record: where the hand keeps its record (a length-1 array of :data:`HAND`, e.g. a view
            of the world's both hands' records), or None for its own.
    """

    def __init__(
        self,
        model,
        data,
        agent: str,
        radius: float,
        drink_steps: int,
        grip: str = "where",
        conditions: str = "worded",
        record: np.ndarray | None = None,
    ) -> None:
        if grip not in GRIPS:
            raise ValueError(f"grip must be one of {GRIPS}, got {grip!r}")
        if conditions not in CONDITIONS:
            raise ValueError(f"conditions must be one of {CONDITIONS}, got {conditions!r}")
        name2id = mujoco.mj_name2id
        compiled()
        self._m, self._d = model, data
        self.grip = grip
        self._grip = grip_pose() if grip == "hand" else None
        #: this hand's record (:data:`HAND`, length 1), changed in place by :func:`hand_step`
        self.record = np.zeros(1, dtype=HAND) if record is None else record
        r = self.record
        self.eq = name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"{agent}_grasp")
        self.glass = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}_glass")
        self.forearm = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}/r_forearm")
        self.wrist_site = name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/r_wrist")
        self.mouth_site = name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/mouth")
        r["eq"], r["glass"] = self.eq, self.glass
        r["wrist"], r["mouth"] = self.wrist_site, self.mouth_site
        self._wrist = data.site_xpos[self.wrist_site]
        self._mouth = data.site_xpos[self.mouth_site]
        # what hand_step reads and writes (views made once)
        self._arrays = (data.eq_active, model.body_gravcomp, data.xpos, data.site_xpos)
        #: where the glass rests on the table (its centre), world frame, m (a view of the record)
        self.spot = r["spot"][0]
        self.spot[:] = model.site_pos[name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}_spot")]
        table = name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")  # a box, not rotated
        (x, y, _), (dx, dy, _) = model.geom_pos[table], model.geom_size[table]
        #: the table top's extent, (x_lo, x_hi, y_lo, y_hi), world frame, m (a view)
        self.table = r["table"][0]
        self.table[:] = (x - dx, x + dx, y - dy, y + dy)
        self.conditions = conditions
        r["worded"] = conditions == "worded"
        #: [A picked up (0/1), drink steps counted, C put down (0/1)] (a view of the record)
        self.counts = r["counts"][0]
        jnt = model.body_jntadr[self.glass]
        self._qadr, self._vadr = model.jnt_qposadr[jnt], model.jnt_dofadr[jnt]
        r["r2"] = radius * radius
        self.radius_sq = float(r["r2"][0])  #: the boundary conditions' radius, squared
        r["drink_steps"] = drink_steps
        self.reset()

    def reset(self) -> None:
        """Release the glass and forget the goals (the glass pose is reset by the caller)."""
        self.release()
        self.counts[:] = 0

    @property
    def attached(self) -> bool:
        return bool(self._d.eq_active[self.eq])

    @property
    def picked(self) -> bool:
        """Goal A: the glass was attached and carried off the table (see the module docstring)."""
        return bool(self.counts[0])

    @property
    def drink_count(self) -> int:
        """Steps a drink was counted."""
        return int(self.counts[1])

    @property
    def put_down(self) -> bool:
        """Goal C: the glass was released on the table after a pick-up."""
        return bool(self.counts[2])

    @property
    def drunk(self) -> bool:
        return self.drink_count >= int(self.record["drink_steps"][0])

    def attach(self) -> None:
        """Weld the glass to the forearm (``grip``: where it is, or in the fixed grip pose, put
        there at once); make it weightless."""
        m, d = self._m, self._d
        if self._grip is None:
            rel_pos, rel_quat = _relative(d, self.forearm, self.glass)
        else:
            rel_pos, rel_quat = self._grip
            self._snap(rel_pos, rel_quat)
        m.eq_data[self.eq, 0:3] = 0.0
        m.eq_data[self.eq, 3:6] = rel_pos
        m.eq_data[self.eq, 6:10] = rel_quat
        d.eq_active[self.eq] = 1
        m.body_gravcomp[self.glass] = 1.0
        if self._grip is not None:
            mujoco.mj_forward(m, d)  # positions (and the constraint) current after the snap

    def _snap(self, rel_pos: np.ndarray, rel_quat: np.ndarray) -> None:
        """Put the glass at ``rel_pos, rel_quat`` relative to the forearm, moving with it."""
        m, d = self._m, self._d
        f = self.forearm
        rot = d.xmat[f].reshape(3, 3)
        pos = d.xpos[f] + rot @ rel_pos
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, d.xquat[f], rel_quat)
        vel = np.empty(6)  # [angular, linear] at the forearm's centre of mass, world frame
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, f, vel, 0)
        omega = vel[:3]
        linear = vel[3:] + np.cross(omega, pos - d.xipos[f])
        q, v = self._qadr, self._vadr
        d.qpos[q : q + 3] = pos
        d.qpos[q + 3 : q + 7] = quat
        d.qvel[v : v + 3] = linear
        glass_rot = np.empty(9)
        mujoco.mju_quat2Mat(glass_rot, quat)
        d.qvel[v + 3 : v + 6] = glass_rot.reshape(3, 3).T @ omega  # free joint: local frame

    def release(self) -> None:
        """Switch the weld off and give the glass its weight back."""
        let_go(self.record, 0, *self._arrays[:2])

    def update(self, desired: bool) -> None:
        """Apply the boundary conditions for one step (positions must be current)."""
        if hand_step(self.record, 0, bool(desired), *self._arrays):
            self.attach()

    def goals(self) -> np.ndarray:
        """The goals reached so far: [A picked up, B drunk, C put down] as booleans."""
        out = np.empty(3, dtype=np.bool_)
        goal_flags(self.record, 0, out)
        return out
