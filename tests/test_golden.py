"""A reduced humanoid run and a reduced B21 run give the metrics, recall traces (the controls' too)
and networks kept in ``tests/golden_reduced_runs.json`` (``python -m tests.golden_runs --write``):
discrete values exactly, floats to ``golden_runs.RTOL`` (the margin that holds across x86-64
CPUs, measured in tests/golden_runs.py). Made again for issue 20's defaults (the B21's rules on
states, the humanoid's boundary conditions as worded)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests import golden_runs


@pytest.mark.parametrize("name", sorted(golden_runs.RUNS))
def test_reduced_run_is_the_golden_one(name, tmp_path):
    expected = json.loads(golden_runs.GOLDEN.read_text())[name]
    actual = golden_runs.run_all(tmp_path, [name])[name]
    assert golden_runs.differences(expected, actual) == []


def test_differences_names_what_changed():
    expected = {"metrics": {"nodes": 5}, "recall_trace": {"winner": "ab"}, "network": {}}
    actual = {"metrics": {"nodes": 5}, "recall_trace": {"winner": "ac"}, "network": {"w": "x"}}
    assert golden_runs.differences(expected, actual) == [
        "recall_trace/winner: expected 'ab', got 'ac'",
        "network/w: expected None, got 'x'",
    ]


def test_floats_differ_only_past_the_tolerance_and_discrete_values_not_at_all():
    x = np.linspace(0.0, 1.0, 500).reshape(250, 2)
    near = x * (1 + 1e-10)  # what another CPU's rounding does
    far = x.copy()
    far[137, 1] += 1e-3
    summary = golden_runs._summary
    assert golden_runs._close(summary(x), summary(near))
    # a change anywhere, sampled or not (the sum)
    assert not golden_runs._close(summary(x), summary(far))
    assert not golden_runs._close(summary(x), summary(x[:-1]))
    ints = np.arange(10)
    bumped = ints.copy()
    bumped[3] += 1
    assert not golden_runs._close(summary(ints), summary(bumped))
    assert (
        golden_runs.differences(
            {"metrics": {"score": 0.5, "nodes": 5}}, {"metrics": {"score": 0.5 + 1e-12, "nodes": 5}}
        )
        == []
    )
    assert golden_runs.differences({"metrics": {"nodes": 5}}, {"metrics": {"nodes": 6}})
