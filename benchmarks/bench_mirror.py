"""What the mirror activation costs the humanoid's recall (mirrorsim.engine.mirror_activation).

    .venv/bin/python benchmarks/bench_mirror.py [--repeats 3] [--episodes 4]

Learns one humanoid network (``--episodes`` demonstration episodes, novelty 0.5), then times the
learned recall (``world.recall.episodes`` x 3000 steps) with ``mirror_activation`` on and off,
best of ``--repeats``, and prints the cost per recall step, the ratio, and the time of the
tracking-lag search and the measures after the recall. On a shared machine the two recalls'
difference is noisy; the added work alone (the per-step keeping of the self-view and the
episode's perception and recognition after it) is timed apart, per kind of recall.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")

from mirrorsim.application import execute as app  # noqa: E402
from mirrorsim.engine import mirror_activation  # noqa: E402

#: the recalls that recognise the self-view: (from_network, keep_views)
KINDS = {
    "learned (keeps the views)": (True, True),
    "shuffled": (True, False),
    "no network (recognised anew)": (False, False),
}


def added_work(run, from_network: bool, keep_views: bool, repeats: int) -> float:
    """Seconds per step of what the mirror activation adds to one recall episode."""
    world, steps = run.world, run.lengths.recall_steps
    world.initialize_episode("recall", 0, np.random.default_rng(0))

    class Learner:
        perceived = run.perception(world.observe().stimulus, np.random.default_rng(0))

    best = float("inf")
    for _ in range(repeats):
        rec = mirror_activation.SelfRecognition(
            run.network,
            run.perception,
            np.random.default_rng(1),
            Learner(),
            from_network,
            keep_views,
        )
        keep_own, keep_seen = rec.keepers(world.self_stimulus)
        winners = np.zeros(steps, dtype=np.int64)
        t0 = time.perf_counter()
        for _ in range(steps):
            keep_own()
            if keep_seen is not None:
                keep_seen()
        rec.finish(winners)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=4)
    args = parser.parse_args()
    overrides = [
        "+world=humanoid",
        "attention.novelty=0.5",
        f"world.learn.episodes={args.episodes}",
    ]
    reg = app.registry()
    cfg = app.compose(overrides)
    run = app.build_run(cfg, reg)
    try:
        run.learn(run.record())
        steps = run.lengths.recall_episodes * run.lengths.recall_steps
        best = {}
        for on in (False, True, False, True) * args.repeats:  # interleaved: drift hits both
            run.mirror_activation = on
            t0 = time.perf_counter()
            traces = run.recall()
            elapsed = time.perf_counter() - t0
            best[on] = min(best.get(on, elapsed), elapsed)
        t0 = time.perf_counter()
        m = mirror_activation.run_measures(traces, {}, run.mirror_views)
        measures_s = time.perf_counter() - t0
        added = {kind: added_work(run, *flags, args.repeats) for kind, flags in KINDS.items()}
    finally:
        run.world.close()
    off, on = best[False], best[True]
    print(f"humanoid recall, {len(run.network)} nodes, {steps} steps, best of {2 * args.repeats}")
    print(f"  mirror_activation=false: {off:.3f} s  ({1e6 * off / steps:.1f} us/step)")
    print(f"  mirror_activation=true:  {on:.3f} s  ({1e6 * on / steps:.1f} us/step)")
    print(f"  cost: {1e6 * (on - off) / steps:+.1f} us/step, ratio on/off {on / off:.3f}")
    print(f"  lag search + measures after the recall: {measures_s:.3f} s")
    print(f"  mirror_index {m['mirror_index']:.3f}, lag {m['mirror_lag_steps']} steps")
    print("  the added work alone, per recall step (best of repeats):")
    for kind, seconds in added.items():
        print(f"    {kind:28s} {1e6 * seconds:.1f} us/step")


if __name__ == "__main__":
    main()
