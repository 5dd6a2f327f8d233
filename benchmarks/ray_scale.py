"""The dispatch cost of a sweep on Ray, by simulation: tiny fig5_6 jobs through each launcher on
this machine, then fig5_6 with 10x the seeds (11000 jobs) projected onto k machines.

    python benchmarks/ray_scale.py                       # 20 and 100 jobs a launcher, ~3 min
    python benchmarks/ray_scale.py --jobs 40,200 --machines 1,4,32
    python benchmarks/ray_scale.py --launchers mirrorsim,mirrorsim_ray
    python benchmarks/ray_scale.py --repeat 3             # each sweep's quickest of 3 (load)

Each launcher runs two sweeps of tiny fig5_6 jobs (one novelty value, ``N`` seeds, 20 learning
and 20 recall steps, no controls) on as many workers as the machine has cores (a local Ray of
that many worker processes for the Ray launchers). From the two:

* a job's **marginal wall time** on those workers, and its **cost per core** (times the workers);
  less the job's own task (its ``duration_s``, the same marginal way) that is the launcher's
  **overhead per job**: composing its config, its ``.hydra/`` record and log, sending it out;
* the **launching process's serial work per job**, which no number of machines shares out:
  Hydra's Ray launcher composes and sends each job there (from its per-job log lines' times);
  the ``mirrorsim_ray`` launcher only cuts batches and reads their results (its debug line);
* the **start-up**: the smaller sweep's wall time less its jobs' marginal time.

The projection for ``--full-jobs`` jobs of ``--job-s`` CPU seconds of work each on k machines of
``--cores`` cores: start-up + max(jobs x (work + overhead) / (k x cores), jobs x serial work).
The ``mirrorsim`` launcher runs on one machine only. The default work per job is this
project's measured full fig5_6 work over its jobs (docs/results.md, "Speed": 12.9 CPU min /
1100 jobs, the full sweep's own CPU time with the compiled recall loop); with 10x the seeds
each seed keeps its 22 jobs, so the share per job stays. Not simulated: a shared filesystem's
latency and the report's reading of 11000 run folders at the end. One run on a shared machine:
compare ratios, not seconds.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")
# every local Ray here on the loopback address (Ray gives its processes the machine's network
# address otherwise; mirrorsim_ray sets this itself for a Ray of its own, Hydra's launcher does not)
os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")

TINY = [
    "+experiment=fig5_6",
    "attention.novelty=0.5",
    "world.learn.episodes=1",
    "world.learn.steps=20",
    "world.recall.episodes=1",
    "world.recall.steps=20",
    "controls=[]",
]
#: 776 CPU s (12.9 min) of work for the 1100 jobs of fig5_6, measured (docs/results.md, "Speed")
FULL_JOB_S = 776 / 1100
LAUNCHERS = {
    "mirrorsim": ("the mirrorsim launcher (joblib's processes)", "hydra.launcher.n_jobs={w}"),
    "mirrorsim_ray": (
        "mirrorsim_ray (batches as Ray tasks)",
        "hydra.launcher.ray.init.num_cpus={w}",
        "hydra.verbose=[mirrorsim.application.ray_launch]",
    ),
    "ray_local": (
        "Hydra's Ray launcher (a task a job)",
        "hydra.launcher.ray.init.num_cpus={w}",
        "hydra.verbose=[hydra_plugins.hydra_ray_launcher._core]",
    ),
}
_STAMP = re.compile(r"^\[(\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3})\]\[HYDRA\] \t#(\d+) : ", re.M)
_SENT = re.compile(r"batches sent in ([\d.]+) s, results read in ([\d.]+) s")
_BATCHES = re.compile(r"mirrorsim_ray launcher: \d+ jobs in (\d+) batches")
#: the mirrorsim_ray launcher's batches for each CPU (its batches_per_worker default)
BATCHES_PER_WORKER = 4


@dataclass
class Sweep:
    jobs: int
    wall: float
    task: float  # the jobs' own duration_s, summed
    serial: float | None  # the launching process's work, summed (None: not known)
    batches: int | None  # mirrorsim_ray: how many batches it sent


def _serial(launcher: str, stderr: str, jobs: int) -> float | None:
    if launcher == "mirrorsim_ray":
        found = _SENT.search(stderr)
        return None if found is None else float(found[1]) + float(found[2])
    if launcher == "ray_local":
        stamps = [datetime.strptime(m[1], "%Y-%m-%d %H:%M:%S,%f") for m in _STAMP.finditer(stderr)]
        if len(stamps) < 2:
            return None
        # the first job's line comes before its compose, the last's before its own: n-1 gaps
        return (stamps[-1] - stamps[0]).total_seconds() * jobs / (len(stamps) - 1)
    return None


def sweep(launcher: str, jobs: int, workers: int, folder: Path) -> Sweep:
    extra = [x.format(w=workers) for x in LAUNCHERS[launcher][1:]]
    command = [
        str(Path(sys.executable).parent / "mirrorsim"),
        "-m",
        *TINY,
        f"seed=range(0,{jobs})",
        f"hydra/launcher={launcher}",
        *extra,
    ]
    start = time.perf_counter()
    proc = subprocess.run(command, cwd=folder, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"ray_scale: {launcher} sweep failed ({proc.returncode}): {proc.stderr[-800:]}")
    runs = [json.loads(p.read_text()) for p in folder.glob("runs/sweeps/*/*/metrics.json")]
    if len(runs) != jobs:
        sys.exit(f"ray_scale: {launcher} sweep left {len(runs)} of {jobs} jobs")
    task = sum(float(r["duration_s"]) for r in runs)
    batches = _BATCHES.search(proc.stderr)
    serial = _serial(launcher, proc.stderr, jobs)
    return Sweep(jobs, wall, task, serial, None if batches is None else int(batches[1]))


@dataclass
class Costs:
    marginal: float  # wall seconds a job adds on the workers
    per_core: float  # marginal x workers
    task: float  # a job's own task, marginal
    overhead: float  # per_core - task
    serial_job: float | None  # the launching process's work per job (Hydra's Ray launcher)
    serial_batch: float | None  # ... per batch (mirrorsim_ray: a batch per 1/4 CPU, any jobs)
    startup: float

    def serial(self, jobs: int, cpus: int) -> float:
        """The launching process's work for ``jobs`` jobs on a cluster of ``cpus`` CPUs."""
        if self.serial_batch is not None:
            return self.serial_batch * min(jobs, BATCHES_PER_WORKER * cpus)
        return jobs * (self.serial_job or 0.0)


def costs(a: Sweep, b: Sweep, workers: int) -> Costs:
    marginal = (b.wall - a.wall) / (b.jobs - a.jobs)
    task = (b.task - a.task) / (b.jobs - a.jobs)
    serial_job = serial_batch = None
    if b.batches:  # the launching process's work grows with the batches, not the jobs
        serial_batch = b.serial / b.batches if b.serial is not None else None
    elif a.serial is not None and b.serial is not None:
        serial_job = (b.serial - a.serial) / (b.jobs - a.jobs)
    per_core = marginal * workers
    startup = a.wall - a.jobs * marginal
    return Costs(marginal, per_core, task, per_core - task, serial_job, serial_batch, startup)


def projected(c: Costs, jobs: int, job_s: float, machines: int, cores: int) -> float:
    spread = jobs * (job_s + c.overhead) / (machines * cores)
    return c.startup + max(spread, c.serial(jobs, machines * cores))


def _minutes(seconds: float) -> str:
    return f"{seconds / 60:7.1f} min" if seconds < 6000 else f"{seconds / 3600:7.1f} h  "


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", default="20,100", help="the two sweep sizes, e.g. 20,100")
    parser.add_argument("--launchers", default=",".join(LAUNCHERS))
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--full-jobs", type=int, default=11000)
    parser.add_argument("--job-s", type=float, default=FULL_JOB_S, help="CPU s of work a job")
    parser.add_argument("--cores", type=int, default=os.cpu_count() or 1, help="a machine's")
    parser.add_argument("--machines", default="1,2,4,8,16,64")
    parser.add_argument("--repeat", type=int, default=1, help="sweeps of each size; the quickest")
    args = parser.parse_args(argv)
    try:
        small, large = (int(x) for x in args.jobs.split(","))
        machines = [int(x) for x in args.machines.split(",")]
    except ValueError:
        parser.error("--jobs takes two counts (e.g. 20,100), --machines counts (e.g. 1,4)")
    if not 0 < small < large:
        parser.error("--jobs: two counts, the first smaller")
    if args.repeat < 1 or args.workers < 1 or args.cores < 1 or min(machines, default=0) < 1:
        parser.error("--repeat, --workers, --cores and --machines take counts of at least 1")
    chosen = [x for x in args.launchers.split(",") if x]
    unknown = [x for x in chosen if x not in LAUNCHERS]
    if unknown:
        parser.error(f"--launchers: unknown {', '.join(unknown)} (known: {', '.join(LAUNCHERS)})")
    if importlib.util.find_spec("ray") is None:
        dropped = [x for x in chosen if x != "mirrorsim"]
        chosen = ["mirrorsim"]
        print(f"ray_scale: Ray is not installed (pip install 'mirrorsim[ray]'): {dropped} left out")
    measured: dict[str, Costs] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for launcher in chosen:
            runs = []
            for n in (small, large):
                tries = []
                for r in range(args.repeat):  # the quickest: the least disturbed by other load
                    folder = Path(tmp) / f"{launcher}-{n}-{r}"
                    folder.mkdir()
                    tries.append(sweep(launcher, n, args.workers, folder))
                runs.append(min(tries, key=lambda s: s.wall))
            measured[launcher] = costs(*runs, args.workers)
    print(
        f"tiny fig5_6 jobs ({' '.join(TINY[1:])}): sweeps of {small} and {large}, "
        f"{args.workers} workers each, on {os.cpu_count()} cores"
    )
    print(
        f"  {'launcher':<14} {'marginal wall':>13} {'per core':>9} {'task':>7} {'overhead':>9} "
        f"{'serial':>9} {'start-up':>9}   (seconds a job; serial: in the launching process)"
    )
    for name, c in measured.items():
        serial = "-"
        if c.serial_job is not None:
            serial = f"{c.serial_job * 1000:.1f} ms"
        elif c.serial_batch is not None:
            serial = f"{c.serial_batch * 1000:.1f} ms/b"
        print(
            f"  {name:<14} {c.marginal:13.3f} {c.per_core:9.3f} {c.task:7.3f} {c.overhead:9.3f} "
            f"{serial:>9} {c.startup:9.1f}   {LAUNCHERS[name][0]}"
        )
    base = measured.get("mirrorsim")
    if base is not None:
        for name, c in measured.items():
            if name != "mirrorsim":
                print(
                    f"  {name} / mirrorsim: overhead a job {c.overhead / base.overhead:.2f}x, "
                    f"cost per core {c.per_core / base.per_core:.2f}x"
                )
    print(
        f"projected: {args.full_jobs} fig5_6 jobs of {args.job_s:.2f} CPU s of work each, "
        f"machines of {args.cores} cores (start-up + the larger of the work spread out and "
        "the launching process's serial work)"
    )
    print("  " + f"{'machines':>8}" + "".join(f"{n:>16}" for n in measured))
    for k in machines:
        cells = []
        for name, c in measured.items():
            if name == "mirrorsim" and k > 1:
                cells.append(f"{'(one machine)':>16}")
            else:
                wall = projected(c, args.full_jobs, args.job_s, k, args.cores)
                cells.append(f"{_minutes(wall):>16}")
        print("  " + f"{k:>8}" + "".join(cells))
    for name, c in measured.items():
        if c.serial_job and c.serial_job > 0:
            cap = 1 / c.serial_job
            useful = (args.job_s + c.overhead) / c.serial_job / args.cores
            print(
                f"  {name}: the launching process sends at most {cap:.0f} jobs/s: "
                f"beyond ~{useful:.0f} machines more add nothing"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
