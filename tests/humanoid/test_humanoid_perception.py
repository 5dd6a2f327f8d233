"""The 34-D stimulus layout and the imitator's proprioception."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid import perception as P  # noqa: E402

GLASS_Q = M.NJ  # a body's glass's qpos address in its own model
GLASS_V = M.NJ  # and dof address


def _world(**options):
    w = HumanoidWorld(HumanoidConfig(proprio_noise=0.0, proprio_vel_noise=0.0, **options))
    w.initialize_episode("record", 0, np.random.default_rng(0))
    return w


@pytest.fixture()
def world():
    """Raw velocities, so the layout tests read physical values."""
    return _world(velocity_encoding="raw")


def _changed(world, edit, body=0):
    """The stimulus entries that ``edit`` of body ``body``'s data (0: the demonstrator's) moves."""
    before = world.observe().stimulus.copy()
    b = world.bodies[body]
    edit(b.data)
    mujoco.mj_forward(b.model, b.data)
    after = world.observe().stimulus
    return np.flatnonzero(~np.isclose(before, after, atol=1e-12, rtol=0))


def test_stimulus_shape_and_names(world):
    obs = world.observe()
    assert obs.stimulus.shape == (34,) and obs.stimulus.dtype == np.float64
    assert obs.in_context is True
    assert len(P.names()) == 34 and P.names()[6] == "q:r_elbow" and P.names()[24] == "glass_z"
    assert sum(s.stop - s.start for s in P.LAYOUT.values()) == 34
    np.testing.assert_allclose(obs.stimulus[P.GLASS_POSITION], M.GLASS_SPOT)
    np.testing.assert_allclose(obs.stimulus[P.GLASS_ORIENTATION], 0, atol=1e-12)


@pytest.mark.parametrize("j", range(11))
def test_a_demonstrator_joint_moves_exactly_its_entries(world, j):
    def angle(d):
        d.qpos[j] += 0.1

    def velocity(d):
        d.qvel[j] += 0.3

    assert _changed(world, angle).tolist() == [j]
    assert _changed(world, velocity).tolist() == [11 + j]


def test_imitator_joints_are_not_in_the_stimulus(world):
    def imitator(d):
        d.qpos[: M.NJ] += 0.1
        d.qvel[: M.NJ] += 0.1
        d.qpos[GLASS_Q + 2] += 0.1

    assert _changed(world, imitator, body=1).size == 0


def test_glass_entries(world):
    def move(d):
        d.qpos[GLASS_Q + 2] += 0.1

    def turn(d):
        mujoco.mju_axisAngle2Quat(d.qpos[GLASS_Q + 3 : GLASS_Q + 7], np.array([0.0, 1, 0]), 0.5)

    def slide(d):
        d.qvel[GLASS_V : GLASS_V + 3] = (0.1, 0.2, 0.3)

    assert _changed(world, move).tolist() == [24]
    assert _changed(world, turn).tolist() == [26]
    np.testing.assert_allclose(world.observe().stimulus[25:28], [0, 0.5, 0], atol=1e-12)
    assert _changed(world, slide).tolist() == [28, 29, 30]


def test_angular_velocity_in_world_frame(world):
    demo = world.bodies[0]
    d = demo.data
    mujoco.mju_axisAngle2Quat(d.qpos[GLASS_Q + 3 : GLASS_Q + 7], np.array([1.0, 0, 0]), np.pi / 2)
    d.qvel[GLASS_V + 3 : GLASS_V + 6] = (0, 0, 1.0)  # about the glass's own axis
    mujoco.mj_forward(demo.model, d)
    np.testing.assert_allclose(world.observe().stimulus[31:34], [0, -1, 0], atol=1e-12)


def test_velocities_are_raw_by_default_and_tanh_on_request():
    raw, seen = _world(), _world(velocity_encoding="tanh")
    assert raw.config.velocity_encoding == "raw" and raw.velocity_scale is None
    speeds = np.linspace(-3, 3, 11)
    for w in (raw, seen):
        demo = w.bodies[0]
        demo.data.qvel[: M.NJ] = speeds
        demo.data.qvel[GLASS_V : GLASS_V + 6] = (0.05, -0.2, 1.0, 0.5, -2.0, 0.1)
        demo.data.qpos[3] += 0.2
        mujoco.mj_forward(demo.model, demo.data)
    x, y = raw.observe().stimulus, seen.observe().stimulus
    scale = P.velocity_scales(0.1, 0.03, 0.2)
    np.testing.assert_allclose(y, P.encode_velocities(x, scale), atol=1e-12)
    np.testing.assert_array_equal(np.delete(y, P.VELOCITIES), np.delete(x, P.VELOCITIES))
    np.testing.assert_allclose(y[P.JOINT_VELOCITIES], np.tanh(speeds / 0.1), atol=1e-12)
    assert y[28] == pytest.approx(np.tanh(0.05 / 0.03)) and y[32] == pytest.approx(np.tanh(-10))
    assert np.abs(y[P.VELOCITIES]).max() <= 1.0
    # decoding gives the speeds back up to the saturation
    back = P.decode_velocities(y, scale)
    np.testing.assert_allclose(back[11:14], speeds[:3].clip(-0.38, 0.38), atol=0.01)
    np.testing.assert_allclose(back[28], 0.05, rtol=1e-6)
    np.testing.assert_array_equal(P.decode_velocities(x, None), x)


def test_proprioception_is_noisy_only_when_asked():
    exact = HumanoidWorld(HumanoidConfig(proprio_noise=0.0, proprio_vel_noise=0.0))
    exact.initialize_episode("recall", 0, np.random.default_rng(0))
    state = exact.observe().state
    np.testing.assert_array_equal(state["qpos"], M.START_POSTURE)
    assert set(state) >= {"qpos", "qvel", "wrist", "glass", "attached"}
    assert state["attached"] is False
    noisy = HumanoidWorld(HumanoidConfig(proprio_noise=0.01, proprio_vel_noise=0.05))
    noisy.initialize_episode("recall", 0, np.random.default_rng(0))
    error = noisy.observe().state["qpos"] - M.START_POSTURE
    assert 0 < np.abs(error).max() < 0.06
