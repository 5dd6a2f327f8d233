"""Controls: what the imitator does when something other than its learned structures chooses the
target, under the same recall protocol (mirrorsim.controls)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import mirrorsim
from mirrorsim import controls
from mirrorsim.engine.mirror import MirrorSystem
from mirrorsim.errors import ConfigError
from mirrorsim.gwr import GrowWhenRequired
from tests.conftest import run_command

OVERRIDES = ["+world=circle", "attention.novelty=0.9", "figures=false"]


class Identity:
    """A perception that leaves vectors as they are."""

    def to_world(self, v):
        return np.asarray(v, dtype=float)


@given(st.integers(0, 60), st.integers(0, 2**31))
def test_a_derangement_moves_every_node(n, seed):
    perm = controls.derangement(n, np.random.default_rng(seed))
    assert sorted(perm.tolist()) == list(range(n))
    if n >= 2:
        assert not np.any(perm == np.arange(n))
    again = controls.derangement(n, np.random.default_rng(seed))
    assert np.array_equal(perm, again)  # seeded


def test_a_shuffled_coupling_activates_another_nodes_schema():
    net = GrowWhenRequired(dim=2, novelty=0.5, seed=0)
    for x in [(0, 0), (5, 0), (0, 5), (5, 5)] * 3:
        net.learn(np.array(x, dtype=float))
    from _mirrorsim_plugins.schemas import SingleTarget

    mirror = MirrorSystem(net, SingleTarget())
    perm = controls.derangement(len(net), np.random.default_rng(1))
    learned = controls.MirrorRecall(mirror, Identity())
    shuffled = controls.MirrorRecall(mirror, Identity(), perm)
    for k, w in enumerate(net.weights):
        winner, target = learned(w)
        assert winner == k and np.array_equal(target, w)
        winner, target = shuffled(w)
        assert winner == k  # the same node is recognised ...
        assert np.array_equal(target, net.weights[perm[k]])  # ... and drives another's target
    assert shuffled(np.array([100.0, 100.0])) == (-1, None)  # novel stays novel


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 300),
    st.integers(1, 6),
    st.floats(0.05, 0.95),
    st.integers(0, 2**31),
)
def test_nearest_is_the_exact_nearest_learnt_stimulus_unless_novel(n, dim, novelty, seed):
    rng = np.random.default_rng(seed)
    # a random walk, like a demonstration (so the search's chunks are tight), plus a few jumps
    points = np.cumsum(rng.normal(0, 0.05, (n, dim)), axis=0)
    points[rng.integers(n, size=3)] += rng.normal(0, 2, (3, dim))
    recall = controls.NearestRecall(points, novelty, Identity())
    radius = -math.log(novelty)
    queries = np.vstack([points[rng.integers(n, size=20)] + rng.normal(0, 0.3, (20, dim))])
    for x in queries:  # in order: each step starts from the last step's match
        winner, target = recall(x)
        d = np.linalg.norm(points - x, axis=1)
        if d.min() > radius:
            assert (winner, target) == (-1, None)
        else:
            assert d[winner] == pytest.approx(d.min(), rel=1e-12, abs=1e-15)
            assert np.array_equal(target, points[winner])


def _every_chunk_sorted(points, centres, radii, size, x, xp, bound_sq):
    """The search before its candidates were filtered, row by row: every chunk's bound (summed
    in the same order; ``centres`` axis by axis), every chunk sorted, every row's full distance;
    the reference."""
    n, d = points.shape
    lower = np.empty(centres.shape[1])
    for c in range(centres.shape[1]):
        s = 0.0
        for j in range(len(xp)):
            t = centres[j, c] - xp[j]
            s += t * t  # not t ** 2: numpy's scalar power is libm's pow, not always t * t
        lower[c] = max(math.sqrt(s) - radii[c], 0.0)
    best, arg = bound_sq, -1
    for c in np.argsort(lower):
        if lower[c] * lower[c] > best:
            break
        for i in range(c * size, min((c + 1) * size, n)):
            s = 0.0
            for j in range(d):
                t = points[i, j] - x[j]
                s += t * t
            if s < best or (s == best and (arg < 0 or i < arg)):
                best, arg = s, i
    return arg, best


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 400), st.sampled_from([5, 40]), st.integers(0, 2**31), st.booleans())
def test_the_search_finds_what_sorting_every_chunk_finds(n, dim, seed, from_last):
    """(40-D: more dimensions than the projection keeps, as in a run; 5-D: fewer.)"""
    from mirrorsim.controls.nearest.index import CHUNK, Index

    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.normal(0, 0.05, (n, dim)), axis=0)  # a walk, as a demonstration is
    index = Index(points)
    last = 0
    for x in points[rng.integers(n, size=10)] + rng.normal(0, 0.2, (10, dim)):
        bound = math.inf
        if from_last:  # as the control starts: from the last step's match
            gap = points[last] - x
            bound = float(gap @ gap) * (1 + 1e-9)
        xp = np.ascontiguousarray((x - index.mean) @ index.axes)
        args = (index.points, index.centres, index.radii, CHUNK, x, xp, bound)
        assert index.nearest(x, bound) == _every_chunk_sorted(*args)
        last = index.nearest(x, bound)[0]


@settings(max_examples=30, deadline=None)
@given(st.integers(2, 400), st.integers(0, 2**31))
def test_the_search_gives_the_lowest_of_exact_duplicates(n, seed):
    from mirrorsim.controls.nearest.index import Index

    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.normal(0, 0.05, (n, 5)), axis=0)
    copies = rng.choice(n, size=max(2, n // 5), replace=False)
    points[copies] = points[copies[0]]  # one stimulus, seen again and again
    index = Index(points)
    for bound in (math.inf, 1.0):
        row, d2 = index.nearest(points[copies[0]].copy(), bound)
        assert (row, d2) == (int(copies.min()), 0.0)
    # and near them: the lowest of the equally near
    x = points[copies[0]] + 1e-3
    row, _ = index.nearest(x, math.inf)
    d = ((points - x) ** 2).sum(axis=1)
    assert row == int(np.flatnonzero(d == d[row]).min())


def test_nearest_recognises_as_a_network_of_every_stimulus_would():
    rng = np.random.default_rng(3)
    points = rng.uniform(0, 1, (40, 3))
    net = GrowWhenRequired(dim=3, novelty=0.6, seed=0)
    recall = controls.NearestRecall(points, 0.6, Identity())
    for x in rng.uniform(-0.5, 1.5, (200, 3)):
        winner, _ = recall(x)
        # the network's rule: novel when exp(-distance) < novelty
        novel = math.exp(-np.linalg.norm(points - x, axis=1).min()) < net.novelty
        assert (winner < 0) == novel


def test_resolve_expands_world_and_names_the_choices():
    assert controls.resolve(["world", "shuffled"], ("nowall", "wallleft")) == [
        "shuffled",
        "nowall",
        "wallleft",
    ]
    assert controls.resolve([], ("nowall",)) == []
    with pytest.raises(ConfigError, match="unknown control 'shufled'.*shuffled, nearest"):
        controls.resolve(["shufled"], ())


def test_every_control_lands_beside_the_learned_measure(circle, in_tmp):
    res = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "r")
    m = res.metrics
    assert m["controls"] == ["shuffled", "nearest", "snapshot", "centre"]
    for name in m["controls"]:
        assert isinstance(m[f"distance_{name}"], float)
    # the circle's learner follows the demonstrator through its nodes; the controls cannot
    assert m["distance"] < 0.5 * m["distance_snapshot"]
    assert m["distance"] < 0.5 * m["distance_centre"]
    assert m["distance_centre"] == pytest.approx(1.0, abs=0.05)  # it stays at the centre
    with np.load(res.run_dir / "recall_trace.npz") as trace:
        assert trace["centre/learner"].shape == trace["learner"].shape
        assert np.allclose(trace["centre/learner"], 0.0, atol=1e-9)


def test_controls_can_be_chosen_or_turned_off(circle, in_tmp):
    none = mirrorsim.run([*OVERRIDES, "controls=[]"], run_dir=in_tmp / "none").metrics
    assert none["controls"] == [] and not [k for k in none if k.startswith("distance_")]
    one = mirrorsim.run([*OVERRIDES, "controls=[snapshot]"], run_dir=in_tmp / "one").metrics
    assert one["controls"] == ["snapshot"]
    assert [k for k in one if k.startswith("distance_")] == ["distance_snapshot"]
    assert one["distance"] == none["distance"]  # controls never change the learned run


def test_controls_that_ignore_the_network_are_computed_once_per_seed(circle, in_tmp):
    a = mirrorsim.run([*OVERRIDES, "attention.novelty=0.8"], run_dir=in_tmp / "a").metrics
    cache = sorted(p.name.rsplit("-", 1)[0] for p in (in_tmp / "runs/datasets/controls").iterdir())
    # shuffled is not cached; the nearest control's search is ("nearest-search"), and its
    # recall, for the seed's runs whose thresholds would make it ("nearest-within-")
    assert [c.split("-")[0] for c in cache] == ["centre", "nearest", "nearest", "snapshot"]
    assert cache[1] == "nearest-search" and cache[2].startswith("nearest-within-")
    b = mirrorsim.run([*OVERRIDES, "attention.novelty=0.95"], run_dir=in_tmp / "b").metrics
    assert a["nodes"] != b["nodes"]
    assert a["distance_snapshot"] == b["distance_snapshot"]  # read back for another network
    assert a["distance_shuffled"] != b["distance_shuffled"]
    # the same numbers as computing it afresh in a folder of its own
    fresh = mirrorsim.run(
        [*OVERRIDES, "attention.novelty=0.95", f"datasets_dir={in_tmp / 'other'}"],
        run_dir=in_tmp / "c",
    ).metrics
    assert fresh["distance_snapshot"] == b["distance_snapshot"]
    other_seed = mirrorsim.run([*OVERRIDES, "seed=1"], run_dir=in_tmp / "d").metrics
    assert other_seed["distance_snapshot"] != a["distance_snapshot"]


def test_a_corrupt_shared_result_is_computed_again(circle, in_tmp):
    a = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "a").metrics
    for path in (in_tmp / "runs/datasets/controls").iterdir():
        path.write_bytes(b"not an npz")
    b = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "b").metrics
    assert b["distance_snapshot"] == a["distance_snapshot"]


def test_the_one_line_summary_shows_the_controls_and_a_bad_name_is_one_line(plugin_dir, tmp_path):
    args = ["+world=circle", f"plugins.paths=[{plugin_dir}]", "attention.novelty=0.9"]
    ok = run_command(*args, "figures=false", cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    line = ok.stdout.strip().splitlines()[-1]
    assert "distance=" in line and "(shuffled " in line and "centre " in line
    before = sorted((tmp_path / "runs" / "circle").iterdir())
    bad = run_command(*args, "controls=[shufled]", cwd=tmp_path)
    assert bad.returncode == 2
    assert bad.stderr.strip().splitlines() == [
        "mirrorsim: error: controls: unknown control 'shufled'; available: shuffled, nearest, "
        "snapshot, centre, world"
    ]
    assert sorted((tmp_path / "runs" / "circle").iterdir()) == before  # no folder left behind


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 2**31), st.floats(0.05, 0.95), st.floats(0.05, 0.95))
def test_the_remembered_nearest_search_answers_as_a_fresh_one(seed, first, second):
    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.normal(0, 0.05, (200, 4)), axis=0)
    episodes = [points[rng.integers(200, size=30)] + rng.normal(0, 0.2, (30, 4)) for _ in "ab"]

    def recall(recaller, queries=episodes):
        out = []
        for ep, xs in enumerate(queries):
            recaller.reset(ep)
            out.append([recaller(x)[0] for x in xs])
        return out

    earlier = controls.NearestRecall(points, first, Identity())
    recall(earlier)
    memo = earlier.memo_out()
    # another threshold, the same perceptions: nothing searched, the same answers as afresh
    again = controls.NearestRecall(points, second, Identity(), memo)
    assert recall(again) == recall(controls.NearestRecall(points, second, Identity()))
    assert again.searched == 0
    assert again._index is None  # nothing searched: no index built either (~0.5 s a job)
    # a perception that differs in the last bit is searched, not taken from memory
    moved = [xs.copy() for xs in episodes]
    moved[1][7, 0] = np.nextafter(moved[1][7, 0], np.inf)
    changed = controls.NearestRecall(points, second, Identity(), memo)
    assert recall(changed, moved) == recall(
        controls.NearestRecall(points, second, Identity()), moved
    )
    assert changed.searched == 1


def test_a_sweeps_jobs_share_one_nearest_search_per_seed(circle, in_tmp):
    a = mirrorsim.run([*OVERRIDES, "attention.novelty=0.8"], run_dir=in_tmp / "a").metrics
    memo = list((in_tmp / "runs/datasets/controls").glob("nearest-search-*.npz"))
    assert len(memo) == 1
    written = memo[0].stat().st_mtime_ns
    b = mirrorsim.run([*OVERRIDES, "attention.novelty=0.5"], run_dir=in_tmp / "b").metrics
    # the circle's learner sees the demonstrator, whatever it does itself: every perception was
    # remembered, nothing searched, nothing written again
    assert memo[0].stat().st_mtime_ns == written
    fresh = mirrorsim.run(
        [*OVERRIDES, "attention.novelty=0.5", f"datasets_dir={in_tmp / 'other'}"],
        run_dir=in_tmp / "c",
    ).metrics
    assert b["distance_nearest"] == fresh["distance_nearest"]
    assert b["nodes"] != a["nodes"]  # another threshold, another network


def test_shared_results_made_by_other_code_are_not_reused(tmp_path):
    mine = tmp_path / "mine.py"
    mine.write_text("class Rules:\n    pass\n")
    import importlib.util
    import sys

    spec = importlib.util.spec_from_file_location("mine_rules", mine)
    module = importlib.util.module_from_spec(spec)
    sys.modules["mine_rules"] = module
    spec.loader.exec_module(module)
    try:
        before = controls.controls_hash({"seed": 0}, [module.Rules])
        assert controls.controls_hash({"seed": 0}, [module.Rules]) == before
        assert controls.controls_hash({"seed": 1}, [module.Rules]) != before
        mine.write_text("class Rules:\n    turn = 'left'\n")  # the rules changed
        controls._fingerprint.cache_clear()
        assert controls.controls_hash({"seed": 0}, [module.Rules]) != before
    finally:
        sys.modules.pop("mine_rules", None)


#: a small humanoid run whose nearest control the sharing tests run in one folder or another
SMALL_HUMANOID = [
    "+world=humanoid",
    "world.learn.episodes=2",
    "world.recall.episodes=1",
    "world.recall.steps=300",
    "figures=false",
    "seed=1",
]


def _nearest_run(novelty: float, folder, run_dir):
    """The small run's metrics and its ``nearest`` control's traces, shared results in
    ``folder``."""
    import mirrorsim

    result = mirrorsim.run(
        [*SMALL_HUMANOID, f"attention.novelty={novelty!r}", f"datasets_dir={folder}"],
        run_dir=run_dir,
    )
    with np.load(result.run_dir / "recall_trace.npz") as z:
        traces = {k: z[k] for k in z.files if k.startswith("nearest/")}
    return result.metrics, traces


def test_nearest_recall_is_shared_by_thresholds_that_accept_the_same_steps(tmp_path):
    """A seed's jobs whose thresholds accept the same remembered steps share one nearest recall
    (the humanoid's perception does not follow its own actions): the same measures and traces,
    bit for bit, as a job that computes its own from nothing."""

    def run(novelty, folder, name):
        return _nearest_run(novelty, folder, tmp_path / name)

    # thresholds so low that every step of this small run is accepted (the nearest learnt
    # stimulus lies < 5.6 away; -ln(0.002) = 6.2): the same mask for the three
    shared = tmp_path / "shared"
    run(0.002, shared, "first")  # makes the seed's remembered search, and keeps its recall
    kept = list((shared / "controls").glob("nearest-within-*.npz"))
    assert len(kept) == 1
    made = kept[0].stat().st_ino  # an atomic write of it again would be a new file
    run(0.0021, shared, "second")  # takes the kept recall
    reused, reused_traces = run(0.0022, shared, "third")  # and so does this one
    alone, alone_traces = run(0.0022, tmp_path / "alone", "alone")
    nearest = {k: v for k, v in alone.items() if k.endswith("_nearest")}
    assert nearest and nearest == {k: reused[k] for k in nearest}
    assert alone_traces.keys() == reused_traces.keys()
    assert all(np.array_equal(alone_traces[k], reused_traces[k]) for k in alone_traces)
    assert list((shared / "controls").glob("nearest-within-*.npz")) == kept
    assert kept[0].stat().st_ino == made  # taken, not made again


def test_a_nearest_recall_serves_every_threshold_between_the_same_two_distances(tmp_path):
    """A nearest recall that refused some steps, and so left the seed's remembered one, is kept
    with the thresholds that would make it (between its largest distance taken and its smallest
    refused): a job whose threshold lies in that range takes it, the same bit for bit as its own;
    one beyond makes its own."""

    def run(novelty, folder, name):
        metrics, traces = _nearest_run(novelty, folder, tmp_path / name)
        return {k: v for k, v in metrics.items() if k.endswith("_nearest")}, traces

    def ranges(folder):
        out = {}
        for path in (folder / "controls").glob("nearest-within-*.npz"):
            lo, hi = path.name.split("-")[2:4]
            out[path.name] = tuple(controls._unbits(h) for h in (lo, hi))
        return out

    def novelty_of(radius_sq):  # NearestRecall's radius_sq is ln(novelty) ** 2
        return math.exp(-math.sqrt(radius_sq))

    shared = tmp_path / "shared"
    run(0.002, shared, "first")  # accepts every step: makes the seed's remembered search
    ((lo, hi),) = ranges(shared).values()
    assert hi == math.inf
    with np.load(next((shared / "controls").glob("nearest-search-*.npz"))) as z:
        d = np.sort(z["d/0"])
    # a threshold between two remembered distances in the upper half: it refuses some steps
    strict = novelty_of(float(d[200] + d[201]) / 2)
    run(strict, shared, "strict")
    made = ranges(shared)
    assert len(made) == 2
    (a, b) = next(r for r in made.values() if r != (lo, hi))
    assert a <= math.log(strict) ** 2 < b < math.inf
    # another threshold in that range takes the kept recall; one past it makes its own
    inside = novelty_of(a + (math.log(strict) ** 2 - a) / 2)
    assert inside != strict
    taken, taken_traces = run(inside, shared, "inside")
    assert ranges(shared) == made
    alone, alone_traces = run(inside, tmp_path / "alone", "alone")
    assert taken == alone
    assert taken_traces.keys() == alone_traces.keys()
    assert all(np.array_equal(taken_traces[k], alone_traces[k]) for k in taken_traces)
    run(novelty_of(b + 1e-6), shared, "beyond")
    assert len(ranges(shared)) == 3


def test_cached_results_are_keyed_by_every_file_a_compiled_loop_depends_on():
    # a kernel change must never let a cached recording or per-seed result outlive it
    from _mirrorsim_plugins.b21 import B21World
    from _mirrorsim_plugins.b21 import fused as b21_fused
    from _mirrorsim_plugins.humanoid import fused as humanoid_fused
    from _mirrorsim_plugins.humanoid.world import HumanoidWorld

    for world, loop in ((B21World, b21_fused), (HumanoidWorld, humanoid_fused)):
        covered = {p.resolve() for p in controls._source_files([world])}
        needed = {Path(f).resolve() for f in (loop.__file__, *loop.DEPENDS)}
        assert needed <= covered, needed - covered


def test_a_recordings_key_changes_with_its_worlds_source(tmp_path, monkeypatch):
    import importlib
    import sys

    from omegaconf import OmegaConf

    from mirrorsim.application import execute as app

    package = tmp_path / "someones_world"
    package.mkdir()
    (package / "__init__.py").write_text("class World:\n    step = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    world = importlib.import_module("someones_world").World
    cfg = OmegaConf.create({"name": "someones", "record_seed": 0, "recall": {"steps": 3}})
    before = app.world_hash(cfg, world)
    assert before != app.world_hash(cfg)  # the code is part of the key
    (package / "__init__.py").write_text("class World:\n    step = 2\n")
    controls._fingerprint.cache_clear()
    after = app.world_hash(cfg, world)
    assert after != before
    cfg.recall.steps = 4  # the recall's lengths never shape a recording
    assert app.world_hash(cfg, world) == after
    sys.modules.pop("someones_world", None)


def test_the_nearest_controls_old_import_paths_are_its_home():
    # the compiled recall loops and older code import these from where they were (issue 21)
    from mirrorsim.compiled import recall_steps as _recall_kernel
    from mirrorsim.controls.nearest import index, recaller, sharing, step
    from mirrorsim.controls.nearest import index as _nearest_kernel
    from mirrorsim.engine import recognition, scheduler

    assert controls.NearestRecall is recaller.NearestRecall
    assert (_nearest_kernel.Index, _nearest_kernel.nearest) == (index.Index, index.nearest)
    assert _nearest_kernel.CHUNK == index.CHUNK and _nearest_kernel.AXES == index.AXES
    for name in ("memo_arrays", "note_step", "remembered_or_nearest", "search_arrays"):
        assert getattr(_recall_kernel, name) is getattr(step, name)
    assert _recall_kernel.recognise is recognition.recognise
    assert (scheduler.NEAREST_MEMO, scheduler.NEAREST_WITHIN) == (sharing.MEMO, sharing.WITHIN)
    assert controls.within_name is controls.covering_name
    assert recaller.NearestRecall.kept is recaller.NearestRecall.record_compiled_steps
