"""A reduced paper sweep run two ways, side by side: naive live simulation vs the project's way.

    python benchmarks/bench_sweep.py                      # fig5_6: 4 novelty values x 10 seeds
    python benchmarks/bench_sweep.py --seeds 4            # 4 x 4: fixed costs weigh more
    python benchmarks/bench_sweep.py --experiment fig9    # the B21 sweep instead
    python benchmarks/bench_sweep.py --novelty 0.15,0.3 --seeds 2

* **naive**: a plain loop over the jobs in one process; each job simulates the demonstration live
  again (a fresh dataset folder per job, so nothing is reused), then learns and recalls.
* **project**: ``mirrorsim -m +experiment=<name> ...`` as a user types it: the joblib launcher, one
  job per core, the demonstration recorded once into the sweep folder (its episodes shared out
  between the workers) and replayed by every job.

Both give the same networks and measures (same seeds, same recording): the script checks it. It
prints both wall times and their ratio; then what does not depend on the sweep's size: a job's
cost in each (the naive one includes its live recording; the project's is the stretch of the sweep
that the jobs replaying the recording took, times the cores, over their number: Hydra's work
between jobs counts), the project's fixed costs (start-up, the one shared
recording, the report), and from these the full sweep's wall time and its ratio. The fixed costs
are a few seconds, so on a 16-job sweep they are a third of the project's time: the default is
4 x 10 jobs, ``--seeds 4`` gives the 4 x 4 one.
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import mirrorsim  # noqa: E402

FULL = {"fig5_6": ("humanoid", 22 * 50), "fig9": ("b21", 15 * 5)}
DEFAULT_NOVELTY = {"fig5_6": "0.12,0.2,0.25,0.3", "fig9": "0.1,0.2,0.3,0.4"}
COMPARED = ("nodes", "edges", "wrist_distance", "scaled_score", "energy", "energy_handcrafted")


def naive(world: str, novelties: list[str], seeds: int, folder: Path) -> tuple[float, dict]:
    results = {}
    start = time.perf_counter()
    for novelty in novelties:
        for seed in range(seeds):
            job = folder / f"n{novelty}-s{seed}"
            res = mirrorsim.run(
                [
                    f"+world={world}",
                    f"attention.novelty={novelty}",
                    f"seed={seed}",
                    "figures=false",
                    f"datasets_dir={job / 'dataset'}",
                ],
                run_dir=job,
            )
            results[(float(novelty), seed)] = res.metrics
    return time.perf_counter() - start, results


def project(experiment: str, novelties: list[str], seeds: int, folder: Path):
    mirrorsim_cli = Path(sys.executable).parent / "mirrorsim"
    start = time.perf_counter()
    subprocess.run(
        [
            str(mirrorsim_cli),
            "-m",
            f"+experiment={experiment}",
            f"attention.novelty={','.join(novelties)}",
            f"seed=range(0,{seeds})",
        ],
        cwd=folder,
        check=True,
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    (summary,) = folder.glob("runs/sweeps/*/summary.csv")
    rows = list(csv.DictReader(summary.open()))
    # When each job that replayed the recording ran: its metrics.json is written last
    for r in rows:
        end = (summary.parent / r["run_dir"] / "metrics.json").stat().st_mtime
        r["_span"] = (end - float(r["duration_s"]), end)
    return wall, {(float(r["novelty"]), int(r["seed"])): r for r in rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", choices=sorted(FULL), default="fig5_6")
    parser.add_argument("--novelty", help="comma-separated novelty values")
    parser.add_argument("--seeds", type=int, default=10)
    args = parser.parse_args(argv)
    world, full_jobs = FULL[args.experiment]
    novelties = (args.novelty or DEFAULT_NOVELTY[args.experiment]).split(",")
    jobs = len(novelties) * args.seeds
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "naive").mkdir()
        (tmp / "project").mkdir()
        t_naive, a = naive(world, novelties, args.seeds, tmp / "naive")
        t_project, b = project(args.experiment, novelties, args.seeds, tmp / "project")
    same = a.keys() == b.keys() and all(
        abs(float(a[k][m]) - float(b[k][m])) <= 1e-9 * max(1.0, abs(float(a[k][m])))
        for k in a
        for m in COMPARED
        if m in a[k]
    )
    # A job's cost in the project: the replaying jobs' stretch of the sweep, times the cores,
    # over their number, so Hydra's own work between jobs (~0.2 s: composing the job's config,
    # saving it, the launcher's dispatch) counts too.
    spans = [r["_span"] for r in b.values() if r["dataset_recorded"] != "True"]
    if len(spans) > cores:
        per_job = (max(e for _, e in spans) - min(s for s, _ in spans)) * cores / len(spans)
    else:
        per_job = t_project * cores / jobs
    naive_job = t_naive / jobs
    fixed = max(t_project - jobs * per_job / cores, 0.0)
    full = fixed + full_jobs * per_job / cores
    print(
        f"reduced {args.experiment}: {len(novelties)} novelty values x {args.seeds} seeds = "
        f"{jobs} jobs of world {world}, {cores} cores"
    )
    print(f"  naive loop, live demonstration per job : {t_naive:8.1f} s")
    print(f"  project (record once, replay, joblib)  : {t_project:8.1f} s")
    print(f"  ratio naive / project                  : {t_naive / t_project:8.2f}x  (target >= 5x)")
    print(f"  same networks and measures             : {'yes' if same else 'NO'}")
    print(
        f"  a job: naive {naive_job:.2f} s, project {per_job:.2f} s on each of {cores} cores "
        f"(ratio {naive_job * cores / per_job:.1f}x); project fixed costs {fixed:.1f} s"
    )
    naive_full = full_jobs * naive_job
    print(
        f"  full {args.experiment} ({full_jobs} jobs) extrapolated: project {full / 60:.1f} min "
        f"wall, naive {naive_full / 60:.0f} min, ratio {naive_full / full:.1f}x"
    )
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
