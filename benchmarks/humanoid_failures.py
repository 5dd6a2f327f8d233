"""Why humanoid recall episodes miss the task: each episode of a sweep's runs put in one class.

Reads every job's ``recall_trace.npz`` of a fig5_6-style sweep folder (the learned mirror
system's recall; the sweeps keep it) and classifies each episode by the first goal it missed:

* ``never attached``: the imitator's glass was never taken (the wrist never within the radius of
  its glass while a node wished to grasp);
* ``grasp lost``: taken, but let go before it was carried off the table (goal A missed);
* ``no drink``: carried, but never held at the mouth long enough (goal B);
* ``no put-down``: drunk, not put back on the table (goal C);
* ``complete``: A, B and C.

With the ``no drink`` episodes' nearest approach to the mouth (cm) of the held glass or the wrist
holding it (the worded drink condition's distance):

    python benchmarks/humanoid_failures.py runs/sweeps/fig5_6-XXXX --min-nodes 30
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

CLASSES = ("never attached", "grasp lost", "no drink", "no put-down", "complete")


def classify(trace) -> list[tuple[str, float]]:
    """Each episode's class and the nearest approach of the held glass, or of the wrist holding
    it, to the mouth, m (inf: never held)."""
    out = []
    for e in range(trace["imit_goals"].shape[0]):
        goals = trace["imit_goals"][e][-1]
        held = trace["imit_attached"][e]
        mouth = trace["imit_mouth"][e]
        glass = np.linalg.norm(trace["imit_glass"][e] - mouth, axis=1)
        gap = np.minimum(glass, np.linalg.norm(trace["imit_wrist"][e] - mouth, axis=1))
        nearest = float(gap[held].min()) if held.any() else float("inf")
        if not held.any():
            kind = "never attached"
        elif not goals[0]:
            kind = "grasp lost"
        elif not goals[1]:
            kind = "no drink"
        elif not goals[2]:
            kind = "no put-down"
        else:
            kind = "complete"
        out.append((kind, nearest))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="a humanoid sweep folder")
    parser.add_argument("--min-nodes", type=int, default=30)
    parser.add_argument("--max-nodes", type=int, default=10**6)
    args = parser.parse_args(argv)
    counts: Counter = Counter()
    misses = []
    runs = 0
    for job in sorted(args.folder.iterdir()):
        metrics, trace = job / "metrics.json", job / "recall_trace.npz"
        if not (metrics.is_file() and trace.is_file()):
            continue
        nodes = json.loads(metrics.read_text()).get("nodes", 0)
        if not args.min_nodes <= nodes <= args.max_nodes:
            continue
        runs += 1
        with np.load(trace) as z:
            for kind, nearest in classify(z):
                counts[kind] += 1
                if kind == "no drink":
                    misses.append(nearest)
    total = sum(counts.values())
    if not total:
        sys.exit(f"humanoid_failures: no runs with {args.min_nodes}-{args.max_nodes} nodes")
    print(f"{args.folder}: {runs} runs, {total} episodes, {args.min_nodes}-{args.max_nodes} nodes")
    for kind in CLASSES:
        print(f"  {kind:15s} {counts[kind]:4d}  ({counts[kind] / total:.0%})")
    if misses:
        m = 100 * np.array(misses)
        print(
            f"  no drink: the held glass or its wrist came {np.median(m):.1f} cm (median; "
            f"{m.min():.1f}-{m.max():.1f}) from the mouth"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
