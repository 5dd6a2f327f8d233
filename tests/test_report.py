"""Sweep reports: summary.csv, figures, partial sweeps, and re-runs that skip finished jobs."""

from __future__ import annotations

import csv
import json
import shutil

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mirrorsim.outputs import report
from tests.conftest import readme_plugin_source, run_command


def _sweep(cwd, plugin_dir, *extra):
    return run_command(
        "-m",
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.5,0.9",
        "seed=range(0,2)",
        "figures=false",
        *extra,
        cwd=cwd,
    )


@pytest.fixture(scope="module")
def circle_sweep(tmp_path_factory):
    """The 4-job sweep of :func:`_sweep`, run once for the tests that look at it: its folder (the
    sweep under ``runs/sweeps``), its plug-in folder and the finished command. Each test works on
    a copy (:func:`_copy_of`)."""
    folder = tmp_path_factory.mktemp("circle_sweep")
    plugin_dir = folder / "my_plugins"
    plugin_dir.mkdir()
    (plugin_dir / "circle.py").write_text(readme_plugin_source())
    proc = _sweep(folder, plugin_dir)
    assert proc.returncode == 0, proc.stderr
    return folder, plugin_dir, proc


def _copy_of(circle_sweep, cwd):
    """The shared sweep's ``runs/`` copied into ``cwd``: the same command run there finds it (a
    sweep's folder is named by its overrides, not by where its plug-ins are)."""
    folder, _, _ = circle_sweep
    shutil.copytree(folder / "runs", cwd / "runs")
    (sweep,) = (cwd / "runs" / "sweeps").iterdir()
    return sweep


def test_a_sweep_leaves_summary_and_figures_and_a_rerun_skips_finished_jobs(in_tmp, circle_sweep):
    _, plugin_dir, proc = circle_sweep
    sweep = _copy_of(circle_sweep, in_tmp)
    rows = list(csv.DictReader((sweep / "summary.csv").open()))
    assert len(rows) == 4
    assert list(rows[0])[:5] == ["world", "novelty", "seed", "nodes", "edges"]
    assert {(r["novelty"], r["seed"]) for r in rows} == {
        ("0.5", "0"),
        ("0.5", "1"),
        ("0.9", "0"),
        ("0.9", "1"),
    }
    assert "distance" in rows[0]
    assert (sweep / "distance.png").stat().st_size > 10_000
    assert "4 of 4 jobs done" in proc.stdout

    # a job killed mid-way leaves no metrics.json: the same command runs just that one again
    done = sorted(sweep.rglob("metrics.json"))
    stamps = {p: p.stat().st_mtime_ns for p in done}
    done[0].unlink()
    again = _sweep(in_tmp, plugin_dir)
    assert again.returncode == 0, again.stderr
    assert [p.name for p in (in_tmp / "runs" / "sweeps").iterdir()] == [sweep.name]
    for path, stamp in stamps.items():
        if path != done[0]:
            assert path.stat().st_mtime_ns == stamp  # untouched: skipped
    assert done[0].is_file()
    # it says how many were done already, and prints a line for the one job it ran, not the rest
    assert "3 of 4 jobs already done, running 1" in again.stderr
    ran = [line for line in again.stdout.splitlines() if line.startswith("mirrorsim: /")]
    assert len(ran) == 1 and done[0].parent.name in ran[0]


def test_a_partial_sweep_is_reported_with_what_is_missing(in_tmp, circle_sweep, capsys):
    sweep = _copy_of(circle_sweep, in_tmp)
    next(sweep.rglob("metrics.json")).unlink()
    rep = report.make_report(sweep)
    assert (len(rep.rows), rep.expected, rep.missing) == (3, 4, 1)
    assert "3 of 4 jobs done, 1 missing" in capsys.readouterr().out
    assert report.main([str(sweep)]) == 0


def test_report_of_a_missing_folder_is_one_line(tmp_path):
    proc = run_command(str(tmp_path / "nope"), cwd=tmp_path, command="mirrorsim-report")
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "does not exist" in proc.stderr


def test_bins_and_intervals():
    # one run of 7 nodes is no mean: it joins the 5s
    assert report.size_bins(np.array([5, 5, 7])) == [(5, 7)]
    # 15 and 16 are nearer each other than either is to 8 or 55
    assert report.size_bins(np.array([8, 8, 15, 16, 55, 55])) == [(8, 8), (15, 16), (55, 55)]
    bins = report.size_bins(np.repeat(np.arange(5, 66), 3))
    assert len(bins) <= 15 and bins[0][0] == 5 and bins[-1][1] >= 65
    assert report.size_bins(np.array([9])) == [(9, 9)]  # a lone run: one bin, said so below
    assert "fewer than 2 runs" in report.bin_caption([(9, 9)], np.array([9]))
    mean, half = report.mean_interval(np.array([1.0, 2.0, 3.0]))
    assert mean == 2.0 and np.isclose(half, 2.4842, atol=1e-3)  # t(0.975, 2) * 1 / sqrt(3)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 80), min_size=2, max_size=120))
def test_every_bin_holds_two_runs_and_every_run_one_bin(sizes):
    nodes = np.array(sizes)
    bins = report.size_bins(nodes)
    counts = [int(((nodes >= lo) & (nodes <= hi)).sum()) for lo, hi in bins]
    assert min(counts) >= 2
    assert sum(counts) == len(nodes)  # disjoint, and no run left out
    assert all(lo <= hi for lo, hi in bins)
    assert all(a[1] < b[0] for a, b in zip(bins, bins[1:], strict=False))
    caption = report.bin_caption(bins, nodes)
    for (lo, hi), n in zip(bins, counts, strict=True):  # the edges, each with its run count
        assert (f"{lo}\u00a0({n}" if lo == hi else f"{lo}\u2013{hi}\u00a0({n}") in caption


def test_a_sweep_folder_it_cannot_write_into_is_one_line(tmp_path, capsys):
    sweep = _fake_sweep(tmp_path, "b21", {"energy": 10.0})
    (sweep / "index.html").mkdir()  # in the way of the sweep's page
    assert report.main([str(sweep)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write" in err and "index.html" in err


def test_pick_pair_takes_the_best_and_the_worst_by_score_then_distance():
    ranking = (("scaled_score", True), ("wrist_distance", False))
    rows = [
        {"run_dir": "a", "scaled_score": 1.0, "wrist_distance": 0.05},
        {"run_dir": "b", "scaled_score": 1.0, "wrist_distance": 0.03},  # ties a, nearer: best
        {"run_dir": "c", "scaled_score": 0.0, "wrist_distance": 0.04},
        {"run_dir": "d", "scaled_score": 0.0, "wrist_distance": 0.09},  # ties c, farther: poor
        {"run_dir": "e", "scaled_score": float("nan"), "wrist_distance": 0.5},  # unranked
        {"run_dir": "f", "wrist_distance": 0.6},  # no score: unranked
    ]
    best, poor = report.pick_pair(rows, ranking)
    assert (best["run_dir"], poor["run_dir"]) == ("b", "d")
    assert report.pick_pair(rows[:1], ranking) is None  # one run is no pair
    # the world's own ranking when none is given: the humanoid's is score, then distance
    humanoid = [{**r, "world": "humanoid"} for r in rows]
    assert [r["run_dir"] for r in report.pick_pair(humanoid)] == ["b", "d"]
    b21 = [
        {"world": "b21", "run_dir": "x", "energy": 10.0, "avoidance_triggers": 3.0},
        {"world": "b21", "run_dir": "y", "energy": 900.0, "avoidance_triggers": 9.0},
        {"world": "b21", "run_dir": "z", "energy": 10.0, "avoidance_triggers": 1.0},
    ]
    assert [r["run_dir"] for r in report.pick_pair(b21)] == ["y", "x"]


def test_summary_has_one_row_per_run_with_every_scalar():
    rows = [
        {
            "world": "w",
            "novelty": 0.2,
            "seed": 1,
            "nodes": 3,
            "edges": 2,
            "energy": 5.0,
            "trace": [1, 2],
        }
    ]
    text = report.summary_csv(rows)
    header, line = text.strip().splitlines()
    assert header == "world,novelty,seed,nodes,edges,energy"
    assert json.dumps(line) and line == "w,0.2,1,3,2,5.0"


def _fake_sweep(tmp_path, world, measures, traces=None, jobs=6):
    """A sweep folder of ``jobs`` finished runs of ``world`` with random measures near
    ``measures`` and, when ``traces`` (a function of the job index) is given, recall traces."""
    rng = np.random.default_rng(0)
    for i in range(jobs):
        run = tmp_path / world / f"job{i}"
        run.mkdir(parents=True)
        m = {k: v * rng.uniform(0.8, 1.2) for k, v in measures.items()}
        m.update(
            world=world,
            novelty=0.1 * (i % 3 + 1),
            seed=i,
            nodes=5 + 10 * (i % 3),
            edges=4,
            complete=True,
        )
        (run / "metrics.json").write_text(json.dumps(m))
        if traces is not None:
            np.savez(run / "recall_trace.npz", **traces(i))
    return tmp_path / world


def test_each_world_gets_its_paper_figures_and_pages(tmp_path):
    fake = {
        "humanoid": {"wrist_distance": 0.05, "scaled_score": 0.9},
        "b21": {"energy": 4000.0, "energy_handcrafted": 5000.0, "energy_random": 250.0},
    }
    sweeps = {w: _fake_sweep(tmp_path, w, m) for w, m in fake.items()}
    # no recall traces: no pair figure, but the pair is still picked for whoever renders it
    rep = report.make_report(sweeps["humanoid"], quiet=True)
    written = {p.name for p in rep.written}
    assert written == {"summary.csv", "fig5_distance.png", "fig6_score.png", "index.html"}
    assert set(rep.pairs) == {"humanoid"}
    written = {p.name for p in report.make_report(sweeps["b21"], quiet=True).written}
    assert written == {"summary.csv", "fig9_energy.png", "index.html"}
    for i in range(6):  # every run got its page, linking back to the sweep's
        page = (sweeps["b21"] / f"job{i}" / "index.html").read_text()
        assert 'href="../index.html"' in page


def _humanoid_trace(i, steps=200):
    t = np.linspace(0, 1, steps)[:, None]
    demo = np.hstack([0.3 * t, 0 * t, 0.5 * t])
    goals = np.zeros((steps, 3), bool)
    goals[steps // 2 :, 0] = True
    arrays = {
        "demo_wrist": demo,
        "imit_wrist": demo + 0.01 * (i + 1),  # job i is i + 1 cm off
        "demo_goals": goals,
        "imit_goals": goals if i == 0 else np.zeros_like(goals),
        "winner": np.zeros(steps, int),
        "shuffled/imit_wrist": demo,  # a control's trace: not the run's own
    }
    return {k: v[None] for k, v in arrays.items()}  # one recall episode


def _b21_trace(i, steps=300):
    a = np.linspace(0, 2 * np.pi, steps)
    arrays = {
        "x": 2.5 + (2 - 0.3 * i) * np.cos(a),
        "y": 2.5 + (2 - 0.3 * i) * np.sin(a),
        "energy": (np.arange(steps) % (i + 2) == 0).astype(float),
        "interrupt_onset": np.zeros(steps),
        "avoidance_onset": np.zeros(steps),
        "winner": np.zeros(steps, int),
    }
    return {k: v[None] for k, v in arrays.items()}


def test_the_pair_figure_shows_the_best_and_the_poor_run(tmp_path):
    import matplotlib.image

    def measures(i):
        return {"scaled_score": 1.0 if i == 0 else 0.0, "wrist_distance": 0.01 * (i + 1)}

    sweep = _fake_sweep(tmp_path, "humanoid", {"wrist_distance": 0.05}, _humanoid_trace)
    for i in range(6):  # the measures the traces were made for
        path = sweep / f"job{i}" / "metrics.json"
        path.write_text(json.dumps({**json.loads(path.read_text()), **measures(i)}))
    rep = report.make_report(sweep, quiet=True)
    assert [r["run_dir"] for r in rep.pairs["humanoid"]] == ["job0", "job5"]
    pair = sweep / "fig4_pair.png"
    assert pair in rep.written
    assert matplotlib.image.imread(pair).shape[1] > 1000  # two panels side by side
    assert 'src="fig4_pair.png"' in (sweep / "index.html").read_text()
    traces = report.load_traces(sweep / "job0")
    assert len(traces) == 1 and "shuffled/imit_wrist" not in traces[0]
    assert traces[0]["demo_wrist"].shape == (200, 3)

    b21 = _fake_sweep(tmp_path, "b21", {"energy": 1000.0, "avoidance_triggers": 2.0}, _b21_trace)
    rep = report.make_report(b21, quiet=True)
    assert (b21 / "b21_trajectory_pair.png") in rep.written
    best, poor = rep.pairs["b21"]
    assert best["energy"] == max(r["energy"] for r in rep.rows)
    assert poor["energy"] == min(r["energy"] for r in rep.rows)


def test_pair_titles_give_the_network_size_and_the_score():
    from _mirrorsim_plugins.b21.figures import pair_title as b21_title
    from _mirrorsim_plugins.humanoid.figures import pair_title

    title = pair_title("a", "best", {"nodes": 45, "scaled_score": 1.0, "wrist_distance": 0.037})
    assert title.startswith("(a) the sweep's best run: 45 nodes, scaled score 1.00")
    assert "wrist distance 3.7 cm" in title
    title = b21_title("b", "poor", {"nodes": 8, "energy": 20.0, "avoidance_triggers": 1.0})
    assert title.startswith("(b) the sweep's poor run: 8 nodes, energy 20")


def test_sweep_figures_draw_the_baselines_and_every_control():
    spec = report.SweepFigure("energy", "energy", references=(("energy_handcrafted", "hand"),))
    rows = [
        {
            "energy": 1.0,
            "energy_handcrafted": 2.0,
            "controls": ["shuffled", "nowall"],
            "energy_shuffled": 0.5,
            "energy_nowall": 0.1,
        },
        {"energy": 1.0, "controls": ["snapshot"], "energy_snapshot": 0.3},
    ]
    drawn = report.figure_references(rows, spec)
    assert [(key, per_run) for key, _, per_run in drawn] == [
        ("energy_handcrafted", False),
        ("energy_shuffled", True),  # depends on the network: a curve against size
        ("energy_nowall", False),  # the same for every run of a seed: a level
        ("energy_snapshot", False),
    ]
    assert "constant target 'nowall'" in drawn[2][1]


@pytest.mark.slow  # ~16 s: renders a sweep's two picked runs and their videos
def test_a_sweep_draws_the_pictures_and_video_of_its_picked_runs_only(in_tmp):
    """The paper's sweeps draw nothing per job (``render=false``); the report draws the pair's
    two runs, once: a second report leaves their files as they are."""
    from tests.conftest import run_command

    proc = run_command(
        "-m",
        "+world=b21",
        "attention.novelty=0.2,0.3,0.4",
        "render=false",
        "world.learn.steps=600",
        "world.recall.steps=400",
        cwd=in_tmp,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
    rep = report.make_report(sweep, quiet=True)  # the sweep's own report drew them already
    picked = {sweep / r["run_dir"] for r in rep.pairs["b21"]}
    jobs = {p.parent for p in sweep.rglob("metrics.json")}
    assert len(jobs) == 3 and len(picked) == 2
    for job in jobs:
        drawn = (job / "recall.mp4").is_file() and (job / "fig7_arena.png").is_file()
        assert drawn == (job in picked), job.name
    assert rep.rendered == []  # drawn once: by the sweep's end, not again
    for job in picked:
        assert 'src="recall.mp4"' in (job / "index.html").read_text()


def test_the_summary_names_each_runs_folder(tmp_path):
    sweep = _fake_sweep(tmp_path, "b21", {"energy": 1000.0})
    report.make_report(sweep, quiet=True, render=False)
    rows = list(csv.DictReader((sweep / "summary.csv").open()))
    assert sorted(r["run_dir"] for r in rows) == [f"job{i}" for i in range(6)]
    assert all((sweep / r["run_dir"] / "metrics.json").is_file() for r in rows)
