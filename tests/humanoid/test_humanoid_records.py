"""The humanoid world's state lives in public records its step functions change in place, and the
step's arithmetic is one compiled function per piece, the very object both loops call."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import (  # noqa: E402
    HumanoidConfig,
    HumanoidWorld,
    interaction,
    perception,
    pid,
    step,
)
from _mirrorsim_plugins.humanoid.demonstrator import via_points  # noqa: E402
from _mirrorsim_plugins.humanoid.model import NJ  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402


@pytest.fixture(scope="module")
def world():
    return HumanoidWorld(HumanoidConfig())


def test_the_step_functions_are_compiled_in_place_and_fused_calls_the_same(world):
    from _mirrorsim_plugins.humanoid import fused

    for module in (pid, interaction, perception, step):
        for name in module.COMPILED:
            assert hasattr(getattr(module, name), "py_func"), (module.__name__, name)
    # the loop reaches them through their modules: the very objects the world's step calls
    assert (fused.pid_module, fused.interaction, fused.perception, fused.step) == (
        pid,
        interaction,
        perception,
        step,
    )


def test_the_world_owns_its_records_and_the_hands_and_views_are_views_of_them(world):
    assert world.step_state.dtype == step.STEP_STATE and world.step_state.shape == (1,)
    assert world.step_params.dtype == step.STEP_PARAMS
    assert world.hand_records.dtype == interaction.HAND and world.hand_records.shape == (2,)
    assert world.view_records.dtype == perception.VIEW and world.view_records.shape == (2,)
    for i, (hand, body) in enumerate(zip(world.hands, world.bodies, strict=True)):
        assert np.shares_memory(hand.record, world.hand_records[i : i + 1])
        assert np.shares_memory(hand.counts, world.hand_records["counts"][i])
        assert body.hand is hand
        assert body.pid.state.dtype == pid.state_dtype(NJ)  # each body's PID: its 11 joints
        assert np.shares_memory(body.pid.target, body.pid.state)
        assert np.shares_memory(body.pid.angles, body.data.qpos)
    assert np.shares_memory(world.view.record, world.view_records[0:1])
    assert np.shares_memory(world.self_view.record, world.view_records[1:2])


def test_acting_and_stepping_change_the_records(world):
    world.initialize_episode("record", 0, np.random.default_rng(0))
    demo, imit = world.bodies
    posture = via_points()["grasp"]
    world.act_demonstrator(PostureCommand(posture, True))
    world.act_learner(PostureCommand(posture + 0.1, False))
    s = world.step_state[0]
    assert list(s["desired"]) == [1, 0] and s["holding"] == 0
    np.testing.assert_array_equal(demo.pid.target, posture)
    np.testing.assert_array_equal(imit.pid.target, posture + 0.1)
    world.step()
    assert world.t == s["t"] == 1
    before = imit.data.qpos[:NJ].copy()
    world.act_learner(None)  # hold_posture=current: the posture it has now
    assert s["holding"] == 1
    np.testing.assert_array_equal(imit.pid.target, before)
    world.initialize_episode("recall", 1, np.random.default_rng(0))
    assert world.t == 0 and not world.step_state[0]["holding"]
    assert not world.step_state[0]["desired"].any()


def test_a_command_posture_is_taken_as_numpy_takes_it(world):
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    target = world.bodies[1].pid.target
    world.act_learner(PostureCommand(list(range(NJ)), True))  # a list: as the slice took it
    np.testing.assert_array_equal(target, np.arange(NJ, dtype=float))
    world.act_learner(PostureCommand(np.float32(0.25), True))  # a scalar broadcasts
    np.testing.assert_array_equal(target, np.full(NJ, 0.25))
    with pytest.raises(ValueError):
        world.act_learner(PostureCommand(np.zeros(NJ + 1), True))


def test_the_trace_is_its_record_as_the_python_step_gave_it(world):
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    for _ in range(3):
        world.act_learner(PostureCommand(via_points()["grasp"], True))
        world.step()
    trace = world.trace()
    d = world.bodies[1].data
    demo, imit = world.hands
    base = world.view_records["base"]
    # the demonstrator's part replayed: its performance's row after as many steps
    played = world.performance.trace
    np.testing.assert_array_equal(trace["demo_wrist"], played["demo_wrist"][3])
    assert trace["demo_desired"] is bool(played["demo_desired"][3])
    np.testing.assert_array_equal(trace["imit_glass"], d.xpos[imit.glass] - base[1])
    np.testing.assert_array_equal(trace["imit_mouth"], d.site_xpos[imit.mouth_site] - base[1])
    assert type(trace["imit_attached"]) is bool and type(trace["imit_desired"]) is bool
    assert trace["imit_desired"] and not trace["demo_desired"]
    assert trace["imit_goals"].dtype == bool and trace["imit_goals"].shape == (3,)
    np.testing.assert_array_equal(trace["imit_goals"], imit.goals())


@pytest.mark.parametrize("steps", [1, 7, 25, 60])
def test_an_episodes_noise_drawn_at_once_is_the_noise_of_as_many_observations(steps):
    from mirrorsim.config import RecallLengths

    config = HumanoidConfig(recall=RecallLengths(episodes=1, steps=20))  # a batch of 20 draws

    def fresh():
        w = HumanoidWorld(config)
        w.initialize_episode("recall", 0, np.random.default_rng(3))
        return w

    observed, skipped = fresh(), fresh()
    noise = skipped.draw_observation_noise(steps)
    for _ in range(steps):
        last = observed.observe()
    expected = last.state["qpos"] - observed.bodies[1].data.qpos[:NJ]
    np.testing.assert_allclose(noise[:NJ] * observed._proprio_sd[:NJ], expected, atol=1e-15)
    # and the next observation's noise is the same both ways
    a, b = observed.observe(), skipped.observe()
    np.testing.assert_array_equal(a.state["qpos"], b.state["qpos"])
