"""Solo recall (``world.recall.mode=solo``): the imitator perceives only itself."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402

from mirrorsim.config import RecallLengths  # noqa: E402
from mirrorsim.errors import ConfigError  # noqa: E402


def _solo_world() -> HumanoidWorld:
    return HumanoidWorld(HumanoidConfig(recall=RecallLengths(episodes=1, steps=300, mode="solo")))


def test_solo_recall_perceives_the_imitators_own_state_and_record_the_demonstrator():
    world = _solo_world()
    rng = np.random.default_rng(0)
    reach = PostureCommand(np.array(world.plan.targets[600][:11]), False)  # a posture on the way
    for phase in ("record", "recall"):
        world.initialize_episode(phase, 0, rng)
        demo = world.demonstrator(phase)
        for _ in range(200):
            obs = world.observe()
            own = world.self_stimulus()
            if demo is not None:  # (None in recall: the demonstrator's performance replayed)
                world.act_demonstrator(demo(obs, rng))
            world.act_learner(reach if phase == "recall" else None)
            world.step()
        if phase == "record":  # it watches the demonstrator, who has moved; it has not
            assert not np.allclose(obs.stimulus, own, atol=1e-3)
        else:  # what it perceives is its own body, moving, not the demonstrator's
            assert np.array_equal(obs.stimulus, own)
            demonstrator = world.performance.views[world.t]  # where it is, replayed
            assert not np.allclose(obs.stimulus, demonstrator, atol=1e-3)
    world.close()


def test_the_demonstrator_still_performs_unseen_in_solo_recall():
    """It is the yardstick of the measures: the same script as in watch mode, step for step."""
    traces = []
    for mode in ("watch", "solo"):
        world = HumanoidWorld(
            HumanoidConfig(recall=RecallLengths(episodes=1, steps=400, mode=mode))
        )
        rng = np.random.default_rng(3)
        world.initialize_episode("recall", 0, rng)
        rows = []
        for _ in range(400):
            world.observe()
            world.act_learner(None)
            world.step()
            rows.append(world.trace()["demo_wrist"])
        traces.append(np.array(rows))
        world.close()
    assert np.array_equal(traces[0], traces[1])


def test_an_unknown_recall_mode_is_one_sentence():
    with pytest.raises(ConfigError, match=r"recall\.mode.*watch, solo.*'alone'"):
        RecallLengths(mode="alone")
