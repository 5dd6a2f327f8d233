"""The inverse models: the paper's (``humanoid_pid``: posture from the target, the grasp wish from
what the target shows, nothing else) and ``humanoid_reach`` (beyond the paper)."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import (  # noqa: E402
    HumanoidWorld,
    PIDConfig,
    PIDInverseModel,
    ReachConfig,
    ReachInverseModel,
)
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid import perception as P  # noqa: E402
from _mirrorsim_plugins.humanoid.demonstrator import via_points  # noqa: E402
from _mirrorsim_plugins.humanoid.kinematics import WRIST_IN_FOREARM, Kinematics  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402

from mirrorsim.world import Observation  # noqa: E402

SPOT = np.array(M.GLASS_SPOT)


@pytest.fixture(scope="module")
def world():
    w = HumanoidWorld()
    w.initialize_episode("recall", 0, np.random.default_rng(0))
    return w


def _target(posture, glass=SPOT):
    t = np.zeros(34)
    t[P.JOINT_ANGLES] = posture
    t[P.GLASS_POSITION] = glass
    return t


def _observation(world, **state):
    """The imitator at its start posture, its glass on the spot, with ``state`` changed."""
    base = dict(world.observe().state)
    base.update(state)
    return Observation(np.zeros(34), True, base)


def test_none_gives_no_command(world):
    inverse = PIDInverseModel(PIDConfig(), world)
    inverse.reset(np.random.default_rng(0))
    assert inverse.command(None, world.observe()) is None


def test_posture_is_the_targets_clipped(world):
    inverse = PIDInverseModel(PIDConfig(), world)
    resting = inverse.command(_target(M.START_POSTURE), world.observe())
    assert isinstance(resting, PostureCommand) and resting.grasp is False
    np.testing.assert_allclose(resting.posture, M.START_POSTURE)
    wild = _target(np.full(11, 10.0), glass=(0.0, 0.0, 0.3))
    command = inverse.command(wild, world.observe())
    np.testing.assert_allclose(command.posture, world.scene_model.jnt_range[M.NJ : 2 * M.NJ, 1])
    assert wild[6] == 10.0  # the target itself is left alone


def test_hand_at_glass_reads_the_targets_posture_and_glass(world):
    inverse = PIDInverseModel(PIDConfig(), world)
    grasp, lift = via_points()["grasp"], via_points()["lift"]
    assert inverse.hand_at_glass(_target(grasp))
    assert not inverse.hand_at_glass(_target(M.START_POSTURE))
    assert not inverse.hand_at_glass(_target(via_points()["pregrasp"]))
    # lifted together: the glass where the lift posture's hand holds it
    kin = Kinematics(world.scene_model)
    held = kin.wrist(lift) + (SPOT - kin.wrist(grasp))
    assert inverse.hand_at_glass(_target(lift, held))
    assert not inverse.hand_at_glass(_target(lift, SPOT))  # the hand went up, the glass did not


# -- the paper's model: innate and task-blind ---------------------------------------------------


def _imitator_states(world):
    """Imitator states that differ in everything but what the paper's model may read: its own
    glass moved about, held or not, its wrist on the glass or far from it."""
    spot = world.observe().state["spot"]
    rng = np.random.default_rng(3)
    for _ in range(6):
        glass = spot + rng.uniform(-0.1, 0.1, 3)
        wrist = glass + rng.uniform(-0.05, 0.05, 3)
        yield dict(glass=glass, wrist=wrist, attached=bool(rng.integers(2)))
    yield dict(glass=spot, wrist=spot + (0.005, 0, 0), attached=False)
    yield dict(glass=spot + (0, 0, 0.3), wrist=spot + (0, 0, 0.31), attached=True)


@pytest.mark.parametrize("name", ["start", "pregrasp", "grasp", "lift", "drink", "retreat"])
def test_the_papers_command_depends_on_the_target_alone(world, name):
    """Moving the imitator's own glass (or its wrist, or holding it) changes nothing."""
    inverse = PIDInverseModel(PIDConfig(), world)
    inverse.reset(np.random.default_rng(0))
    kin = Kinematics(world.scene_model)
    q = via_points()[name]
    # the target's glass where the demonstrator's hand holds it (grasp onwards) or on its spot
    glass = SPOT if name in ("start", "pregrasp", "grasp", "retreat") else None
    if glass is None:
        glass = kin.wrist(q) + (SPOT - kin.wrist(via_points()["grasp"]))
    target = _target(q, glass)
    first = inverse.command(target, world.observe())
    np.testing.assert_array_equal(first.posture, inverse.posture(target))
    assert first.grasp is inverse.hand_at_glass(target)
    for state in _imitator_states(world):
        again = inverse.command(target, _observation(world, **state))
        np.testing.assert_array_equal(again.posture, first.posture)
        assert again.grasp is first.grasp


def test_the_papers_grasp_wish_is_what_the_target_shows(world):
    inverse = PIDInverseModel(PIDConfig(), world)
    kin = Kinematics(world.scene_model)
    grasp, lift = via_points()["grasp"], via_points()["lift"]
    held = kin.wrist(lift) + (SPOT - kin.wrist(grasp))
    shows = {
        "grasp": (_target(grasp), True),
        "lift, glass in the hand": (_target(lift, held), True),
        "lift, glass left behind": (_target(lift), False),
        "start": (_target(M.START_POSTURE), False),
        "pregrasp": (_target(via_points()["pregrasp"]), False),
    }
    for what, (target, wished) in shows.items():
        assert inverse.command(target, world.observe()).grasp is wished, what
    # ... also when the imitator already holds its glass: a target away from the glass lets go
    holding = _observation(world, attached=True, glass=world.observe().state["spot"])
    assert inverse.command(_target(M.START_POSTURE), holding).grasp is False


def _grip(inverse, target):
    """Drive a fresh world's imitator with ``inverse`` towards ``target`` from its start posture:
    the wrist-to-glass distance when the hand closed (None: it never did)."""
    world = HumanoidWorld()  # its own: this one moves
    inverse.reset(np.random.default_rng(0))
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    gap = None
    for _ in range(400):
        world.act_learner(inverse.command(target, world.observe()))
        world.step()
        if gap is None and world.hands[1].attached:
            state = world.observe().state
            gap = float(np.linalg.norm(state["wrist"] - state["glass"]))
    world.close()
    return gap


def test_the_papers_model_closes_the_hand_at_the_boundary_condition_the_reach_on_the_glass(world):
    """Posture control towards the grasp posture: the paper's model takes hold as the wrist enters
    the world's 4 cm sphere; humanoid_reach steers the wrist on to the glass and closes within its
    2 cm, so the glass sits in its hand as in the demonstrator's."""
    assert world.default_inverse_model == "humanoid_pid"
    grasp = _target(via_points()["grasp"])
    paper = _grip(PIDInverseModel(PIDConfig(), world), grasp)
    reach = _grip(ReachInverseModel(ReachConfig(), world), grasp)
    assert paper is not None and 0.03 < paper <= 0.04 + 1e-3
    assert reach is not None and reach <= 0.02 + 1e-3


# -- humanoid_reach: beyond the paper -----------------------------------------------------------


def test_reach_brings_the_wrist_onto_its_glass_and_grasps_only_there(world):
    inverse = ReachInverseModel(ReachConfig(), world)
    assert inverse.config.name == "humanoid_reach"
    target = _target(via_points()["grasp"])
    far = inverse.command(target, world.observe())  # the imitator's hand is at its start
    assert far.grasp is False
    assert np.abs(far.posture - target[:11]).max() > 1e-3  # the arm was corrected ...
    np.testing.assert_array_equal(far.posture[:3], target[:3])  # ... and only the right arm
    np.testing.assert_array_equal(far.posture[7:], target[7:11])
    kin = Kinematics(world.scene_model)
    glass = world.observe().state["glass"]
    pos, rot = kin.forearm(far.posture)
    assert np.linalg.norm(pos + rot @ WRIST_IN_FOREARM - glass) < 0.005
    on_glass = _observation(world, wrist=glass + (0.01, 0, 0))
    assert inverse.command(target, on_glass).grasp is True
    # the reach reads the imitator's own glass: moved, the commanded arm follows it
    moved = _observation(world, glass=glass + (0.03, 0.02, 0))
    assert np.abs(inverse.command(target, moved).posture - far.posture).max() > 1e-3


def test_a_held_glass_is_kept_until_carried_and_released_when_the_hand_leaves(world):
    inverse = ReachInverseModel(ReachConfig(), world)
    away = _target(M.START_POSTURE)  # shows the hand away from the glass
    at = _target(via_points()["grasp"])
    spot = world.observe().state["spot"]
    held = dict(attached=True, qpos=via_points()["grasp"], glass=spot)
    assert inverse.command(away, _observation(world, **held)).grasp is True  # never lifted yet
    lifted = dict(held, glass=spot + (0, 0, 0.2))
    assert inverse.command(at, _observation(world, **lifted)).grasp is True
    assert inverse.command(away, _observation(world, **held)).grasp is False  # put down: let go
    # after the release the hand withdraws before it takes hold again
    free = dict(attached=False, wrist=spot + (0.01, 0, 0), glass=spot)
    assert inverse.command(at, _observation(world, **free)).grasp is False
    withdrawn = dict(free, wrist=spot + (-0.1, 0, 0.05))
    assert inverse.command(at, _observation(world, **withdrawn)).grasp is False  # still far
    assert inverse.command(at, _observation(world, **free)).grasp is True  # back on the glass
    inverse.reset(np.random.default_rng(0))  # a new episode starts ready to grasp
    assert inverse.command(at, _observation(world, **free)).grasp is True


def test_carry_moves_the_held_glass_to_the_targets_glass(world):
    inverse = ReachInverseModel(ReachConfig(carry=True), world)
    kin = Kinematics(world.scene_model)
    grasp, lift = via_points()["grasp"], via_points()["lift"]
    pos, rot = kin.forearm(grasp)
    spot = world.observe().state["spot"]
    grip = rot.T @ (spot + (0.0, 0.0, 0.02) - pos)  # held 2 cm higher than the demonstrator held it
    glass = kin.wrist(lift) + (SPOT - kin.wrist(grasp))
    state = dict(attached=True, qpos=grasp, glass=pos + rot @ grip)
    command = inverse.command(_target(lift, glass), _observation(world, **state))
    pos, rot = kin.forearm(command.posture)
    assert np.linalg.norm(pos + rot @ grip - glass) < 0.005
    uncorrected = ReachInverseModel(ReachConfig(), world)
    plain = uncorrected.command(_target(lift, glass), _observation(world, **state))
    np.testing.assert_allclose(plain.posture, lift)
