"""The world contract: phases, holding posture on None, recall imitation, determinism."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import (  # noqa: E402
    HumanoidConfig,
    HumanoidWorld,
    PIDConfig,
    PIDInverseModel,
)
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid.demonstrator import via_points  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402

from mirrorsim.world import World  # noqa: E402

NJ = M.NJ


def _episode(world, phase, rng, learner=None, steps=None):
    """What the scheduler does for one episode; returns the stacked trace."""
    world.initialize_episode(phase, 0, rng)
    demo = world.demonstrator(phase)  # (None in recall: the performance is replayed)
    rows = []
    for _ in range(steps or world.config.recall.steps):
        obs = world.observe()
        if demo is not None:
            world.act_demonstrator(demo(obs, rng))
        if learner is not None:
            world.act_learner(learner(obs))
        world.before_step()
        world.step()
        world.after_step()
        rows.append(world.trace())
    return {k: np.stack([np.asarray(r[k]) for r in rows]) for k in rows[0]}


@pytest.fixture(scope="module")
def world():
    return HumanoidWorld(HumanoidConfig())


def test_class_attributes(world):
    assert isinstance(world, World)
    assert world.name == "humanoid" and world.stimulus_dim == 34
    assert world.default_inverse_model == "humanoid_pid"
    assert world.has_demonstrator_in_recall is True
    assert world.innate_behaviour("record") is None
    world.initialize_episode("record", 0, np.random.default_rng(0))
    assert world.demonstrator("record") is not None and world.performance is None
    # in recall the demonstrator performs too, replayed: no controller acts on it
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    assert world.demonstrator("recall") is None and world.performance is not None
    cfg = world.config
    assert (cfg.learn.episodes, cfg.learn.steps, cfg.recall.episodes, cfg.recall.steps) == (
        20,
        3000,
        3,
        3000,
    )


def test_record_imitator_holds_its_start_posture(world):
    trace = _episode(world, "record", np.random.default_rng(0), steps=1500)
    assert np.abs(world.bodies[1].data.qpos[:NJ] - M.START_POSTURE).max() < 2e-3
    assert np.ptp(trace["imit_wrist"], axis=0).max() < 5e-3
    assert trace["demo_attached"].any() and not trace["imit_attached"].any()


def test_recall_holds_posture_and_grip_on_none(world):
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    grasp = via_points()["grasp"]
    for _ in range(50):
        world.act_learner(PostureCommand(via_points()["drink"], False))
        world.step()
    moving = world.bodies[1].data.qpos[:NJ].copy()  # on its way to the drink posture
    for _ in range(500):
        world.act_learner(None)
        world.step()
    held = world.bodies[1].data.qpos[:NJ]
    assert np.abs(held - moving).max() < 0.05  # it stopped where it was
    assert np.abs(held - via_points()["drink"]).max() > 0.1  # and did not go on to the target
    # with hold_posture="target" it goes on to the last target instead
    other = HumanoidWorld(HumanoidConfig(hold_posture="target"))
    other.initialize_episode("recall", 0, np.random.default_rng(0))
    other.act_learner(PostureCommand(grasp, False))
    for _ in range(500):
        other.act_learner(None)
        other.step()
    assert np.abs(other.bodies[1].data.qpos[:NJ] - grasp).max() < 0.01


def test_recall_imitating_the_live_stimulus_succeeds(world):
    """An ideal mirror system (target = what it sees, 30 steps late) achieves all three goals."""
    inverse = PIDInverseModel(PIDConfig(), world)
    inverse.reset(np.random.default_rng(0))
    seen = []

    def learner(obs):
        seen.append(obs.stimulus)
        return inverse.command(seen[-30] if len(seen) >= 30 else None, obs)

    trace = _episode(world, "recall", np.random.default_rng(5), learner)
    metrics = world.measure([trace])
    assert metrics["demonstrator_score"] == 4.0 and metrics["score"] == 4.0
    assert metrics["scaled_score"] == 1.0
    assert metrics["wrist_distance_window"] < metrics["wrist_distance"] < 0.08


def test_same_seed_same_episode(world):
    a = _episode(world, "record", np.random.default_rng(11), steps=2000)
    b = _episode(HumanoidWorld(HumanoidConfig()), "record", np.random.default_rng(11), steps=2000)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])
    c = _episode(world, "record", np.random.default_rng(12), steps=2000)
    assert not np.array_equal(a["demo_wrist"], c["demo_wrist"])


def test_trace_keys_and_shapes(world):
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    row = world.trace()
    for key in ("demo_wrist", "imit_wrist", "demo_glass", "imit_glass"):
        assert np.shape(row[key]) == (3,)
    assert np.shape(row["demo_goals"]) == (3,) and isinstance(row["imit_attached"], bool)
    np.testing.assert_allclose(row["demo_wrist"], row["imit_wrist"])  # same start, own frames


def test_trace_keeps_the_attachment_wishes(world):
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    world.act_learner(PostureCommand(M.START_POSTURE, True))
    row = world.trace()
    assert row["imit_desired"] is True and row["demo_desired"] is False


def test_node_labels_name_the_task_phases(world):
    from _mirrorsim_plugins.humanoid import perception as P
    from _mirrorsim_plugins.humanoid.kinematics import Kinematics

    assert world.figure_names == {
        "network": "fig3a_network",
        "activation": "fig3b_activation",
        "mirror": "fig3c_mirror",
        "pair": "fig4_pair",
    }
    q = via_points()
    kin = Kinematics(world.scene_model)
    spot = np.array(M.GLASS_SPOT)
    in_hand = spot - kin.wrist(q["grasp"])  # the glass relative to the wrist, once held

    def vector(posture, glass=spot, dq=None, glass_v=None):
        raw = np.zeros(34)
        raw[P.JOINT_ANGLES], raw[P.GLASS_POSITION] = posture, glass
        raw[P.JOINT_VELOCITIES] = 0.0 if dq is None else dq
        raw[P.GLASS_VELOCITY] = 0.0 if glass_v is None else glass_v
        return P.encode_velocities(raw, world.velocity_scale)  # world units: as perceived

    towards = q["grasp"] - q["pregrasp"]
    up, down = np.array([0, 0, 0.5]), np.array([0, 0, -0.5])
    vectors = [
        vector(M.START_POSTURE),
        vector(q["pregrasp"], dq=towards),
        vector(q["grasp"]),
        vector(q["lift"], kin.wrist(q["lift"]) + in_hand, glass_v=up),
        vector(q["drink"], kin.wrist(q["drink"]) + in_hand),
        vector(q["above"], kin.wrist(q["above"]) + in_hand, glass_v=down),
        vector(q["retreat"], dq=-towards),
    ]
    assert world.node_labels(np.array(vectors)) == list(world.PHASES)


def test_the_rest_control_is_what_the_imitator_sees_of_the_demonstrator_at_rest():
    world = HumanoidWorld()
    rest = world.constant_target("rest")
    world.initialize_episode("recall", 0, np.random.default_rng(3))
    assert np.array_equal(world.observe().stimulus, rest)  # at the start: still, glass on its spot
    assert not np.any(rest[11:22]) and not np.any(rest[28:34])  # no velocities


def test_observed_state_is_built_on_demand_with_the_noise_of_one_draw_per_observe():
    import copy

    world = HumanoidWorld(HumanoidConfig())
    world.initialize_episode("recall", 0, np.random.default_rng(7))
    draws = copy.deepcopy(world._rng)  # the stream the eager build drew one observe at a time
    sd = world._proprio_sd
    for step in range(5):
        observations = [world.observe(), world.observe()]  # each observe draws its own noise
        for obs in observations:
            noise = sd * draws.standard_normal(2 * NJ)
            imit = world.bodies[1].data
            joints = np.concatenate([imit.qpos[:NJ], imit.qvel[:NJ]])
            assert np.array_equal(obs.state["qpos"], (joints + noise)[:NJ])
            assert np.array_equal(obs.state["qvel"], (joints + noise)[NJ:])
            assert obs.state["step"] == step and set(obs.state) >= {"wrist", "glass", "spot"}
        stale = world.observe()
        draws.standard_normal(2 * NJ)
        world.step()
        with pytest.raises(RuntimeError, match="in the step it was made"):
            stale.state["qpos"]
