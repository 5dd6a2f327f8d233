"""The scheduler and a whole run, on the README's example world: order, seeds, observer hooks."""

from __future__ import annotations

import numpy as np

import mirrorsim
from mirrorsim import hookimpl, plugins
from mirrorsim.engine.scheduler import Scheduler, derive_rng

OVERRIDES = ["+world=circle", "attention.novelty=0.9", "figures=false"]


def test_agents_step_in_the_order_they_were_added():
    order = []

    class A:
        def __init__(self, name):
            self.name = name

        def step(self):
            order.append(self.name)

    s = Scheduler()
    for name in "abc":
        s.add(A(name))
    s.step()
    s.step()
    assert order == list("abcabc") and s.steps == 2


def test_derived_generators_are_independent_and_stable():
    a1, a2, b = (
        derive_rng(5, "a").random(3),
        derive_rng(5, "a").random(3),
        derive_rng(5, "b").random(3),
    )
    assert np.array_equal(a1, a2) and not np.array_equal(a1, b)
    assert not np.array_equal(derive_rng(6, "a").random(3), a1)


def _strip(metrics):
    volatile = (
        "duration_s",
        "record_s",
        "learn_s",
        "recall_s",
        "baselines_s",
        "controls_s",
        "dataset_recorded",
    )
    return {k: v for k, v in metrics.items() if k not in volatile}


def test_same_seed_same_numbers_other_seed_other_numbers(circle, in_tmp):
    a = mirrorsim.run([*OVERRIDES, "seed=1"], run_dir=in_tmp / "a")
    b = mirrorsim.run([*OVERRIDES, "seed=1"], run_dir=in_tmp / "b")
    c = mirrorsim.run([*OVERRIDES, "seed=2"], run_dir=in_tmp / "c")
    assert _strip(a.metrics) == _strip(b.metrics)
    with np.load(a.run_dir / "network.npz") as na, np.load(b.run_dir / "network.npz") as nb:
        assert all(np.array_equal(na[k], nb[k]) for k in na.files)
    assert a.metrics["distance"] != c.metrics["distance"]
    # the recording is shared: only the first run recorded it
    assert a.metrics["dataset"] == c.metrics["dataset"]


def test_run_writes_its_artifacts(circle, in_tmp):
    res = mirrorsim.run(["+world=circle", "attention.novelty=0.9"], run_dir=in_tmp / "r")
    names = {p.name for p in res.run_dir.iterdir()}
    assert {
        "metrics.json",
        "network.npz",
        "recall_trace.npz",
        "network.png",
        "activation.png",
    } <= names
    m = res.metrics
    for key in ("world", "seed", "novelty", "nodes", "edges", "gated_steps", "complete"):
        assert key in m
    with np.load(res.run_dir / "network.npz") as net:
        assert net["weights"].shape == (m["nodes"], 2)
        assert len(net["frozen"]) == len(net["habituation"]) == m["nodes"]
        assert net["schema_targets"].shape == net["weights"].shape
    with np.load(res.run_dir / "recall_trace.npz") as trace:
        assert trace["winner"].shape == (1, 400)
        assert trace["winner"].min() >= -1 and trace["winner"].max() < m["nodes"]
    assert not list(res.run_dir.glob(".*.tmp"))


def test_run_returns_the_absolute_run_folder_the_command_line_prints(circle, in_tmp):
    res = mirrorsim.run(OVERRIDES)
    assert res.run_dir.is_absolute() and (res.run_dir / "metrics.json").is_file()
    assert res.run_dir.parent == (in_tmp / "runs" / "circle").resolve()
    given = mirrorsim.run(OVERRIDES, run_dir="here")
    assert given.run_dir == (in_tmp / "here").resolve()


def test_a_complete_run_is_not_run_again(circle, in_tmp):
    first = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "r")
    again = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "r")
    assert again.metrics == first.metrics  # read back, not recomputed (same duration_s too)


def test_observer_hooks_see_every_phase_and_node_event(circle, in_tmp):
    seen = {"steps": {}, "episodes": [], "added": 0, "removed": 0, "run_end": 0}

    class Observer:
        @hookimpl
        def on_step_end(self, run, phase, episode, step):
            key = phase if phase != "recall" else f"recall/{run.driver}"
            seen["steps"][key] = seen["steps"].get(key, 0) + 1

        @hookimpl
        def on_episode_end(self, run, phase, episode):
            seen["episodes"].append((phase, episode))

        @hookimpl
        def on_node_added(self, run, node_id, weight):
            seen["added"] += 1

        @hookimpl
        def on_node_removed(self, run, node_id):
            seen["removed"] += 1

        @hookimpl
        def on_run_end(self, run, metrics):
            seen["run_end"] += 1
            metrics["observed"] = True

    observer = Observer()
    plugins.register(observer, name="observer")
    try:
        res = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "r")
    finally:
        plugins.unregister(observer)
    m = res.metrics
    # every recall the learner's body makes: the mirror system's, then each control's
    recalls = {f"recall/{name}": 400 for name in ["mirror", *m["controls"]]}
    assert m["controls"] == ["shuffled", "nearest", "snapshot", "centre"]
    assert seen["steps"] == {"record": 800, "learn": m["gated_steps"], **recalls}
    assert seen["episodes"] == [
        ("record", 0),
        ("record", 1),
        ("learn", 0),
        ("learn", 1),
        *[("recall", 0)] * len(recalls),
    ]
    assert seen["added"] - seen["removed"] == m["nodes"]
    assert seen["run_end"] == 1 and m["observed"] is True


def test_learning_step_by_step_or_in_one_call_gives_the_same_run(circle, in_tmp):
    # Without on_step_end the learning phase runs compiled, an episode per call; with it, it
    # steps in Python so the hook sees every step. Same network and measures either way.
    fast = mirrorsim.run([*OVERRIDES, "attention.novelty=0.9"], run_dir=in_tmp / "fast")

    class StepObserver:
        @hookimpl
        def on_step_end(self, run, phase, episode, step):
            pass

    observer = StepObserver()
    plugins.register(observer, name="step-observer")
    try:
        slow = mirrorsim.run([*OVERRIDES, "attention.novelty=0.9"], run_dir=in_tmp / "slow")
    finally:
        plugins.unregister(observer)
    assert _strip(fast.metrics) == _strip(slow.metrics)
    with np.load(fast.run_dir / "network.npz") as a, np.load(slow.run_dir / "network.npz") as b:
        assert all(np.array_equal(a[k], b[k]) for k in a.files)
        assert len(a["weights"]) > 3


def test_a_finished_run_lets_go_of_its_arrays_without_the_cycle_collector(in_tmp, circle):
    """A run and its agents refer to each other; when the run ends, its learnt stimuli and its
    traces go at once (``Run.close``), not when the cycle collector comes round: a sweep worker
    otherwise held several jobs' arrays at once."""
    import gc
    import weakref

    import mirrorsim

    refs = []

    class Observer:
        @hookimpl
        def on_run_end(self, run, metrics):
            refs.append(weakref.ref(run.learnt))
            refs.append(weakref.ref(run.traces[0]["winner"]))
            refs.append(weakref.ref(run))

    observer = Observer()
    plugins.register(observer, name="observer")
    enabled = gc.isenabled()
    gc.disable()
    try:
        mirrorsim.run(["+world=circle", "attention.novelty=0.9", "figures=false"],
                      run_dir=in_tmp / "run")  # fmt: skip
        learnt, winners, run = (ref() for ref in refs)
        assert run is not None  # the run itself is still in its cycle: gc is off
        assert learnt is None and winners is None
    finally:
        if enabled:
            gc.enable()
        plugins.unregister(observer)
