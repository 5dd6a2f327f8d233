"""Humanoid world speed and PID tracking, printed beside raw MuJoCo.

    .venv/bin/python benchmarks/bench_humanoid.py [--steps 20000] [--repeats 3]

Speed: world steps per second (``HumanoidWorld.step``: each body's PID + physics + the boundary
conditions, both bodies in record; and the whole per-step loop a recall runs: observe, act, step,
trace, the imitator alone, the demonstrator's performance replayed) beside raw ``mujoco.mj_step``:
of the whole two-humanoid scene (both bodies in one model, as the world simulated them before
issue 24: the yardstick the issues' targets name) and of the imitator's own model, best of
``--repeats``, and their ratio.

Learning: steps per second of the learning phase replaying a recorded demonstration (perception
scaling + noise, then the mirror system's learn step: GWR and motor schemas), as a run does it.

Tracking: a step of the 11 postural targets from the start posture (the demonstrator's joints,
imitator mirrored); per joint the overshoot, the 2 % settling time and the error left after 1 s.
"""

from __future__ import annotations

import argparse
import copy
import os
import time

os.environ.setdefault("MUJOCO_GL", "disable")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402
from _mirrorsim_plugins.humanoid.model import JOINTS, NJ  # noqa: E402

STEP = np.array([0.2, 0.3, 0.3, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5, 0.3, 0.5])


def best(fn, repeats: int) -> float:
    return min(fn() for _ in range(repeats))


def _episodes(world: HumanoidWorld, steps: int, phase: str = "record"):
    """Yield once per step, starting a fresh ``phase`` episode every ``recall.steps`` steps."""
    rng = np.random.default_rng(0)
    length = world.config.recall.steps
    for i in range(steps):
        if i % length == 0:
            world.initialize_episode(phase, i // length, rng)
        yield i


def _scene(world: HumanoidWorld) -> mujoco.MjModel:
    """A copy of the whole two-humanoid scene (both bodies in one model)."""
    return copy.copy(M.scene(world.config.timestep))


def bench_raw_hold(world: HumanoidWorld, steps: int) -> float:
    """Bare mj_step of the whole scene from the start state, constant torques holding it."""
    world.initialize_episode("record", 0, np.random.default_rng(0))
    m = _scene(world)
    d = mujoco.MjData(m)
    d.qpos[:] = world.scene_qpos()
    mujoco.mj_forward(m, d)
    d.ctrl[:] = d.qfrc_bias[: 2 * NJ]
    t = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    elapsed = time.perf_counter() - t
    assert np.abs(d.qpos[: 2 * NJ] - world.scene_qpos()[: 2 * NJ]).max() < 0.5, "raw drifted"
    return elapsed


def bench_step_hold(world: HumanoidWorld, steps: int) -> float:
    """HumanoidWorld.step() with both humanoids holding the start posture under PID (record)."""
    world.initialize_episode("record", 0, np.random.default_rng(0))
    t = time.perf_counter()
    for _ in range(steps):
        world.step()
    return time.perf_counter() - t


def record_torques(world: HumanoidWorld, steps: int):
    """The torques and weld states of the demonstrator performing (record episodes: both bodies
    simulated), the imitator holding: in the whole scene's order (demonstrator, imitator)."""
    torques = np.empty((steps, 2 * NJ))
    welds = np.empty((steps, 2), dtype=np.uint8)
    demo, imit = world.bodies
    controller = None
    for i in _episodes(world, steps):
        if i % world.config.recall.steps == 0:
            controller = world.demonstrator("record")
        world.act_demonstrator(controller(None, None))
        world.step()
        torques[i, :NJ], torques[i, NJ:] = demo.data.ctrl, imit.data.ctrl
        welds[i] = demo.data.eq_active[0], imit.data.eq_active[0]
    return torques, welds


def bench_raw_perform(world: HumanoidWorld, torques, welds) -> float:
    """Bare mj_step of the whole two-humanoid scene replaying the performing episodes' torques
    and weld switches (the yardstick: both bodies in one model)."""
    m = _scene(world)
    d = mujoco.MjData(m)
    length = world.config.recall.steps
    t = time.perf_counter()
    for i in range(len(torques)):
        if i % length == 0:
            world.initialize_episode("record", i // length, np.random.default_rng(0))
            d.qpos[:] = world.scene_qpos()
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.ctrl[:] = torques[i]
        d.eq_active[:] = welds[i]
        mujoco.mj_step(m, d)
    return time.perf_counter() - t


def bench_raw_imitator(world: HumanoidWorld, torques, welds) -> float:
    """Bare mj_step of the imitator's own model (all a recall simulates) replaying its half of
    the same torques and welds."""
    imit = world.bodies[1]
    m = copy.copy(imit.model)
    d = mujoco.MjData(m)
    length = world.config.recall.steps
    t = time.perf_counter()
    for i in range(len(torques)):
        if i % length == 0:
            world.initialize_episode("record", i // length, np.random.default_rng(0))
            d.qpos[:] = imit.data.qpos
            d.qvel[:] = 0.0
            mujoco.mj_forward(m, d)
        d.ctrl[:] = torques[i, NJ:]
        d.eq_active[0] = welds[i, 1]
        mujoco.mj_step(m, d)
    return time.perf_counter() - t


def bench_step_perform(world: HumanoidWorld, steps: int) -> float:
    """act_demonstrator + HumanoidWorld.step() over performing episodes (record: both bodies)."""
    t = time.perf_counter()
    controller = None
    for i in _episodes(world, steps):
        if i % world.config.recall.steps == 0:
            controller = world.demonstrator("record")
        world.act_demonstrator(controller(None, None))
        world.step()
    return time.perf_counter() - t


def bench_loop(world: HumanoidWorld, steps: int) -> float:
    """The whole per-step loop of a recall: observe, act, step, trace (the imitator simulated,
    the demonstrator's performance replayed: each episode's simulated once, before the timing)."""
    for _ in _episodes(world, steps, "recall"):  # (the performances made and kept)
        pass
    t = time.perf_counter()
    for _ in _episodes(world, steps, "recall"):
        world.observe()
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
    demo = world.bodies[0]
    hold = np.abs(demo.data.qpos[:NJ] - demo.pid.target).max()
    target = demo.pid.target + STEP
    demo.pid.target[:] = target
    n = int(round(1.0 / dt))
    err = np.empty((n, NJ))
    for k in range(n):
        world.step()
        err[k] = target - demo.data.qpos[:NJ]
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
    (``compiled_recall=false``), beside bare ``mj_step`` calls of the whole two-humanoid scene
    and of the imitator's own model replaying the same episodes' torques and welds, timed in
    turn, best of ``repeats``; prints them and returns the compiled loop's ratio to the scene's
    mj_step. Checks that both loops' traces are equal."""
    from _recall import recall_step_us

    _, steps, run = recall_step_us(["+world=humanoid", f"attention.novelty={novelty}", "seed=0"], 1)
    world = run.world
    torques, welds = record_torques(world, steps)
    raw_us = imit_us = compiled_us = python_us = float("inf")
    traces = {}
    run.recall()  # the demonstrator's performances simulated once (kept), as in a sweep's job
    for _ in range(repeats):  # interleaved: a shared machine
        raw_us = min(raw_us, bench_raw_perform(world, torques, welds) / steps * 1e6)
        imit_us = min(imit_us, bench_raw_imitator(world, torques, welds) / steps * 1e6)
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
        f"  bare mj_step, two-humanoid scene {raw_us:6.1f} us\n"
        f"  bare mj_step, imitator's model {imit_us:6.1f} us\n"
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
        (
            "perform",
            "raw mj_step, imitator model",
            best(lambda: bench_raw_imitator(world, torques, welds), r),
            None,
        ),
        ("perform", "full recall step loop", best(lambda: bench_loop(world, n), r), 4),
    ]
    print(
        f"humanoid world, {n} steps, best of {r}, timestep {world.config.timestep} s, "
        f"substeps {world.config.substeps}"
    )
    print("  hold: both humanoids still at the start posture; perform: the demonstrator's")
    print("  episodes (raw replays the same torques and weld switches on a copy of the whole")
    print("  two-humanoid scene, or of the imitator's own model: what a recall simulates)")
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
