"""The B21 experiment through the command line, as a user types it."""

from __future__ import annotations

import json

from tests.conftest import run_command


def test_b21_run_through_the_cli(in_tmp):
    proc = run_command(
        "+world=b21",
        "attention.novelty=0.3",
        "world.learn.steps=1500",
        "world.recall.steps=1200",
        "world.recall.interrupt_every=400",
        cwd=in_tmp,
    )
    assert proc.returncode == 0, proc.stderr
    (run_dir,) = (in_tmp / "runs" / "b21").iterdir()
    m = json.loads((run_dir / "metrics.json").read_text())
    for key in (
        "energy",
        "energy_handcrafted",
        "energy_random",
        "avoidance_triggers",
        "nodes",
        "edges",
        "gated_steps",
    ):
        assert key in m, key
    assert 0 < m["gated_steps"] <= 1500 and m["nodes"] >= 2
    assert m["interrupts"] == 2  # at steps 400 and 800 of 1200
    assert m["energy_handcrafted"] > m["energy_random"]
    for png in ("fig8a_network.png", "fig8b_activation.png", "b21_trajectory.png"):
        assert (run_dir / png).stat().st_size > 5_000, png


def test_fig9_experiment_shrunk_by_overrides(in_tmp):
    proc = run_command(
        "-m",
        "+experiment=fig9",
        "attention.novelty=0.2,0.4",
        "seed=0",
        "world.learn.steps=800",
        "world.recall.steps=400",
        "hydra/launcher=basic",
        cwd=in_tmp,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
    assert sweep.name.startswith("fig9-")
    summary = (sweep / "summary.csv").read_text().splitlines()
    assert len(summary) == 3  # header + the 2 jobs the overrides asked for, not the full 75
    assert "energy_handcrafted" in summary[0] and "energy_random" in summary[0]
    assert (sweep / "fig9_energy.png").stat().st_size > 10_000
    assert list((sweep / "datasets").glob("b21-*.npz"))  # the recording lives in the sweep
