"""The B21's compiled recall loop (``plugins/b21/fused.py``) gives the Python step loop's numbers
bit for bit, for the paper's model and its controls, under both readings of a target by the rules
(``b21_rules``: its state; ``b21_rules_continuous``), and for the baselines, the behaviour-cloning
ones included; it stands aside for anything else."""

from __future__ import annotations

import math

import numpy as np
import pytest

import mirrorsim.controls
from mirrorsim.errors import StimulusError
from mirrorsim.world import Observation
from tests.conftest import count_compiled, learnt_run_of

REDUCED = [
    "attention.novelty=0.3",
    "world.learn.steps=3000",
    "world.recall.episodes=2",
    "world.recall.steps=1500",
    "world.recall.interrupt_every=400",  # three interrupts an episode
]
#: every recall a fig9 job makes (the learned mirror system, its controls, the baselines)
NAMES = ("mirror", "shuffled", "nearest", "snapshot", "nowall", "wallleft", "handcrafted", "random")


def learnt_run(*overrides: str):
    return learnt_run_of(["+world=b21", "seed=1", *REDUCED, *overrides])


def _bits(value) -> bytes:
    return np.ascontiguousarray(value).tobytes()


def world_state(run) -> dict:
    """What the world, the space, the learner and the inverse model keep after an episode."""
    w, im, imitator = run.world, run.inverse_model, run.imitator
    robot = w.arena.robot
    obs, last = w.observe(), run.observation
    ranges, pose, energy = w.sensed()
    return {
        "t": w.t,
        "step state": _bits(w.step_state),
        "step state dtype": w.step_state.dtype,
        "ranges": _bits(ranges),
        "pose": _bits(pose),
        "energy": _bits(energy),
        "trace": {k: _bits(v) for k, v in w.trace().items()},
        "observation": (_bits(obs.stimulus), obs.in_context, _bits(obs.state["pose"])),
        "same ranges": obs.stimulus is obs.state["ranges"] and obs.stimulus is ranges,
        "last observation": (_bits(last.stimulus), _bits(last.state["ranges"])),
        "last pose": _bits(last.state["pose"]),
        "body": _bits([*robot.position, robot.angle, *robot.velocity, robot.angular_velocity]),
        "bodies to check": len(w.arena.space._bodies_to_check),
        "world rng": w.rng.bit_generator.state,
        "perception rng": imitator.rng.bit_generator.state,
        "rules rng": im.rng.bit_generator.state,
        "wander": (im.wander.action, im.wander.left),
        "goals memo": list(im.goal_memo),
        "goals": [_bits(v) for v in im.goal_memo.values()],
        "winner": imitator.winner,
        "perceived": _bits(imitator.perceived),
        "mirror": (run.mirror._last_winner, run.mirror._run_length),
    }


def control_state(recaller) -> dict:
    if not isinstance(recaller, mirrorsim.controls.NearestRecall):
        return {}
    memo = recaller.memo_out()
    return {
        "nearest": (recaller.t, recaller.last, recaller.searched, recaller.decided),
        "memo": {k: (v.dtype, _bits(v)) for k, v in memo.items()},
    }


def recalls(run, compiled: bool, names=NAMES):
    """Each recall's traces and the state after it, the loop chosen by ``compiled``."""
    run.compiled_recall = compiled
    out = {}
    baselines = run.world.baselines()
    for name in names:
        if name == "mirror":
            traces, state = run.recall(), {}
        elif name in baselines:
            controller = baselines[name]
            traces = run.recall_baseline(name, controller)
            agent = run.schedule.agents[-1]  # the last episode's
            state = {
                "agent rng": agent.rng.bit_generator.state,
                "side": getattr(controller, "side", None),
                "wanderer": vars(controller.wanderer).copy() if name == "random" else None,
            }
        else:
            recaller = run.control_recaller(name)
            traces, state = run.recall(recaller, name), control_state(recaller)
        out[name] = (traces, {**state, **world_state(run)})
    return out


def assert_same(python, compiled):
    for name, (traces, state) in python.items():
        c_traces, c_state = compiled[name]
        for a, b in zip(traces, c_traces, strict=True):
            assert list(a) == list(b), name
            for key in a:
                assert a[key].dtype == b[key].dtype, (name, key)
                assert a[key].shape == b[key].shape, (name, key)
                assert _bits(a[key]) == _bits(b[key]), f"{name}: {key}"
        assert state.keys() == c_state.keys()
        for key, value in state.items():
            assert value == c_state[key], (name, key)


@pytest.fixture
def compiled_calls(monkeypatch):
    """How many recall episodes the compiled loop ran (not None)."""
    from _mirrorsim_plugins.b21 import fused

    return count_compiled(monkeypatch, fused)


@pytest.fixture
def wander_draws(monkeypatch):
    """How many times the wanderer drew a move (in either loop)."""
    from _mirrorsim_plugins.b21 import wander

    draws = []
    original = wander.Wanderer.__call__

    def counted(self, rng):
        draws.append(self.left <= 0)
        return original(self, rng)

    monkeypatch.setattr(wander.Wanderer, "__call__", counted)
    return draws


CONTINUOUS = "inverse_model=b21_rules_continuous"


@pytest.mark.parametrize(
    "overrides",
    [
        (),
        ("perception.noise=0", "world.sonar_noise=0"),
        ("attention.novelty=0.1",),
        (CONTINUOUS,),
        (CONTINUOUS, "attention.novelty=0.1"),
    ],
    ids=["paper", "no-noise", "small-network", "continuous", "continuous-small-network"],
)
def test_the_compiled_loop_gives_the_python_loops_numbers(overrides, compiled_calls, wander_draws):
    run = learnt_run(*overrides)
    assert run.inverse_model.config.target == ("continuous" if CONTINUOUS in overrides else "state")
    python = recalls(run, compiled=False)
    assert compiled_calls == []
    drawn = sum(wander_draws)
    compiled = recalls(learnt_run(*overrides), compiled=True)
    assert compiled_calls and all(compiled_calls)
    assert sum(wander_draws) - drawn == drawn  # the same moves drawn, in Python both times
    assert_same(python, compiled)
    # what the step exercises: interrupts, avoidance, wandering (no node won), every command
    traces = [t for name in NAMES for t in python[name][0]]
    assert all(t["interrupt_onset"].sum() == 3 for t in traces)
    assert sum(t["avoidance_onset"].sum() for t in traces) > 0
    assert drawn > 0
    assert set(np.concatenate([t["command"] for t in traces]).tolist()) == {0.0, 1.0, 2.0}


def test_the_loop_in_slices_gives_the_same_numbers(compiled_calls, monkeypatch):
    # a call runs at most SLICE steps (a Ctrl-C is taken between calls): resuming changes nothing
    from _mirrorsim_plugins.b21 import fused

    names = ("shuffled", "nearest")
    python = recalls(learnt_run(), compiled=False, names=names)
    monkeypatch.setattr(fused, "SLICE", 333)
    compiled = recalls(learnt_run(), compiled=True, names=names)
    assert compiled_calls and all(compiled_calls)
    assert_same(python, compiled)


def test_the_nearest_control_with_its_remembered_search_as_in_python(compiled_calls):
    def nearest_recalls(compiled: bool):
        run = learnt_run()
        run.compiled_recall = compiled
        first = run.control_recaller("nearest")  # no memo: every step searched, then kept
        out = [(run.recall(first, "nearest"), control_state(first))]
        memo = first.memo_out()
        # a memo that answers every step but one of episode 1 (searched from there on: the
        # B21 perceives its own actions; the index is built then, mid-episode)
        broken = {k: v.copy() for k, v in memo.items()}
        broken["x/1"][100, 0] += 1e-3
        # and a threshold that rejects the farther half of the remembered steps
        median = float(np.median(np.concatenate([memo["d/0"], memo["d/1"]])))
        strict = math.exp(-math.sqrt(median))  # radius_sq = ln(novelty) ** 2 = the median
        for remembered, novelty in (
            (memo, float(run.network.novelty)),
            (broken, float(run.network.novelty)),
            (memo, strict),
        ):
            again = mirrorsim.controls.NearestRecall(
                run.learnt, novelty, run.perception, remembered
            )
            out.append((run.recall(again, "nearest"), control_state(again)))
        return out, world_state(run)

    python, python_state = nearest_recalls(False)
    compiled, compiled_state = nearest_recalls(True)
    assert compiled_calls and all(compiled_calls)
    searched = [p[1]["nearest"][2] for p in python]
    assert searched[0] == 2 * 1500 and searched[1] == 0 and 0 < searched[2] < 1500
    lo, hi = python[3][1]["nearest"][3]
    assert lo < hi < math.inf  # the strict threshold refused some steps
    for (p_traces, p_state), (c_traces, c_state) in zip(python, compiled, strict=True):
        assert_same({"n": (p_traces, p_state)}, {"n": (c_traces, c_state)})
    assert python_state == compiled_state


@pytest.mark.parametrize(
    "overrides",
    [
        ("world.sonar_model=raycast",),
        ("inverse_model=b21_explored",),
        ("schema=sequence",),
        ("compiled_recall=false",),
    ],
)
def test_other_components_keep_the_python_loop(overrides, compiled_calls):
    run = learnt_run(*overrides, "world.recall.episodes=1", "world.recall.steps=200")
    run.recall()
    assert not any(compiled_calls)


def test_an_observer_step_hook_keeps_the_python_loop(compiled_calls):
    run = learnt_run("world.recall.episodes=1", "world.recall.steps=200")
    seen = []
    run.hooks.step_end = lambda **kw: seen.append(kw["step"])
    run.recall()
    assert compiled_calls == [] and len(seen) == 200


def test_a_nan_in_the_sonar_is_a_stimulus_error_in_both_loops():
    for compiled in (False, True):
        run = learnt_run("world.recall.episodes=1")
        run.compiled_recall = compiled
        original = run.world.initialize_episode

        def broken(*args, original=original, world=run.world):
            original(*args)
            world.observe().stimulus[3] = math.nan  # (its state's ranges: the same array)

        run.world.initialize_episode = broken
        with pytest.raises(StimulusError, match="NaN or inf"):
            run.recall()


def cloned_run(*overrides: str):
    """:func:`learnt_run`'s run and the recording it learnt (what the cloned baselines fit)."""
    from mirrorsim.application import execute as app
    from mirrorsim.application.cli import check_overrides, name_inverse_model

    args = ["+world=b21", "seed=1", *REDUCED, *overrides]
    reg = app.registry(*app.plugin_options(args))
    run = app.build_run(check_overrides(name_inverse_model(args, reg), reg), reg)
    recording = run.record()
    run.learn(recording)
    return run, recording


def cloned_recalls(compiled: bool, *overrides: str) -> dict:
    """Each cloned baseline's traces and what it and the world keep after it."""
    pytest.importorskip("sklearn")
    from mirrorsim.config import CloningConfig

    run, recording = cloned_run(*overrides)
    run.compiled_recall = compiled
    out = {}
    for name in ("bc_knn", "bc_mlp"):
        traces = run.recall_cloned(name, recording, CloningConfig())
        agent = run.schedule.agents[-1]  # the last episode's
        learner = agent.controller.learner
        state = {
            "agent rng": agent.rng.bit_generator.state,
            "warm": learner.warm,
            "scratch": [_bits(a) for a in (*learner.scratch, learner.counts)],
        }
        out[name] = (traces, {**state, **world_state(run)})
    return out


@pytest.mark.parametrize(
    "overrides", [(), ("perception.noise=0", "world.sonar_noise=0")], ids=["paper", "no-noise"]
)
def test_the_cloned_baselines_in_the_compiled_loop_give_the_python_loops_numbers(
    overrides, compiled_calls
):
    python = cloned_recalls(False, *overrides)
    assert compiled_calls == []
    compiled = cloned_recalls(True, *overrides)
    assert compiled_calls == [True] * 4  # both baselines' two episodes
    assert_same(python, compiled)
    commands = {n: set(np.concatenate([t["command"] for t in python[n][0]])) for n in python}
    assert all(len(c) > 1 for c in commands.values())  # (a clone that says one thing: trivial)
    assert python["bc_knn"][1]["warm"] and -1.0 in commands["bc_knn"]  # (it waits, and turns)


def test_a_cloned_baseline_whose_perception_declares_no_kernel_keeps_the_python_loop(
    compiled_calls,
):
    pytest.importorskip("sklearn")
    from _mirrorsim_plugins.perception import MinMaxPerception

    from mirrorsim.cloning.drivers import ClonedCommands

    class Scaled(MinMaxPerception):
        def __call__(self, stimulus, rng):
            return super().__call__(stimulus, rng)

    run, recording = cloned_run("world.recall.episodes=1", "world.recall.steps=200")
    from mirrorsim import cloning
    from mirrorsim.config import CloningConfig

    driver = cloning.build("bc_knn", run, recording, CloningConfig())
    assert driver.kernel() is not None
    driver.perception.__class__ = Scaled
    assert driver.kernel() is None and ClonedCommands.kernel(driver) is None
    run.recall_baseline("bc_knn", driver)
    assert compiled_calls == [False]
    assert run.python_recall == ["the baseline 'ClonedCommands' declares no compiled kernel for "
                                 "this world"]  # fmt: skip


def test_a_nan_in_the_sonar_is_a_stimulus_error_for_a_cloned_baseline_in_both_loops():
    pytest.importorskip("sklearn")
    from mirrorsim import cloning
    from mirrorsim.config import CloningConfig

    for compiled in (False, True):
        run, recording = cloned_run("world.recall.episodes=1", "world.recall.steps=200")
        run.compiled_recall = compiled
        driver = cloning.build("bc_mlp", run, recording, CloningConfig())
        original = run.world.initialize_episode

        def broken(*args, original=original, world=run.world):
            original(*args)
            world.observe().stimulus[3] = math.nan

        run.world.initialize_episode = broken
        with pytest.raises(StimulusError, match="NaN or inf"):
            run.recall_baseline("bc_mlp", driver)


def test_the_conformance_check_passes_the_b21s_loop():
    from mirrorsim.testing import check_compiled_recall

    run = learnt_run("world.recall.episodes=1", "world.recall.steps=600")
    check_compiled_recall(run, controls=("shuffled", "nearest", "snapshot", "nowall"))


@pytest.mark.parametrize("target", ["state", "continuous"])
def test_the_compiled_rules_command_as_the_rule_inverse_model(target):
    from _mirrorsim_plugins.b21 import RuleInverseModel, RulesConfig, fused

    run = learnt_run("world.recall.episodes=1", "world.recall.steps=200")
    world = run.world
    im = RuleInverseModel(RulesConfig(target=target), world)
    rng = np.random.default_rng(5)
    top = world.sonar.max_range
    # the sonar: recorded and random snapshots; targets: learnt stimuli and random ones
    currents = np.concatenate(
        [run.learnable, rng.uniform(0.0, top, (3000, world.sonar.count)),
         np.minimum(rng.exponential(0.6, (3000, world.sonar.count)), top)]
    )  # fmt: skip
    targets = np.concatenate(
        [run.perception.to_world(run.learnt), rng.uniform(-0.2, top + 0.2, (3000, 20)),
         np.minimum(rng.exponential(0.6, (3000, world.sonar.count)), top)]
    )  # fmt: skip
    targets = targets[rng.permutation(len(targets))][: len(currents)]
    mine = fused.rule_commands(im, currents, targets)
    theirs = [
        im.command(t, Observation(c, False, {"ranges": c}))
        for c, t in zip(currents, targets, strict=True)
    ]
    assert mine.tolist() == theirs
    assert set(theirs) == {0, 1, 2}


def test_a_world_that_overrides_its_step_keeps_the_python_loop(compiled_calls):
    from _mirrorsim_plugins.b21 import B21World

    class Slower(B21World):
        def step(self) -> None:
            super().step()

    run = learnt_run("world.recall.episodes=1", "world.recall.steps=200")
    world = Slower(run.world.config)
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    assert world.compiled_recall_episode(run, run.imitator, 200, None) is None


def test_the_python_step_and_the_loop_share_the_step_functions():
    # one source: the loop calls the very functions the world's Python step and the rules call
    from _mirrorsim_plugins.b21 import arena, energy, fused, motion, rules, sonar, wallfollow

    from mirrorsim.cloning import predict

    homes = {
        "arbitrate": motion,
        "analytic_ranges": sonar,
        "clip_noise": sonar,
        "step_energy": energy,
        "heading_of": arena,
        "heading_velocity": arena,
        "rule_command": rules,
        "goal_numbers": rules,
        "handcrafted_command": wallfollow,
        "knn_class": predict,
        "mlp_class": predict,
    }
    for name, home in homes.items():
        assert getattr(fused, name) is getattr(home, name), name
    for gone in ("py_hypot", "py_mod", "_same_arithmetic", "_side_wall", "_perceive", "_decide"):
        assert not hasattr(fused, gone), gone
