"""Humanoid world speed and PID tracking, printed beside raw MuJoCo on the same model.

    .venv/bin/python benchmarks/bench_humanoid.py [--steps 20000] [--repeats 3]

Speed: world steps per second (``HumanoidWorld.step``: PID for both humanoids + physics + the
boundary conditions; and the whole per-step loop a recall runs: observe, demonstrator, act, step,
trace) beside raw ``mujoco.mj_step`` on the same compiled model, best of ``--repeats``, and their
ratio (target: step() >= 0.5 x raw).

Learning: steps per second of the learning phase replaying a recorded demonstration (perception
scaling + noise, then the mirror system's learn step: GWR and motor schemas), as a run does it.

Tracking: a step of the 11 postural targets from the start posture (the demonstrator's joints,
imitator mirrored); per joint the overshoot, the 2 % settling time and the error left after 1 s.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid.model import JOINTS, NJ  # noqa: E402

STEP = np.array([0.2, 0.3, 0.3, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5])


def best(fn, repeats: int) -> float:
    return min(fn() for _ in range(repeats))


def _episodes(world: HumanoidWorld, steps: int):
    """Yield once per step, starting a fresh recall episode every ``recall.steps`` steps."""
    rng = np.random.default_rng(0)
    length = world.config.recall.steps
    for i in range(steps):
        if i % length == 0:
            world.initialize_episode("recall", i // length, rng)
        yield i


def bench_raw_hold(world: HumanoidWorld, steps: int) -> float:
    """Bare mj_step from the start state, constant torques holding it against gravity."""
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[:] = world.data.qpos
    mujoco.mj_forward(m, d)
    d.ctrl[:] = d.qfrc_bias[: 2 * NJ]
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    elapsed = time.perf_counter() - t
    assert np.abs(d.qpos[: 2 * NJ] - world.data.qpos[: 2 * NJ]).max() < 0.5, "raw state drifted"
    return elapsed


def bench_step_hold(world: HumanoidWorld, steps: int) -> float:
    """HumanoidWorld.step() with both humanoids holding the start posture under PID."""
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    t = time.perf_counter()
    for _ in range(steps):
        world.step()
    return time.perf_counter() - t


def record_torques(world: HumanoidWorld, steps: int):
    """The torques and weld states of the demonstrator performing (imitator holding)."""
    torques = np.empty((steps, 2 * NJ))
    welds = np.empty((steps, world.model.neq), dtype=np.uint8)
    demo = world.demonstrator("recall")
    for i in _episodes(world, steps):
        world.act_demonstrator(demo(None, None))
        world.step()
        torques[i] = world.data.ctrl
        welds[i] = world.data.eq_active
    return torques, welds


def bench_raw_perform(world: HumanoidWorld, torques, welds) -> float:
    """Bare mj_step replaying the performing episodes' torques and weld switches."""
    m = world.model
    d = mujoco.MjData(m)
    length = world.config.recall.steps
    t = time.perf_counter()
    for i in range(len(torques)):
        if i % length == 0:
            world.initialize_episode("recall", i // length, np.random.default_rng(0))
            d.qpos[:] = world.data.qpos
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.ctrl[:] = torques[i]
        d.eq_active[:] = welds[i]
        mujoco.mj_step(m, d)
    return time.perf_counter() - t


def bench_step_perform(world: HumanoidWorld, steps: int) -> float:
    """act_demonstrator + HumanoidWorld.step() over performing episodes."""
    demo = world.demonstrator("recall")
    t = time.perf_counter()
    for _ in _episodes(world, steps):
        world.act_demonstrator(demo(None, None))
        world.step()
    return time.perf_counter() - t


def bench_loop(world: HumanoidWorld, steps: int) -> float:
    """The whole per-step loop of a recall: observe, demonstrator, act, step, trace."""
    rng = np.random.default_rng(0)
    demo = world.demonstrator("recall")
    t = time.perf_counter()
    for _ in _episodes(world, steps):
        obs = world.observe()
        world.act_demonstrator(demo(obs, rng))
        world.act_learner(None)
        world.before_step()
        world.step()
        world.after_step()
        world.trace()
    return time.perf_counter() - t


def tracking(world: HumanoidWorld) -> None:
    world.initialize_episode("record", 0, np.random.default_rng(0))
    dt = world.config.timestep * world.config.substeps
    for _ in range(500):  # settle at the start posture
        world.step()
    hold = np.abs(world.data.qpos[:NJ] - world.pid.target[:NJ]).max()
    target = world.pid.target[:NJ] + STEP
    world.pid.target[:NJ] = target
    n = int(round(1.0 / dt))
    err = np.empty((n, NJ))
    for k in range(n):
        world.step()
        err[k] = target - world.data.qpos[:NJ]
    print(f"PID hold error at the start posture after 1 s: {hold:.1e} rad (max over joints)")
    print(f"step response, dt = {dt * 1000:.1f} ms:")
    print(f"  {'joint':<13} {'step':>5} {'overshoot':>10} {'settle 2%':>10} {'error @1s':>10}")
    for j, name in enumerate(JOINTS):
        bad = np.flatnonzero(np.abs(err[:, j]) > 0.02 * STEP[j])
        settle = (bad.max() + 1) * dt if bad.size else 0.0
        over = max(0.0, -err[:, j].min()) / STEP[j] * 100
        print(f"  {name:<13} {STEP[j]:5.2f} {over:9.1f}% {settle:9.3f}s {abs(err[-1, j]):10.1e}")


def bench_learning(world: HumanoidWorld, episodes: int = 4) -> None:
    """Replay ``episodes`` recorded demonstration episodes into a fresh mirror system."""
    from _mirrorsim_plugins.perception import MinMaxConfig, MinMaxPerception
    from _mirrorsim_plugins.schemas import SingleTarget

    from mirrorsim.engine.mirror import MirrorSystem
    from mirrorsim.gwr import GrowWhenRequired
    from mirrorsim.testing import rollout

    steps = world.config.learn.steps
    stimuli = np.concatenate(
        [rollout(world, "record", steps, seed=e, trace=False)["stimulus"] for e in range(episodes)]
    )
    perception = MinMaxPerception(MinMaxConfig(name="minmax"), dim=world.stimulus_dim)
    start = time.perf_counter()
    perception.fit(stimuli)
    x = perception(stimuli, np.random.default_rng(0))
    mirror = MirrorSystem(GrowWhenRequired(dim=world.stimulus_dim), SingleTarget())
    for xi in x:
        mirror.learn(xi)
    elapsed = time.perf_counter() - start
    print(
        f"learning from a replayed dataset: {len(x) / elapsed:9.0f} steps/s "
        f"{elapsed / len(x) * 1e6:6.1f} us/step ({len(x)} steps, {len(mirror.attention)} nodes)"
    )


def recall_beside_physics(repeats: int, novelty: float) -> float:
    """A learnt run's recall step (``Run.recall``: 3 x 3000 steps of the paper's model), in the
    compiled loop (``plugins/humanoid/fused.py``, the default) and in the Python step loop
    (``compiled_recall=false``), beside bare ``mj_step`` calls of its own compiled model replaying
    the same episodes' torques and welds, timed in turn, best of ``repeats``; prints the three and
    returns the compiled loop's ratio to mj_step. Checks that both loops' traces are equal."""
    from _recall import recall_step_us

    _, steps, run = recall_step_us(["+world=humanoid", f"attention.novelty={novelty}", "seed=0"], 1)
    world = run.world
    torques, welds = record_torques(world, steps)
    raw_us = compiled_us = python_us = float("inf")
    traces = {}
    for _ in range(repeats):  # interleaved: a shared machine
        raw_us = min(raw_us, bench_raw_perform(world, torques, welds) / steps * 1e6)
        for compiled in (True, False):
            run.compiled_recall = compiled
            t0 = time.perf_counter()
            traces[compiled] = run.recall()
            us = (time.perf_counter() - t0) / steps * 1e6
            if compiled:
                compiled_us = min(compiled_us, us)
            else:
                python_us = min(python_us, us)
    same = all(
        np.array_equal(a[k], b[k])
        for a, b in zip(traces[True], traces[False], strict=True)
        for k in a
    )
    ratio = compiled_us / raw_us
    print(
        f"recall step of a learnt run (novelty {novelty}, {len(run.network)} nodes, {steps} "
        f"steps, best of {repeats}):\n"
        f"  bare mj_step of its model      {raw_us:6.1f} us\n"
        f"  compiled recall loop (default) {compiled_us:6.1f} us  ratio {ratio:.2f} "
        f"(target <= 1.5)\n"
        f"  Python step loop               {python_us:6.1f} us  ratio {python_us / raw_us:.2f}"
        f"  ({python_us / compiled_us:.1f}x the compiled loop)\n"
        f"  the two loops' traces: {'equal bit for bit' if same else 'DIFFERENT'}"
    )
    return ratio


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=21000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--novelty", type=float, default=0.5)
    parser.add_argument("--recall-only", action="store_true", help="only the recall vs mj_step")
    args = parser.parse_args()
    recall_beside_physics(args.repeats, args.novelty)
    from _recall import same_as_before

    same_as_before("humanoid")
    if args.recall_only:
        return
    world = HumanoidWorld(HumanoidConfig())
    n, r = args.steps, args.repeats
    torques, welds = record_torques(world, n)
    rows = [
        ("hold", "raw mujoco.mj_step", best(lambda: bench_raw_hold(world, n), r), None),
        ("hold", "HumanoidWorld.step()", best(lambda: bench_step_hold(world, n), r), 0),
        (
            "perform",
            "raw mujoco.mj_step",
            best(lambda: bench_raw_perform(world, torques, welds), r),
            None,
        ),
        ("perform", "act_demonstrator + step()", best(lambda: bench_step_perform(world, n), r), 2),
        ("perform", "full recall step loop", best(lambda: bench_loop(world, n), r), 2),
    ]
    print(
        f"humanoid world, {n} steps, best of {r}, timestep {world.config.timestep} s, "
        f"substeps {world.config.substeps}"
    )
    print("  hold: both humanoids still at the start posture; perform: the demonstrator's")
    print("  episodes (raw replays the same torques and weld switches on a copy of the data)")
    for scene, what, elapsed, raw in rows:
        line = (
            f"  {scene:<8} {what:<27} {n / elapsed:9.0f} steps/s {elapsed / n * 1e6:6.1f} us/step"
        )
        if raw is not None:
            line += f"  ratio to raw {rows[raw][2] / elapsed:.2f}"
            if rows.index((scene, what, elapsed, raw)) in (1, 3):
                line += " (target >= 0.5)"
        print(line)
    bench_learning(world)
    tracking(world)
    world.close()


if __name__ == "__main__":
    main()
