"""What the imitator sees: the 34-D view of the demonstrator and its glass (paper section 4).

=========  ====  ==========================================================================
 indices   n     entry
=========  ====  ==========================================================================
 0:11      11    demonstrator's joint angles, rad, in ``model.JOINTS`` order
 11:22     11    demonstrator's joint velocities, same order, *perceived* (see below)
 22:25     3     its glass's centre, m, in the demonstrator's torso frame (x forward, y left,
                 z up from the waist = table top; a glass at rest has z = 0.06)
 25:28     3     its glass's orientation, rotation vector (axis * angle, rad) from upright
 28:31     3     its glass's linear velocity (world frame = torso frame orientation), perceived
 31:34     3     its glass's angular velocity, world frame, perceived
=========  ====  ==========================================================================

**Velocities.** With ``velocity_encoding="raw"`` (the default, the paper's input) the velocity
entries are the physical values, rad/s and m/s. ``velocity_encoding="tanh"`` (beyond the paper)
turns every velocity entry into ``tanh(v / scale)``: 0 for a still joint, close to +-1 once it
moves faster than a few times its ``scale`` (``world.joint_velocity_scale`` 0.1 rad/s,
``world.glass_velocity_scale`` 0.03 m/s, ``world.glass_angular_velocity_scale`` 0.2 rad/s, about
2-5 % of the demonstration's peak speeds): the imitator sees *which way* each joint and the glass
move, and whether they move at all, more than how fast. Why one might: the perception plug-in
scales each entry by its range over the recording, so with raw velocities the fast transport (the
lift to the mouth, up to 5 rad/s) takes the whole range and the slow phases at the table
(approach, grasp, put-down, release), where the boundary conditions decide the score, are squeezed
into a few per cent of it. (A linear change of units, rad/s or deg/step, changes nothing after
min-max scaling.) :func:`decode_velocities` inverts the encoding (up to its saturation).

The view's layout is a public record (:data:`VIEW`: where the body's joints and its glass sit in
the MuJoCo arrays, and its torso origin; :attr:`View.record`, the world keeps both views' in
``HumanoidWorld.view_records``); the entries read straight off the data are one function,
:func:`view_entries`, which :class:`View` and the compiled recall loop (``fused.py``) both call
compiled. The other two, the glass's rotation vector (MuJoCo's ``mju_quat2Vel``) and its
world-frame angular velocity (numpy's BLAS ``dgemv``, as ``np.matmul`` makes it), each caller
gets from the same C function: :class:`View` through the bindings, the compiled loop by address.

The vector is noise-free; the perception plug-in adds scaled noise at replay. The imitator's
own state (``Observation.state``) uses the same conventions for itself: ``qpos`` and ``qvel`` (its
11 joint angles and velocities, with the world's proprioception noise), ``wrist`` and ``glass``
(its right wrist and glass centre in its torso frame), ``attached``, and for convenience ``mouth``
and ``spot`` (its mouth and its glass's table spot, torso frame).
"""

from __future__ import annotations

import mujoco
import numpy as np

from .jit import compile_in_place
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

#: Every velocity entry of the stimulus (encoded by ``View`` when ``velocity_encoding="tanh"``).
VELOCITIES = np.r_[11:22, 28:34]

LAYOUT = {
    "joint_angles": JOINT_ANGLES,
    "joint_velocities": JOINT_VELOCITIES,
    "glass_position": GLASS_POSITION,
    "glass_orientation": GLASS_ORIENTATION,
    "glass_velocity": GLASS_VELOCITY,
    "glass_angular_velocity": GLASS_ANGULAR_VELOCITY,
}


def velocity_scales(joint: float, glass: float, glass_angular: float) -> np.ndarray:
    """The 34-vector of encoding scales: 1 for positions, ``joint`` for joint velocities, ``glass``
    for the glass's linear and ``glass_angular`` for its angular velocity."""
    scale = np.ones(DIM)
    scale[JOINT_VELOCITIES] = joint
    scale[GLASS_VELOCITY] = glass
    scale[GLASS_ANGULAR_VELOCITY] = glass_angular
    return scale


def encode_velocities(stimulus: np.ndarray, scale: np.ndarray | None) -> np.ndarray:
    """``stimulus`` (raw units, ``(..., 34)``) with every velocity entry turned into
    ``tanh(v / scale)``; positions unchanged (``scale`` None: raw velocities, unchanged). Returns
    a new array."""
    out = np.array(stimulus, dtype=float)
    if scale is None:
        return out
    out[..., VELOCITIES] = np.tanh(out[..., VELOCITIES] / scale[VELOCITIES])
    return out


def decode_velocities(vector: np.ndarray, scale: np.ndarray | None) -> np.ndarray:
    """The inverse of :func:`encode_velocities` (``scale`` None: the vector is raw already).

    Encoded entries are clipped to +-0.999 first, so a saturated one comes back as
    ``3.8 * scale``: a node's velocity is a direction more than a speed."""
    out = np.array(vector, dtype=float)
    if scale is not None:
        u = np.clip(out[..., VELOCITIES], -0.999, 0.999)
        out[..., VELOCITIES] = np.arctanh(u) * scale[VELOCITIES]
    return out


def names() -> list[str]:
    """A name for each of the 34 entries, e.g. ``q:r_elbow``, ``dq:neck_x``, ``glass_z``."""
    out = [f"q:{j}" for j in JOINTS] + [f"dq:{j}" for j in JOINTS]
    for prefix in ("glass_", "glass_rot_", "glass_v", "glass_w"):
        out += [f"{prefix}{a}" for a in "xyz"]
    return out


#: one view's layout: where the body's 11 joints start in ``qpos`` and ``qvel``, its glass's free
#: joint's qpos and dof addresses, the glass's body id, and the body's torso origin (world, m)
VIEW = np.dtype(
    [
        ("joints", np.int64),
        ("qpos_adr", np.int64),
        ("dof_adr", np.int64),
        ("glass", np.int64),
        ("base", np.float64, (3,)),
    ]
)


def view_entries(x, views, b, qpos, qvel):  # pragma: no cover - compiled
    """The entries of view ``b`` of the records ``views`` (:data:`VIEW`) read off the data into
    the stimulus ``x``: the joints' angles and velocities, the glass's position in the torso
    frame and its linear velocity (the orientation and the angular velocity: the caller's)."""
    v = views[b]
    joints, q, dof, base = v["joints"], v["qpos_adr"], v["dof_adr"], v["base"]
    for j in range(NJ):
        x[j] = qpos[joints + j]
        x[NJ + j] = qvel[joints + j]
    for j in range(3):
        x[GLASS_POSITION.start + j] = qpos[q + j] - base[j]
        x[GLASS_VELOCITY.start + j] = qvel[dof + j]


#: this module's compiled functions (:func:`.jit.compile_in_place`)
COMPILED = ("view_entries",)


def compiled() -> None:
    """Compile :data:`COMPILED` in place (once; at the first :class:`View` made)."""
    compile_in_place(globals(), COMPILED)


class View:
    """Builds the stimulus from the live MuJoCo data of the demonstrator (``agent`` 0's joints),
    or, with ``joints=NJ`` and the imitator's glass, the imitator's view of itself (the same
    frame and encoding: the mirror system recognises its own body as it recognises the
    demonstrator's, :mod:`mirrorsim.engine.mirror_activation`).

    Args:
        data: the MuJoCo data (after kinematics, so the glass's ``xmat`` is current).
        glass_body: the demonstrator's glass body id.
        base: the demonstrator's torso origin in the world.
        qpos_adr, dof_adr: the glass's free joint's qpos and dof addresses.
        velocity_scale: the 34-vector of :func:`velocity_scales` for the tanh encoding of the
            velocity entries, or None for raw velocities.
        joints: where the body's 11 joints start in ``qpos`` and ``qvel`` (0: the demonstrator,
            ``NJ``: the imitator).
    """

    def __init__(
        self,
        data,
        glass_body: int,
        base: np.ndarray,
        qpos_adr: int,
        dof_adr: int,
        velocity_scale: np.ndarray | None = None,
        joints: int = 0,
        record: np.ndarray | None = None,
    ):
        compiled()
        #: this view's layout (:data:`VIEW`, length 1; given: e.g. a view of the world's records)
        self.record = np.zeros(1, dtype=VIEW) if record is None else record
        r = self.record
        r["joints"], r["qpos_adr"], r["dof_adr"], r["glass"] = joints, qpos_adr, dof_adr, glass_body
        r["base"] = base
        self.base = r["base"][0]  #: the body's torso origin in the world (a view of the record)
        self._qpos, self._qvel = data.qpos, data.qvel
        self._gquat = data.qpos[qpos_adr + 3 : qpos_adr + 7]
        self._gang = data.qvel[dof_adr + 3 : dof_adr + 6]
        self._gmat = data.xmat[glass_body].reshape(3, 3)
        if velocity_scale is None:
            self._inv_scale = None
        else:  # per slice of velocities: two slice operations are cheaper than fancy indexing
            self._inv_scale = [
                (part, 1.0 / velocity_scale[part])
                for part in (JOINT_VELOCITIES, slice(GLASS_VELOCITY.start, DIM))
            ]

    def __call__(self) -> np.ndarray:
        x = np.empty(DIM)
        view_entries(x, self.record, 0, self._qpos, self._qvel)
        mujoco.mju_quat2Vel(x[GLASS_ORIENTATION], self._gquat, 1.0)
        # A free joint's angular velocity is in the body frame; turn it into the world frame.
        np.matmul(self._gmat, self._gang, out=x[GLASS_ANGULAR_VELOCITY])
        if self._inv_scale is not None:
            for part, inv_scale in self._inv_scale:
                v = x[part]
                np.multiply(v, inv_scale, out=v)
                np.tanh(v, out=v)
        return x
