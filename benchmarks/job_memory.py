"""A sweep's jobs in this one process, with its resident memory after each job and its peak.

    MUJOCO_GL=disable python benchmarks/job_memory.py -m +experiment=fig5_6 \
        'attention.novelty=0.5,0.75,0.8' 'seed=range(0,5)' hydra.sweep.dir=/tmp/mem

The arguments are ``mirrorsim``'s; the sweep runs on the ``mirrorsim`` launcher with one worker,
this process (``hydra.launcher.n_jobs=1`` is added), so each line is what a sweep worker holds
after that job (``VmRSS``) and the most it has held so far (``ru_maxrss``). A worker that keeps
what its jobs freed grows from seed to seed; one that gives it back stays flat. Give the sweep a
``datasets_dir`` of its own to measure the seeds' first jobs too (they make the shared results).
(Issue 24's memory: docs/results.md.)
"""

from __future__ import annotations

import resource
import sys


def _resident_mb() -> int:
    with open("/proc/self/status") as status:
        for line in status:
            if line.startswith("VmRSS"):
                return int(line.split()[1]) // 1024
    return -1


def main() -> None:
    from mirrorsim.application import batch
    from mirrorsim.application.cli import main as mirrorsim

    run_one = batch.run_one

    def measured(job, idx, *args, **kwargs):
        ret = run_one(job, idx, *args, **kwargs)
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024
        print(f"job {idx}: {_resident_mb()} MB after, {peak} MB peak", file=sys.stderr)
        return ret

    batch.run_one = measured
    sys.argv = ["mirrorsim", *sys.argv[1:], "hydra.launcher.n_jobs=1"]
    mirrorsim()


if __name__ == "__main__":
    main()
