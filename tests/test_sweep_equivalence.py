"""A sweep gives each job exactly the run it would get alone.

In a sweep the recording is shared out between parallel workers (each records some episodes),
read once per worker and replayed into compiled learning; a single run records and learns by
itself. Same seeds, same networks and measures.
"""

from __future__ import annotations

import json

import numpy as np

import mirrorsim
from tests.conftest import run_command

SMALL = [
    "+world=b21",
    "world.learn.episodes=4",
    "world.learn.steps=600",
    "world.recall.steps=500",
    "world.recall.interrupt_every=250",
    "figures=false",
    "render=false",  # drawing changes no number (tests/test_render.py); it costs time
]
VOLATILE = {"duration_s", "record_s", "learn_s", "recall_s", "baselines_s", "controls_s", "dataset"}
VOLATILE |= {"dataset_recorded", "render_s"}


def test_sweep_jobs_equal_single_runs(in_tmp):
    (in_tmp / "sweep").mkdir()
    proc = run_command(
        "-m",
        *SMALL,
        "attention.novelty=0.2,0.4",
        "seed=0,1",
        "hydra/launcher=mirrorsim",  # the experiments' launcher: batches, configs set in place
        "hydra.launcher.n_jobs=2",
        cwd=in_tmp / "sweep",
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    jobs = list((in_tmp / "sweep" / "runs" / "sweeps").glob("*/*/metrics.json"))
    assert len(jobs) == 4
    (datasets,) = (in_tmp / "sweep" / "runs" / "sweeps").glob("*/datasets")
    assert [p.name for p in datasets.glob("*.npz")] == [next(datasets.glob("b21-*.npz")).name]
    for metrics_file in jobs:
        swept = json.loads(metrics_file.read_text())
        alone = mirrorsim.run(
            [*SMALL, f"attention.novelty={swept['novelty']}", f"seed={swept['seed']}"],
            run_dir=in_tmp / "alone" / metrics_file.parent.name,
        )
        assert {k: v for k, v in swept.items() if k not in VOLATILE} == {
            k: v for k, v in alone.metrics.items() if k not in VOLATILE
        }
        with (
            np.load(metrics_file.parent / "network.npz") as a,
            np.load(alone.run_dir / "network.npz") as b,
        ):
            assert a.files == b.files
            assert all(np.array_equal(a[k], b[k]) for k in a.files)
