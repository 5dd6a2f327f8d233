"""Sweep reports: summary.csv, figures, partial sweeps, and re-runs that skip finished jobs."""

from __future__ import annotations

import csv
import json

import numpy as np

from mirrorsim import report
from tests.conftest import run_command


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


def test_a_sweep_leaves_summary_and_figures_and_a_rerun_skips_finished_jobs(in_tmp, plugin_dir):
    proc = _sweep(in_tmp, plugin_dir)
    assert proc.returncode == 0, proc.stderr
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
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


def test_a_partial_sweep_is_reported_with_what_is_missing(in_tmp, plugin_dir, capsys):
    assert _sweep(in_tmp, plugin_dir).returncode == 0
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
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
    assert report.size_bins(np.array([5, 5, 7])) == [(5, 5), (7, 7)]
    bins = report.size_bins(np.arange(5, 66))
    assert len(bins) <= 15 and bins[0][0] == 5 and bins[-1][1] >= 65
    mean, half = report.mean_interval(np.array([1.0, 2.0, 3.0]))
    assert mean == 2.0 and np.isclose(half, 2.4842, atol=1e-3)  # t(0.975, 2) * 1 / sqrt(3)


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


def test_each_world_gets_its_paper_figures(tmp_path):
    rng = np.random.default_rng(0)
    fake = {
        "humanoid": {"wrist_distance": 0.05, "scaled_score": 0.9},
        "b21": {"energy": 4000.0, "energy_handcrafted": 5000.0, "energy_random": 250.0},
    }
    for world, measures in fake.items():
        for i in range(6):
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
    written = {p.name for p in report.make_report(tmp_path / "humanoid", quiet=True).written}
    assert written == {"summary.csv", "fig5_distance.png", "fig6_score.png"}
    written = {p.name for p in report.make_report(tmp_path / "b21", quiet=True).written}
    assert written == {"summary.csv", "fig9_energy.png"}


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
