"""The speed work changes no result: a reduced humanoid run and a reduced B21 run give the same
metrics, recall traces (the controls' too) and networks, bit for bit, as the code before it
(``tests/golden_reduced_runs.json``, made by ``python -m tests.golden_runs --write`` on main at
7191932)."""

from __future__ import annotations

import json

import pytest

from tests import golden_runs


@pytest.mark.parametrize("name", sorted(golden_runs.RUNS))
def test_reduced_run_is_bit_for_bit_the_golden_one(name, tmp_path):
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
