"""The humanoid's behaviour-cloning baselines (``bc_knn``, ``bc_mlp``: a ``ClonedTargets``
recaller) run in the compiled recall loop (``fused.py``) from the kernel they declare
(:class:`~mirrorsim.cloning.drivers.ClonedTargetsKernel`), with the Python loop's traces, measures
and state bit for bit; solo recall, and a recaller that declares none, keep the Python loop, and
the run's log says so once."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from mirrorsim.cloning.drivers import ClonedTargets, ClonedTargetsKernel
from mirrorsim.config import CloningConfig
from tests.conftest import count_compiled, python_loop_lines
from tests.test_compiled_recall import assert_same, nan_in_the_view, world_state

#: a short run: the demonstration of 2 episodes, 2 recall episodes of 1500 steps (the imitator
#: takes hold of its glass in them: the loop hands over to Python and resumes)
SHORT = [
    "+world=humanoid",
    "seed=1",
    "attention.novelty=0.8",
    "world.learn.episodes=2",
    "world.learn.steps=1500",
    "world.recall.episodes=2",
    "world.recall.steps=1500",
]
#: the MLP's fit kept short (its numbers are what they are; only the loops are compared)
OPTIONS = CloningConfig(epochs=20)
SOLO_LINE = (
    "the cloned baseline's targets follow the imitator's own view in solo recall: they are "
    "predicted for the compiled loop only from the demonstrator's replayed view"
)


def recorded_run(*overrides: str):
    """The run ``mirrorsim <SHORT, overrides>`` builds, its demonstration recorded and learnt,
    and the recording (what the baselines are cloned from)."""
    from mirrorsim.application import execute as app
    from mirrorsim.application.cli import check_overrides, name_inverse_model

    args = [*SHORT, *overrides]
    reg = app.registry(*app.plugin_options(args))
    run = app.build_run(check_overrides(name_inverse_model(args, reg), reg), reg)
    recording = run.record()
    run.learn(recording)
    return run, recording


@pytest.fixture
def compiled_calls(monkeypatch):
    """Per recall episode, whether the compiled loop ran it."""
    from _mirrorsim_plugins.humanoid import fused

    return count_compiled(monkeypatch, fused)


def cloned_recalls(compiled: bool, names=("bc_knn", "bc_mlp"), overrides=()):
    """Each baseline's traces, measures and the world's and learner's state after it."""
    run, recording = recorded_run(*overrides)
    run.compiled_recall = compiled
    out = {}
    for name in names:
        traces = run.recall_cloned(name, recording, OPTIONS)
        learner = run.imitator.recaller.learner
        state = world_state(run) | {"warm": learner.warm}
        state |= {f"scratch{i}": a.copy() for i, a in enumerate(learner.scratch)}
        out[name] = (traces, None, state), dict(run.world.measure(traces))
    return run, out


def test_the_cloned_baselines_compiled_recall_is_the_python_loops(compiled_calls, caplog):
    caplog.set_level(logging.INFO)
    run, python = cloned_recalls(compiled=False)
    assert compiled_calls == [] and run.python_recall == []
    run, compiled = cloned_recalls(compiled=True)
    assert compiled_calls == [True] * 4 and run.compiled_episodes == 4
    assert run.python_recall == [] and python_loop_lines(caplog) == []
    assert_same({n: p[0] for n, p in python.items()}, {n: c[0] for n, c in compiled.items()})
    for name in python:
        assert python[name][1] == compiled[name][1], name  # the measures (score_bc_knn ...)
    # exercised: the imitator took hold of its glass (a hand-over to Python), the kNN searched
    # warm, the steps' targets differ (a table of many rows)
    knn = python["bc_knn"][0][0]
    assert any(t["imit_attached"].any() for t in knn) and python["bc_knn"][0][2]["warm"]
    assert len({row.tobytes() for row in knn[0]["imit_wrist"]}) > 100


def test_in_solo_recall_the_cloned_baselines_keep_the_python_loop(compiled_calls, caplog):
    # the imitator perceives itself: its targets follow its own steps, not a replayed view
    caplog.set_level(logging.INFO)
    run, recording = recorded_run("world.recall.mode=solo", "world.recall.steps=30")
    run.recall_cloned("bc_knn", recording, OPTIONS)
    run.recall_cloned("bc_knn", recording, OPTIONS)
    assert compiled_calls == [False] * 4
    assert run.python_recall == [SOLO_LINE]
    assert python_loop_lines(caplog) == [f"recall runs in the Python loop: {SOLO_LINE}"]
    run.recall()  # (the mirror system's solo recall is compiled as ever)
    assert compiled_calls[4:] == [True, True]


def test_a_cloned_recaller_that_declares_no_kernel_keeps_the_python_loop(compiled_calls, caplog):
    class TheirCloned(ClonedTargets):
        def __call__(self, x):  # its own call: it declares no kernel (ClonedTargets.kernel)
            return super().__call__(x)

    caplog.set_level(logging.INFO)
    run, recording = recorded_run("world.recall.steps=30")
    declared = run.recall_cloned("bc_knn", recording, OPTIONS)
    kernel = run.imitator.recaller.kernel(30)
    assert isinstance(kernel, ClonedTargetsKernel) and compiled_calls == [True, True]
    theirs = TheirCloned(kernel.learner, run.perception)
    assert theirs.kernel(30) is None
    kernel.learner.warm = False  # (as a fresh fit starts)
    traces = run.recall(theirs, "bc_knn")
    assert compiled_calls[2:] == [False, False]
    why = "the recaller 'TheirCloned' declares no compiled kernel"
    assert run.python_recall == [why]
    assert python_loop_lines(caplog) == [f"recall runs in the Python loop: {why}"]
    for a, b in zip(declared, traces, strict=True):  # the same numbers, stepped in Python
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_a_nan_in_the_view_is_a_stimulus_error_at_that_step_in_both_loops(monkeypatch):
    from _mirrorsim_plugins.humanoid import fused

    from mirrorsim.errors import StimulusError

    tabled = []
    table = fused.cloned_table
    monkeypatch.setattr(fused, "cloned_table", lambda *a: tabled.append(1) or table(*a))
    stepped = []
    for compiled in (False, True):
        run, recording = recorded_run("world.recall.steps=30")
        run.compiled_recall = compiled
        nan_in_the_view(run, 7)
        with pytest.raises(StimulusError, match="NaN or inf"):
            run.recall_cloned("bc_mlp", recording, OPTIONS)
        stepped.append(run.world.t)
    assert stepped == [7, 7] and tabled == [1]  # (the compiled loop raised at the step)
