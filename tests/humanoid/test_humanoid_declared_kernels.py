"""The humanoid's compiled recall loop is assembled from what the components declare
(:mod:`mirrorsim.kernels`, the inverse model's :class:`~.inverse_model.PIDKernel`), not from
their types: a third party's component that declares a kernel gets it, with the Python loop's
numbers bit for bit; one that declares none keeps the Python loop, and the run's log says so
once."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from mirrorsim.errors import StimulusError
from mirrorsim.kernels import TABLE, PerceptionKernel, RecallKernel
from tests.conftest import python_loop_lines
from tests.test_compiled_recall import assert_same, learnt_run, recalls

NAMES = ("mirror", "nearest", "snapshot", "rest")


class TheirScaling:
    """Someone's perception: not the ``minmax`` plug-in's class, the same arithmetic (the
    recording's numbers, taken from a fitted one), and its kernel declared."""

    def __init__(self, fitted) -> None:
        self.dim = fitted.dim
        self.offset, self.scale = fitted.lo.copy(), fitted.span.copy()
        self.sd = float(fitted.config.noise)

    def fit(self, stimuli: np.ndarray) -> None:  # (fitted already)
        pass

    def __call__(self, stimulus: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        s = np.asarray(stimulus, dtype=float)
        if not np.isfinite(s).all():
            raise StimulusError("stimulus holds NaN or inf")
        x = (s - self.offset) / self.scale
        # (a row, or rows at once: the mirror activation perceives the own body's episode)
        return x + rng.standard_normal(s.shape) * self.sd if self.sd > 0 else x

    def to_world(self, vector: np.ndarray) -> np.ndarray:
        return np.asarray(vector, dtype=float) * self.scale + self.offset

    def kernel(self) -> PerceptionKernel:
        return PerceptionKernel(self.offset, self.scale, self.sd)


class TheirScalingUndeclared(TheirScaling):
    kernel = None  # declares none


class TheirPosture:
    """Someone's inverse model: not a ``PIDInverseModel`` (it asks one for each command), its
    command a function of the target alone, and it declares so (a ``PIDKernel``)."""

    def __init__(self, pid) -> None:
        self.pid, self.asked = pid, 0

    def reset(self, rng) -> None:
        pass

    def command(self, target, observation):
        self.asked += 1
        return self.pid.command(target, observation)

    def kernel(self):
        from _mirrorsim_plugins.humanoid.inverse_model import PIDKernel

        return PIDKernel(self.command)


class TheirPostureUndeclared(TheirPosture):
    kernel = None


class Alternating:
    """Someone's recaller: two targets (world units), turn about, whatever it perceives."""

    def __init__(self, targets: np.ndarray) -> None:
        self.targets = np.ascontiguousarray(targets, dtype=float)
        self.t = 0

    def reset(self, episode: int) -> None:
        self.t = 0

    def __call__(self, x: np.ndarray):
        k = self.t % 2
        self.t += 1
        return -1, self.targets[k]

    def kernel(self, steps: int) -> RecallKernel:
        rows = (self.t + np.arange(steps, dtype=np.int64)) % 2
        return RecallKernel(TABLE, self.targets, rows=rows)

    def resume(self, kernel: RecallKernel, steps: int) -> None:
        self.t += steps


class AlternatingUndeclared(Alternating):
    kernel = None


def _perceiving(run, perception) -> None:
    run.perception = run.imitator.perception = perception


def _commanding(run, inverse_model) -> None:
    run.inverse_model = run.imitator.inverse_model = inverse_model


_said = python_loop_lines


@pytest.fixture
def compiled_calls(monkeypatch):
    from _mirrorsim_plugins.humanoid import fused

    from tests.conftest import count_compiled

    return count_compiled(monkeypatch, fused)


def test_a_perception_of_another_class_that_declares_a_kernel_runs_compiled(compiled_calls, caplog):
    caplog.set_level(logging.INFO, logger="mirrorsim")
    outs = {}
    for compiled in (False, True):
        run = learnt_run()
        _perceiving(run, TheirScaling(run.perception))
        outs[compiled] = recalls(run, compiled=compiled, names=NAMES)
        assert run.python_recall == []
    assert compiled_calls and all(compiled_calls)
    assert run.compiled_episodes == len(compiled_calls)
    assert _said(caplog) == []
    assert_same(outs[False], outs[True])
    # and the same numbers as the minmax plug-in's own (the one it copied)
    assert_same(outs[True], recalls(learnt_run(), compiled=True, names=NAMES))


def test_a_perception_that_declares_no_kernel_keeps_the_python_loop_said_once(
    compiled_calls, caplog
):
    caplog.set_level(logging.INFO, logger="mirrorsim")
    run = learnt_run()
    _perceiving(run, TheirScalingUndeclared(run.perception))
    out = recalls(run, compiled=True, names=NAMES)
    assert compiled_calls == [False] * (2 * len(NAMES))
    assert run.compiled_episodes == 0
    why = "the perception 'TheirScalingUndeclared' declares no compiled kernel"
    assert run.python_recall == [why]
    assert _said(caplog) == [f"recall runs in the Python loop: {why}"]
    python = learnt_run()
    _perceiving(python, TheirScalingUndeclared(python.perception))
    assert_same(recalls(python, compiled=False, names=NAMES), out)


def test_an_inverse_model_of_another_class_with_a_kernel_and_without(compiled_calls, caplog):
    caplog.set_level(logging.INFO, logger="mirrorsim")
    names = ("mirror", "nearest")
    outs, asked = {}, {}
    for compiled in (False, True):
        run = learnt_run()
        theirs = TheirPosture(run.inverse_model)
        _commanding(run, theirs)
        outs[compiled] = recalls(run, compiled=compiled, names=names)
        asked[compiled] = theirs.asked
    assert compiled_calls and all(compiled_calls)
    assert_same(outs[False], outs[True])
    assert 0 < asked[True] < asked[False]  # each target's command made once, then looked up
    assert _said(caplog) == []
    run = learnt_run()
    _commanding(run, TheirPostureUndeclared(run.inverse_model))
    undeclared = recalls(run, compiled=True, names=names)
    assert compiled_calls[-4:] == [False] * 4
    assert _said(caplog) == [
        "recall runs in the Python loop: the inverse model 'TheirPostureUndeclared' declares no "
        "compiled kernel for this world"
    ]
    assert_same(outs[False], undeclared)


def test_a_subclass_whose_command_is_its_own_declares_none(compiled_calls, caplog):
    from _mirrorsim_plugins.humanoid.inverse_model import (
        PIDInverseModel,
        PIDKernel,
        ReachInverseModel,
    )

    class TheirPID(PIDInverseModel):
        def command(self, target, observation):  # (its own: the kernel no longer stands for it)
            return super().command(target, observation)

    caplog.set_level(logging.INFO, logger="mirrorsim")
    run = learnt_run()
    assert isinstance(run.inverse_model.kernel(), PIDKernel)
    assert ReachInverseModel(world=run.world).kernel() is None  # (it reads its own glass)
    run.inverse_model.__class__ = TheirPID
    assert run.inverse_model.kernel() is None
    run.recall()
    assert compiled_calls == [False, False]
    assert _said(caplog) == [
        "recall runs in the Python loop: the inverse model 'TheirPID' declares no compiled "
        "kernel for this world"
    ]


def test_a_recaller_of_its_own_with_a_kernel_and_without(compiled_calls, caplog):
    caplog.set_level(logging.INFO, logger="mirrorsim")

    def their_recall(kind, compiled: bool):
        run = learnt_run()
        run.compiled_recall = compiled
        recaller = kind(run.perception.to_world(run.network.weights[[0, -1]]))
        traces = run.recall(recaller, "theirs")
        return run, recaller.t, traces

    _, t, traces = their_recall(Alternating, compiled=False)
    run, t_compiled, c_traces = their_recall(Alternating, compiled=True)
    assert compiled_calls and all(compiled_calls) and run.compiled_episodes == len(compiled_calls)
    assert t == t_compiled
    for a, b in zip(traces, c_traces, strict=True):
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert _said(caplog) == []
    run, _, undeclared = their_recall(AlternatingUndeclared, compiled=True)
    assert run.compiled_episodes == 0
    assert _said(caplog) == [
        "recall runs in the Python loop: the recaller 'AlternatingUndeclared' declares no "
        "compiled kernel"
    ]
    for a, b in zip(traces, undeclared, strict=True):
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
