"""Benchmark the Gymnasium environments: the mirror policy in the Gymnasium loop against the same
run's own recall (the same steps, the same numbers), and the environments under random actions.

    .venv/bin/python benchmarks/bench_envs.py [--steps 3000] [--repeats 3]

For each world, one short run (reduced learning, one recall episode of ``--steps``) is made in a
temporary folder; then prints steps per second of (a) ``Run.recall`` of the policy's relearnt run,
(b) the Gymnasium loop ``env.step(policy.act(obs))`` (through ``gymnasium.make``'s wrappers), and
(c) ``env.step`` alone under random actions, with the ratio (b) / (a): what the Gymnasium loop
costs against mirrorsim's own recall.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "disable")

import mirrorsim  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))  # its siblings, run from a checkout
from _timing import best_of  # noqa: E402

WORLDS = {
    "b21": ["+world=b21", "attention.novelty=0.3", "world.learn.steps=4000"],
    "humanoid": [
        "+world=humanoid",
        "attention.novelty=0.5",
        "world.learn.episodes=3",
        "world.learn.steps=1500",
    ],
}


def gym_loop(policy, env) -> None:
    obs, info = env.reset(seed=policy.seed)
    policy.reset(info["episode"])
    done = False
    while not done:
        obs, _, terminated, truncated, _ = env.step(policy.act(obs))
        done = terminated or truncated


def random_loop(env) -> None:
    env.reset(seed=0)
    env.action_space.seed(0)
    done = False
    while not done:
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        done = terminated or truncated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for world, overrides in WORLDS.items():
            lengths = [f"world.recall.steps={args.steps}", "world.recall.episodes=1"]
            run_dir = Path(tmp) / world
            mirrorsim.run(
                [*overrides, *lengths, "controls=[]", "figures=false", f"datasets_dir={tmp}"],
                run_dir=run_dir,
            )
            policy = mirrorsim.policy(run_dir)
            env = policy.make_env()
            recall = args.steps / best_of(args.repeats, policy.run.recall)
            loop = args.steps / best_of(args.repeats, functools.partial(gym_loop, policy, env))
            alone = args.steps / best_of(args.repeats, functools.partial(random_loop, env))
            print(
                f"{world:9s} recall {recall:9.0f} steps/s | Gymnasium loop with the policy "
                f"{loop:9.0f} steps/s ({loop / recall:.2f} x recall) | env.step, random actions "
                f"{alone:9.0f} steps/s"
            )
            env.close()
            policy.close()


if __name__ == "__main__":
    main()
