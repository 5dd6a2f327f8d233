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
    """A world in a record episode: both bodies simulated step by step (a recall replays the
    demonstrator's performance)."""
    w = HumanoidWorld(HumanoidConfig())
    w.initialize_episode("record", 0, np.random.default_rng(0))
    return w


def _body(world, hand):
    """The body (its own model and data) ``hand`` belongs to."""
    return world.bodies[world.hands.index(hand)]


def _rel(world, hand):
    d = _body(world, hand).data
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
    d = _body(world, hand).data
    start = d.xpos[hand.glass].copy()
    _run(world, points["drink"], True, 600)
    lifted = d.xpos[hand.glass]
    assert lifted[2] - start[2] > 0.3  # carried up to the mouth
    assert hand.picked
    np.testing.assert_allclose(_rel(world, hand), rel, atol=2e-3)  # rigidly held
    mouth = world.observe().state["mouth"]
    assert np.linalg.norm(world.observe().state["glass"] - mouth) < world.config.radius
    assert hand.drunk
    # weightless: gravity compensation carries the glass's whole weight, the weld none of it
    dof = M.NJ + 2  # its glass, linear z (in its own model)
    assert d.qfrc_gravcomp[dof] == pytest.approx(M.GLASS_MASS * 9.81, rel=1e-6)
    assert np.abs(d.qfrc_constraint[dof]) < 0.05 * M.GLASS_MASS * 9.81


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
    assert _body(world, hand).data.qfrc_gravcomp[M.NJ + 2] == 0.0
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
    imit = world.bodies[1]
    d = imit.data
    d.qpos[M.NJ + 2] += 0.2  # its glass's z
    mujoco.mj_forward(imit.model, d)
    _run(world, M.START_POSTURE, False, 400)
    assert world.observe().state["glass"][2] == pytest.approx(M.GLASS_HALF_HEIGHT, abs=1e-3)


def _place_glass(world, hand, offset):
    """Put ``hand``'s glass, upright and still, at ``offset`` (world frame) from its wrist."""
    body = _body(world, hand)
    m, d = body.model, body.data
    jnt = m.body_jntadr[hand.glass]
    q, v = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
    d.qpos[q : q + 3] = hand._wrist + offset
    d.qpos[q + 3 : q + 7] = (1, 0, 0, 0)
    d.qvel[v : v + 6] = 0
    mujoco.mj_forward(m, d)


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
    world.initialize_episode("record", 0, np.random.default_rng(0))
    hand = world.hands[agent]
    points = via_points()
    _run(world, points["pregrasp"], False, 300)
    _place_glass(world, hand, np.array(offset))
    body = _body(world, hand)
    assert np.linalg.norm(hand._wrist - body.data.xpos[hand.glass]) < world.config.radius
    hand.update(True)
    assert hand.attached
    pos, quat = grip_pose()
    np.testing.assert_allclose(_rel(world, hand), pos, atol=1e-9)  # snapped, at once
    rel_quat = np.empty(4)
    mujoco.mju_mulQuat(
        rel_quat, _inverse(body.data.xquat[hand.forearm]), body.data.xquat[hand.glass]
    )
    np.testing.assert_allclose(np.abs(rel_quat @ quat), 1.0, atol=1e-9)
    np.testing.assert_allclose(body.model.eq_data[hand.eq, 3:6], pos)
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
    world.initialize_episode("record", 0, np.random.default_rng(0))
    hand = world.hands[1]
    points = via_points()
    _run(world, points["pregrasp"], False, 300)
    _place_glass(world, hand, np.array(offset))
    before = _rel(world, hand)
    hand.update(True)
    assert hand.attached
    np.testing.assert_allclose(_body(world, hand).model.eq_data[hand.eq, 3:6], before, atol=1e-12)
    _hold_both(world, points["drink"], 400)
    np.testing.assert_allclose(_rel(world, hand), before, atol=2e-3)
    assert np.linalg.norm(before - grip_pose()[0]) > 0.01  # not the fixed grip


def _inverse(quat):
    out = np.empty(4)
    mujoco.mju_negQuat(out, quat)
    return out


# -- the boundary conditions as the paper words them (``world.conditions``) ------------------------


def _hand_at(conditions, *, held, wrist=None, glass=None):
    """The imitator's hand of a fresh world under ``conditions``, its glass held or not, with the
    wrist and the glass centre put where given (world frame; positions as ``update`` reads them)."""
    world = HumanoidWorld(HumanoidConfig(conditions=conditions))
    world.initialize_episode("record", 0, np.random.default_rng(0))
    hand = world.hands[1]
    d = world.bodies[1].data
    if held:
        d.eq_active[hand.eq] = 1
    if wrist is not None:
        d.site_xpos[hand.wrist_site] = wrist
    if glass is not None:
        d.xpos[hand.glass] = glass
    return world, hand


def _mouth(conditions):
    world, hand = _hand_at(conditions, held=False)
    return world.bodies[1].data.site_xpos[hand.mouth_site].copy()


@pytest.mark.parametrize("conditions, drinks", [("worded", 1), ("sphere", 0)])
def test_a_drink_counts_with_the_wrist_at_the_mouth_under_worded(conditions, drinks):
    """The paper: 'when the wrist/glass is close enough to the mouth to drink'. The glass 5 cm
    off the mouth, the wrist at it: a drink under ``worded``, none under ``sphere``."""
    mouth = _mouth(conditions)
    _, hand = _hand_at(conditions, held=True, wrist=mouth, glass=mouth + (0.03, 0, -0.04))
    hand.update(True)
    assert hand.attached and hand.drink_count == drinks
    # the glass centre at the mouth counts under both; a glass not held counts under neither
    _, hand = _hand_at(conditions, held=True, wrist=mouth + (0, 0, -0.05), glass=mouth)
    hand.update(True)
    assert hand.drink_count == 1
    _, hand = _hand_at(conditions, held=False, wrist=mouth, glass=mouth)
    hand.update(False)
    assert hand.drink_count == 0


@pytest.mark.parametrize("conditions, released", [("worded", True), ("sphere", False)])
def test_a_put_down_anywhere_on_the_table_releases_under_worded(conditions, released):
    """The paper: 'when the wrist/glass is close enough to the table to put down the glass'. A
    held glass lifted off the table, then lowered to its resting height 20 cm from its spot
    (still over the table): released, and goal C, under ``worded``; kept under ``sphere``."""
    world, hand = _hand_at(conditions, held=True)
    lifted = hand.spot + (0.12, 0.16, 0.10)
    world.bodies[1].data.xpos[hand.glass] = lifted
    hand.update(True)
    assert hand.picked and hand.attached
    elsewhere = hand.spot + (0.12, 0.16, 0.002)  # 20 cm off the spot, 2 mm above the rest height
    world.bodies[1].data.xpos[hand.glass] = elsewhere
    hand.update(True)  # still desired: kept
    assert hand.attached
    hand.update(False)
    assert hand.attached is not released and hand.put_down is released
    np.testing.assert_array_equal(hand.goals(), [True, False, released])


def test_worded_keeps_a_glass_off_the_table_or_above_it():
    """Under ``worded`` a glass at its resting height but beyond the table top's edge, or more
    than ``radius`` above the table, is not put down."""
    world, hand = _hand_at("worded", held=True)
    x_hi = hand.table[1]
    assert x_hi == pytest.approx(0.73)  # the table box: x 0.17 .. 0.73, y -1 .. 1
    for glass in (
        (x_hi + 0.01, hand.spot[1], hand.spot[2]),
        hand.spot + (0, 0, 1.01 * world.config.radius),
    ):
        world.bodies[1].data.xpos[hand.glass] = glass
        hand.update(False)
        assert hand.attached
    world.bodies[1].data.xpos[hand.glass] = (x_hi - 0.01, hand.spot[1], hand.spot[2] - 0.001)
    hand.update(False)
    assert not hand.attached


@pytest.mark.parametrize("conditions", ["worded", "sphere"])
def test_goal_a_needs_the_glass_lifted_off_the_table_under_worded(conditions):
    """Goal A under ``worded``: carried more than ``radius`` above the resting height; a glass
    slid 20 cm along the table was not picked up (under ``sphere``, out of the spot's sphere,
    it was)."""
    world, hand = _hand_at(conditions, held=True)
    radius = world.config.radius
    world.bodies[1].data.xpos[hand.glass] = hand.spot + (0.12, 0.16, 0.0)
    hand.update(True)
    assert hand.picked is (conditions == "sphere")
    hand.update(False)  # let go there: put down under worded, but not a pick-up first
    assert not hand.put_down
    world, hand = _hand_at(conditions, held=True)
    world.bodies[1].data.xpos[hand.glass] = hand.spot + (0, 0, 0.99 * radius)
    hand.update(True)
    assert not hand.picked
    world.bodies[1].data.xpos[hand.glass] = hand.spot + (0, 0, 1.01 * radius)
    hand.update(True)
    assert hand.picked


@pytest.mark.parametrize("conditions", ["worded", "sphere"])
def test_the_attach_condition_is_the_same_under_both(conditions):
    world, hand = _hand_at(conditions, held=False)
    radius = world.config.radius
    world.bodies[1].data.site_xpos[hand.wrist_site] = hand.spot + (0.99 * radius, 0, 0)
    world.bodies[1].data.xpos[hand.glass] = hand.spot
    hand.update(False)
    assert not hand.attached  # not desired
    world.bodies[1].data.site_xpos[hand.wrist_site] = hand.spot + (1.01 * radius, 0, 0)
    world.bodies[1].data.xpos[hand.glass] = hand.spot
    hand.update(True)
    assert not hand.attached  # too far
    world.bodies[1].data.site_xpos[hand.wrist_site] = hand.spot + (0.99 * radius, 0, 0)
    world.bodies[1].data.xpos[hand.glass] = hand.spot
    hand.update(True)
    assert hand.attached


def test_an_unknown_reading_of_the_conditions_is_refused():
    from _mirrorsim_plugins.humanoid.interaction import Hand

    world = HumanoidWorld(HumanoidConfig())
    with pytest.raises(ValueError, match="conditions"):
        imit = world.bodies[1]
        Hand(imit.model, imit.data, "imit", 0.04, 20, conditions="cube")
