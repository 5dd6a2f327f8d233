"""The PID inverse model: posture from the target, attachment desired from the glass height."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidWorld, PIDConfig, PIDInverseModel  # noqa: E402
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid import perception as P  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402


@pytest.fixture(scope="module")
def world():
    return HumanoidWorld()


def _target(height):
    t = np.zeros(34)
    t[P.JOINT_ANGLES] = M.START_POSTURE
    t[P.GLASS_POSITION] = (M.GLASS_SPOT[0], M.GLASS_SPOT[1], height)
    return t


def test_none_gives_no_command(world):
    inverse = PIDInverseModel(PIDConfig(), world)
    inverse.reset(np.random.default_rng(0))
    assert inverse.command(None, world.observe()) is None


def test_posture_and_attachment_from_the_target(world):
    inverse = PIDInverseModel(PIDConfig(lift_threshold=0.02), world)
    obs = world.observe()
    resting = inverse.command(_target(M.GLASS_HALF_HEIGHT), obs)
    assert isinstance(resting, PostureCommand) and resting.grasp is False
    np.testing.assert_allclose(resting.posture, M.START_POSTURE)
    assert inverse.command(_target(M.GLASS_HALF_HEIGHT + 0.015), obs).grasp is False
    assert inverse.command(_target(M.GLASS_HALF_HEIGHT + 0.025), obs).grasp is True
    wild = _target(0.3)
    wild[P.JOINT_ANGLES] = 10.0
    command = inverse.command(wild, obs)
    np.testing.assert_allclose(command.posture, world.model.jnt_range[M.NJ : 2 * M.NJ, 1])
    assert wild[6] == 10.0  # the target itself is left alone
