"""The humanoid's compiled recall loop (``plugins/humanoid/fused.py``) gives the Python step loop's
numbers bit for bit, for the paper's model and its controls; it stands aside for anything else."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mirrorsim.controls
from mirrorsim.compiled import native
from mirrorsim.errors import StimulusError
from tests.conftest import count_compiled, learnt_run_of

REDUCED = [
    "attention.novelty=0.8",
    "world.learn.episodes=2",
    "world.learn.steps=1500",
    "world.recall.episodes=2",
    "world.recall.steps=1500",
]


def learnt_run(*overrides: str):
    return learnt_run_of(["+world=humanoid", "seed=1", *REDUCED, *overrides])


def world_state(run) -> dict:
    """What the world and the learner keep after an episode (the next one starts from it): the
    MuJoCo state, and every public record the compiled loop changes in place, field by field
    (the world's step state, the PID's, the hands' and the views')."""
    w = run.world
    hands = [(h.picked, h.drink_count, h.put_down, h.attached) for h in w.hands]
    out = {"hands": hands, "t": w.t}
    for body in w.bodies:  # each in its own model
        for key in ("qpos", "qvel", "ctrl", "eq_active"):
            out[f"{body.agent}.{key}"] = getattr(body.data, key).copy()
        out[f"{body.agent}.gravcomp"] = body.model.body_gravcomp.copy()
        for name in ("state", "gains"):
            record = getattr(body.pid, name)
            for field in record.dtype.names:
                out[f"{body.agent}.pid.{name}.{field}"] = record[field].copy()
    for name in ("step_state", "step_params", "hand_records", "view_records"):
        record = getattr(w, name)
        for field in record.dtype.names:
            out[f"{name}.{field}"] = record[field].copy()
    return out | {
        "winner": run.imitator.winner,
        "perceived": run.imitator.perceived.copy(),
        "observed": run.observation.stimulus.copy(),
        "rng": run.imitator.rng.bit_generator.state,
        "mirror": run.mirror.recall_state(),
    }


def recalls(run, compiled: bool, names=("mirror", "shuffled", "nearest", "snapshot", "rest")):
    """Each recall's traces and the world's state after it, the loop chosen by ``compiled``."""
    run.compiled_recall = compiled
    out = {}
    for name in names:
        if name == "mirror":
            traces = run.recall()
            views = [tuple(v.copy() for v in pair) for pair in run.mirror_views]
        else:
            traces, views = run.recall(run.control_recaller(name), name), None
        out[name] = (traces, views, world_state(run))
    return out


def assert_same(python, compiled):
    for name, (traces, views, state) in python.items():
        c_traces, c_views, c_state = compiled[name]
        for a, b in zip(traces, c_traces, strict=True):
            assert a.keys() == b.keys()
            for key in a:
                assert a[key].dtype == b[key].dtype, (name, key)
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{name}: {key}")
        if views is not None:
            for pair, c_pair in zip(views, c_views, strict=True):
                for a, b in zip(pair, c_pair, strict=True):
                    np.testing.assert_array_equal(a, b)
        for key, value in state.items():
            if isinstance(value, np.ndarray):
                np.testing.assert_array_equal(value, c_state[key], err_msg=key)
            else:
                assert value == c_state[key], key


@pytest.fixture
def compiled_calls(monkeypatch):
    """How many recall episodes the compiled loop ran (not None)."""
    from _mirrorsim_plugins.humanoid import fused

    return count_compiled(monkeypatch, fused)


@pytest.mark.parametrize(
    "overrides",
    [
        (),  # the paper's model, mirror activation on, the worded boundary conditions
        ("world.conditions=sphere",),
        ("world.grip=hand", "world.hold_posture=target"),
        ("world.recall.mode=solo",),
        ("world.substeps=2", "perception.noise=0", "mirror_activation=false"),
    ],
    ids=["paper", "conditions-sphere", "grip-hand", "solo", "substeps-no-noise"],
)
def test_the_compiled_loop_gives_the_python_loops_numbers(overrides, compiled_calls):
    run = learnt_run(*overrides)
    python = recalls(run, compiled=False)
    assert compiled_calls == []
    run = learnt_run(*overrides)
    compiled = recalls(run, compiled=True)
    assert compiled_calls and all(compiled_calls)
    assert_same(python, compiled)
    # the boundary conditions were exercised: both took hold (each a hand-over to Python), and
    # the demonstrator picked up, drank and put down
    assert python["mirror"][0][0]["demo_attached"].any()
    assert python["mirror"][0][0]["demo_goals"][-1].all()
    if "world.recall.mode=solo" not in overrides:
        assert any(t["imit_attached"].any() for t in python["mirror"][0])


def test_frames_for_the_video_are_kept_as_in_python(compiled_calls):
    from mirrorsim.outputs.frames import FrameKeeper

    def kept(compiled: bool):
        run = learnt_run("world.recall.mode=solo")
        run.frames = FrameKeeper({"recall": 50}, episodes={"recall": (1,)})
        out = recalls(run, compiled, names=("mirror", "shuffled"))
        return out, run.frames.frames

    python, python_frames = kept(False)
    compiled, compiled_frames = kept(True)
    assert compiled_calls and all(compiled_calls)
    assert_same(python, compiled)
    assert len(python_frames) == 1500 // 50  # episode 1 of the mirror recall only
    for a, b in zip(python_frames, compiled_frames, strict=True):
        assert (a.phase, a.episode, a.step, a.winner) == (b.phase, b.episode, b.step, b.winner)
        assert a.state.keys() == b.state.keys()
        for key in a.state:
            np.testing.assert_array_equal(a.state[key], b.state[key])


def test_the_loop_in_slices_gives_the_same_numbers(compiled_calls, monkeypatch):
    # a call runs at most SLICE steps (a Ctrl-C is taken between calls): resuming changes nothing
    from _mirrorsim_plugins.humanoid import fused

    python = recalls(learnt_run(), compiled=False, names=("mirror", "nearest"))
    monkeypatch.setattr(fused, "SLICE", 333)
    compiled = recalls(learnt_run(), compiled=True, names=("mirror", "nearest"))
    assert compiled_calls and all(compiled_calls)
    assert_same(python, compiled)


def test_the_nearest_control_with_its_remembered_search_as_in_python(compiled_calls):
    def nearest_recalls(compiled: bool):
        run = learnt_run()
        run.compiled_recall = compiled
        first = run.control_recaller("nearest")  # no memo: every step searched, then kept
        out = [(run.recall(first, "nearest"), first.searched, first.memo_out(), first.decided)]
        memo = out[0][2]
        # a memo that answers every step but one of episode 1, which is searched (the index is
        # built then, mid-episode)
        broken = {k: v.copy() for k, v in memo.items()}
        broken["x/1"][100, 0] += 1e-3
        # and a threshold that rejects the farther half of the remembered steps: the largest
        # distance taken and the smallest refused
        # (the thresholds that would make it: NearestRecall.within) are the same both ways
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
            recalled = run.recall(again, "nearest")
            out.append((recalled, again.searched, again.memo_out(), again.decided))
        return out, world_state(run)

    python, python_state = nearest_recalls(False)
    compiled, compiled_state = nearest_recalls(True)
    assert compiled_calls and all(compiled_calls)
    assert [p[1] for p in python] == [c[1] for c in compiled]
    assert [p[3] for p in python] == [c[3] for c in compiled]
    assert python[0][1] == 2 * 1500 and python[1][1] == 0 and python[2][1] >= 1
    lo, hi = python[3][3]
    # it refused some steps, and the memo still answered every one: what the imitator
    # perceives is the demonstrator's replayed performance, whatever its own body does
    assert python[3][1] == 0 and lo < hi < math.inf
    for (p_traces, _, p_memo, _), (c_traces, _, c_memo, _) in zip(python, compiled, strict=True):
        assert_same({"n": (p_traces, None, python_state)}, {"n": (c_traces, None, compiled_state)})
        assert p_memo.keys() == c_memo.keys()
        for key in p_memo:
            assert p_memo[key].dtype == c_memo[key].dtype
            np.testing.assert_array_equal(p_memo[key], c_memo[key])


@pytest.mark.parametrize(
    ("overrides", "why"),
    [
        (("world.velocity_encoding=tanh",), None),  # a world setting: nothing to say
        (("schema=sequence",), "the schema update 'SequenceTargets' declares no compiled kernel"),
        (
            ("inverse_model=humanoid_reach",),
            "the inverse model 'ReachInverseModel' declares no compiled kernel for this world",
        ),
        (("compiled_recall=false",), None),
    ],
)
def test_other_components_keep_the_python_loop(overrides, why, compiled_calls):
    # what keeps it is what a component declares (mirrorsim.kernels), said once in the log
    run = learnt_run(*overrides)
    run.recall()
    assert not any(compiled_calls)
    assert run.python_recall == ([] if why is None else [why])


@pytest.mark.parametrize("method", ["step", "trace", "act_learner"])
def test_a_world_subclass_overriding_its_step_keeps_the_python_loop(method, compiled_calls):
    run = learnt_run()
    base = type(run.world)
    original = getattr(base, method)

    def wrapped(self, *args):
        return original(self, *args)

    run.world.__class__ = type("Subclassed", (base,), {method: wrapped})
    assert len(run.recall()) == 2  # stepped in Python
    assert compiled_calls == []  # (the world answered None before asking fused)


def test_an_observer_step_hook_keeps_the_python_loop(compiled_calls):
    run = learnt_run()
    seen = []
    run.hooks.step_end = lambda **kw: seen.append(kw["step"])
    run.recall()
    assert compiled_calls == [] and len(seen) == 2 * 1500


def nan_in_the_view(run, row: int) -> None:
    """From the next recall episode on, ``run``'s imitator sees a NaN in the demonstrator's
    replayed view after ``row`` steps (one joint velocity; the kept performance unchanged)."""
    original = run.world.initialize_episode

    def broken(*args, world=run.world):
        original(*args)
        seen = world.performance.views.copy()  # (the kept performance stays as it is)
        seen[row, 14] = np.nan  # a demonstrator's joint velocity, as the imitator sees it
        world.performance = world.performance._replace(views=seen)

    run.world.initialize_episode = broken


def test_a_nan_in_the_view_is_a_stimulus_error_in_both_loops():
    for compiled in (False, True):
        run = learnt_run()
        run.compiled_recall = compiled
        nan_in_the_view(run, 5)
        with pytest.raises(StimulusError, match="NaN or inf"):
            run.recall()


def test_the_conformance_check_passes_the_humanoids_loop_and_catches_a_wrong_one():
    from mirrorsim.testing import ContractError, check_compiled_recall

    run = learnt_run("world.recall.episodes=1", "world.recall.steps=400")
    check_compiled_recall(run, controls=("shuffled", "rest"))
    world = type(run.world)
    original = world.compiled_recall_episode

    def off_by_one_step(self, *args):
        out = original(self, *args)
        if out is not None:
            out["imit_wrist"] = out["imit_wrist"].copy()
            out["imit_wrist"][-1, 2] += 1e-12  # a last bit's worth, at the last step
        return out

    world.compiled_recall_episode = off_by_one_step
    try:
        with pytest.raises(ContractError, match="'imit_wrist' .* not the Python loop's"):
            check_compiled_recall(run)
    finally:
        world.compiled_recall_episode = original
    # components the loop does not reproduce: no compiled loop ran, and the check says so
    run = learnt_run("world.velocity_encoding=tanh", "world.recall.episodes=1")
    with pytest.raises(ContractError, match="answered None for every recall"):
        check_compiled_recall(run, controls=())


def test_numpy_blas_is_found_here():
    # without it the compiled loop stands aside (correct, but the speed is gone): fail loudly
    assert native.numpy_blas() is not None


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 80),
    cols=st.sampled_from([1, 3, 34, 35]),
    seed=st.integers(0, 2**32 - 1),
)
def test_native_products_are_numpys_bit_for_bit(rows, cols, seed):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((rows, cols)) * 10.0 ** rng.integers(-3, 4)
    x = rng.standard_normal(cols)
    blas = native.numpy_blas()
    out = np.empty(rows)
    native.matvec(blas, a, x, out)
    np.testing.assert_array_equal(out, a.dot(x))
    np.testing.assert_array_equal(out, a @ x)
    assert native.dot(blas, x, x) == x.dot(x) == x @ x
