"""The ``nearest`` control's exact search on a run's own data, beside a full scan in the same run.

    python benchmarks/bench_nearest.py                 # the humanoid (fig5_6's run) and the B21
    python benchmarks/bench_nearest.py --world humanoid --repeats 5

For each world, one learnt run (``mirrorsim +world=<world> ...``: the humanoid as a fig5_6 job,
60000 learnt stimuli of 34-D; the B21's default run) and its ``nearest`` recall give the data:
the learnt stimuli and every recall step's perception. Then each perception's nearest stimulus
is searched again, in step order, each step from the last step's match as the recall does
(``Index.nearest``), and by a compiled full scan of every stimulus (the reference: the same
rows, checked); the best of ``--repeats`` of each, microseconds a search, and their ratio.
(Issue 24: docs/results.md.)
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")
for _blas in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_blas, "1")  # as a sweep's workers have

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _recall import learnt_run  # noqa: E402

RUNS = {
    "humanoid": ["+experiment=fig5_6", "attention.novelty=0.75", "seed=0"],
    "b21": ["+world=b21", "attention.novelty=0.3", "seed=0"],
}


def searched(world: str) -> tuple[np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """(the learnt stimuli, each recall episode's perceptions, their nearest rows) of the
    ``nearest`` recall of ``world``'s run."""
    with tempfile.TemporaryDirectory() as tmp:
        run = learnt_run(RUNS[world], Path(tmp))
    recaller = run.control_recaller("nearest")
    run.recall(recaller, "nearest")
    memo = recaller.memo_out()
    episodes = sorted(int(k.split("/")[1]) for k in memo if k.startswith("x/"))
    return (
        recaller.points,
        [memo[f"x/{e}"] for e in episodes],
        [memo[f"i/{e}"] for e in episodes],
    )


def _full_scan():
    from numba import njit

    @njit(cache=False)
    def scan(points, xs, out):  # every stimulus, every step: the lowest row of the nearest
        for t in range(xs.shape[0]):
            best, arg = math.inf, -1
            for i in range(points.shape[0]):
                s = 0.0
                for j in range(points.shape[1]):
                    g = points[i, j] - xs[t, j]
                    s += g * g
                if s < best:
                    best, arg = s, i
            out[t] = arg

    return scan


def indexed(index, xs: np.ndarray) -> np.ndarray:
    """Each perception's nearest row, in order, from the last step's match (as a recall)."""
    out = np.empty(len(xs), dtype=np.int64)
    last = -1
    for t, x in enumerate(xs):
        bound = math.inf
        if last >= 0:
            gap = index.points[last] - x
            bound = float(gap @ gap) * (1 + 1e-9)
        last = out[t] = index.nearest(x, bound)[0]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--world", choices=sorted(RUNS), action="append")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    from mirrorsim.controls.nearest.index import AXES, CHUNK, Index

    scan = _full_scan()
    for world in args.world or ["humanoid", "b21"]:
        points, episodes, rows = searched(world)
        t0 = time.perf_counter()
        index = Index(points)
        build = time.perf_counter() - t0
        xs = np.ascontiguousarray(np.concatenate(episodes))
        steps = len(xs)
        best_index = best_scan = math.inf
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            found = np.concatenate([indexed(index, x) for x in episodes])
            best_index = min(best_index, time.perf_counter() - t0)
            assert np.array_equal(found, np.concatenate(rows)), "not the recall's rows"
        full = np.empty(steps, dtype=np.int64)
        scan(points, xs[:2], full[:2])  # (compiled before it is timed)
        for _ in range(max(1, args.repeats - 1)):
            t0 = time.perf_counter()
            scan(points, xs, full)
            best_scan = min(best_scan, time.perf_counter() - t0)
        assert np.array_equal(full, found), "the index and the full scan disagree"
        us_index, us_scan = best_index / steps * 1e6, best_scan / steps * 1e6
        print(
            f"{world}: {len(points)} stimuli of {points.shape[1]}-D, {steps} searches "
            f"(index: {AXES} axes, chunks of {CHUNK}, built in {build:.3f} s)\n"
            f"  index {us_index:.1f} us a search, full scan {us_scan:.1f} us: "
            f"{us_scan / us_index:.1f}x faster, the same rows"
        )


if __name__ == "__main__":
    main()
