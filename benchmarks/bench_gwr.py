"""Microseconds per GWR learning step (``learn``, and compiled ``learn_sequence``) beside a
per-node-loop baseline.

Run ``python benchmarks/bench_gwr.py`` (about 30 s) or ``--quick`` (about 10 s).

For each network size N in {60, 500, 5000} and input dimension D in {20, 34}:

1. *Build*: learn from points scattered around N random centres in the unit cube, with a novelty
   threshold of 0.999 (every input is novel, so a node is inserted whenever the winner is
   habituated), edges that never expire and the marsland variant (no freezing or forgetting to
   slow growth down), until the network has N nodes; then set every edge age to 0 and max_age
   back to its default. Other parameters are the defaults.
2. *Time*: from that state (restored afresh for every repeat), learn a stream of points drawn near
   existing nodes (node + N(0, 0.01^2) per dimension) with the default novelty 0.3, so every step
   adapts, nothing is inserted, and N stays put (``N end`` shows it). One untimed warm-up pass,
   then the best of several repeats, ``time.perf_counter``, garbage collector off.

Columns: ``marom`` and ``marsland`` are this implementation's two variants, one ``learn`` call
per step (marom with its default forgetting, so part of the time nodes are frozen and skip the
move); ``seq m`` / ``seq M`` the same two through ``learn_sequence`` (the whole stream in one call,
the compiled loop the learning phase uses; same final state, checked); ``loop`` is the
baseline; ``x`` is ``loop / marsland`` (like for like: the baseline implements the marsland rules);
``deg`` is the mean node degree, which sets how many rows a step updates.

The baseline finds its winner the way the public reference gwr-tb (``AssociativeGWR.find_bmus``
and ``find_bs``) does: a Python loop over the nodes calling ``np.linalg.norm(w_i - x)`` for each,
then a scan for the best two; then it applies the same update rules per node (winner, then each
neighbour in a loop, as gwr-tb's ``update_neighbors``). Its edges are a dict of dicts rather
than gwr-tb's dense N x N matrices that age *all* edges every step, which if anything flatters
the baseline. After timing, the baseline's final state is checked against ours (marsland)
from the same start and stream, so both do the same work.
"""

from __future__ import annotations

import argparse
import gc
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout, uninstalled

from mirrorsim.gwr import GrowWhenRequired  # noqa: E402

TARGETS = "<= 10 us at N=60, D=34; >= 5x the loop baseline there; <= 60 us at N=5000"


# -- the baseline ----------------------------------------------------------------------------------
class LoopGWR:
    """Marsland's rules with gwr-tb's per-node winner search and per-neighbour update loop."""

    def __init__(self, net: GrowWhenRequired):
        state = net.state_dict()
        self.p = {k: state[k] for k in ("novelty", "firing_threshold", "eps_b", "eps_n")}
        self.tau_b, self.tau_n, self.alpha, self.h0 = net.tau_b, net.tau_n, net.alpha, net.h0
        self.max_age = net.max_age
        self.weights = [w.copy() for w in state["weights"]]
        self.habn = list(state["habituation"])
        self.edges: list[dict[int, int]] = [{} for _ in self.weights]
        for (i, j), age in zip(state["edges"].tolist(), state["edge_ages"].tolist(), strict=True):
            self.edges[i][j] = self.edges[j][i] = age

    def __len__(self) -> int:
        return len(self.weights)

    def find_bs(self, x):
        distances = np.zeros(len(self.weights))
        for i in range(len(self.weights)):  # gwr-tb: one np.linalg.norm per node
            distances[i] = np.linalg.norm(self.weights[i] - x)
        if distances[0] < distances[1]:
            b, s = 0, 1
        else:
            b, s = 1, 0
        for i in range(2, len(distances)):
            if distances[i] < distances[s]:
                if distances[i] < distances[b]:
                    s, b = b, i
                else:
                    s = i
        return b, distances[b], s

    def habituate(self, i, tau):
        self.habn[i] += (self.alpha * (self.h0 - self.habn[i]) - 1.0) / tau

    def learn(self, x):
        b, distance, s = self.find_bs(x)
        p = self.p
        if math.exp(-distance) < p["novelty"] and self.habn[b] < p["firing_threshold"]:
            self.edges[b].pop(s, None)
            self.edges[s].pop(b, None)
            self.weights.append((self.weights[b] + x) / 2.0)
            self.habn.append(self.h0)
            r = len(self.weights) - 1
            self.edges.append({b: 0, s: 0})
            self.edges[b][r] = self.edges[s][r] = 0
            return r
        self.edges[b][s] = self.edges[s][b] = 0
        self.weights[b] = self.weights[b] + p["eps_b"] * self.habn[b] * (x - self.weights[b])
        for i in self.edges[b]:  # gwr-tb's update_neighbors: one node at a time
            self.weights[i] = self.weights[i] + p["eps_n"] * self.habn[i] * (x - self.weights[i])
        self.habituate(b, self.tau_b)
        for i in self.edges[b]:
            self.habituate(i, self.tau_n)
        dead = []
        for i in self.edges[b]:
            self.edges[b][i] += 1
            self.edges[i][b] = self.edges[b][i]
            if self.edges[b][i] > self.max_age:
                dead.append(i)
        for i in dead:
            del self.edges[b][i], self.edges[i][b]
        orphans = sorted((i for i in dead if not self.edges[i]), reverse=True)
        for i in orphans:  # delete and renumber, as gwr-tb's remove_isolated_nodes
            del self.weights[i], self.habn[i], self.edges[i]
            self.edges = [{j - (j > i): a for j, a in nbrs.items()} for nbrs in self.edges]
            b -= b > i
        return b


# -- building and timing ---------------------------------------------------------------------------
def build(n: int, dim: int, seed: int) -> dict:
    """The state of a default network grown to ``n`` nodes (see the module docstring)."""
    rng = np.random.default_rng(seed)
    centres = rng.random((n, dim))
    # marsland while building: no freezing or forgetting to slow the growth down
    net = GrowWhenRequired(
        dim=dim, novelty=0.999, max_age=10**9, variant="marsland", capacity=2 * n, seed=seed
    )
    while len(net) < n:
        net.learn(centres[rng.integers(n)] + 0.05 * rng.standard_normal(dim))
    state = net.state_dict()
    state.update(variant="marom", max_age=50, edge_ages=np.zeros_like(state["edge_ages"]))
    return state


def restore(state: dict, **changes) -> GrowWhenRequired:
    return GrowWhenRequired.from_state_dict({**state, "novelty": 0.3, **changes})


def timed(stream, repeats: int, fresh, sequence: bool = False) -> tuple[float, int]:
    """Best microseconds per step over ``repeats`` passes of ``stream``, each on ``fresh()``:
    a ``learn`` call per step, or (``sequence``) one ``learn_sequence`` call for the stream.

    Also returns the network size at the end of the last pass.
    """
    best = math.inf
    array = np.array(stream)
    for attempt in range(repeats + 1):  # the first pass warms caches up and is not counted
        net = fresh()
        learn = net.learn
        gc.disable()
        try:
            start = time.perf_counter()
            if sequence:
                net.learn_sequence(array)
            else:
                for x in stream:
                    learn(x)
            elapsed = time.perf_counter() - start
        finally:
            gc.enable()
        if attempt:
            best = min(best, elapsed)
    return best / len(stream) * 1e6, len(net)


def measure(n: int, dim: int, quick: bool, seed: int = 0) -> dict:
    state = build(n, dim, seed)
    rng = np.random.default_rng(seed + 1)
    steps = (1000 if quick else 5000) if n < 5000 else (300 if quick else 2000)
    nodes = state["weights"]
    noise = 0.01 * rng.standard_normal((steps, dim))
    stream = list(nodes[rng.integers(len(nodes), size=steps)] + noise)
    repeats = 3 if quick else 7
    row = {"N": len(nodes), "D": dim, "deg": 2 * len(state["edges"]) / len(nodes)}
    for variant in ("marom", "marsland"):
        fresh = lambda v=variant: restore(state, variant=v)  # noqa: E731
        row[variant], row[f"N end {variant}"] = timed(stream, repeats, fresh)
        row[f"seq {variant}"], _ = timed(stream, repeats, fresh, sequence=True)
        stepped, at_once = fresh(), fresh()
        for x in stream:
            stepped.learn(x)
        at_once.learn_sequence(np.array(stream))
        row[f"seq same {variant}"] = all(
            np.array_equal(a, b)
            for a, b in zip(
                (stepped.weights, stepped.habituation, stepped.edges, stepped.edge_ages),
                (at_once.weights, at_once.habituation, at_once.edges, at_once.edge_ages),
                strict=True,
            )
        )
    # The baseline costs ~N x 2.5 us a step: give it fewer steps at large N.
    loop_steps = stream[: max(20, min(steps, 300_000 // n))]
    row["loop"], _ = timed(loop_steps, 1 if quick else 3, lambda: LoopGWR(restore(state)))
    row["x"] = row["loop"] / row["marsland"]
    # Same work: the baseline ends where we end, from the same start and stream.
    ours, theirs = restore(state, variant="marsland"), LoopGWR(restore(state))
    for x in loop_steps:
        ours.learn(x)
        theirs.learn(x)
    row["same"] = (
        len(ours) == len(theirs.weights)
        and np.allclose(ours.weights, np.array(theirs.weights), rtol=1e-12, atol=1e-12)
        and row["seq same marom"]
        and row["seq same marsland"]
    )
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer steps and repeats")
    args = parser.parse_args(argv)
    print(f"mirrorsim GWR learning cost, us per step ({'quick' if args.quick else 'full'} run)")
    print(f"targets: {TARGETS}")
    header = (
        f"{'N':>5} {'D':>3} {'deg':>5} {'marom':>8} {'marsland':>9} {'seq m':>7} {'seq M':>7}"
        f" {'loop':>9} {'x':>7} {'N end m/M':>11} same"
    )
    print(header)
    print("-" * len(header))
    rows = {}
    for n in (60, 500, 5000):
        for dim in (20, 34):
            r = measure(n, dim, args.quick)
            rows[n, dim] = r
            ends = f"{r['N end marom']}/{r['N end marsland']}"
            print(
                f"{r['N']:>5} {r['D']:>3} {r['deg']:>5.2f} {r['marom']:>8.2f} {r['marsland']:>9.2f}"
                f" {r['seq marom']:>7.2f} {r['seq marsland']:>7.2f} {r['loop']:>9.1f}"
                f" {r['x']:>6.1f}x {ends:>11} {'yes' if r['same'] else 'NO'}",
                flush=True,
            )
    small, large = rows[60, 34], rows[5000, 34]
    checks = [
        ("<= 10 us at N=60, D=34 (marom, learn per step)", small["marom"] <= 10),
        ("<= 10 us at N=60, D=34 (marsland, learn per step)", small["marsland"] <= 10),
        (
            "<= 10 us at N=60, D=34 (learn_sequence, both)",
            max(small["seq marom"], small["seq marsland"]) <= 10,
        ),
        (
            "<= 60 us at N=5000, D=34 (learn_sequence, both)",
            max(large["seq marom"], large["seq marsland"]) <= 60,
        ),
        (">= 5x the loop baseline at N=60, D=34", small["x"] >= 5),
        ("<= 60 us at N=5000, D=34 (marom)", large["marom"] <= 60),
        ("<= 60 us at N=5000, D=34 (marsland)", large["marsland"] <= 60),
        (
            "baseline, learn and learn_sequence end in the same state",
            all(r["same"] for r in rows.values()),
        ),
    ]
    print()
    for text, ok in checks:
        print(f"  {'holds ' if ok else 'MISSED'}  {text}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
