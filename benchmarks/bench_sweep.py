"""A reduced paper sweep three ways, side by side: naive live simulation, the project's way, and
the project's way without the controls; then the issue-13 ratios from that one run.

    python benchmarks/bench_sweep.py                      # fig5_6: 6 novelty values x 4 seeds
    python benchmarks/bench_sweep.py --no-naive           # the same without the (slow) naive loop
    python benchmarks/bench_sweep.py --experiment fig9    # the B21 sweep instead
    python benchmarks/bench_sweep.py --novelty 0.15,0.3 --seeds 2

* **naive**: a plain loop over the jobs in one process; each job simulates the demonstration live
  again (a fresh dataset folder per job, so nothing is reused), then learns and recalls.
* **project**: ``mirrorsim -m +experiment=<name> ...`` as a user types it: the mirrorsim
  launcher (jobs in batches, one worker per core), the demonstration recorded once into the sweep
  folder (its episodes shared out between the workers) and replayed by every job; and the same
  with ``controls=[]``.

Both give the same networks and measures (same seeds, same recording): the script checks it. From
three sweeps each way (2 novelty values x 2 seeds; all values x the same 2 seeds; all values x
``--seeds``), which share their fixed costs (start-up, the one recording, the report), come CPU
seconds (the sweep's processes' own: a shared machine's load inflates wall seconds, not these): a
job's marginal cost on one core (the launcher's work between jobs counts) and a seed's (what its
first job makes for the others: ``snapshot``, the constants, the ``nearest`` search), with and
without the controls, and from them the full sweep's work and the controls' share of it, a job
against 9000 bare ``mj_step`` calls of the humanoid's model timed in the same run (fig5_6), and the
full sweep's wall time extrapolated (the smallest sweep's wall plus the rest of the work over the
cores). The sweeps run on one worker: each seed's shared results are then made once, as in a full
sweep, where a small one on two workers would make some twice; with one BLAS thread, as a full
sweep's workers have (``ONE_BLAS_THREAD``). A job's cost outside its task is timed apart, Hydra's
``run_job`` against the mirrorsim launcher's, interleaved in one process.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import mirrorsim  # noqa: E402

FULL = {"fig5_6": ("humanoid", 22 * 50), "fig9": ("b21", 15 * 5)}
DEFAULT_NOVELTY = {"fig5_6": "0.4,0.58,0.68,0.74,0.78,0.815", "fig9": "0.1,0.2,0.3,0.4,0.46,0.5"}
#: the full sweeps' seeds (what each seed's shared results are made for once)
FULL_SEEDS = {"fig5_6": 50, "fig9": 5}
#: A full sweep's worker has one BLAS thread (joblib gives each of its n_jobs = cores workers
#: cores // n_jobs); a one-worker sweep runs its jobs in the launching process, whose idle BLAS
#: threads would spin on the other core (measured: +0.45 CPU s a job, no wall time). So the
#: one-worker sweeps here get what a full sweep's workers get.
ONE_BLAS_THREAD = {k: "1" for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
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


def project(experiment: str, novelties: list[str], seeds: int, folder: Path, *extra: str):
    mirrorsim_cli = Path(sys.executable).parent / "mirrorsim"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(
        [
            str(mirrorsim_cli),
            "-m",
            f"+experiment={experiment}",
            f"attention.novelty={','.join(novelties)}",
            f"seed=range(0,{seeds})",
            *extra,
        ],
        cwd=folder,
        check=True,
        capture_output=True,
        text=True,
        env={**os.environ, **ONE_BLAS_THREAD},
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # the CPU time of the sweep's processes (the launcher's workers are its children): what a
    # shared machine's other load does not inflate as it does the wall time
    cpu = sum(getattr(after, k) - getattr(before, k) for k in ("ru_utime", "ru_stime"))
    (summary,) = folder.glob("runs/sweeps/*/summary.csv")  # the sweep ended with its report
    rows = {}
    for path in summary.parent.glob("*/metrics.json"):  # each job's own record
        r = json.loads(path.read_text())
        r["dataset_recorded"] = str(r.get("dataset_recorded"))
        rows[float(r["novelty"]), int(r["seed"])] = r
    return wall, rows, cpu


def costs(a: tuple, b: tuple, c: tuple, seeds: int) -> tuple[float, float]:
    """(A job's marginal cost on one core, a seed's): CPU seconds from three sweeps that share
    their fixed costs (start-up, the recording, the report): ``a`` 2 novelty values x 2 seeds,
    ``b`` all values x the same 2 seeds (only jobs more: what each seed's first job makes for the
    others, its ``snapshot``, constants and ``nearest`` search, is in both), ``c`` all values x
    ``seeds`` seeds (seeds more)."""
    job = (b[2] - a[2]) / (len(b[1]) - len(a[1]))
    seed = (c[2] - b[2] - (len(c[1]) - len(b[1])) * job) / (seeds - 2)
    return job, seed


def launcher_per_job(jobs: int = 40) -> tuple[float, float]:
    """CPU seconds a job costs outside its task: (Hydra's way: ``load_sweep_config`` and
    ``run_job``, as the joblib and basic launchers run a job; the mirrorsim launcher's:
    :class:`mirrorsim.application.batch.JobConfig` moved to the job and
    :func:`mirrorsim.application.batch.run_one`), each over ``jobs`` jobs of fig5_6 with a task that
    does nothing, interleaved in one process."""
    from hydra._internal.callbacks import Callbacks
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.utils import run_job
    from hydra.types import HydraContext, RunMode
    from omegaconf import open_dict

    from mirrorsim.application import batch
    from mirrorsim.application import execute as app

    app.registry()
    with tempfile.TemporaryDirectory() as tmp:
        GlobalHydra.instance().clear()
        h = Hydra.create_main_hydra2("mirrorsim", create_config_search_path(str(app.conf_dir())))
        sweep = ["+experiment=fig5_6", f"hydra.sweep.dir={tmp}"]
        master = h.compose_config("config", sweep, RunMode.MULTIRUN, with_log_configuration=False)
        context = HydraContext(config_loader=h.config_loader, callbacks=Callbacks(master))
        overrides = [
            ["+experiment=fig5_6", "attention.novelty=0.5", f"seed={s}"] for s in range(jobs)
        ]
        job = batch.JobConfig(context, master, overrides[0])

        def ours(i):
            job.move_to(overrides[i])
            batch.run_one(job, i, context, lambda cfg: None)

        def hydras(i):
            cfg = context.config_loader.load_sweep_config(master, overrides[i])
            with open_dict(cfg):
                cfg.hydra.job.id, cfg.hydra.job.num = f"mirrorsim_{i}", i
            HydraConfig.instance().set_config(cfg)
            run_job(
                hydra_context=context,
                config=cfg,
                task_function=lambda cfg: None,
                job_dir_key="hydra.sweep.dir",
                job_subdir_key="hydra.sweep.subdir",
            )

        spent = {ours: 0.0, hydras: 0.0}
        for i in range(jobs):
            for way in (hydras, ours):
                t0 = time.process_time()
                way(i)
                spent[way] += time.process_time() - t0
        GlobalHydra.instance().clear()
    return spent[hydras] / jobs, spent[ours] / jobs


def bare_mj_step_s(steps: int) -> float:
    """Seconds of ``steps`` bare ``mujoco.mj_step`` calls of the humanoid world's model,
    replaying a demonstration's torques (``bench_humanoid.py``'s measure)."""
    sys.path.insert(0, str(Path(__file__).parent))
    from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld
    from bench_humanoid import bench_raw_perform, record_torques

    world = HumanoidWorld(HumanoidConfig())
    torques, welds = record_torques(world, steps)
    seconds = float("inf")
    for _ in range(3):
        t0 = time.process_time()
        bench_raw_perform(world, torques, welds)
        seconds = min(seconds, time.process_time() - t0)
    world.close()
    return seconds


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", choices=sorted(FULL), default="fig5_6")
    parser.add_argument("--novelty", help="comma-separated novelty values")
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--no-naive", action="store_true", help="skip the naive loop")
    args = parser.parse_args(argv)
    world, full_jobs = FULL[args.experiment]
    novelties = (args.novelty or DEFAULT_NOVELTY[args.experiment]).split(",")
    jobs = len(novelties) * args.seeds
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        a = None
        if not args.no_naive:
            (tmp / "naive").mkdir()
            t_naive, a = naive(world, novelties, args.seeds, tmp / "naive")
        runs = {}
        plan = {"a": (novelties[:2], 2), "b": (novelties, 2), "c": (novelties, args.seeds)}
        for label, extra in (("controls", ()), ("bare", ("controls=[]",))):
            for part, (values, seeds) in plan.items():
                folder = tmp / f"{label}-{part}"
                folder.mkdir()
                # one worker: each seed's shared results made once, by its first job, as in the
                # full sweep (two workers starting on one seed's jobs at once would both make
                # them: a small sweep would then overstate a job's cost)
                one = "hydra.launcher.n_jobs=1"
                runs[label, part] = project(args.experiment, values, seeds, folder, one, *extra)
        physics = bare_mj_step_s(9000) if world == "humanoid" else None
    t_project, b, _ = runs["controls", "c"]
    t_bare = runs["bare", "c"][0]
    same = a is None or (
        a.keys() == b.keys()
        and all(
            abs(float(a[k][m]) - float(b[k][m])) <= 1e-9 * max(1.0, abs(float(a[k][m])))
            for k in a
            for m in COMPARED
            if m in a[k]
        )
    )
    per_job, per_seed = costs(*(runs["controls", p] for p in "abc"), args.seeds)
    bare_job, bare_seed = costs(*(runs["bare", p] for p in "abc"), args.seeds)
    t_small, small, _ = runs["controls", "a"]
    seeds_full = FULL_SEEDS[args.experiment]
    work = (full_jobs - len(small)) * per_job + (seeds_full - 2) * per_seed
    bare_work = (full_jobs - len(small)) * bare_job + (seeds_full - 2) * bare_seed
    full = t_small + work / cores
    try:
        hydra_job, our_job = launcher_per_job()
    except ImportError:  # code from before the mirrorsim launcher (a baseline run)
        hydra_job = our_job = float("nan")
    print(
        f"reduced {args.experiment}: {len(novelties)} novelty values x {args.seeds} seeds = "
        f"{jobs} jobs of world {world} (and sweeps of {len(small)} and {2 * len(novelties)} for "
        f"the marginal costs), {cores} cores"
    )
    print("  (one run on a shared machine: compare the ratios and CPU seconds, not wall seconds)")
    if a is not None:
        naive_job = t_naive / jobs
        print(f"  naive loop, live demonstration per job : {t_naive:8.1f} s wall")
    print(f"  project (record once, replay, batches) : {t_project:8.1f} s wall on one worker")
    print(f"  project without controls (controls=[]) : {t_bare:8.1f} s wall on one worker")
    if a is not None:
        print(f"  ratio naive / project                  : {t_naive / t_project:8.2f}x")
        print(f"  same networks and measures             : {'yes' if same else 'NO'}")
    print(
        f"  a job's marginal cost on one core: {per_job:.2f} CPU s ({bare_job:.2f} without "
        f"controls: +{(per_job / bare_job - 1) * 100:.0f}%); a seed's shared results: "
        f"{per_seed:.2f} CPU s ({bare_seed:.2f})"
    )
    print(
        f"  the full {args.experiment}'s work: {work / 60:.1f} CPU min, {bare_work / 60:.1f} "
        f"without controls: controls +{(work / bare_work - 1) * 100:.0f}% (target <= +20%)"
    )
    print(
        f"  a job's cost outside its task (config, .hydra/ record, log, callbacks), fig5_6: "
        f"Hydra's run_job {hydra_job * 1000:.0f} ms, mirrorsim launcher {our_job * 1000:.0f} ms "
        f"CPU (ratio {hydra_job / our_job:.1f}x; target <= 50 ms)"
    )
    if physics is not None:
        print(
            f"  9000 bare mj_step of the model: {physics:.2f} CPU s; a job = "
            f"{per_job / physics:.1f}x that (target <= 2.5x), {bare_job / physics:.1f}x "
            "without controls"
        )
    target = {"fig5_6": 4 * 60, "fig9": 30}[args.experiment]
    line = (
        f"  full {args.experiment} ({full_jobs} jobs) extrapolated (the {len(small)}-job sweep's "
        f"wall + the other jobs' and seeds' work / cores): {full / 60:.1f} min wall (target <= "
        f"{target / 60:.1f} min)"
    )
    if a is not None:
        naive_full = full_jobs * naive_job
        line += f", naive {naive_full / 60:.0f} min, ratio {naive_full / full:.1f}x"
    print(line)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
