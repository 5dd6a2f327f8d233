"""Each humanoid in its own model (issue 24): the demonstrator's recall performance is simulated
once, in its own model, and replayed; the same bit for bit for every recall of a seed."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import importlib  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld, model, performance  # noqa: E402
from _mirrorsim_plugins.humanoid.pid import PostureCommand  # noqa: E402

from mirrorsim import controls  # noqa: E402
from mirrorsim.config import RecallLengths  # noqa: E402
from tests.conftest import learnt_run_of  # noqa: E402

SMALL = [
    "+world=humanoid",
    "seed=4",
    "world.learn.episodes=2",
    "world.learn.steps=800",
    "world.recall.episodes=1",
    "world.recall.steps=800",
]
DEMO_KEYS = [f"demo_{k}" for k in performance.TRACE_KEYS]


@pytest.fixture()
def nothing_kept(monkeypatch):
    """No performance kept from before: each recall episode simulates its own."""
    monkeypatch.setattr(performance, "_kept", performance.OrderedDict())
    monkeypatch.setattr(performance, "KEPT", 0)


def test_each_body_is_simulated_in_a_model_of_its_own():
    world = HumanoidWorld(HumanoidConfig())
    try:
        for agent, body in zip(model.AGENTS, world.bodies, strict=True):
            model.check_layout(body.model, (agent,))  # its 11 joints, its glass: nothing else
            other = "imit" if agent == "demo" else "demo"
            names = [body.model.body(i).name for i in range(body.model.nbody)]
            assert f"{agent}_glass" in names and not any(other in n for n in names)
        assert world.bodies[0].model is not world.bodies[1].model
    finally:
        world.close()


def test_the_performance_is_the_same_for_every_recall_and_threshold_of_a_seed(nothing_kept):
    """The learned recall, each control's, at two thresholds: each simulates the demonstrator
    anew here, and every one gives it the same trajectory bit for bit; so does the demonstrator
    simulated live, step by step, as in record."""
    traces = {}
    for novelty in (0.5, 0.8):
        run = learnt_run_of([*SMALL, f"attention.novelty={novelty}"])
        try:
            traces[novelty, "mirror"] = run.recall()
            for name in ("shuffled", "nearest", "snapshot", "rest"):
                traces[novelty, name] = run.recall(run.control_recaller(name), name)
        finally:
            run.world.close()
    (first, reference), *others = traces.items()
    imitators = set()
    for key, episodes in others:
        for a, b in zip(reference, episodes, strict=True):
            for k in DEMO_KEYS:
                assert np.array_equal(a[k], b[k]), (first, key, k)
        imitators.add(episodes[0]["imit_wrist"].tobytes())
    assert len(imitators) > 3  # the imitators did move differently
    # the demonstrator simulated step by step (its controller acting, as in record) on the
    # recall episode's plan: the same trajectory
    world = HumanoidWorld(HumanoidConfig(recall=RecallLengths(episodes=1, steps=800)))
    try:
        from mirrorsim.engine.scheduler import derive_rng

        world.initialize_episode("record", 0, np.random.default_rng(0))
        world.plan = _plan(world.config, 800, derive_rng(4, "recall/world/0"))  # the recall's
        controller = world.demonstrator("record")
        live = []
        for _ in range(800):
            world.act_demonstrator(controller(world.observe(), None))
            world.act_learner(PostureCommand(model.START_POSTURE, False))
            world.step()
            live.append(world.trace()["demo_wrist"])
        assert np.array_equal(np.array(live), reference[0]["demo_wrist"])
    finally:
        world.close()


def _plan(config, steps, rng):
    """The demonstrator's plan of an episode, as ``initialize_episode`` draws it."""
    from _mirrorsim_plugins.humanoid import demonstrator

    return demonstrator.plan(steps, rng, config.posture_noise, config.timing_noise)


def test_a_performance_is_kept_beside_the_seeds_controls_and_read_back(
    tmp_path, monkeypatch, nothing_kept
):
    config = HumanoidConfig(recall=RecallLengths(episodes=1, steps=200))
    world = HumanoidWorld(config)
    world.share_results(tmp_path)
    world.initialize_episode("recall", 0, np.random.default_rng(5))
    made = world.performance
    files = list(tmp_path.glob("demonstrator-*.npz"))
    assert len(files) == 1 and made.steps == 200
    world.close()

    def simulated(*args, **kwargs):
        raise AssertionError("simulated again")

    monkeypatch.setattr(performance, "perform", simulated)
    again = HumanoidWorld(config)
    again.share_results(tmp_path)
    again.initialize_episode("recall", 0, np.random.default_rng(5))
    read = again.performance
    for a, b in zip(made, read, strict=True):
        if isinstance(a, dict):
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
        else:
            assert np.array_equal(a, b)
    # another episode's plan is another performance
    with pytest.raises(AssertionError, match="simulated again"):
        again.initialize_episode("recall", 1, np.random.default_rng(6))
    again.close()


def test_the_key_changes_with_the_code_that_simulates_the_demonstrator(tmp_path, monkeypatch):
    """The key hashes the source of the world's plug-in: an edit of the module that simulates a
    performance (in a copy of the plug-ins) gives another key; the config and the plan too."""
    import _mirrorsim_plugins

    source = Path(_mirrorsim_plugins.__file__).parent
    copy = tmp_path / "copied_plugins"
    shutil.copytree(source, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.syspath_prepend(str(tmp_path))
    try:
        world_class = importlib.import_module("copied_plugins.humanoid.world").HumanoidWorld
        config = HumanoidConfig()
        plan = _plan(config, 300, np.random.default_rng(0))
        controls._fingerprint.cache_clear()
        before = performance.key(config, plan, 300, world_class)
        assert performance.key(config, plan, 300, world_class) == before
        for edited in ("performance.py", "body.py", "step.py", "pid.py", "interaction.py"):
            path = copy / "humanoid" / edited
            path.write_text(path.read_text() + "\n# edited\n")
            controls._fingerprint.cache_clear()
            after = performance.key(config, plan, 300, world_class)
            assert after != before, edited
            before = after
        other = HumanoidConfig(radius=0.05)
        assert performance.key(other, plan, 300, world_class) != before
        replanned = _plan(config, 300, np.random.default_rng(1))
        assert performance.key(config, replanned, 300, world_class) != before
    finally:
        controls._fingerprint.cache_clear()
        for name in [n for n in sys.modules if n.startswith("copied_plugins")]:
            del sys.modules[name]


def test_a_recall_step_after_the_episode_is_refused():
    world = HumanoidWorld(HumanoidConfig(recall=RecallLengths(episodes=1, steps=5)))
    try:
        world.initialize_episode("recall", 0, np.random.default_rng(0))
        for _ in range(5):
            world.step()
        with pytest.raises(RuntimeError, match="5 steps long"):
            world.step()
    finally:
        world.close()


def test_the_scene_draws_both_bodies_where_they_are():
    world = HumanoidWorld(HumanoidConfig(recall=RecallLengths(episodes=1, steps=900)))
    try:
        world.initialize_episode("recall", 0, np.random.default_rng(0))
        for _ in range(900):
            world.act_learner(PostureCommand(model.START_POSTURE + 0.2, False))
            world.step()
        m, d = world.scene()
        qpos = world.render_state()["qpos"]
        np.testing.assert_array_equal(d.qpos, qpos)
        nj = model.NJ
        np.testing.assert_array_equal(qpos[:nj], world.performance.qpos[900, :nj])
        np.testing.assert_array_equal(qpos[nj : 2 * nj], world.bodies[1].data.qpos[:nj])
        # the wrists where the bodies' own models have them
        import mujoco

        for agent, body in zip(model.AGENTS, world.bodies, strict=True):
            site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/r_wrist")
            if agent == "demo":
                expected = world.performance.trace["demo_wrist"][900] + body.base
            else:
                expected = body.data.site_xpos[body.hand.wrist_site]
            np.testing.assert_allclose(d.site_xpos[site], expected, atol=1e-12)
    finally:
        world.close()


@pytest.mark.parametrize("options", [{}, {"grip": "hand", "substeps": 2, "timestep": 0.001}])
def test_the_compiled_performance_is_the_python_steps_bit_for_bit(options):
    from _mirrorsim_plugins.humanoid import demonstrator

    world = HumanoidWorld(HumanoidConfig(**options))
    try:
        plan = demonstrator.plan(1200, np.random.default_rng(2), 0.02, 0.1)
        made = []
        for compiled in (True, False):
            world.bodies[0].reset()
            made.append(performance.perform(world, world.bodies[0], plan, 1200, compiled))
        (a, b) = made
        assert a.trace["demo_attached"].any()  # it took hold (the loop handed the grasp back)
        assert np.array_equal(a.views, b.views) and np.array_equal(a.qpos, b.qpos)
        assert all(np.array_equal(a.trace[k], b.trace[k]) for k in DEMO_KEYS)
    finally:
        world.close()
