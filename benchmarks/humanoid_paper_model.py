"""The paper's findings for the humanoid world (section 4.2), measured: the findings script.

For a few novelty thresholds and seeds 0-4 it runs the whole mirror system (``mirrorsim.run``:
record once per world config, learn, recall; the paper's lengths: 20 x 3000 learning steps,
3 x 3000 recall steps), sequentially, and prints one row per novelty value, means over the
seeds: nodes, wrist distance, scaled score, goals A (pick up), B (drink), C (put down) as shares
of the episodes, and three diagnostics from ``recall_trace.npz`` that tell *why* a goal fails:

* ``grasp gap``: per episode, the imitator's wrist-to-glass distance when it first took hold of
  its glass (cm; the world attaches within 4 cm; the demonstrator grasps at ~1 cm), or, when it
  never did, the closest its wrist came while it wished attachment (``inf``: it never wished);
* ``mouth gap``: the closest the held glass came to the mouth (cm; a drink needs 4 cm);
* ``spot gap``: the closest the held glass came back to its table spot after it had been carried
  off it (cm; a put-down needs 4 cm, and the wish to hold let go there).

    .venv/bin/python benchmarks/humanoid_paper_model.py                       # the paper's model
    .venv/bin/python benchmarks/humanoid_paper_model.py -o inverse_model=humanoid_reach
    .venv/bin/python benchmarks/humanoid_paper_model.py --novelty 0.4 --seeds 5 -v   # per episode

``-o`` passes further overrides to every run; ``--dir`` keeps the runs and the cached recording
(default ``runs/humanoid_paper_model``; a run whose folder already holds ``metrics.json`` is not
run again, so pass a fresh folder after changing the code).
"""

from __future__ import annotations

import argparse
import json
import os
import time
import zlib
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import numpy as np  # noqa: E402

import mirrorsim  # noqa: E402

NOVELTY = (0.6, 0.7, 0.75, 0.8)  # ~14-48 nodes under per-quantity scaling


def _gaps(trace: dict[str, np.ndarray], episode: int) -> tuple[float, float, float]:
    """(grasp gap, mouth gap, spot gap) of one recall episode, m (inf: never came to it)."""
    wrist, glass = trace["imit_wrist"][episode], trace["imit_glass"][episode]
    mouth, held = trace["imit_mouth"][episode], trace["imit_attached"][episode].astype(bool)
    wish = trace["imit_desired"][episode].astype(bool)
    spot = glass[0]
    first = int(np.argmax(held)) if held.any() else len(held)
    gap = np.linalg.norm(wrist - glass, axis=1)
    if held.any():  # where the glass sat from the wrist when it was taken
        grasp = float(gap[first])
    else:
        grasp = float(gap[wish].min()) if wish.any() else np.inf
    to_mouth = np.linalg.norm(glass - mouth, axis=1)
    mouth_gap = float(to_mouth[held].min()) if held.any() else np.inf
    lifted = np.cumsum(np.linalg.norm(glass - spot, axis=1) > 0.04) > 0
    back = held & lifted
    to_spot = np.linalg.norm(glass - spot, axis=1)
    spot_gap = float(to_spot[back].min()) if back.any() else np.inf
    return grasp, mouth_gap, spot_gap


def one_run(novelty: float, seed: int, overrides: list[str], folder: Path) -> dict:
    tag = zlib.crc32(" ".join(overrides).encode())
    run_dir = folder / f"novelty{novelty}-seed{seed}-{tag:08x}"
    if (run_dir / "metrics.json").exists():
        metrics = json.loads((run_dir / "metrics.json").read_text())
    else:
        metrics = mirrorsim.run(
            [
                "+world=humanoid",
                f"attention.novelty={novelty}",
                f"seed={seed}",
                "figures=false",
                "world.recall.episodes=3",
                f"datasets_dir={folder / 'datasets'}",
                *overrides,
            ],
            run_dir=run_dir,
        ).metrics
    with np.load(run_dir / "recall_trace.npz") as npz:
        trace = {k: npz[k] for k in npz.files}
    goals = trace["imit_goals"].any(axis=1)  # (episodes, 3)
    gaps = np.array([_gaps(trace, e) for e in range(len(goals))])
    return {"metrics": metrics, "goals": goals, "gaps": gaps}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--novelty", type=float, nargs="+", default=list(NOVELTY))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("-o", "--override", action="append", default=[], help="extra override")
    parser.add_argument("--dir", type=Path, default=Path("runs/humanoid_paper_model"))
    parser.add_argument("-v", "--verbose", action="store_true", help="one line per episode")
    args = parser.parse_args()
    print(f"humanoid, seeds 0-{args.seeds - 1}; overrides: {args.override or 'none'}")
    print(
        "| novelty | nodes | scaled score | A | B | C | wrist distance (cm) "
        "| grasp / mouth / spot gap, median (cm) | s/run |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for novelty in args.novelty:
        runs, t0 = [], time.perf_counter()
        for seed in range(args.seeds):
            r = one_run(novelty, seed, args.override, args.dir)
            runs.append(r)
            if args.verbose:
                m = r["metrics"]
                for e, (g, gap) in enumerate(zip(r["goals"], r["gaps"], strict=True)):
                    flags = "".join(c if ok else "-" for c, ok in zip("ABC", g, strict=True))
                    print(
                        f"    seed {seed} ep {e}: {m['nodes']} nodes, {flags}, gaps "
                        + " / ".join(f"{100 * x:.1f}" for x in gap)
                    )
        nodes = np.mean([r["metrics"]["nodes"] for r in runs])
        scaled = np.mean([r["metrics"]["scaled_score"] for r in runs])
        dist = np.mean([r["metrics"]["wrist_distance"] for r in runs])
        goals = np.concatenate([r["goals"] for r in runs]).mean(axis=0)
        gaps = np.median(np.concatenate([r["gaps"] for r in runs]), axis=0)
        seconds = (time.perf_counter() - t0) / args.seeds
        print(
            f"| {novelty:g} | {nodes:.1f} | {scaled:.2f} | {goals[0]:.2f} | {goals[1]:.2f} "
            f"| {goals[2]:.2f} | {100 * dist:.1f} | "
            + " / ".join(f"{100 * x:.1f}" for x in gaps)
            + f" | {seconds:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
