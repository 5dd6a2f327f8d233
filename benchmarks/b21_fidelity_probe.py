"""Fidelity probe for the B21 rule inverse model, without the mirror-system engine.

Records the demonstration (the robot following the human for ``learn.steps`` steps), keeps the
in-context sonar snapshots, picks ``k`` of them as stand-in "nodes" (k-means, or a random choice),
and in recall drives the robot with the rule inverse model, the nearest node to the current noisy
sonar being the target each step (optionally: no node, so wandering, when the nearest is farther
than a novelty radius). Prints the energy against the hand-crafted and the random baselines; the
target the engine will be checked against is imitator >= 0.6 x handcrafted and >= 2 x random.

    .venv/bin/python benchmarks/b21_fidelity_probe.py [--nodes 5 20 50] [--seeds 3]

With ``--engine 0.1 0.3 0.5`` it instead runs the whole mirror system (``mirrorsim.run``: record,
GWR learning at each novelty value, recall, baselines) in a temporary folder and prints the same
ratios, with the network sizes the novelty values gave.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _mirrorsim_plugins.b21 import B21Config, B21World, RuleInverseModel, RulesConfig

from mirrorsim.testing import rollout as run_episode


def kmeans(x: np.ndarray, k: int, rng: np.random.Generator, iters: int = 30) -> np.ndarray:
    """Plain Lloyd's k-means, initialised on k distinct samples."""
    centres = x[rng.choice(len(x), size=k, replace=False)].copy()
    for _ in range(iters):
        d = ((x[:, None, :] - centres[None, :, :]) ** 2).sum(-1)
        label = d.argmin(1)
        for j in range(k):
            members = x[label == j]
            if len(members):
                centres[j] = members.mean(0)
    return centres


class NearestNodeImitator:
    """Stand-in for perception -> attention -> schema -> inverse model, with fixed node vectors."""

    def __init__(self, nodes: np.ndarray, model: RuleInverseModel, radius: float | None):
        self.nodes = nodes
        self.model = model
        self.radius = radius
        self.winners: list[int] = []

    def __call__(self, observation, rng):
        d = np.sqrt(((self.nodes - observation.stimulus) ** 2).sum(1))
        j = int(d.argmin())
        if self.radius is not None and d[j] > self.radius:
            self.winners.append(-1)
            return self.model.command(None, observation)
        self.winners.append(j)
        return self.model.command(self.nodes[j], observation)


def engine(novelties: list[float], seeds: int) -> None:
    """The real pipeline at each novelty value (needs the mirrorsim engine)."""
    import tempfile

    import mirrorsim

    print("novelty  seed  nodes  energy  handcrafted  random  no-node  x handcrafted  x random  ok")
    with tempfile.TemporaryDirectory() as tmp:
        for novelty in novelties:
            for seed in range(seeds):
                m = mirrorsim.run(
                    [
                        "+world=b21",
                        f"attention.novelty={novelty}",
                        f"seed={seed}",
                        "figures=false",
                        f"datasets_dir={tmp}/datasets",
                    ],
                    run_dir=f"{tmp}/{novelty}-{seed}",
                ).metrics
                rh = m["energy"] / m["energy_handcrafted"]
                rr = m["energy"] / m["energy_random"] if m["energy_random"] > 0 else float("inf")
                ok = rh >= 0.6 and rr >= 2
                print(
                    f"{novelty:7.2f}  {seed:4d}  {m['nodes']:5d}  {m['energy']:6.0f}  "
                    f"{m['energy_handcrafted']:11.0f}  {m['energy_random']:6.0f}  "
                    f"{m['recall_no_node_fraction']:7.1%}  {rh:13.2f}  {rr:8.2f}  "
                    f"{'yes' if ok else 'NO'}",
                    flush=True,
                )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, nargs="+", default=[5, 10, 20, 50])
    ap.add_argument("--seeds", type=int, default=3, help="recall episodes (seeds) per setting")
    ap.add_argument("--choice", choices=["kmeans", "random"], default="kmeans")
    ap.add_argument(
        "--novelty-quantile",
        type=float,
        default=None,
        help="no winner when the nearest node is farther than this quantile of the recorded "
        "snapshots' nearest-node distances (e.g. 0.99); default: always a winner",
    )
    ap.add_argument(
        "--engine",
        type=float,
        nargs="+",
        metavar="NOVELTY",
        help="run the whole mirror system (mirrorsim.run) at these novelty values instead",
    )
    args = ap.parse_args()
    if args.engine:
        engine(args.engine, args.seeds)
        return
    config = B21Config()
    world = B21World(config)
    t0 = time.perf_counter()
    rec = run_episode(world, "record", config.learn.steps, seed=0)
    stimuli = rec["stimulus"][rec["in_context"]]
    print(
        f"record: {config.learn.steps} steps in {time.perf_counter() - t0:.2f} s, "
        f"{len(stimuli)} in context ({len(stimuli) / config.learn.steps:.1%})"
    )
    seeds = range(100, 100 + args.seeds)
    base = {}
    for name, controller in world.baselines().items():
        base[name] = world.measure(
            [
                run_episode(world, "recall", config.recall.steps, seed=s, controller=controller)
                for s in seeds
            ]
        )["energy"]
    print(f"handcrafted energy {base['handcrafted']:.0f}   random energy {base['random']:.0f}")
    print("nodes  choice   energy  triggers  no-node  x handcrafted  x random  ok")
    rng = np.random.default_rng(0)
    for k in args.nodes:
        if args.choice == "kmeans":
            nodes = kmeans(stimuli, k, rng)
        else:
            nodes = stimuli[rng.choice(len(stimuli), size=k, replace=False)]
        radius = None
        if args.novelty_quantile is not None:
            d = np.sqrt(((stimuli[:, None, :] - nodes[None]) ** 2).sum(-1)).min(1)
            radius = float(np.quantile(d, args.novelty_quantile))
        model = RuleInverseModel(RulesConfig(), world)
        traces, winners = [], []
        for s in seeds:
            model.reset(np.random.default_rng(s + 7))
            imitator = NearestNodeImitator(nodes, model, radius)
            traces.append(
                run_episode(world, "recall", config.recall.steps, seed=s, controller=imitator)
            )
            winners += imitator.winners
        m = world.measure(traces)
        rh = m["energy"] / base["handcrafted"]
        rr = m["energy"] / base["random"] if base["random"] > 0 else float("inf")
        ok = rh >= 0.6 and rr >= 2
        print(
            f"{k:5d}  {args.choice:7s} {m['energy']:7.0f}  {m['avoidance_triggers']:8.1f}  "
            f"{np.mean(np.array(winners) < 0):7.1%}  {rh:13.2f}  {rr:8.2f}  {'yes' if ok else 'NO'}"
        )


if __name__ == "__main__":
    main()
