"""Fig 9 with two inverse models: each sweep's learned curve beside its own controls.

    python benchmarks/fig9_compare.py RULES_SWEEP EXPLORED_SWEEP [--out fig9_compare.png]
    python benchmarks/fig9_compare.py --traces RUN_DIR [RUN_DIR ...]


Each argument is a fig9 sweep folder (its ``summary.csv``, as ``mirrorsim-report`` writes it) or
a ``summary.csv`` itself (``docs/figures/fig9_summary.csv``). The figure draws, per sweep, the
mean energy per bin of network sizes with its 95% interval, its shuffled-coupling control binned
alike, and its constant no-wall and wall-left targets as levels; the hand-crafted follower and
random wandering once (they do not depend on the inverse model). It prints, per novelty
threshold, the mean energy of each sweep and their ratio (the same networks: the learning does
not depend on the inverse model), then the same per bin of network sizes.

``--traces``: for each run folder (its ``recall_trace.npz``, default B21 geometry), where the robot
was in recall: the share of steps with some wall's rim distance in the energy band, the share
that earned (in the band and heading within the angle of it), the share with every wall beyond
the band, and the share of FORWARD commands: why two inverse models earn differently.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))  # its sibling, run from a checkout
import sweep_compare  # noqa: E402


def read(where: Path) -> list[dict]:
    return sweep_compare.read(where, "fig9_compare", needs="energy")


column = sweep_compare.column


def figure(path: Path, sweeps: list[tuple[str, list[dict]]]) -> Path:
    """Each sweep's energy against network size with its shuffled coupling and its constant
    wall-left / no-wall targets, the baselines once (:func:`sweep_compare.figure`)."""
    return sweep_compare.figure(
        path,
        sweeps,
        "energy",
        "Fig 9 with two inverse models: recalled energy against network size",
        levels=("wallleft", "nowall"),
        ylabel="energy acquired in recall (units, after the avoidance penalty)",
    )


def table(sweeps: list[tuple[str, list[dict]]]) -> str:
    (a_name, a), (b_name, b) = sweeps
    lines = [
        f"| novelty | nodes | {a_name} | {b_name} | ratio | {b_name} shuffled | "
        f"{b_name} nowall | {b_name} wallleft |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for nov in sorted({r["novelty"] for r in a} & {r["novelty"] for r in b}):
        ra = [r for r in a if r["novelty"] == nov]
        rb = [r for r in b if r["novelty"] == nov]
        ea, eb = column(ra, "energy").mean(), column(rb, "energy").mean()
        ratio = f"{eb / ea:.2f}" if ea > 0 else "-"
        lines.append(
            f"| {nov:.2f} | {column(rb, 'nodes').mean():.1f} | {ea:.0f} | {eb:.0f} | {ratio} | "
            f"{column(rb, 'energy_shuffled').mean():.0f} | {column(rb, 'energy_nowall').mean():.0f}"
            f" | {column(rb, 'energy_wallleft').mean():.0f} |"
        )
    lines.append("")
    lines.append(f"| nodes | runs | {a_name} | {b_name} | ratio |")
    lines.append("|---|---|---|---|---|")
    for lo, hi in ((1, 12), (13, 29), (30, 10**6)):
        sa = [r for r in a if lo <= r["nodes"] <= hi]
        sb = [r for r in b if lo <= r["nodes"] <= hi]
        if sa and sb:
            ea, eb = column(sa, "energy").mean(), column(sb, "energy").mean()
            label = f"{lo}-{hi}" if hi < 10**6 else f">= {lo}"
            ratio = f"{eb / ea:.2f}" if ea > 0 else "-"
            lines.append(f"| {label} | {len(sb)} | {ea:.0f} | {eb:.0f} | {ratio} |")
    return "\n".join(lines)


def where_it_was(run_dir: Path) -> str:
    from _mirrorsim_plugins.b21 import B21Config

    c = B21Config()
    path = run_dir / "recall_trace.npz"
    if not path.is_file():
        raise SystemExit(f"fig9_compare: error: {path} does not exist")
    with np.load(path) as t:
        x, y, energy, command = (t[k].ravel() for k in ("x", "y", "energy", "command"))
    rim = np.stack([x, c.arena_size - x, y, c.arena_size - y]) - c.robot_radius
    in_band = ((rim >= c.energy_band_min) & (rim <= c.energy_band_max)).any(axis=0)
    beyond = (rim > c.energy_band_max).all(axis=0)
    return (
        f"{run_dir}: in the band {in_band.mean():.0%}, earning {(energy > 0).mean():.0%} "
        f"(heading within {c.energy_angle_deg:g} deg in the band: "
        f"{(energy > 0).sum() / max(in_band.sum(), 1):.0%}), beyond the band {beyond.mean():.0%}, "
        f"FORWARD {(command == 0).mean():.0%}"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="fig9_compare", description=__doc__.split("\n")[0])
    parser.add_argument("first", type=Path, nargs="?", help="the first sweep (e.g. b21_rules)")
    parser.add_argument("second", type=Path, nargs="?", help="the second (e.g. b21_explored)")
    parser.add_argument("--traces", type=Path, nargs="+", help="run folders: where each robot was")
    parser.add_argument("--names", nargs=2, default=("b21_rules", "b21_explored"))
    parser.add_argument("--out", type=Path, default=Path("fig9_compare.png"))
    args = parser.parse_args(argv)
    if args.traces:
        for run_dir in args.traces:
            print(where_it_was(run_dir))
        return 0
    if args.second is None:
        parser.error("give two sweeps (or --traces RUN_DIR ...)")
    sweeps = [(args.names[0], read(args.first)), (args.names[1], read(args.second))]
    print(table(sweeps))
    print(f"wrote {figure(args.out, sweeps)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
