"""The plug-in module registers the world and the inverse model; Fig. 4 is written."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import _mirrorsim_plugins.humanoid as plugin  # noqa: E402
import numpy as np  # noqa: E402
from _mirrorsim_plugins.humanoid.figures import wrist_trajectories  # noqa: E402
from _mirrorsim_plugins.humanoid.model import GLASS_SPOT  # noqa: E402


def test_hooks_register_world_and_inverse_model():
    seen = {}

    def register(name, factory, config=None):
        seen[name] = (factory, config)

    plugin.register_worlds(register)
    plugin.register_inverse_models(register)
    assert seen["humanoid"] == (plugin.HumanoidWorld, plugin.HumanoidConfig)
    assert seen["humanoid_pid"] == (plugin.PIDInverseModel, plugin.PIDConfig)
    assert seen["humanoid_reach"] == (plugin.ReachInverseModel, plugin.ReachConfig)
    world = seen["humanoid"][0](seen["humanoid"][1]())
    inverse = seen["humanoid_pid"][0](seen["humanoid_pid"][1](), world)
    assert inverse.command(None, world.observe()) is None
    world.close()


def test_fig4_is_written(tmp_path):
    t = np.linspace(0, 1, 200)[:, None]
    demo = np.array(GLASS_SPOT) + t * (0.1, 0.1, 0.4)
    trace = {
        "demo_wrist": demo,
        "imit_wrist": demo + 0.01,
        "demo_glass": demo,
        "demo_mouth": np.tile(demo[-1], (200, 1)),
    }
    path = wrist_trajectories(tmp_path, trace, np.array(GLASS_SPOT), 0.04)
    assert path.exists() and path.stat().st_size > 10_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert list(tmp_path.iterdir()) == [path]
