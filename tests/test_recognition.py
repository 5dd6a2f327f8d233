"""The recall step's engine arithmetic has one source (issue 21): the Python recall calls the
functions the compiled recall loops call (:mod:`mirrorsim.engine.recognition`, ``minmax_step``),
which give numpy's numbers bit for bit; the recognition threshold ``(ln a_T)^2`` is computed in one
function (:func:`mirrorsim.gwr.novelty_radius_sq`)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from mirrorsim.compiled import native
from mirrorsim.controls.nearest.recaller import NearestRecall
from mirrorsim.engine import recognition
from mirrorsim.gwr import GrowWhenRequired, novelty_radius_sq

ROOT = Path(__file__).resolve().parents[1]


def _net(n: int, dim: int, novelty: float, seed: int = 0) -> GrowWhenRequired:
    rng = np.random.default_rng(seed)
    net = GrowWhenRequired(dim=dim, novelty=novelty, seed=seed)
    net.learn_sequence(rng.random((n, dim)))
    return net


def _numpy_recognise(net: GrowWhenRequired, x: np.ndarray) -> int:
    """What recognise gave before it called the compiled function (numpy's winner search)."""
    weights, half_sq, novel_sq = net.recognition_arrays()
    scores = half_sq - weights.dot(x)
    s = int(scores.argmin())
    return -1 if x.dot(x) + 2.0 * scores[s] > novel_sq else s


@pytest.mark.skipif(native.numpy_blas() is None, reason="numpy's BLAS not confirmed here")
@pytest.mark.parametrize("novelty", [0.3, 0.8, 0.95])
def test_the_networks_recognition_is_the_compiled_loops_and_numpys(novelty):
    net = _net(400, 7, novelty)
    rng = np.random.default_rng(1)
    stimuli = np.vstack([rng.random((300, 7)), net.weights[:20]])  # exact matches too
    weights, half_sq, novel_sq = net.recognition_arrays()
    scores = np.empty(len(weights))
    blas = native.numpy_blas()
    for x in stimuli:
        compiled = recognition.recognise(blas, weights, half_sq, novel_sq, x, scores)
        assert net.recognise(x) == compiled == _numpy_recognise(net, x)
    assert (net.recognise_many(stimuli) == [net.recognise(x) for x in stimuli]).all()


def test_recognition_of_a_strided_or_integer_stimulus_and_of_an_empty_network():
    net = _net(50, 4, 0.5)
    x = np.random.default_rng(2).random((4, 2))[:, 0]  # not contiguous
    assert net.recognise(x) == _numpy_recognise(net, np.ascontiguousarray(x))
    assert net.recognise([0, 1, 0, 1]) == _numpy_recognise(net, np.array([0.0, 1.0, 0.0, 1.0]))
    assert GrowWhenRequired(dim=4, novelty=0.5).recognise(np.zeros(4)) == -1


def test_winner_bookkeeping_counts_a_run_and_resets_on_no_winner():
    last, run, runs = -1, 0, []
    for winner in (3, 3, 3, 5, 5, -1, 5):
        last, run = recognition.note_winner(last, run, winner)
        runs.append(run)
    assert runs == [0, 1, 2, 0, 1, 0, 0]
    assert last == 5


def test_minmax_perception_is_the_former_numpy_arithmetic_bit_for_bit():
    from _mirrorsim_plugins.perception import MinMaxConfig, MinMaxPerception

    rng = np.random.default_rng(3)
    recording = rng.standard_normal((200, 6)) * [1, 2, 3, 1e-4, 5, 6]
    for noise in (0.0, 0.01):
        perception = MinMaxPerception(MinMaxConfig(noise=noise), 6)
        perception.fit(recording)
        for stimulus in (recording[7], recording, recording.reshape(10, 20, 6)):
            got = perception(stimulus, np.random.default_rng(4))
            x = (stimulus - perception.lo) / perception.span
            if noise:
                x = x + np.random.default_rng(4).standard_normal(x.shape) * noise
            assert got.shape == x.shape and np.array_equal(got, x)


def test_one_function_computes_the_recognition_threshold():
    assert novelty_radius_sq(0.8) == math.log(0.8) ** 2
    net = _net(10, 3, 0.8)
    assert net.recognition_arrays()[2] == novelty_radius_sq(0.8)
    near = NearestRecall(np.zeros((3, 3)), 0.8, perception=type("P", (), {"to_world": None}))
    assert near.radius_sq == novelty_radius_sq(0.8)
    # no other module squares a logarithm of its own
    squared_log = re.compile(r"log\([^()]*\)\s*\*\*\s*2")
    home = ROOT / "mirrorsim" / "gwr" / "__init__.py"
    sources = [*(ROOT / "mirrorsim").rglob("*.py"), *(ROOT / "plugins").rglob("*.py")]
    found = [p for p in sources if p != home and squared_log.search(p.read_text())]
    assert found == []
