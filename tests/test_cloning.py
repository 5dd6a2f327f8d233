"""The behaviour-cloning baselines (issue 23): their predictions are scikit-learn's, their training
pairs the mirror system's own steps, their numbers seeded, chosen by ``baselines=[...]`` and shared
per seed."""

from __future__ import annotations

import sys

import numpy as np
import pytest

pytest.importorskip("sklearn")

from mirrorsim import cloning  # noqa: E402
from mirrorsim.cloning import models  # noqa: E402
from mirrorsim.cloning.pairs import command_of, training_pairs  # noqa: E402
from mirrorsim.config import CloningConfig  # noqa: E402
from mirrorsim.errors import ConfigError, StimulusError  # noqa: E402
from mirrorsim.store import datasets
from tests.conftest import learnt_run_of, run_command  # noqa: E402

#: a B21 run of a short demonstration and recall (~2 s without the controls)
B21 = [
    "+world=b21",
    "attention.novelty=0.3",
    "world.learn.steps=2500",
    "world.recall.steps=400",
    "controls=[]",
    "figures=false",
    "render=false",
]


def _data(classify: bool, n=400, dim=5, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.random((n, dim))
    if classify:  # four classes, by region: a learnable rule, some noise
        y = (x[:, 0] > 0.5).astype(int) * 2 + (x[:, 1] > 0.5) ^ (rng.random(n) < 0.1)
        return x, y.astype(np.int64)
    return x, np.sin(3 * x[:, :3]) + 0.05 * rng.normal(size=(n, 3))


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
@pytest.mark.parametrize("kind", ["knn", "mlp"])
@pytest.mark.parametrize("classify", [True, False])
def test_a_cloned_prediction_is_scikit_learns(kind, classify):
    x, y = _data(classify)
    learner = models.fit(kind, x, y, classify, k=5, hidden=16, epochs=40, seed=3)
    estimator = models.estimator(kind, classify, k=5, hidden=16, epochs=40, seed=3).fit(x, y)
    queries = np.random.default_rng(9).random((200, x.shape[1]))
    expected = estimator.predict(queries)
    if classify:
        got = [learner.predict_class(q) for q in queries]
        assert got == list(expected)
        assert len(set(got)) > 1  # (a learner that says one class would pass trivially)
    else:
        got = np.array([learner.predict(q) for q in queries])
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def test_the_knn_ties_go_to_the_lower_row_and_the_lower_class():
    x = np.array([[0.0], [1.0], [1.0], [3.0]])
    labels = np.array([0, 2, 1, 0])
    one = models.fit("knn", x, labels, True, 1, 1, 1, 0)
    assert one.predict_class(np.array([1.0])) == 2  # rows 1 and 2 equally near: row 1's
    two = models.fit("knn", x, labels, True, 2, 1, 1, 0)
    assert two.predict_class(np.array([0.6])) == 1  # rows 1 and 2: classes 2 and 1 tie


def test_the_knn_search_finds_the_rows_a_full_scan_in_row_order_finds():
    # the pruned search (the index's chunks and projection, the last answer's bound) against
    # every row's distance summed in order, ties to the lower row; quarters make exact ties
    rng = np.random.default_rng(4)
    grid = np.round(rng.random((400, 6)) * 4) / 4
    x = np.concatenate([rng.random((300, 6)), grid, grid[:100], rng.random((100, 6)) + 3])
    labels = rng.integers(0, 3, len(x))
    learner = models.fit("knn", x, labels, True, 7, 1, 1, 0)
    walk = x[:300] + rng.normal(0, 0.02, (300, 6))  # each near the last: the bound prunes
    queries = np.concatenate([walk, grid[rng.integers(0, 400, 100)], rng.random((100, 6)) * 5])
    ties = 0
    for q in queries:
        learner.predict_class(q)
        d = np.zeros(len(x))
        for j in range(x.shape[1]):  # (summed in the search's order)
            d += (x[:, j] - q[j]) ** 2
        want = np.lexsort((np.arange(len(x)), d))[:7]
        assert learner.scratch[1].tolist() == want.tolist()
        assert learner.scratch[0].tolist() == d[want].tolist()
        ties += len(set(d[want])) < 7
    assert learner.warm and ties > 50


def _recording(actions: bool):
    episode = np.repeat([0, 1], 6).astype(np.int32)
    context = np.ones(12, dtype=bool)
    context[[3, 10]] = False
    commands = [None if i % 4 == 0 else i % 3 for i in range(12)]
    stimuli = np.arange(24, dtype=float).reshape(12, 2)
    return datasets.Recording(
        stimuli, context, episode, actions=datasets.actions_of(commands) if actions else None
    )


def test_the_learners_commands_are_the_classes_of_its_in_context_steps():
    rec = _recording(actions=True)
    learnt = rec.learnable / 10  # what the network saw of them
    pairs = training_pairs(rec, learnt, lead=3)
    assert pairs.classify and pairs.commands == [None, 0, 1, 2]
    every = [None if i % 4 == 0 else i % 3 for i in range(12)]
    want = [c for c, keep in zip(every, rec.in_context, strict=True) if keep]
    assert [pairs.commands[k] for k in pairs.outputs] == want
    assert np.array_equal(pairs.inputs, learnt)


def test_from_observation_each_step_is_paired_with_its_episodes_state_lead_steps_later():
    rec = _recording(actions=False)
    learnt = rec.learnable / 10
    pairs = training_pairs(rec, learnt, lead=2)
    # steps 0..5 (episode 0, step 3 out of context) and 6..11 (step 10 out): i -> i + 2 where
    # both are in context and in one episode
    steps = [(0, 2), (2, 4), (6, 8), (7, 9), (9, 11)]
    row = np.cumsum(rec.in_context) - 1
    assert np.array_equal(pairs.inputs, learnt[[row[i] for i, _ in steps]])
    assert np.array_equal(pairs.outputs, learnt[[row[j] for _, j in steps]])
    assert not pairs.classify
    with pytest.raises(StimulusError, match="6 steps later"):
        training_pairs(rec, learnt, lead=6)


def test_a_recorded_command_reads_back_in_the_worlds_terms():
    assert command_of(np.array([np.nan])) is None
    assert command_of(np.array([2.0])) == 2 and isinstance(command_of(np.array([2.0])), int)
    assert np.array_equal(command_of(np.array([0.5, 1.0])), [0.5, 1.0])


def test_the_baselines_resolve_in_run_order_and_a_bad_name_is_one_sentence():
    assert cloning.resolve(["bc_mlp", "world"], ["handcrafted", "random"]) == [
        "handcrafted",
        "random",
        "bc_mlp",
    ]
    assert cloning.resolve([], ["handcrafted"]) == []
    with pytest.raises(ConfigError, match="unknown baseline 'nope'; available: handcrafted, "):
        cloning.resolve(["nope"], ["handcrafted"])


def test_the_shared_name_changes_with_every_option():
    base = cloning.shared_name("bc_knn", CloningConfig())
    for change in ({"k": 3}, {"hidden": 8}, {"epochs": 5}, {"lead": 9}):
        assert cloning.shared_name("bc_knn", CloningConfig(**change)) != base


def _learnt(args):
    """:func:`tests.conftest.learnt_run_of`, and the recording it learnt."""
    run = learnt_run_of(args)
    return run, run.record()  # (recorded again: the same recording, the record seed's)


def test_a_knn_is_fitted_without_scikit_learn_and_an_mlp_with_it(monkeypatch):
    # (a seed's bc_knn costs no import of scikit-learn and scipy.stats: ~1.5 s a process)
    x, y = _data(True, n=60)
    with monkeypatch.context() as patch:
        for name in [n for n in sys.modules if n.split(".")[0] == "sklearn"] + ["sklearn"]:
            patch.setitem(sys.modules, name, None)  # importing it raises ImportError
        learner = models.fit("knn", x, y, True, 3, 8, 5, 0)
        with pytest.raises(ImportError):
            models.fit("mlp", x, y, True, 3, 8, 5, 0)
    expected = models.estimator("knn", True, 3, 8, 5, 0).fit(x, y).predict(x)
    assert [learner.predict_class(q) for q in x] == list(expected)


def test_b21_knn_of_one_neighbour_gives_back_its_own_training_commands():
    run, recording = _learnt([*B21, "cloning.k=1"])
    driver = cloning.build("bc_knn", run, recording, CloningConfig(k=1))
    actions = recording.actions[recording.in_context, 0]
    got = [driver.commands[driver.learner.predict_class(x)] for x in run.learnt]
    want = [command_of(np.array([a])) for a in actions]
    assert len(set(map(str, want))) == 4  # forward, left, right and waiting all there
    assert got == want


def _metrics(tmp_path, name, *extra):
    import mirrorsim

    result = mirrorsim.run(
        [*B21, *extra, f"datasets_dir={tmp_path / name / 'datasets'}"], run_dir=tmp_path / name
    )
    return result.metrics


@pytest.mark.slow  # three runs, each recording its own demonstration (~12 s)
def test_the_same_seed_gives_the_same_cloned_numbers_and_another_seed_others(tmp_path):
    # each run in its own datasets folder: nothing shared between them, everything computed
    both = ["baselines=[bc_knn,bc_mlp]"]
    first, again = (_metrics(tmp_path, n, *both, "seed=1") for n in ("a", "b"))
    other = _metrics(tmp_path, "c", *both, "seed=2")
    keys = [k for k in first if k.endswith(("_bc_knn", "_bc_mlp"))]
    assert "energy_bc_knn" in keys and "energy_bc_mlp" in keys
    assert {k: first[k] for k in keys} == {k: again[k] for k in keys}
    assert {k: first[k] for k in keys} != {k: other[k] for k in keys}


def test_baselines_bc_knn_runs_that_one_alone_and_a_seeds_result_is_shared(tmp_path, monkeypatch):
    fits = []
    original = models.fit
    monkeypatch.setattr(models, "fit", lambda *a, **k: fits.append(a[0]) or original(*a, **k))
    one = _metrics(tmp_path, "a", "baselines=[bc_knn]")
    assert one["baselines"] == ["bc_knn"] and fits == ["knn"]
    assert "energy_bc_knn" in one
    assert not [k for k in one if k.endswith(("_bc_mlp", "_handcrafted", "_random"))]
    # another network of the same seed, the same datasets folder: read back, not learnt again
    import mirrorsim

    folder = tmp_path / "a" / "datasets"
    again = mirrorsim.run(
        [*B21, "baselines=[bc_knn]", "attention.novelty=0.4", f"datasets_dir={folder}"],
        run_dir=tmp_path / "b",
    ).metrics
    assert fits == ["knn"] and again["energy_bc_knn"] == one["energy_bc_knn"]
    assert again["nodes"] != one["nodes"]


def test_a_result_asked_once_is_computed_by_one_job_and_the_other_reads_it(tmp_path):
    import threading
    import time

    from mirrorsim.controls import SharedResults

    computed, got = [], []

    def fit_and_recall():  # (two jobs of a seed at once: the second comes while it runs)
        computed.append(1)
        time.sleep(0.3)
        return {"energy": 1.0}, [{"x": np.arange(3.0)}]

    def job():
        got.append(SharedResults(tmp_path, "k").get("bc_mlp-x", fit_and_recall, once=True))

    jobs = [threading.Thread(target=job) for _ in range(2)]
    for j in jobs:
        j.start()
    for j in jobs:
        j.join()
    assert len(computed) == 1 and [m for m, _ in got] == [{"energy": 1.0}] * 2
    assert [t[0]["x"].tolist() for _, t in got] == [[0.0, 1.0, 2.0]] * 2


def test_a_cloned_target_goes_to_the_inverse_model(circle, tmp_path):
    import mirrorsim

    args = ["+world=circle", "attention.novelty=0.9", "figures=false", "controls=[]"]
    asked = []
    run, recording = _learnt(args)
    command = run.inverse_model.command
    run.inverse_model.command = lambda target, obs: asked.append(target) or command(target, obs)
    traces = run.recall_cloned("bc_mlp", recording, CloningConfig(lead=5))
    assert len(asked) == sum(len(t["winner"]) for t in traces) and asked[0] is not None
    assert all((t["winner"] == -1).all() for t in traces)  # no node: no network
    metrics = mirrorsim.run([*args, "baselines=[bc_knn,bc_mlp]"], run_dir=tmp_path / "r").metrics
    assert metrics["baselines"] == ["bc_knn", "bc_mlp"]
    assert {"distance_bc_knn", "distance_bc_mlp"} <= set(metrics)


def test_a_bad_baseline_is_one_line_and_exit_2(tmp_path):
    out = run_command("+world=b21", "baselines=[nope]", cwd=tmp_path, timeout=120)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        "mirrorsim: error: baselines: unknown baseline 'nope'; available: handcrafted, random, "
        "bc_knn, bc_mlp, world"
    ]
    assert not (tmp_path / "runs").exists()


def test_a_bad_cloning_option_is_one_sentence_before_anything_runs(tmp_path):
    import mirrorsim

    with pytest.raises(ConfigError, match="^cloning.k must be at least 1, got 0$"):
        mirrorsim.run(["+world=b21", "cloning.k=0"], run_dir=tmp_path / "r")
    assert not (tmp_path / "r" / "metrics.json").exists()


def test_without_scikit_learn_asking_for_cloning_says_how_to_install_it(monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "sklearn" else real(name, *a)
    )
    assert cloning.resolve(["world"], ["handcrafted"]) == ["handcrafted"]  # (not needed: fine)
    with pytest.raises(ConfigError, match=r"bc_mlp need scikit-learn.*'mirrorsim\[cloning\]'"):
        cloning.resolve(["bc_mlp"], ["handcrafted"])
