"""The behaviour-cloning baselines beside the mirror system, binned by network size (issue 23).

Reads a finished sweep run with the cloning baselines on, e.g.

    mirrorsim -m +experiment=fig9 'baselines=[world,bc_knn,bc_mlp]'
    python benchmarks/cloning_tables.py runs/sweeps/<that sweep's folder>

and prints, per network-size bin, the mean of the world's headline measure for the learned
networks, each baseline and each control (a baseline's and a per-seed control's value is the same
for every run of a seed: the bins differ only in which runs they hold), and the sweep's share of
time in the baselines.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # its siblings, run from a checkout
from paper_findings import summary_rows  # noqa: E402

#: each world's measures, its bins (nodes, inclusive) and the columns beside the learned
WORLDS = {
    "b21": (
        ("energy",),
        ((1, 10), (11, 30), (31, 1000)),
        ("bc_knn", "bc_mlp", "handcrafted", "random", "shuffled", "nearest", "snapshot",
         "nowall", "wallleft"),
    ),
    "humanoid": (
        ("scaled_score", "wrist_distance"),
        ((1, 9), (10, 29), (30, 1000)),
        ("bc_knn", "bc_mlp", "shuffled", "nearest", "snapshot", "rest"),
    ),
}  # fmt: skip


def _mean(rows: list[dict], key: str) -> float:
    values = [r[key] for r in rows if isinstance(r.get(key), float)]
    return float(np.mean(values)) if values else float("nan")


def table(rows: list[dict]) -> str:
    """The binned table of one world's runs, a Markdown table per measure."""
    world = str(rows[0]["world"])
    measures, bins, beside = WORLDS[world]
    beside = [b for b in beside if any(f"{measures[0]}_{b}" in r for r in rows)]
    out = []
    for measure in measures:
        scale, unit = (100.0, " cm") if measure == "wrist_distance" else (1.0, "")
        fmt = "{:.0f}" if world == "b21" else "{:.2f}"
        out.append(f"{measure}{unit}:\n")
        out.append("| nodes | runs | learned | " + " | ".join(beside) + " |")
        out.append("|---" * (3 + len(beside)) + "|")
        for lo, hi in bins:
            sel = [r for r in rows if lo <= r["nodes"] <= hi]
            if not sel:
                continue
            cells = [fmt.format(scale * _mean(sel, measure))]
            cells += [fmt.format(scale * _mean(sel, f"{measure}_{b}")) for b in beside]
            label = f"{lo}+" if hi >= 1000 else f"{lo}-{hi}"
            out.append(f"| {label} | {len(sel)} | " + " | ".join(cells) + " |")
        out.append("")
    total = sum(r.get("duration_s", 0.0) for r in rows)
    base = sum(r.get("baselines_s", 0.0) for r in rows)
    out.append(f"baselines: {base:.1f} s of the jobs' {total:.1f} s ({100 * base / total:.1f} %)")
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, help="a finished sweep's folder (its summary.csv)")
    args = parser.parse_args(argv)
    path = args.sweep / "summary.csv"
    if not path.is_file():
        print(f"cloning_tables: {path} is missing: run the sweep first", file=sys.stderr)
        return 2
    rows = summary_rows(path)
    if not rows or str(rows[0].get("world")) not in WORLDS:
        print(f"cloning_tables: {path} holds no b21 or humanoid runs", file=sys.stderr)
        return 2
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
