"""The MJCF scene: two 11-DoF humanoids, named joints, fixed torsos, free glasses, collisions."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import model  # noqa: E402
from dm_control import mjcf  # noqa: E402


@pytest.fixture(scope="module")
def physics():
    return mjcf.Physics.from_mjcf_model(model.build())


def test_each_humanoid_has_eleven_named_hinges(physics):
    m = physics.model.ptr
    for agent in model.AGENTS:
        names = [m.joint(i).name for i in range(m.njnt) if m.joint(i).name.startswith(agent + "/")]
        assert names == [f"{agent}/{j}" for j in model.JOINTS]
        for name in names:
            assert m.joint(name).type == mujoco.mjtJoint.mjJNT_HINGE
    assert len(model.JOINTS) == 11
    assert sum(j.startswith("neck") for j in model.JOINTS) == 3
    assert sum(j.startswith(("r_shoulder", "l_shoulder")) for j in model.JOINTS) == 6
    assert sum(j.endswith("elbow") for j in model.JOINTS) == 2


def test_layout_torsos_fixed_and_glasses_free(physics):
    m = physics.model.ptr
    model.check_layout(m)
    free = [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_FREE]
    assert free == ["demo_glass", "imit_glass"]
    for agent in model.AGENTS:
        assert m.body(f"{agent}/torso").jntnum[0] == 0  # welded to the world
    assert m.nu == 22 and m.neq == 2
    for site in ("demo/mouth", "imit/mouth", "demo/r_wrist", "imit/r_wrist", "demo_spot"):
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, site) >= 0


def _collides(m, a, b):
    ga, gb = m.geom(a), m.geom(b)
    return bool((ga.contype & gb.conaffinity) or (gb.contype & ga.conaffinity))


def test_glass_collides_only_with_table_and_floor(physics):
    m = physics.model.ptr
    others = [m.geom(i).name for i in range(m.ngeom)]
    for agent in model.AGENTS:
        hits = {g for g in others if g and _collides(m, f"{agent}_glass", g)}
        assert hits == {"table", "floor"}
    assert _collides(m, "demo/r_forearm", "table")
    assert not _collides(m, "demo/r_forearm", "demo_glass")
    assert not _collides(m, "demo/r_forearm", "imit/r_forearm")


def test_start_posture_is_above_the_table(physics):
    d = physics.data.ptr
    d.qpos[: model.NJ] = model.START_POSTURE
    d.qpos[model.NJ : 2 * model.NJ] = model.START_POSTURE
    mujoco.mj_forward(physics.model.ptr, d)
    assert model.START_POSTURE[6] > 1.0  # elbow bent
    wrist = physics.named.data.site_xpos["demo/r_wrist"]
    assert wrist[2] > model.BASE_HEIGHT + 0.08
    m = physics.model.ptr
    arms = {
        m.geom(f"{a}/{s}_{p}").id
        for a in model.AGENTS
        for s in "rl"
        for p in ("upper_arm", "forearm")
    }
    touching = {g for c in d.contact[: d.ncon] for g in (c.geom1, c.geom2)}
    assert not arms & touching
    np.testing.assert_allclose(
        physics.named.data.xpos["demo_glass"], model.base_position("demo") + model.GLASS_SPOT
    )
