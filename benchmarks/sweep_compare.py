"""Several sweeps of one experiment on one figure: each sweep's learned curve beside its controls.

    python benchmarks/sweep_compare.py SWEEP [SWEEP ...] --names A B ... --measure scaled_score
    python benchmarks/sweep_compare.py watch/ solo/ --names watch solo --measure energy

Made for solo reproduction (issue 12, point 2): Figs 6 and 9 with solo recall as a second curve
(``world.recall.mode=solo``, ``schema=sequence``) and the single-target schema in solo as its
control. Each argument is a sweep folder (its ``summary.csv``, as ``mirrorsim-report`` writes it)
or a ``summary.csv`` itself. Per sweep the figure draws the mean of ``--measure`` per bin of network
sizes with its 95% interval and the shuffled-coupling control binned alike (where the sweep has
it); the first sweep's world baselines (hand-crafted, random) as levels. It prints, per bin of
network sizes, each sweep's mean and the number of runs, and each sweep's share of recall steps
that won no node (``no_winner_fraction``, where the runs have it).
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from mirrorsim.outputs.report import _binned_curve, bin_caption, mean_interval, size_bins
from mirrorsim.store import atomic

#: the size bins of the printed table (the paper's: below 10, 10-29, 30 and more)
TABLE_BINS = ((1, 9), (10, 29), (30, 10**6))
#: world baselines drawn as levels when the first sweep has them
LEVELS = (("handcrafted", "hand-crafted", "k"), ("random", "random wandering", "0.5"))


def read(where: Path, prog: str = "sweep_compare", needs: str = "nodes") -> list[dict]:
    """The rows of a sweep's ``summary.csv`` (``where`` is the sweep folder or the file), numbers
    as floats; a missing file, or one without the column ``needs``, ends the program in one line
    named ``prog``."""
    path = where / "summary.csv" if where.is_dir() else where
    if not path.is_file():
        raise SystemExit(f"{prog}: error: {path} does not exist (run mirrorsim-report)")
    rows = []
    for row in csv.DictReader(path.open()):
        out = dict(row)
        for key, value in row.items():
            try:
                out[key] = float(value)
            except (TypeError, ValueError):
                pass
        rows.append(out)
    if not rows or needs not in rows[0]:
        raise SystemExit(f"{prog}: error: {path} is not a sweep summary with {needs!r}")
    return rows


def column(rows: list[dict], key: str) -> np.ndarray:
    return np.array([r.get(key, np.nan) for r in rows], dtype=float)


def per_seed_level(rows: list[dict], key: str) -> tuple[float, float]:
    per_seed = {(r["seed"], r[key]) for r in rows if isinstance(r.get(key), float)}
    return mean_interval(np.array([v for _, v in sorted(per_seed)]))


def figure(
    path: Path,
    sweeps: list[tuple[str, list[dict]]],
    measure: str,
    title: str,
    levels: tuple[str, ...] = (),
    min_runs: int = 5,
    ylabel: str | None = None,
) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    # the bins of the sweep with the fewest runs, so that each sweep has min_runs in each
    fewest = min((rows for _, rows in sweeps), key=len)
    nodes_few = column(fewest, "nodes").astype(int)
    bins = size_bins(nodes_few, min_runs=min_runs)
    fig = Figure(figsize=(10.5, 5.6), layout="constrained")
    ax = fig.subplots()
    first = sweeps[0][1]
    drawn_levels: list[float] = []  # what the y axis must show of the levels
    for suffix, label, colour in LEVELS:
        key = f"{measure}_{suffix}"
        if key in first[0]:
            m, h = per_seed_level(first, key)
            drawn_levels.append(m)
            ax.axhline(m, color=colour, lw=1.5, label=f"{label} (mean over seeds)")
            ax.axhspan(m - h, m + h, color=colour, alpha=0.08, lw=0)
    colours = (("C0", "C9"), ("C3", "C1"), ("C2", "C8"), ("C4", "C6"), ("C5", "C7"))
    for k, (name, rows) in enumerate(sweeps):
        main, light = colours[k % len(colours)]
        nodes = column(rows, "nodes").astype(int)
        _binned_curve(ax, bins, nodes, column(rows, measure), main, "o-", f"{name}: learned")
        shuffled = column(rows, f"{measure}_shuffled")
        if np.isfinite(shuffled).any():
            _binned_curve(ax, bins, nodes, shuffled, light, "s--", f"{name}: shuffled coupling")
        for control, style in zip(levels, (":", "-.", (0, (1, 3))), strict=False):
            key = f"{measure}_{control}"
            if key in rows[0]:
                m, _ = per_seed_level(rows, key)
                drawn_levels.append(m)
                ax.axhline(m, color=main, lw=1.2, ls=style, label=f"{name}: constant {control}")
    ax.set_xlabel("network size (nodes)")
    ax.set_ylabel(ylabel or measure.replace("_", " "))
    values = np.concatenate([column(rows, measure) for _, rows in sweeps])
    if np.nanmin(values) >= 0:  # a measure that cannot be negative: its intervals are cut at 0
        ax.set_ylim(bottom=-0.02 * ax.get_ylim()[1])
        # the runs' largest value with room, and every level drawn (the bands may be cut)
        top = 1.25 * np.nanmax([np.nanmax(column(rows, measure)) for _, rows in sweeps])
        top = max([top, *(1.05 * m for m in drawn_levels)])
        ax.set_ylim(top=min(ax.get_ylim()[1], top))
    ax.set_title(title, fontsize=10, wrap=True)
    ax.grid(alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside right upper")
    fig.supxlabel(
        "Solid lines and bands: the mean of each sweep's runs per bin of network size with its "
        f"95% interval (cut at the axes); {bin_caption(bins, nodes_few, min_runs)} in each sweep. "
        "Dashed: the shuffled-coupling control, "
        "binned alike"
        + ("; dotted / dash-dotted: constant targets (mean over seeds)." if levels else "."),
        fontsize=8,
        x=0.01,
        ha="left",
        wrap=True,
    )
    return atomic.save_figure(path, fig, dpi=130)


def table(sweeps: list[tuple[str, list[dict]]], measure: str) -> str:
    names = [name for name, _ in sweeps]
    lines = [
        "| nodes | " + " | ".join(f"{n} (runs; no node)" for n in names) + " |",
        "|---|" + "---|" * len(names),
    ]
    for lo, hi in TABLE_BINS:
        cells = []
        for _, rows in sweeps:
            part = [r for r in rows if lo <= r["nodes"] <= hi]
            if not part:
                cells.append("-")
                continue
            m = np.nanmean(column(part, measure))
            idle = column(part, "no_winner_fraction")
            idle_text = f"; {np.nanmean(idle):.2f}" if np.isfinite(idle).any() else ""
            cells.append(f"{m:.2f} ({len(part)}{idle_text})")
        label = f"{lo}-{hi}" if hi < 10**6 else f">= {lo}"
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="sweep_compare", description=__doc__.split("\n")[0])
    parser.add_argument("sweeps", type=Path, nargs="+", help="sweep folders or summary.csv files")
    parser.add_argument("--names", nargs="+", help="one name per sweep (default: folder names)")
    parser.add_argument("--measure", default="scaled_score", help="the summary column to draw")
    parser.add_argument("--title", default=None)
    parser.add_argument("--levels", nargs="*", default=[], help="constant controls drawn as levels")
    parser.add_argument("--min-runs", type=int, default=5, help="fewest runs a size bin holds")
    parser.add_argument("--out", type=Path, default=Path("sweep_compare.png"))
    args = parser.parse_args(argv)
    names = args.names or [p.name for p in args.sweeps]
    if len(names) != len(args.sweeps):
        parser.error(f"{len(args.sweeps)} sweeps but {len(names)} names")
    sweeps = [(name, read(path)) for name, path in zip(names, args.sweeps, strict=True)]
    if any(args.measure not in rows[0] for _, rows in sweeps):
        raise SystemExit(f"sweep_compare: error: not every sweep has the column {args.measure!r}")
    title = args.title or f"{args.measure.replace('_', ' ')} against network size"
    print(table(sweeps, args.measure))
    out = figure(args.out, sweeps, args.measure, title, tuple(args.levels), args.min_runs)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
