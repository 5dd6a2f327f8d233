"""The paper's findings, checked on the paper's sweeps: each finding, our number, PASS or MISS.

Reads the ``summary.csv`` of a fig9 and / or a fig5_6 sweep (runs them first with ``--run``) and
prints, for seeds 0-4 (``--seeds``, ``--first``), every finding issues 9 and 20 ask of the paper's
model, beside the paper's own sentence:

    python benchmarks/paper_findings.py --run                 # both sweeps, seeds 0-4, then check
    python benchmarks/paper_findings.py runs/sweeps/fig9-XXXX runs/sweeps/fig5_6-YYYY
    python benchmarks/paper_findings.py --run --world b21     # one world
    python benchmarks/paper_findings.py --full --first 5      # the held-out seeds 5-9

Without folders it reads the sweep folders of ``mirrorsim -m +experiment=fig9 'seed=range(0,5)'``
and ``... +experiment=fig5_6 'seed=range(0,5)'`` (with ``--full``: of the full experiments).
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

import numpy as np

EXPERIMENT = {"b21": "fig9", "humanoid": "fig5_6"}


def sweep_overrides(world: str, full: bool, seeds: int) -> list[str]:
    extra = [] if full else [f"seed=range(0,{seeds})"]
    return [f"+experiment={EXPERIMENT[world]}", *extra]


def sweep_dir(world: str, full: bool, seeds: int) -> Path:
    from mirrorsim.application.execute import sweep_name

    return Path("runs") / "sweeps" / sweep_name(sweep_overrides(world, full, seeds))


def summary_rows(path: Path) -> list[dict]:
    """A sweep's ``summary.csv``, a dict a run, numbers as floats."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = []
    for row in rows:
        parsed = {}
        for k, v in row.items():
            try:
                parsed[k] = float(v)
            except (TypeError, ValueError):
                parsed[k] = v
        out.append(parsed)
    return out


def load(folder: Path, seeds: int, first: int = 0) -> list[dict]:
    path = Path(folder) / "summary.csv"
    if not path.is_file():
        sys.exit(f"paper_findings: {path} is missing: run the sweep first (or pass --run)")
    return [r for r in summary_rows(path) if first <= r.get("seed", 0) < first + seeds]


def column(rows, key, where=lambda r: True) -> np.ndarray:
    return np.array([r[key] for r in rows if where(r) and isinstance(r.get(key), float)])


def permutation_p(a: np.ndarray, b: np.ndarray, rounds: int = 20000, seed: int = 0) -> float:
    """Two-sided permutation test of equal means."""
    rng = np.random.default_rng(seed)
    both = np.concatenate([a, b])
    observed = abs(a.mean() - b.mean())
    hits = 0
    for _ in range(rounds):
        rng.shuffle(both)
        hits += abs(both[: len(a)].mean() - both[len(a) :].mean()) >= observed - 1e-12
    return (hits + 1) / (rounds + 1)


class Findings:
    def __init__(self) -> None:
        self.missed = 0

    def check(self, paper: str, ours: str, ok: bool | None) -> None:
        ok = None if ok is None else bool(ok)  # numpy comparisons give numpy booleans
        mark = {True: "PASS", False: "MISS", None: "INFO"}[ok]
        self.missed += ok is False
        print(f"  [{mark}] {ours}\n         paper: {paper}")


def humanoid(rows, f: Findings) -> None:
    big = lambda r: r["nodes"] >= 30  # noqa: E731
    small = lambda r: r["nodes"] < 10  # noqa: E731
    print(
        f"humanoid: {len(rows)} runs, networks of {column(rows, 'nodes').min():.0f} to "
        f"{column(rows, 'nodes').max():.0f} nodes"
    )
    for label, sel in (("30+ nodes", big), ("< 10 nodes", small)):
        n = len(column(rows, "nodes", sel))
        if not n:
            print(f"  no runs with {label}")
            continue
        parts = [f"{k} {column(rows, k, sel).mean():.2f}" for k in ("goal_a", "goal_b", "goal_c")]
        print(
            f"  {label}: {n} runs, scaled score {column(rows, 'scaled_score', sel).mean():.2f}, "
            f"wrist distance {100 * column(rows, 'wrist_distance', sel).mean():.1f} cm, "
            + ", ".join(parts)
        )
    s_big = column(rows, "scaled_score", big)
    goals = [column(rows, k, big) for k in ("goal_a", "goal_b", "goal_c")]
    f.check(
        '"The best networks are those of 30 or more nodes, as they can match the demonstrated '
        'movement *and* achieve perfect object-interactions."',
        f"30+ nodes: scaled score {s_big.mean():.2f} (>= 0.9), goals A/B/C "
        + "/".join(f"{g.mean():.2f}" for g in goals)
        + " (each >= 0.9)",
        bool(len(s_big)) and s_big.mean() >= 0.9 and all(g.mean() >= 0.9 for g in goals),
    )
    s_small, a_small = column(rows, "scaled_score", small), column(rows, "goal_a", small)
    f.check(
        '"the small-sized networks (< 10 nodes) that achieve good trajectories (Figure 5), are in '
        'fact not very successfully in achieving the task"; they "cut corners ... missing the '
        'glass, or missing the mouth"',
        f"< 10 nodes: scaled score {s_small.mean():.2f} (<= 0.5), goal A reached in "
        f"{a_small.mean():.2f} of episodes (< 0.5: the glass missed in most)",
        bool(len(s_small)) and s_small.mean() <= 0.5 and a_small.mean() < 0.5,
    )
    shuffled = column(rows, "scaled_score_shuffled", big)
    if len(shuffled):
        f.check(
            "(no control in the paper) the coupling of node to schema is what reproduces the task",
            f"30+ nodes, shuffled coupling: scaled score {shuffled.mean():.2f} against "
            f"{s_big.mean():.2f} learned (<= half)",
            shuffled.mean() <= 0.5 * s_big.mean(),
        )
    for c in ("nearest", "snapshot", "rest"):
        v = column(rows, f"scaled_score_{c}")
        if len(v):
            f.check("(no control in the paper)", f"control {c}: scaled score {v.mean():.2f}", None)
    d = column(rows, "wrist_distance", lambda r: r["nodes"] > 5)
    rest = column(rows, "wrist_distance_rest")
    bins = []
    for lo, hi in ((6, 9), (10, 19), (20, 29), (30, 44), (45, 1000)):
        v = column(rows, "wrist_distance", lambda r, lo=lo, hi=hi: lo <= r["nodes"] <= hi)
        if len(v):
            bins.append((f"{lo}-{hi if hi < 1000 else ''}", v.mean()))
    close = bool(len(rest)) and all(m <= 0.5 * rest.mean() for _, m in bins)
    f.check(
        "\"the path trajectories are consistently close to the demonstrator's, for all network "
        'sizes greater than 5"',
        f"> 5 nodes: wrist distance {100 * d.mean():.1f} cm (max of a run {100 * d.max():.1f}); "
        + ", ".join(f"{k} nodes {100 * m:.1f}" for k, m in bins)
        + (
            f" cm; each bin <= half an imitator at rest's {100 * rest.mean():.1f} cm"
            if len(rest)
            else ""
        ),
        close,
    )


def b21(rows, f: Findings, small_max: int) -> None:
    small = lambda r: r["nodes"] <= small_max  # noqa: E731
    e = lambda key, sel=lambda r: True: column(rows, key, sel)  # noqa: E731
    print(f"b21: {len(rows)} runs, networks of {e('nodes').min():.0f} to {e('nodes').max():.0f}")
    hand, rand = e("energy_handcrafted").mean(), e("energy_random").mean()
    learned_small = e("energy", small)
    print(
        f"  hand-crafted {hand:.0f}, random {rand:.0f}; learned, <= {small_max} nodes: "
        f"{learned_small.mean():.0f} ({len(learned_small)} runs), all: {e('energy').mean():.0f}"
    )
    for lo, hi in ((1, 10), (11, 20), (21, 30), (31, 40), (41, 1000)):
        sel = lambda r, lo=lo, hi=hi: lo <= r["nodes"] <= hi  # noqa: E731
        v = e("energy", sel)
        if len(v):
            print(
                f"    {lo}-{hi if hi < 1000 else ''} nodes: energy {v.mean():.0f} (n={len(v)}), "
                f"shuffled {e('energy_shuffled', sel).mean():.0f}, "
                f"nearest {e('energy_nearest', sel).mean():.0f}"
            )
    snapshot = e("energy_snapshot")
    if len(snapshot) and len(learned_small):
        f.check(
            "(no control in the paper) the learned structures, not the rules, follow the wall",
            f"learned at <= {small_max} nodes {learned_small.mean():.0f} against random "
            f"snapshot targets {snapshot.mean():.0f}: "
            f"{learned_small.mean() / snapshot.mean():.2f}x (>= 1.3)",
            learned_small.mean() >= 1.3 * snapshot.mean(),
        )
    ratios = []
    for lo, hi in ((1, small_max), (small_max + 1, 30), (31, 1000)):
        sel = lambda r, lo=lo, hi=hi: lo <= r["nodes"] <= hi  # noqa: E731
        learned_bin, shuffled_bin = e("energy", sel), e("energy_shuffled", sel)
        if len(learned_bin) and len(shuffled_bin):
            ratios.append(
                (f"{lo}-{hi if hi < 1000 else ''}", shuffled_bin.mean(), learned_bin.mean())
            )
    if ratios:
        f.check(
            "(no control in the paper) the node -> schema coupling matters",
            "shuffled coupling against learned, by size: "
            + ", ".join(f"{k} nodes {s:.0f} / {v:.0f}" for k, s, v in ratios)
            + " (each <= half)",
            all(s <= 0.5 * v for _, s, v in ratios),
        )
    nowall = e("energy_nowall")
    if len(nowall):
        f.check(
            'the inverse model is innate: "how the robot can decide how to get from one '
            'perceptual state to another"',
            f"constant no-wall target: {nowall.mean():.0f} = {nowall.mean() / hand:.2f}x "
            "hand-crafted (<= 0.3)",
            nowall.mean() <= 0.3 * hand,
        )
    wallleft = e("energy_wallleft")
    if len(wallleft):
        f.check(
            "(no control in the paper)", f"constant wall-left target: {wallleft.mean():.0f}", None
        )
    learned = e("energy")
    f.check(
        "Fig 9: the learned behaviour lies between random wandering and the hand-crafted one",
        f"learned {learned.mean():.0f} (runs {learned.min():.0f}-{learned.max():.0f}) between "
        f"random {rand:.0f} and hand-crafted {hand:.0f}",
        rand < learned.mean() < hand,
    )
    large = e("energy", lambda r: r["nodes"] > 30)
    f.check(
        '"We see that small networks are preferred"',
        f"<= {small_max} nodes {learned_small.mean():.0f} against > 30 nodes "
        + (
            f"{large.mean():.0f}: {learned_small.mean() / large.mean():.2f}x (>= 1.2)"
            if len(large)
            else "(none)"
        ),
        bool(len(large)) and learned_small.mean() >= 1.2 * large.mean(),
    )
    a = e("energy", lambda r: 30 <= r["nodes"] <= 40)
    b = e("energy", lambda r: r["nodes"] > 40)
    if len(a) >= 2 and len(b) >= 2:
        p = permutation_p(a, b)
        f.check(
            '"increasing them by more than 30 nodes does not have a significant effect"',
            f"30-40 nodes {a.mean():.0f} (n={len(a)}) against > 40 nodes {b.mean():.0f} "
            f"(n={len(b)}): permutation test p = {p:.3f} (no significant effect: p >= 0.05)",
            p >= 0.05,
        )
    else:
        f.check(
            '"... more than 30 nodes does not have a significant effect"',
            f"too few runs past 30 nodes ({len(a)} at 30-40, {len(b)} above)",
            False,
        )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="*", type=Path, help="sweep folders (summary.csv)")
    parser.add_argument("--run", action="store_true", help="run the sweeps first")
    parser.add_argument("--full", action="store_true", help="the full experiments' folders")
    parser.add_argument("--world", choices=("b21", "humanoid"), action="append")
    parser.add_argument("--seeds", type=int, default=5, help="N seeds (default 5)")
    parser.add_argument(
        "--first", type=int, default=0, help="the first seed (default 0; 5: held-out seeds 5-9)"
    )
    parser.add_argument("--small", type=int, default=10, help="b21: 'small' networks, nodes")
    args = parser.parse_args(argv)
    worlds = args.world or ["b21", "humanoid"]
    folders = {}
    for folder in args.folders:
        rows = load(folder, args.seeds, args.first)
        folders[str(rows[0]["world"])] = folder
    for world in worlds:
        if world in folders:
            continue
        if args.run:
            cmd = ["mirrorsim", "-m", *sweep_overrides(world, args.full, args.seeds)]
            print("$ " + " ".join(cmd), flush=True)
            subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        folders[world] = sweep_dir(world, args.full, args.seeds)
    f = Findings()
    for world in worlds:
        rows = load(folders[world], args.seeds, args.first)
        print(f"\n{folders[world]}")
        if world == "humanoid":
            humanoid(rows, f)
        else:
            b21(rows, f, args.small)
    print(f"\n{f.missed} finding(s) missed")
    return 1 if f.missed else 0


if __name__ == "__main__":
    sys.exit(main())
