"""Controls for the B21 rule inverse model: does the learnt network, or the rules, follow walls?

For each seed and novelty value it builds the run exactly as ``mirrorsim +world=b21
attention.novelty=N seed=S`` does (:func:`mirrorsim.app.build_run`), learns from the shared
recording, recalls (the learnt energy) and runs the world's baselines (``handcrafted``,
``random``). Then, under the same recall protocol and world seeds (``Run.recall_baseline``), it
drives the rule inverse model with NO network, the target given to the rules being

* ``nowall``: always the same recorded in-context snapshot of the no-wall state (the roomiest one);
* ``wallleft``: always the same recorded in-context snapshot with the wall on the left at the
  demonstrator's distance, parallel (``wall-left/good/parallel``, nearest to the demonstrator's
  rim distance and to 0 deg);
* ``snapshot``: a random recorded in-context snapshot, drawn afresh every step.

The controls do not depend on the novelty, so they run once per seed. Prints one row per novelty
value (means over the seeds) and, with ``--raw``, one per run; ``--json`` also writes them.

    .venv/bin/python benchmarks/b21_controls_probe.py --novelty 0.1 0.3 0.5 --seeds 5
    .venv/bin/python benchmarks/b21_controls_probe.py --fig9 --seeds 5      # fig9's thresholds
    .venv/bin/python benchmarks/b21_controls_probe.py ... world.human_cross_prob=0.5  # overrides
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from pathlib import Path

import numpy as np
from _mirrorsim_plugins.b21.rules import RuleInverseModel, perceive

from mirrorsim import app, datasets
from mirrorsim.cli import check_overrides, name_inverse_model

FIG9 = [0.05, 0.08, 0.1, 0.13, 0.16, 0.2, 0.23, 0.26, 0.3, 0.33, 0.36, 0.4, 0.43, 0.46, 0.5]
CONTROLS = ("nowall", "wallleft", "snapshot")


class FixedTarget:
    """A controller: the run's rule inverse model, fed ``pick(rng)`` instead of a node's vector."""

    def __init__(self, model: RuleInverseModel, pick, rng: np.random.Generator) -> None:
        self.model, self.pick = model, pick
        model.reset(rng)

    def __call__(self, observation, rng) -> int:
        return self.model.command(self.pick(rng), observation)


def control_targets(stimuli: np.ndarray, model: RuleInverseModel, wall_rim: float):
    """The constant no-wall and wall-left targets picked from the recorded in-context stimuli."""
    sonar, config = model.sonar, model.config
    nowall, best_room = None, -1.0
    wallleft, best_err = None, math.inf
    for x in stimuli:
        state, wall = perceive(sonar, x.tolist(), config)
        if state.side == "none" and x.min() > best_room:
            nowall, best_room = x, float(x.min())
        elif state.side == "left" and str(state).endswith("good/parallel"):
            err = abs(wall.distance - wall_rim) + abs(wall.convergence)
            if err < best_err:
                wallleft, best_err = x, err
    return nowall, wallleft


def one_seed(overrides: list[str], novelties: list[float], seed: int, tmp: str) -> list[dict]:
    reg = app.registry()
    rows = []
    controls: dict[str, float] = {}
    for novelty in novelties:
        ov = ["+world=b21", f"attention.novelty={novelty}", f"seed={seed}", "figures=false"]
        ov += overrides
        cfg = check_overrides(name_inverse_model(ov, reg), reg)
        run = app.build_run(cfg, reg)
        try:
            world, w = run.world, run.world.config
            h = app.world_hash(cfg.world)
            path = datasets.cache_path(Path(tmp), world.name, h, int(w.record_seed))
            expect = {"world": world.name, "config_hash": h, "record_seed": int(w.record_seed)}
            recording, _ = datasets.load_or_record_episodes(
                path, expect, run.record_episode, int(w.learn.episodes)
            )
            m = run.execute(recording)
            labels = world.node_labels(run.perception.to_world(run.network.weights))
            row = {
                "novelty": novelty,
                "seed": seed,
                "nodes": m["nodes"],
                "energy": m["energy"],
                "handcrafted": m["energy_handcrafted"],
                "random": m["energy_random"],
                "no_node": m["recall_no_node_fraction"],
                "triggers": m["avoidance_triggers"],
                "labels": {k: labels.count(k) for k in sorted(set(labels))},
            }
            if not controls:
                stimuli = recording.stimuli[recording.in_context]
                model = run.inverse_model
                wall_rim = w.wall_distance - w.robot_radius
                nowall, wallleft = control_targets(stimuli, model, wall_rim)
                picks = {
                    "nowall": lambda rng, x=nowall: x,
                    "wallleft": lambda rng, x=wallleft: x,
                    "snapshot": lambda rng, x=stimuli: x[rng.integers(len(x))],
                }
                for name in CONTROLS:
                    ctl = FixedTarget(model, picks[name], run.rng(f"recall/inverse_model/{name}"))
                    controls[name] = world.measure(run.recall_baseline(name, ctl))["energy"]
            row.update(controls)
            rows.append(row)
        finally:
            world.close()
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--novelty", type=float, nargs="+", default=[0.1, 0.3, 0.5])
    ap.add_argument("--fig9", action="store_true", help="conf/experiment/fig9.yaml's thresholds")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. N-1")
    ap.add_argument("--raw", action="store_true", help="also print every run")
    ap.add_argument("--json", type=Path, help="write the rows here")
    ap.add_argument("overrides", nargs="*", help="extra mirrorsim overrides")
    args = ap.parse_args()
    novelties = FIG9 if args.fig9 else args.novelty
    t0 = time.perf_counter()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            for r in one_seed(args.overrides, novelties, seed, tmp):
                rows.append(r)
                if args.raw:
                    print(
                        f"  nov {r['novelty']:.2f} seed {r['seed']} nodes {r['nodes']:3d} "
                        f"E {r['energy']:6.0f} nowall {r['nowall']:6.0f} "
                        f"wallleft {r['wallleft']:6.0f} snap {r['snapshot']:6.0f} "
                        f"hand {r['handcrafted']:6.0f} rand {r['random']:6.0f} "
                        f"no-node {r['no_node']:.1%} {r['labels']}",
                        flush=True,
                    )
    keys = ("nodes", "energy", "nowall", "wallleft", "snapshot", "handcrafted", "random", "no_node")
    print(f"overrides: {' '.join(args.overrides) or '(none)'}; seeds 0-{args.seeds - 1}")
    print(
        "novelty  nodes  learned  nowall  wallleft  snapshot  handcrafted  random  no-node  "
        "learned/snapshot  nowall/hand"
    )
    for novelty in novelties:
        sel = [r for r in rows if r["novelty"] == novelty]
        mean = {k: float(np.mean([r[k] for r in sel])) for k in keys}
        print(
            f"{novelty:7.2f}  {mean['nodes']:5.1f}  {mean['energy']:7.0f}  {mean['nowall']:6.0f}  "
            f"{mean['wallleft']:8.0f}  {mean['snapshot']:8.0f}  {mean['handcrafted']:11.0f}  "
            f"{mean['random']:6.0f}  {mean['no_node']:7.1%}  "
            f"{mean['energy'] / max(mean['snapshot'], 1):16.2f}  "
            f"{mean['nowall'] / mean['handcrafted']:11.2f}"
        )
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
