"""A reduced paper sweep under several settings, its results binned by network size.

How docs/results.md chose what the paper leaves open (the humanoid's time scale, the perception's
scaling) and checked it on seeds it did not choose on: each setting (a space-separated list of
overrides; ``-`` for the defaults) runs the world's sweep over a few thresholds and seeds, and the
table gives, per network-size bin, the mean of the world's measures and controls.

    python benchmarks/binned_sweep.py --world humanoid --seeds 0-4 - world.timestep=0.004
    python benchmarks/binned_sweep.py --world humanoid --seeds 5-9 world.timestep=0.004
    python benchmarks/binned_sweep.py --world b21 --seeds 0-4 - inverse_model=b21_rules_continuous

The sweeps are ordinary ``mirrorsim -m`` sweeps (their folders under ``runs/sweeps/`` are reused by
a second call, so printing a table again costs nothing).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # its siblings, run from a checkout
from paper_findings import EXPERIMENT, summary_rows  # noqa: E402

THRESHOLDS = {
    "humanoid": "0.2,0.3,0.36,0.4,0.44,0.47,0.5,0.52",
    "b21": "0.05,0.1,0.16,0.23,0.3,0.36,0.43,0.5",
}
BINS = {
    "humanoid": ((1, 9), (10, 29), (30, 1000)),
    "b21": ((1, 10), (11, 30), (31, 1000)),
}
MEASURES = {
    "humanoid": ("scaled_score", "goal_a", "goal_b", "goal_c", "scaled_score_shuffled",
                 "scaled_score_nearest", "wrist_distance"),
    "b21": ("energy", "energy_shuffled", "energy_snapshot", "energy_nearest", "energy_nowall"),
}  # fmt: skip


def seeds(text: str) -> tuple[int, int]:
    lo, _, hi = text.partition("-")
    return int(lo), int(hi or lo) + 1


def sweep(world: str, setting: list[str], first: int, end: int, thresholds: str) -> Path:
    """Run (or reuse) the sweep of ``setting``; its folder."""
    from mirrorsim.application.execute import sweep_name

    overrides = [
        f"+experiment={EXPERIMENT[world]}",
        f"attention.novelty={thresholds}",
        f"seed=range({first},{end})",
        *setting,
    ]
    folder = Path("runs") / "sweeps" / sweep_name(overrides)
    if not (folder / "summary.csv").is_file():
        t0 = time.perf_counter()
        subprocess.run(["mirrorsim", "-m", *overrides], check=True, stdout=subprocess.DEVNULL)
        print(f"  ({' '.join(setting) or 'defaults'}: {time.perf_counter() - t0:.0f} s)")
    return folder


def table(world: str, results: dict[str, list[dict]]) -> str:
    measures = MEASURES[world]
    head = ["setting", "nodes", "runs", *measures]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, rows in results.items():
        for lo, hi in BINS[world]:
            sel = [r for r in rows if lo <= r["nodes"] <= hi]
            if not sel:
                continue
            cells = [name, f"{lo}-{hi if hi < 1000 else ''}", str(len(sel))]
            for m in measures:
                v = np.array([r[m] for r in sel if isinstance(r.get(m), float)])
                scale = 100 if m.startswith("wrist") else 1
                fmt = "{:.0f}" if world == "b21" else ("{:.1f}" if scale == 100 else "{:.2f}")
                cells.append(fmt.format(scale * v.mean()) if len(v) else "")
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("settings", nargs="+", help="a setting: overrides separated by spaces")
    parser.add_argument("--world", choices=sorted(EXPERIMENT), required=True)
    parser.add_argument("--seeds", default="0-4", help="first-last seed (default 0-4)")
    parser.add_argument("--thresholds", help="novelty thresholds, comma-separated")
    args = parser.parse_args(argv)
    first, end = seeds(args.seeds)
    thresholds = args.thresholds or THRESHOLDS[args.world]
    results = {}
    for text in args.settings:
        setting = [] if text.strip() == "-" else text.split()
        folder = sweep(args.world, setting, first, end, thresholds)
        results[" ".join(setting) or "defaults"] = summary_rows(folder / "summary.csv")
    print(f"\n{args.world}, seeds {args.seeds}, thresholds {thresholds}")
    print(table(args.world, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
