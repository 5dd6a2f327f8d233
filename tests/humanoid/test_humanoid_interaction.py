"""Attach / release through the runtime weld, weightlessness and the boundary conditions."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid.demonstrator import via_points  # noqa: E402
from _mirrorsim_plugins.humanoid.interaction import grip_pose  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402


@pytest.fixture()
def world():
    w = HumanoidWorld(HumanoidConfig())
    w.initialize_episode("recall", 0, np.random.default_rng(0))
    return w


def _rel(world, hand):
    d = world.data
    rot = d.xmat[hand.forearm].reshape(3, 3)
    return rot.T @ (d.xpos[hand.glass] - d.xpos[hand.forearm])


def _run(world, posture, grasp, steps):
    for _ in range(steps):
        world.act_learner(PostureCommand(posture, grasp))
        world.step()


def test_attached_glass_follows_the_wrist_weightless(world):
    hand = world.hands[1]
    points = via_points()
    _run(world, points["grasp"], False, 500)
    assert not hand.attached  # not desired: no attachment even though the wrist is at the glass
    _run(world, points["grasp"], True, 1)
    assert hand.attached and not hand.picked  # grasped; picked up once it leaves the table spot
    rel = _rel(world, hand)
    start = world.data.xpos[hand.glass].copy()
    _run(world, points["drink"], True, 600)
    lifted = world.data.xpos[hand.glass]
    assert lifted[2] - start[2] > 0.3  # carried up to the mouth
    assert hand.picked
    np.testing.assert_allclose(_rel(world, hand), rel, atol=2e-3)  # rigidly held
    mouth = world.observe().state["mouth"]
    assert np.linalg.norm(world.observe().state["glass"] - mouth) < world.config.radius
    assert hand.drunk
    # weightless: gravity compensation carries the glass's whole weight, the weld none of it
    dof = M.NJ * 2 + 6 + 2  # imitator glass, linear z
    assert world.data.qfrc_gravcomp[dof] == pytest.approx(M.GLASS_MASS * 9.81, rel=1e-6)
    assert np.abs(world.data.qfrc_constraint[dof]) < 0.05 * M.GLASS_MASS * 9.81


def test_release_only_near_the_table_spot(world):
    hand = world.hands[1]
    points = via_points()
    _run(world, points["grasp"], True, 400)
    assert hand.attached
    _run(world, points["lift"], True, 400)
    _run(world, points["lift"], False, 200)  # not desired, but 15 cm above the spot: kept
    assert hand.attached and not hand.put_down
    _run(world, points["putdown"], False, 400)  # lowered: released within 4 cm of the spot
    assert not hand.attached and hand.put_down
    _run(world, points["retreat"], False, 500)
    glass = world.observe().state["glass"]
    assert np.linalg.norm(glass - M.GLASS_SPOT) < world.config.radius  # on the table, at its spot
    assert glass[2] == pytest.approx(M.GLASS_HALF_HEIGHT, abs=1e-3)
    assert world.data.qfrc_gravcomp[M.NJ * 2 + 8] == 0.0
    np.testing.assert_array_equal(hand.goals(), [True, False, True])


def test_a_glass_let_go_where_it_stood_scores_nothing(world):
    hand = world.hands[1]
    points = via_points()
    _run(world, points["grasp"], True, 400)
    assert hand.attached
    _run(world, points["grasp"], False, 50)  # released at the spot, never lifted
    assert not hand.attached
    np.testing.assert_array_equal(hand.goals(), [False, False, False])


def test_no_attachment_from_afar_and_a_detached_glass_falls(world):
    hand = world.hands[1]
    _run(world, M.START_POSTURE, True, 300)  # desired, but the wrist is ~10 cm away
    assert not hand.attached
    # a glass let go in mid-air falls on to the table
    d = world.data
    d.qpos[M.NJ * 2 + 7 + 2] += 0.2
    mujoco.mj_forward(world.model, d)
    _run(world, M.START_POSTURE, False, 400)
    assert world.observe().state["glass"][2] == pytest.approx(M.GLASS_HALF_HEIGHT, abs=1e-3)


def _place_glass(world, hand, offset):
    """Put ``hand``'s glass, upright and still, at ``offset`` (world frame) from its wrist."""
    d = world.data
    jnt = world.model.body_jntadr[hand.glass]
    q, v = world.model.jnt_qposadr[jnt], world.model.jnt_dofadr[jnt]
    d.qpos[q : q + 3] = hand._wrist + offset
    d.qpos[q + 3 : q + 7] = (1, 0, 0, 0)
    d.qvel[v : v + 6] = 0
    mujoco.mj_forward(world.model, d)


def _hold_both(world, posture, steps):
    for _ in range(steps):
        world.act_demonstrator(PostureCommand(posture, True))
        world.act_learner(PostureCommand(posture, True))
        world.step()


_OFFSETS = [(0.005, 0, 0), (0.0, 0.02, -0.01), (-0.02, -0.01, 0.03), (0, 0, -0.039)]


@pytest.mark.parametrize("agent", [0, 1])
@pytest.mark.parametrize("offset", _OFFSETS)
def test_grip_hand_snaps_the_glass_into_one_fixed_grip(agent, offset):
    """``grip=hand``: wherever within 4 cm the wrist takes the glass, it sits in the one grip
    pose of the demonstrator's scripted grasp relative to the forearm, for both humanoids, and
    stays there as the arm moves."""
    world = HumanoidWorld(HumanoidConfig(grip="hand"))
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    hand = world.hands[agent]
    points = via_points()
    _run(world, points["pregrasp"], False, 300)
    _place_glass(world, hand, np.array(offset))
    assert np.linalg.norm(hand._wrist - world.data.xpos[hand.glass]) < world.config.radius
    hand.update(True)
    assert hand.attached
    pos, quat = grip_pose()
    np.testing.assert_allclose(_rel(world, hand), pos, atol=1e-9)  # snapped, at once
    rel_quat = np.empty(4)
    mujoco.mju_mulQuat(
        rel_quat, _inverse(world.data.xquat[hand.forearm]), world.data.xquat[hand.glass]
    )
    np.testing.assert_allclose(np.abs(rel_quat @ quat), 1.0, atol=1e-9)
    np.testing.assert_allclose(world.model.eq_data[hand.eq, 3:6], pos)
    _hold_both(world, points["drink"], 400)
    np.testing.assert_allclose(_rel(world, hand), pos, atol=2e-3)  # held in the grip


def test_grip_pose_is_the_scripted_grasp():
    """The grip: the glass upright on its spot with the arm at the ``grasp`` via point; its
    centre ~1 cm from the wrist site (the script's grasp target)."""
    pos, _ = grip_pose()
    assert 0.005 < np.linalg.norm(pos - (0, 0, -M.FOREARM)) < 0.02


@pytest.mark.parametrize("offset", _OFFSETS[1:])
def test_grip_where_welds_the_glass_where_it_is(offset):
    world = HumanoidWorld(HumanoidConfig(grip="where"))
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    hand = world.hands[1]
    points = via_points()
    _run(world, points["pregrasp"], False, 300)
    _place_glass(world, hand, np.array(offset))
    before = _rel(world, hand)
    hand.update(True)
    assert hand.attached
    np.testing.assert_allclose(world.model.eq_data[hand.eq, 3:6], before, atol=1e-12)
    _hold_both(world, points["drink"], 400)
    np.testing.assert_allclose(_rel(world, hand), before, atol=2e-3)
    assert np.linalg.norm(before - grip_pose()[0]) > 0.01  # not the fixed grip


def _inverse(quat):
    out = np.empty(4)
    mujoco.mju_negQuat(out, quat)
    return out
