"""Two runs of one sweep (old code, new code) binned by network size: does each bin's mean move?

    python benchmarks/two_sweeps_binned.py OLD NEW [--measures scaled_score wrist_distance]

Each argument is a sweep folder (its ``summary.csv``) or a ``summary.csv``. The bins are the old
sweep's (:func:`mirrorsim.outputs.report.size_bins` of its node counts), used for both; per bin and
measure it prints a Markdown table row: the old mean and its 95% interval (Student's t), the new
mean, and whether the new mean lies within the old interval. Then the jobs paired by their
``seed`` and ``novelty``: how many have the same network size, and the same value of each measure.
Made for issue 24 (each humanoid in its own model): the findings may not move.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from mirrorsim.outputs.report import mean_interval, size_bins


def rows(path: Path) -> list[dict[str, str]]:
    path = path / "summary.csv" if path.is_dir() else path
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def column(table: list[dict[str, str]], key: str) -> np.ndarray:
    return np.array([float(r[key]) for r in table])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path)
    parser.add_argument("new", type=Path)
    parser.add_argument("--measures", nargs="+", default=["scaled_score", "wrist_distance"])
    args = parser.parse_args(argv)
    try:
        old, new = rows(args.old), rows(args.new)
    except (OSError, KeyError) as exc:
        print(f"two_sweeps_binned: cannot read a summary.csv: {exc}", file=sys.stderr)
        return 2
    old_nodes, new_nodes = column(old, "nodes"), column(new, "nodes")
    bins = size_bins(old_nodes)
    print(f"{len(old)} old runs, {len(new)} new runs")
    header = "| nodes | runs (old / new) |"
    for m in args.measures:
        header += f" {m}: old mean [95% interval] | new mean | within |"
    print(header)
    print("|" + "---|" * (2 + 3 * len(args.measures)))
    outside = 0
    for lo, hi in bins:
        a = (old_nodes >= lo) & (old_nodes <= hi)
        b = (new_nodes >= lo) & (new_nodes <= hi)
        line = f"| {lo}-{hi} | {a.sum()} / {b.sum()} |"
        for m in args.measures:
            mean, half = mean_interval(column(old, m)[a])
            if not b.any():
                line += f" {mean:.4g} [{mean - half:.4g}, {mean + half:.4g}] | - | - |"
                continue
            new_mean = float(np.mean(column(new, m)[b]))
            within = mean - half - 1e-12 <= new_mean <= mean + half + 1e-12
            outside += not within
            line += (
                f" {mean:.4g} [{mean - half:.4g}, {mean + half:.4g}] | {new_mean:.4g} |"
                f" {'yes' if within else 'NO'} |"
            )
        print(line)
    print(f"bins x measures outside the old 95% interval: {outside}")
    pair = {(r["seed"], r["novelty"]): r for r in old}
    matched = [
        (pair[(r["seed"], r["novelty"])], r) for r in new if (r["seed"], r["novelty"]) in pair
    ]
    same = sum(a["nodes"] == b["nodes"] for a, b in matched)
    print(f"jobs paired by seed and novelty: {len(matched)}; the same network size: {same}")
    for m in args.measures:
        equal = sum(float(a[m]) == float(b[m]) for a, b in matched)
        print(f"  the same {m}: {equal}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
