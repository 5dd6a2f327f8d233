"""The MJCF scenes: 11-DoF upper-body humanoids, a table at waist level and one glass each.

Built with :mod:`dm_control.mjcf`. Each humanoid is simulated in a model of its own,
:func:`own_model`: the humanoid, its glass, the table and the floor (the two never touch, so one's
motion cannot perturb the other's, not even in its last bits); the whole scene, both humanoids and
both glasses (:func:`scene`), is for drawing and for kinematics only. Each humanoid is its own
``mjcf.RootElement`` (model name ``demo`` or ``imit``) attached to the world at its waist, with no
joint, so its torso is fixed to the world. The attachment prefixes every name: the joints are
``demo/neck_x`` ... ``imit/l_elbow``. The table and the glasses live in the top-level model (a
free joint cannot sit inside an attached sub-model).

Frames: z up, both humanoids face +x; a humanoid's right is its -y side. The demonstrator stands at
``y = +SEPARATION/2``, the imitator at ``y = -SEPARATION/2``; each torso frame is the world frame
translated to its waist (``BASE_HEIGHT``, the table top height), so "in its own body frame" is
"minus its torso origin".

Joints of one humanoid, in qpos order (``JOINTS``; all hinges, angles in radians):

====  ===============  =====================  ============================================
 i    name             axis (body frame)      positive direction
====  ===============  =====================  ============================================
 0    neck_x           +x                     roll, head tilts to its left
 1    neck_y           +y                     pitch, nod down
 2    neck_z           +z                     yaw, turn to its left
 3    r_shoulder_x     -x                     abduction (right arm out to the side)
 4    r_shoulder_y     -y                     flexion (arm raised forward)
 5    r_shoulder_z     +z                     internal rotation (forearm swings inwards)
 6    r_elbow          -y                     flexion (0 = straight arm)
 7    l_shoulder_x     +x                     abduction (left arm out to the side)
 8    l_shoulder_y     -y                     flexion
 9    l_shoulder_z     -z                     internal rotation
10    l_elbow          -y                     flexion
====  ===============  =====================  ============================================

A humanoid's own model's qpos is ``[its joints (11), its glass's free joint (7)]`` and qvel
``[11, 6]``; the whole scene's qpos is ``[demo joints (11), imit joints (11), demo glass (7), imit
glass (7)]`` and qvel ``[11, 11, 6, 6]``. :func:`check_layout` checks either, so the inner loop
can use fixed slices instead of named indexing.

Collisions (contype/conaffinity bits): table and floor ``1/0``; glasses ``2/1`` (they touch only the
table and the floor); arms ``4/1`` (they touch only the table); torso and head touch nothing.
"""

from __future__ import annotations

import copy
import functools
import os

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from dm_control import mjcf  # noqa: E402

AGENTS = ("demo", "imit")
JOINTS = (
    "neck_x",
    "neck_y",
    "neck_z",
    "r_shoulder_x",
    "r_shoulder_y",
    "r_shoulder_z",
    "r_elbow",
    "l_shoulder_x",
    "l_shoulder_y",
    "l_shoulder_z",
    "l_elbow",
)
NJ = len(JOINTS)

#: Table top height = waist height, metres.
BASE_HEIGHT = 0.78
#: Distance between the two humanoids along y.
SEPARATION = 1.0
SHOULDER_Z = 0.40
SHOULDER_Y = 0.20
UPPER_ARM = 0.28
FOREARM = 0.26
NECK_Z = 0.47
#: Mouth site in the head frame (the lips, on the front of the head sphere).
MOUTH = (0.10, 0.0, 0.07)
HEAD_RADIUS = 0.10
GLASS_RADIUS = 0.035
GLASS_HALF_HEIGHT = 0.06
GLASS_MASS = 0.2
#: Where a glass rests, in its humanoid's torso frame (its centre, on the table top).
GLASS_SPOT = (0.36, -0.16, GLASS_HALF_HEIGHT)

_AXES = {
    "neck_x": (1, 0, 0),
    "neck_y": (0, 1, 0),
    "neck_z": (0, 0, 1),
    "r_shoulder_x": (-1, 0, 0),
    "r_shoulder_y": (0, -1, 0),
    "r_shoulder_z": (0, 0, 1),
    "r_elbow": (0, -1, 0),
    "l_shoulder_x": (1, 0, 0),
    "l_shoulder_y": (0, -1, 0),
    "l_shoulder_z": (0, 0, -1),
    "l_elbow": (0, -1, 0),
}
_RANGES = {
    "neck_x": (-0.6, 0.6),
    "neck_y": (-0.8, 0.8),
    "neck_z": (-1.2, 1.2),
    "shoulder_x": (-1.0, 2.5),
    "shoulder_y": (-1.0, 3.0),
    "shoulder_z": (-1.5, 1.5),
    "elbow": (0.0, 2.7),
}
#: Torque limits per joint (N m), in ``JOINTS`` order.
TORQUE_LIMIT = np.array([20, 20, 20, 80, 80, 40, 50, 80, 80, 40, 50], dtype=float)

#: The start posture: arms hanging with the elbows bent (forearms forward, above the table edge).
START_POSTURE = np.array([0.0, 0.1, 0.0, 0.1, 0.0, 0.0, 1.5, 0.1, 0.0, 0.0, 1.5])


def _range(joint: str) -> tuple[float, float]:
    return _RANGES.get(joint, _RANGES.get(joint[2:], (-1.0, 1.0)))


def _humanoid(name: str) -> mjcf.RootElement:
    """One upper-body humanoid, its waist at the origin, facing +x."""
    root = mjcf.RootElement(model=name)
    root.compiler.angle = "radian"
    root.default.joint.damping = 0.5
    root.default.joint.armature = 0.02
    root.default.joint.limited = True
    root.default.geom.rgba = (0.7, 0.6, 0.5, 1) if name == "demo" else (0.5, 0.6, 0.7, 1)
    # gravcomp on the fixed torso changes nothing, but makes the compiled model count gravcomp
    # bodies (ngravcomp > 0), without which MuJoCo ignores a runtime ``body_gravcomp`` on a glass.
    torso = root.worldbody.add("body", name="torso", gravcomp=1)
    torso.add(
        "geom",
        name="torso",
        type="capsule",
        fromto=(0, 0, 0.08, 0, 0, SHOULDER_Z - 0.05),
        size=(0.11,),
        mass=20,
        contype=0,
        conaffinity=0,
    )
    torso.add(
        "geom",
        name="shoulders",
        type="capsule",
        fromto=(0, -SHOULDER_Y, SHOULDER_Z, 0, SHOULDER_Y, SHOULDER_Z),
        size=(0.05,),
        mass=2,
        contype=0,
        conaffinity=0,
    )
    head = torso.add("body", name="head", pos=(0, 0, NECK_Z))
    for axis in ("neck_x", "neck_y", "neck_z"):
        head.add("joint", name=axis, type="hinge", axis=_AXES[axis], range=_range(axis))
    head.add(
        "geom",
        name="neck",
        type="capsule",
        fromto=(0, 0, -0.06, 0, 0, 0.04),
        size=(0.04,),
        contype=0,
        conaffinity=0,
    )
    head.add(
        "geom",
        name="head",
        type="sphere",
        pos=(0, 0, 0.1),
        size=(HEAD_RADIUS,),
        mass=3,
        contype=0,
        conaffinity=0,
    )
    head.add("site", name="mouth", pos=MOUTH, size=(0.015,), rgba=(0.8, 0.1, 0.1, 1))
    for side, sign in (("r", -1), ("l", 1)):
        upper = torso.add("body", name=f"{side}_upper_arm", pos=(0, sign * SHOULDER_Y, SHOULDER_Z))
        for axis in ("x", "y", "z"):
            joint = f"{side}_shoulder_{axis}"
            upper.add("joint", name=joint, type="hinge", axis=_AXES[joint], range=_range(joint))
        upper.add(
            "geom",
            name=f"{side}_upper_arm",
            type="capsule",
            fromto=(0, 0, 0, 0, 0, -UPPER_ARM),
            size=(0.04,),
            mass=1.5,
            contype=4,
            conaffinity=1,
        )
        fore = upper.add("body", name=f"{side}_forearm", pos=(0, 0, -UPPER_ARM))
        joint = f"{side}_elbow"
        fore.add("joint", name=joint, type="hinge", axis=_AXES[joint], range=_range(joint))
        fore.add(
            "geom",
            name=f"{side}_forearm",
            type="capsule",
            fromto=(0, 0, 0, 0, 0, -FOREARM),
            size=(0.03,),
            mass=1.0,
            contype=4,
            conaffinity=1,
        )
        fore.add("site", name=f"{side}_wrist", pos=(0, 0, -FOREARM), size=(0.02,))
    for i, joint in enumerate(JOINTS):
        limit = TORQUE_LIMIT[i]
        root.actuator.add(
            "motor", name=joint, joint=joint, ctrllimited=True, ctrlrange=(-limit, limit)
        )
    return root


def base_position(agent: str) -> np.ndarray:
    """World position of ``agent``'s torso frame (its waist)."""
    y = SEPARATION / 2 if agent == "demo" else -SEPARATION / 2
    return np.array([0.0, y, BASE_HEIGHT])


@functools.lru_cache(maxsize=8)
def _scene_xml(timestep: float, agents: tuple[str, ...]) -> tuple[str, dict]:
    root = build(timestep, agents)
    return root.to_xml_string(), root.get_assets()


def physics(timestep: float = 0.002, agent: str | None = None) -> mjcf.Physics:
    """A fresh, compiled scene: ``agent``'s own model (its humanoid, its glass, the table), or
    with ``agent`` None the whole :func:`build` scene. Each scene's XML is made once per process
    and timestep (0.05 s a time): every job of a sweep compiles the same one."""
    agents = AGENTS if agent is None else (agent,)
    xml, assets = _scene_xml(float(timestep), agents)
    return mjcf.Physics.from_xml_string(xml_string=xml, assets=dict(assets))


@functools.lru_cache(maxsize=8)
def _compiled(timestep: float, agents: tuple[str, ...]):
    import mujoco

    xml, assets = _scene_xml(float(timestep), agents)
    return mujoco.MjModel.from_xml_string(xml, dict(assets))


def own_model(timestep: float, agent: str):
    """A fresh copy of ``agent``'s own model (its humanoid, its glass, the table), a
    ``mujoco.MjModel``: compiled once per process and timestep, copied for each world (a world
    changes its weld's pose and its glass's gravity compensation)."""
    return copy.copy(_compiled(float(timestep), (agent,)))


def scene(timestep: float = 0.002):
    """The whole scene (both humanoids, both glasses), compiled once per process and timestep:
    a ``mujoco.MjModel`` for kinematics and drawing only (nothing simulates it, nothing changes
    it)."""
    return _compiled(float(timestep), AGENTS)


def build(timestep: float = 0.002, agents: tuple[str, ...] = AGENTS) -> mjcf.RootElement:
    """The scene of ``agents`` (default: both, the whole scene) as an ``mjcf.RootElement``
    (compile it with ``mjcf.Physics``): their humanoids and glasses, the table, the floor."""
    root = mjcf.RootElement(model="mirror_humanoids")
    root.compiler.angle = "radian"
    root.option.timestep = timestep
    root.option.integrator = "implicitfast"
    root.option.gravity = (0, 0, -9.81)
    root.visual.headlight.ambient = (0.4, 0.4, 0.4)
    root.worldbody.add("light", pos=(0.5, 0, 3), dir=(0, 0, -1))
    root.worldbody.add(
        "geom",
        name="floor",
        type="plane",
        size=(3, 3, 0.1),
        rgba=(0.8, 0.8, 0.8, 1),
        contype=1,
        conaffinity=0,
    )
    for agent in agents:
        frame = root.attach(_humanoid(agent))
        frame.pos = base_position(agent)
    root.worldbody.add(
        "geom",
        name="table",
        type="box",
        pos=(0.45, 0, BASE_HEIGHT - 0.02),
        size=(0.28, 1.0, 0.02),
        rgba=(0.55, 0.4, 0.25, 1),
        contype=1,
        conaffinity=0,
    )
    for agent in agents:
        spot = base_position(agent) + GLASS_SPOT
        root.worldbody.add("site", name=f"{agent}_spot", pos=spot, size=(0.01,), rgba=(0, 0, 0, 1))
        glass = root.worldbody.add("body", name=f"{agent}_glass", pos=spot)
        glass.add("freejoint", name=f"{agent}_glass")
        # Collision: a box (box-box contacts keep the glass standing still); looks: a cylinder.
        glass.add(
            "geom",
            name=f"{agent}_glass",
            type="box",
            size=(GLASS_RADIUS * 0.9, GLASS_RADIUS * 0.9, GLASS_HALF_HEIGHT),
            mass=GLASS_MASS,
            contype=2,
            conaffinity=1,
            friction=(1.0, 0.01, 0.001),
            rgba=(0.6, 0.8, 1.0, 0.0),
            group=3,
        )
        glass.add(
            "geom",
            name=f"{agent}_glass_visual",
            type="cylinder",
            size=(GLASS_RADIUS, GLASS_HALF_HEIGHT),
            mass=0,
            contype=0,
            conaffinity=0,
            rgba=(0.6, 0.8, 1.0, 0.6),
        )
        forearm = root.find("body", f"{agent}/r_forearm")
        root.equality.add(
            "weld",
            name=f"{agent}_grasp",
            body1=forearm,
            body2=glass,
            active=False,
            solref=(0.01, 1),
        )
    return root


def check_layout(model, agents: tuple[str, ...] = AGENTS) -> None:
    """Assert the qpos/qvel layout the inner loop relies on (see the module docstring) of the
    scene of ``agents`` (one agent: its own model)."""
    import mujoco

    n = len(agents)
    for a, agent in enumerate(agents):
        for i, joint in enumerate(JOINTS):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{agent}/{joint}")
            assert jid >= 0, f"{agent}/{joint} missing"
            assert model.jnt_qposadr[jid] == a * NJ + i, f"{agent}/{joint} qpos out of place"
            assert model.jnt_dofadr[jid] == a * NJ + i, f"{agent}/{joint} dof out of place"
            assert model.actuator_trnid[a * NJ + i, 0] == jid, f"{agent}/{joint} actuator order"
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{agent}_glass")
        assert model.jnt_qposadr[jid] == n * NJ + 7 * a, f"{agent}_glass qpos out of place"
        assert model.jnt_dofadr[jid] == n * NJ + 6 * a, f"{agent}_glass dof out of place"
    assert model.nq == n * (NJ + 7) and model.nv == n * (NJ + 6) and model.nu == n * NJ
