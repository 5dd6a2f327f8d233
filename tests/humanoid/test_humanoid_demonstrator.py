"""The scripted demonstrator: noise-free it always succeeds; noisy it sometimes fails."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid import demonstrator as D  # noqa: E402


def _perform(world, rng, phase="record"):
    world.initialize_episode(phase, 0, rng)
    controller = world.demonstrator(phase)
    for _ in range(world.config.learn.steps):
        obs = world.observe()
        world.act_demonstrator(controller(obs, rng))
        world.step()
    return world.hands[0].goals()


def test_noise_free_demonstrator_picks_up_drinks_and_puts_down():
    world = HumanoidWorld(HumanoidConfig(posture_noise=0.0, timing_noise=0.0))
    for seed in (0, 1):
        goals = _perform(world, np.random.default_rng(seed))
        np.testing.assert_array_equal(goals, [True, True, True])
    # the imitator only watched: its glass never moved
    assert not world.hands[1].picked


def test_noisy_demonstrator_sometimes_fails_and_is_seeded():
    world = HumanoidWorld(HumanoidConfig(posture_noise=0.08, timing_noise=0.2))
    rng = np.random.default_rng(3)
    results = [tuple(_perform(world, rng)) for _ in range(8)]
    assert any(r != (True, True, True) for r in results)
    again = np.random.default_rng(3)
    assert [tuple(_perform(world, again)) for _ in range(8)] == results


def test_plan_scales_to_the_episode_and_marks_the_grasp():
    rng = np.random.default_rng(0)
    plan = D.plan(3000, rng)
    assert plan.targets.shape == (3000, 11) and plan.desired.shape == (3000,)
    np.testing.assert_allclose(plan.targets[0], D.via_points()["start"], atol=1e-9)
    np.testing.assert_allclose(plan.targets[-1], D.via_points()["start"], atol=1e-12)
    first, last = np.flatnonzero(plan.desired)[[0, -1]]
    assert (first, last) == (750, 2349)  # the grasp hold starts; the release hold ends it
    short = D.plan(300, rng)
    assert short.targets.shape == (300, 11) and np.flatnonzero(short.desired)[0] == 75
    noisy = D.plan(3000, np.random.default_rng(1), posture_noise=0.05, timing_noise=0.1)
    assert not np.allclose(noisy.targets, plan.targets)
    assert D.NOMINAL_STEPS == 3000


@pytest.mark.parametrize("name", ["pregrasp", "grasp", "lift", "drink", "putdown", "retreat"])
def test_via_points_are_within_joint_ranges(name):
    world = HumanoidWorld()
    q = D.via_points()[name]
    lo, hi = world.bodies[0].model.jnt_range[:11].T
    assert ((q >= lo - 1e-9) & (q <= hi + 1e-9)).all()


def test_substeps_keep_the_episode_length_and_the_skill():
    world = HumanoidWorld(
        HumanoidConfig(timestep=0.001, substeps=2, posture_noise=0.0, timing_noise=0.0)
    )
    goals = _perform(world, np.random.default_rng(0))
    np.testing.assert_array_equal(goals, [True, True, True])
    assert world.bodies[0].data.time == pytest.approx(6.0)


def test_the_kept_via_points_are_what_the_inverse_kinematics_finds():
    # plugins/humanoid/via_points.py keeps them so that no process solves them; after a change to
    # the model or the script: python -m _mirrorsim_plugins.humanoid.demonstrator. The solve is
    # not bit for bit across CPUs (scipy's least squares on another BLAS: 3.3e-8 rad measured
    # between two x86-64 machines); 1e-6 rad is 30x that and 1/20000 of the posture noise
    solved, kept = D.solve_via_points(), D.via_points()
    assert solved.keys() == kept.keys()
    for name in solved:
        np.testing.assert_allclose(kept[name], solved[name], rtol=0, atol=1e-6, err_msg=name)


def test_writing_the_via_points_round_trips_them_exactly(tmp_path):
    path = D.write_via_points(tmp_path / "via_points.py")
    namespace: dict = {}
    exec(path.read_text(), namespace)
    solved = D.solve_via_points()
    for name, q in namespace["VIA_POINTS"].items():
        assert np.array_equal(np.array(q), solved[name]), name
