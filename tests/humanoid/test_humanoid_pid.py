"""The PID posture controller tracks a step of the postural targets."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid.model import NJ  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PID, PIDGains  # noqa: E402

from mirrorsim.errors import ConfigError  # noqa: E402

STEP = np.array([0.2, 0.3, 0.3, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5])


@pytest.fixture(scope="module")
def world():
    return HumanoidWorld(HumanoidConfig())


def test_pid_tracks_a_step_target(world):
    world.initialize_episode("record", 0, np.random.default_rng(0))
    for _ in range(250):
        world.step()
    demo, imit = world.bodies
    target = np.concatenate([demo.pid.target + STEP, imit.pid.target + STEP * 0.5])
    demo.pid.target[:], imit.pid.target[:] = target[:NJ], target[NJ:]
    err = []
    for _ in range(500):  # 1 s
        world.step()
        err.append(np.abs(target - np.concatenate([demo.data.qpos[:NJ], imit.data.qpos[:NJ]])))
    err = np.array(err)
    # settled within 2 % of the step after 0.8 s, and the steady-state error is tiny
    assert (err[400:, :NJ] <= 0.02 * STEP + 1e-4).all()
    assert err[-1].max() < 2e-3
    # the arms (shoulders, elbows) settle faster: within 2 % after 0.4 s
    assert (err[200:, 3:NJ] <= 0.02 * STEP[3:] + 1e-4).all()


def test_pid_arithmetic():
    q, v, u = np.zeros(22), np.full(22, 0.5), np.zeros(22)
    gains = PIDGains()
    pid = PID(gains, 0.01, q, v, u)
    pid.reset(np.full(22, 0.1))
    pid()
    kp, ki, kd, _ = gains.arrays()
    expected = kp * 0.1 + ki * 0.1 * 0.01 - kd * 0.5
    np.testing.assert_allclose(u[:NJ], expected)
    np.testing.assert_allclose(u[NJ:], expected)
    for _ in range(10000):  # the integral torque saturates at i_limit
        pid()
    np.testing.assert_allclose(pid.integral[:NJ], gains.arrays()[3])


def test_gains_validated():
    with pytest.raises(ConfigError, match="world.pid.kp_elbow"):
        PIDGains(kp_elbow=-1)


def _numpy_pid(gains, dt, target, integral, q, v):
    """The controller's arithmetic as numpy operations (its form before it was compiled)."""
    kp, ki, kd, ilim = (np.tile(g, 2) for g in gains.arrays())
    e = target - q
    integral = np.maximum(np.minimum(integral + ki * dt * e, ilim), -ilim)
    u = kp * e
    u += integral
    u -= kd * v
    return u, integral


def test_compiled_pid_gives_the_numpy_torques_bit_for_bit():
    rng = np.random.default_rng(1)
    gains = PIDGains()
    q, v, ctrl = rng.normal(size=2 * NJ), rng.normal(size=2 * NJ), np.zeros(2 * NJ)
    pid = PID(gains, 0.002, q, v, ctrl)
    pid.target[:] = q + rng.normal(scale=0.5, size=2 * NJ)
    integral = np.zeros(2 * NJ)
    for _ in range(200):  # long enough for some integrals to reach their limit
        q += 0.01 * rng.normal(size=2 * NJ)
        v[:] = rng.normal(size=2 * NJ)
        pid()
        torques, integral = _numpy_pid(gains, 0.002, pid.target, integral, q, v)
        assert np.array_equal(ctrl, torques)
        assert np.array_equal(pid.integral, integral)
    assert (np.abs(integral) == np.tile(gains.arrays()[3], 2)).any()
