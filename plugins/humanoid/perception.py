"""What the imitator sees: the 34-D view of the demonstrator and its glass (paper section 4).

=========  ====  ==========================================================================
 indices   n     entry
=========  ====  ==========================================================================
 0:11      11    demonstrator's joint angles, rad, in ``model.JOINTS`` order
 11:22     11    demonstrator's joint velocities, rad/s, same order
 22:25     3     its glass's centre, m, in the demonstrator's torso frame (x forward, y left,
                 z up from the waist = table top; a glass at rest has z = 0.06)
 25:28     3     its glass's orientation, rotation vector (axis * angle, rad) from upright
 28:31     3     its glass's linear velocity, m/s (world frame = torso frame orientation)
 31:34     3     its glass's angular velocity, rad/s, world frame
=========  ====  ==========================================================================

The vector is raw and noise-free; the perception plug-in adds scaled noise at replay. The imitator's
own state (``Observation.state``) uses the same conventions for itself: ``qpos`` and ``qvel`` (its
11 joint angles and velocities, with the world's proprioception noise), ``wrist`` and ``glass``
(its right wrist and glass centre in its torso frame), ``attached``, and for convenience ``mouth``
and ``spot`` (its mouth and its glass's table spot, torso frame).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .model import JOINTS, NJ

DIM = 34
JOINT_ANGLES = slice(0, 11)
JOINT_VELOCITIES = slice(11, 22)
GLASS_POSITION = slice(22, 25)
GLASS_ORIENTATION = slice(25, 28)
GLASS_VELOCITY = slice(28, 31)
GLASS_ANGULAR_VELOCITY = slice(31, 34)
#: Index of the glass centre's height in the stimulus.
GLASS_HEIGHT = 24

LAYOUT = {
    "joint_angles": JOINT_ANGLES,
    "joint_velocities": JOINT_VELOCITIES,
    "glass_position": GLASS_POSITION,
    "glass_orientation": GLASS_ORIENTATION,
    "glass_velocity": GLASS_VELOCITY,
    "glass_angular_velocity": GLASS_ANGULAR_VELOCITY,
}


def names() -> list[str]:
    """A name for each of the 34 entries, e.g. ``q:r_elbow``, ``dq:neck_x``, ``glass_z``."""
    out = [f"q:{j}" for j in JOINTS] + [f"dq:{j}" for j in JOINTS]
    for prefix in ("glass_", "glass_rot_", "glass_v", "glass_w"):
        out += [f"{prefix}{a}" for a in "xyz"]
    return out


class View:
    """Builds the stimulus from the live MuJoCo data of the demonstrator (``agent`` 0's joints).

    Args:
        data: the MuJoCo data (after kinematics, so the glass's ``xmat`` is current).
        glass_body: the demonstrator's glass body id.
        base: the demonstrator's torso origin in the world.
    """

    def __init__(self, data, glass_body: int, base: np.ndarray, qpos_adr: int, dof_adr: int):
        self._q = data.qpos[0:NJ]
        self._v = data.qvel[0:NJ]
        self._gpos = data.qpos[qpos_adr : qpos_adr + 3]
        self._gquat = data.qpos[qpos_adr + 3 : qpos_adr + 7]
        self._gvel = data.qvel[dof_adr : dof_adr + 3]
        self._gang = data.qvel[dof_adr + 3 : dof_adr + 6]
        self._gmat = data.xmat[glass_body].reshape(3, 3)
        self._base = np.asarray(base, dtype=float)

    def __call__(self) -> np.ndarray:
        x = np.empty(DIM)
        x[JOINT_ANGLES] = self._q
        x[JOINT_VELOCITIES] = self._v
        np.subtract(self._gpos, self._base, out=x[GLASS_POSITION])
        mujoco.mju_quat2Vel(x[GLASS_ORIENTATION], self._gquat, 1.0)
        x[GLASS_VELOCITY] = self._gvel
        # A free joint's angular velocity is in the body frame; turn it into the world frame.
        np.matmul(self._gmat, self._gang, out=x[GLASS_ANGULAR_VELOCITY])
        return x
