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

The boundary conditions (spheres of ``radius``, ~4 cm, round the glass, the mouth and the table
spot where the glass first rests):

* **attach** when attachment is desired, the glass is not held and the wrist is within ``radius``
  of the glass centre;
* **release** when attachment is no longer desired, the glass is held and its centre is within
  ``radius`` of the table spot (a glass held elsewhere stays in the hand);
* **drink** is counted on every step the glass is held with its centre within ``radius`` of the
  mouth.

:class:`Hand` also keeps the goals of the paper's score, cumulative over the episode: A picked up
(attached and carried out of the table spot's sphere: a glass grasped and let go where it stood
was not picked up), B drunk (held at the mouth for at least ``drink_steps`` steps in all), C put
down (released at the table spot after a pick-up).
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

GRIPS = ("hand", "where")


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


class Hand:
    """One humanoid's right hand, its glass and its goals.

    Args:
        model, data: the compiled MuJoCo model and its data.
        agent: ``"demo"`` or ``"imit"``.
        radius: the boundary-condition radius, m.
        drink_steps: steps at the mouth that count as a drink.
        grip: ``"where"`` (weld the glass in its current pose relative to the forearm) or
            ``"hand"`` (snap it into the fixed grip :func:`grip_pose`).
    """

    def __init__(
        self, model, data, agent: str, radius: float, drink_steps: int, grip: str = "where"
    ) -> None:
        if grip not in GRIPS:
            raise ValueError(f"grip must be one of {GRIPS}, got {grip!r}")
        name2id = mujoco.mj_name2id
        self._m, self._d = model, data
        self.grip = grip
        self._grip = grip_pose() if grip == "hand" else None
        self.eq = name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"{agent}_grasp")
        self.glass = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}_glass")
        self.forearm = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}/r_forearm")
        self.wrist_site = name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/r_wrist")
        self.mouth_site = name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/mouth")
        self._wrist = data.site_xpos[self.wrist_site]
        self._mouth = data.site_xpos[self.mouth_site]
        self.spot = model.site_pos[name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}_spot")].copy()
        self._glass_pos = data.xpos[self.glass]
        jnt = model.body_jntadr[self.glass]
        self._qadr, self._vadr = model.jnt_qposadr[jnt], model.jnt_dofadr[jnt]
        self._r2 = radius * radius
        self.radius_sq = self._r2  #: the boundary conditions' radius, squared
        self._drink_steps = drink_steps
        self.reset()

    def reset(self) -> None:
        """Release the glass and forget the goals (the glass pose is reset by the caller)."""
        self.release()
        self.picked = False
        self.drink_count = 0
        self.put_down = False

    @property
    def attached(self) -> bool:
        return bool(self._d.eq_active[self.eq])

    @property
    def drunk(self) -> bool:
        return self.drink_count >= self._drink_steps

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
        self._d.eq_active[self.eq] = 0
        self._m.body_gravcomp[self.glass] = 0.0

    def update(self, desired: bool) -> None:
        """Apply the boundary conditions for one step (positions must be current)."""
        if self._d.eq_active[self.eq]:
            g = self._glass_pos
            dx = g - self._mouth
            if dx @ dx <= self._r2:
                self.drink_count += 1
            dx = g - self.spot
            at_spot = dx @ dx <= self._r2
            if not at_spot:
                self.picked = True  # carried off the table: goal A
            if not desired and at_spot:
                self.release()
                if self.picked:
                    self.put_down = True  # goal C needs a glass that was picked up first
        elif desired:
            dx = self._wrist - self._glass_pos
            if dx @ dx <= self._r2:
                self.attach()

    def goals(self) -> np.ndarray:
        """The goals reached so far: [A picked up, B drunk, C put down] as booleans."""
        return np.array([self.picked, self.drunk, self.put_down])
