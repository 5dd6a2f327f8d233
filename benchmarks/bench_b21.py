"""Benchmark the B21 world: steps per second (physics + 20 sonar rays), both sonar models.

    .venv/bin/python benchmarks/bench_b21.py [--steps 6000] [--repeats 3]

Prints, for the record phase (robot + human + camera + scripted controllers) and the recall phase
(robot alone, hand-crafted controller), the world steps per second with the analytic sonar (the
default) and with pymunk ray casts, their ratio, the bare sonar cost per snapshot, the largest
difference between the two sonar models' readings over a long walk (they must agree), and the
world time of a full default run (10000 record + 3 x 6000 recall steps). First, a learnt run's
recall step, compiled (``plugins/b21/fused.py``) and in the Python loop, beside the bare physics
of its world (pymunk ``space.step`` plus the sonar casts), their ratios, and whether the two
loops' traces are the same bit for bit (``--recall-only``: only that).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from _mirrorsim_plugins.b21 import B21Config, B21World

from mirrorsim.testing import rollout as run_episode

sys.path.insert(0, str(Path(__file__).resolve().parent))  # its siblings, run from a checkout
from _timing import best_of  # noqa: E402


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


def bare_physics_us(world: B21World, steps: int, repeats: int, model: str) -> float:
    """Microseconds a step of bare pymunk ``space.step`` plus one sonar snapshot (``model``:
    ``raycast``, 20 pymunk segment queries, or ``analytic``) of the robot, on the world's space
    at the start of a recall episode, best of ``repeats``."""
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    arena, sonar, dt, size = world.arena, world.sonar, world.config.dt, world.config.arena_size
    space, robot = arena.space, arena.robot
    arena.drive(robot, world.config.forward_speed, 0.0)

    def loop():
        for _ in range(steps):
            space.step(dt)
            x, y, h = arena.pose(robot)
            if model == "raycast":
                sonar.raycast(space, x, y, h)
            else:
                sonar.analytic(x, y, h, size)

    return best_of(repeats, loop) / steps * 1e6


def recall_beside_physics(repeats: int, novelty: float) -> None:
    """A learnt run's recall step (``Run.recall``, the paper's model; the compiled loop and the
    Python loop, and each of the per-job controls a fig9 job runs) beside the bare physics of its
    world: ``space.step`` plus the sonar casts; prints them, their ratios, and whether the two
    loops' traces are the same bit for bit."""
    from _recall import recall_step_us

    recall_us, steps, run = recall_step_us(
        ["+world=b21", f"attention.novelty={novelty}", "seed=0"], repeats
    )
    world = run.world
    raycast = bare_physics_us(world, steps, repeats, "raycast")
    analytic = bare_physics_us(world, steps, repeats, "analytic")
    model = world.config.sonar_model
    timed: dict[str, dict[bool, float]] = {}
    same = True
    for name in ("mirror", "shuffled", "nearest"):
        traces = {}
        for compiled in (True, False):
            run.compiled_recall = compiled

            def recall(name=name, compiled=compiled, traces=traces):
                recaller = None if name == "mirror" else run.control_recaller(name)
                traces[compiled] = run.recall(recaller, name)

            timed.setdefault(name, {})[compiled] = best_of(repeats, recall) / steps * 1e6
        for a, b in zip(traces[True], traces[False], strict=True):
            same &= a.keys() == b.keys() and all(
                a[k].dtype == b[k].dtype and a[k].tobytes() == b[k].tobytes() for k in a
            )
    run.compiled_recall = True
    compiled_us, python_us = timed["mirror"][True], timed["mirror"][False]
    print(
        f"recall step of a learnt run (novelty {novelty}, {len(run.network)} nodes, {steps} "
        f"steps, {model} sonar): compiled {compiled_us:.1f} us (the first recalls, the "
        f"compiled code loaded by the first: {recall_us:.1f} us), Python loop {python_us:.1f} us "
        f"({python_us / compiled_us:.1f}x)"
    )
    print(
        f"  bare space.step + 20 sonar ray casts: {raycast:.1f} us, ratio "
        f"{compiled_us / raycast:.2f} (Python loop {python_us / raycast:.2f}; target <= 1.5); "
        "+ analytic sonar: "
        f"{analytic:.1f} us, ratio {compiled_us / analytic:.2f} (Python loop "
        f"{python_us / analytic:.2f})"
    )
    for name in ("shuffled", "nearest"):
        c, py = timed[name][True], timed[name][False]
        print(f"  the {name} control's recall step: compiled {c:.1f} us, Python loop {py:.1f} us")
    print(
        "  the compiled loop's traces (mirror, shuffled, nearest): "
        + ("the Python loop's bit for bit" if same else "DIFFERENT from the Python loop's")
    )
    if not same:
        raise SystemExit(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--novelty", type=float, default=0.3)
    ap.add_argument("--recall-only", action="store_true", help="only the recall vs the physics")
    args = ap.parse_args()
    recall_beside_physics(args.repeats, args.novelty)
    from _recall import same_as_before

    same_as_before("b21")
    if args.recall_only:
        return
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
