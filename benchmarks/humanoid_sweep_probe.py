"""The humanoid world's network size, distance and score against the novelty threshold.

Runs the whole mirror system (``mirrorsim.run``: record once, learn, recall; paper lengths unless
overridden) for each novelty value and seed, sequentially, in a scratch folder (the recording is
cached there and shared by all runs), and prints one row per novelty value, means over the seeds:

    novelty | nodes | wrist_distance | scaled_score | score | demonstrator_score | goals | s/run

    .venv/bin/python benchmarks/humanoid_sweep_probe.py                      # 0.1 0.15 0.2 0.25 0.3
    .venv/bin/python benchmarks/humanoid_sweep_probe.py --novelty 0.3 --seeds 5
    .venv/bin/python benchmarks/humanoid_sweep_probe.py -o world.velocity_encoding=raw

``-o`` passes any further override to every run (e.g. ``attention.max_age=200``; the inverse
model's options need it named: ``-o inverse_model=humanoid_reach -o inverse_model.carry=true``).
``--dir`` keeps the runs (and the cached recording) in a folder of your choice instead of a
temporary one; a run whose folder already holds a complete ``metrics.json`` is not run again.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
import zlib
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402

import mirrorsim  # noqa: E402

COLUMNS = ("nodes", "wrist_distance", "scaled_score", "score", "demonstrator_score")


def probe(novelty: float, seeds: int, overrides: list[str], folder: Path) -> dict[str, float]:
    """Means over ``seeds`` runs at ``novelty`` (plus the goals and the seconds per run)."""
    rows = []
    for seed in range(seeds):
        t0 = time.perf_counter()
        tag = zlib.crc32(" ".join(overrides).encode())  # a run folder per override set
        run_dir = folder / f"novelty{novelty}-seed{seed}-{tag:08x}"
        result = mirrorsim.run(
            [
                "+world=humanoid",
                f"attention.novelty={novelty}",
                f"seed={seed}",
                "figures=false",
                f"datasets_dir={folder / 'datasets'}",
                *overrides,
            ],
            run_dir=run_dir,
        )
        m = result.metrics
        rows.append(
            [m[k] for k in COLUMNS]
            + [m["goal_a"], m["goal_b"], m["goal_c"], time.perf_counter() - t0]
        )
    mean = np.mean(rows, axis=0)
    keys = (*COLUMNS, "goal_a", "goal_b", "goal_c", "seconds")
    return dict(zip(keys, mean.tolist(), strict=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--novelty", type=float, nargs="+", default=[0.1, 0.15, 0.2, 0.25, 0.3])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("-o", "--override", action="append", default=[], help="extra override")
    parser.add_argument("--dir", type=Path, default=None, help="keep the runs here")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.dir or tmp)
        print(f"humanoid, {args.seeds} seeds per row; overrides: {args.override or 'none'}")
        print(
            "| novelty | nodes | wrist_distance (m) | scaled_score | score | demonstrator_score "
            "| goals A B C | s/run |"
        )
        print("|---|---|---|---|---|---|---|---|")
        for novelty in args.novelty:
            r = probe(novelty, args.seeds, args.override, folder)
            print(
                f"| {novelty:g} | {r['nodes']:.1f} | {r['wrist_distance']:.4f} "
                f"| {r['scaled_score']:.3f} | {r['score']:.2f} | {r['demonstrator_score']:.2f} "
                f"| {r['goal_a']:.2f} {r['goal_b']:.2f} {r['goal_c']:.2f} | {r['seconds']:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
