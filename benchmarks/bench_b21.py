"""Benchmark the B21 world: steps per second (physics + 20 sonar rays), both sonar models.

    .venv/bin/python benchmarks/bench_b21.py [--steps 6000] [--repeats 3]

Prints, for the record phase (robot + human + camera + scripted controllers) and the recall phase
(robot alone, hand-crafted controller), the world steps per second with the analytic sonar (the
default) and with pymunk ray casts, their ratio, the bare sonar cost per snapshot, the largest
difference between the two sonar models' readings over a long walk (they must agree), and the
world time of a full default run (10000 record + 3 x 6000 recall steps).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _mirrorsim_plugins.b21 import B21Config, B21World

from mirrorsim.testing import rollout as run_episode


def best_of(repeats: int, fn) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def steps_per_second(model: str, phase: str, steps: int, repeats: int) -> float:
    world = B21World(B21Config(sonar_model=model))
    controller = world.baselines()["handcrafted"] if phase == "recall" else None
    return steps / best_of(repeats, lambda: run_episode(world, phase, steps, 0, controller))


def sonar_cost(repeats: int, n: int = 20000) -> tuple[float, float]:
    world = B21World(B21Config())
    world.initialize_episode("record", 0, np.random.default_rng(0))
    sonar, space, size = world.sonar, world.arena.space, world.config.arena_size
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(0.3, size - 0.3, (n, 2)), rng.uniform(-np.pi, np.pi, n)])

    def analytic():
        for x, y, h in poses:
            sonar.analytic(x, y, h, size)

    def raycast():
        for x, y, h in poses:
            sonar.raycast(space, x, y, h)

    return best_of(repeats, analytic) / n * 1e6, best_of(repeats, raycast) / n * 1e6


def agreement(steps: int) -> float:
    """Max |analytic - raycast| over the noise-free readings along a recorded walk."""
    world = B21World(B21Config(sonar_noise=0.0))
    trace = run_episode(world, "record", steps, seed=3)
    world.initialize_episode("record", 0, np.random.default_rng(0))
    sonar, space, size = world.sonar, world.arena.space, world.config.arena_size
    worst = 0.0
    for x, y, h in zip(trace["x"], trace["y"], trace["heading"], strict=True):
        a = sonar.analytic(x, y, h, size)
        r = sonar.raycast(space, x, y, h)
        worst = max(worst, float(np.abs(a - r).max()))
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"B21 world, {args.steps} steps per measurement, best of {args.repeats}")
    print(f"{'phase':8s} {'analytic steps/s':>17s} {'raycast steps/s':>16s} {'ratio':>6s}")
    rates = {}
    for phase in ("record", "recall"):
        a = steps_per_second("analytic", phase, args.steps, args.repeats)
        r = steps_per_second("raycast", phase, args.steps, args.repeats)
        rates[phase] = (a, r)
        print(f"{phase:8s} {a:17.0f} {r:16.0f} {a / r:6.2f}")
    ua, ur = sonar_cost(args.repeats)
    print(
        f"sonar snapshot (20 rays): analytic {ua:.1f} us, raycast {ur:.1f} us, ratio {ur / ua:.2f}"
    )
    print(f"max |analytic - raycast| over a 10000-step walk: {agreement(10000):.2e} m")
    for model, k in (("analytic", 0), ("raycast", 1)):
        full = 10000 / rates["record"][k] + 3 * 6000 / rates["recall"][k]
        print(f"full default run (10000 record + 3 x 6000 recall steps), {model}: {full:.2f} s")


if __name__ == "__main__":
    main()
