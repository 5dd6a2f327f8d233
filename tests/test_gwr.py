"""Tests of the Grow When Required network (``mirrorsim.gwr``), one or more per rule of GWR.md.

Small networks are built in exact states through ``from_state_dict`` (the public restore path), so
each rule can be checked on its own; hypothesis varies the geometry and the counters.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from mirrorsim.components import Attention
from mirrorsim.errors import ConfigError, StimulusError
from mirrorsim.gwr import GrowWhenRequired

FAST = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
NEVER_NOVEL = 1e-12  # activity is never below this for the distances used here


def make(weights, h=None, edges=(), ages=None, *, steps=2, **params) -> GrowWhenRequired:
    """A network in an exact state: nodes ``weights`` (ids 0..n-1), counters ``h``, edges."""
    weights = np.asarray(weights, dtype=float)
    n, dim = weights.shape
    params.setdefault("variant", "marsland")
    params.setdefault("forget_every", 0)
    listener = params.pop("listener", None)
    state = GrowWhenRequired(dim=dim, **params).state_dict()
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    state.update(
        weights=weights,
        habituation=np.ones(n) if h is None else np.asarray(h, dtype=float),
        node_ids=np.arange(n),
        edges=edges,
        edge_ages=np.zeros(len(edges), dtype=np.int64) if ages is None else np.asarray(ages),
        next_id=n,
        steps=steps,
    )
    if isinstance(listener, Recorder):  # it knows the nodes the state starts with
        listener.nodes = {i: row.copy() for i, row in enumerate(weights)}
    return GrowWhenRequired.from_state_dict(state, listener=listener)


def two_best(w, x) -> tuple[int, int] | None:
    """Winner and second by brute force, or None when any of the three best nearly tie."""
    d = np.linalg.norm(w - x, axis=1)
    order = np.argsort(d, kind="stable")
    gaps = np.diff(d[order[:3]])
    return None if (gaps < 1e-6).any() else (int(order[0]), int(order[1]))


def edge_map(net) -> dict[tuple[int, int], int]:
    return {(int(i), int(j)): int(a) for (i, j), a in zip(net.edges, net.edge_ages, strict=True)}


def snapshot(net) -> dict:
    """Everything a network holds, as bytes, so two snapshots compare bit for bit."""
    out = {}
    for key, value in net.state_dict().items():
        out[key] = (
            (value.dtype.str, value.shape, value.tobytes()) if hasattr(value, "shape") else value
        )
    out["_half_sq"] = net._half_sq[: len(net)].tobytes()  # the cache must follow the weights too
    return out


class Recorder:
    """A listener that replays the events into its own {node_id: weight} map."""

    def __init__(self):
        self.nodes: dict[int, np.ndarray] = {}
        self.events: list[tuple] = []

    def node_added(self, node_id, weight, x):
        assert node_id not in self.nodes
        self.nodes[node_id] = weight
        self.events.append(("added", node_id))

    def node_updated(self, node_id, weight, x, rate):
        assert node_id in self.nodes and 0.0 < rate < 1.0
        self.nodes[node_id] = weight
        self.events.append(("updated", node_id, rate))

    def node_removed(self, node_id):
        del self.nodes[node_id]
        self.events.append(("removed", node_id))


coords = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


# -- start -----------------------------------------------------------------------------------------
def test_first_two_inputs_become_unwired_start_nodes():
    rec = Recorder()
    net = GrowWhenRequired(dim=3, listener=rec)
    assert isinstance(net, Attention)
    assert net.learn(np.array([0.0, 1.0, 2.0])) == 0
    assert net.learn([3, 4, 5]) == 1  # a list of ints is accepted
    np.testing.assert_array_equal(net.weights, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_array_equal(net.habituation, [1.0, 1.0])
    np.testing.assert_array_equal(net.node_ids, [0, 1])
    assert net.edges.shape == (0, 2) and net.edge_ages.shape == (0,)
    assert len(net) == 2 and rec.events == [("added", 0), ("added", 1)]
    # The third input wires the two (winner, second) and adapts.
    net.learn(np.array([0.0, 1.0, 2.5]))
    assert edge_map(net) == {(0, 1): 1}


# -- insertion -------------------------------------------------------------------------------------
@FAST
@given(distance=st.floats(0.0, 6.0), h_s=st.floats(0.048, 1.0), novelty=st.floats(0.05, 0.95))
def test_a_node_is_added_only_when_novel_and_habituated(distance, h_s, novelty):
    novel = math.exp(-distance) < novelty
    habituated = h_s < 0.1
    assume(abs(math.exp(-distance) - novelty) > 1e-9 and abs(h_s - 0.1) > 1e-9)
    net = make([[0.0, 0.0], [20.0, 0.0]], h=[h_s, 1.0], edges=[(0, 1)], novelty=novelty)
    index = net.learn(np.array([0.0, distance]))
    assert (len(net) == 3) == (novel and habituated)
    assert index == (2 if novel and habituated else 0)


@FAST
@given(
    w=st.lists(st.tuples(coords, coords), min_size=3, max_size=6, unique=True),
    x=st.tuples(coords, coords),
    wired=st.booleans(),
)
def test_new_node_halfway_wired_to_winner_and_second_which_lose_their_edge(w, x, wired):
    w, x = np.array(w), np.array(x)
    best = two_best(w, x)
    assume(best is not None)
    s, t = best
    assume(np.linalg.norm(w[s] - x) > 1e-3)  # novel
    edges = [(min(s, t), max(s, t))] if wired else []
    h = np.full(len(w), 0.05)  # all habituated
    rec = Recorder()
    net = make(w, h=h, edges=edges, novelty=0.999999, listener=rec)
    assert net.learn(x) == len(w)
    r = len(w)
    np.testing.assert_array_equal(net.weights[r], (w[s] + x) / 2)
    assert net.habituation[r] == 1.0
    assert edge_map(net) == {(s, r): 0, (t, r): 0}
    # On an insertion step nothing else changes: the winner neither moves nor habituates.
    np.testing.assert_array_equal(net.weights[:r], w)
    np.testing.assert_array_equal(net.habituation[:r], h)
    assert rec.events == [("added", r)] and net.node_ids[r] == r


# -- adaptation: edges ----------------------------------------------------------------------------
@pytest.mark.parametrize("old_age", [None, 0, 7])
def test_winner_second_edge_is_created_or_refreshed_then_aged(old_age):
    w = [[0.0, 0.0], [1.0, 0.0], [5.0, 5.0]]
    edges, ages = [(0, 2), (1, 2)], [3, 4]
    if old_age is not None:
        edges, ages = [(0, 1), *edges], [old_age, *ages]
    net = make(w, edges=edges, ages=ages, novelty=NEVER_NOVEL)
    assert net.learn(np.array([0.1, 0.0])) == 0
    # Reset to 0, then every edge of the winner ages by one: the fresh edge ends at 1.
    assert edge_map(net) == {(0, 1): 1, (0, 2): 4, (1, 2): 4}


@FAST
@given(
    n=st.integers(3, 7),
    data=st.data(),
)
def test_only_the_winners_edges_age(n, data):
    w = np.array(
        data.draw(st.lists(st.tuples(coords, coords), min_size=n, max_size=n, unique=True))
    )
    pairs = [(i, j) for i in range(n) for j in range(i + 1, n)]
    chosen = data.draw(st.lists(st.sampled_from(pairs), unique=True, max_size=len(pairs)))
    ages = data.draw(st.lists(st.integers(0, 20), min_size=len(chosen), max_size=len(chosen)))
    x = np.array(data.draw(st.tuples(coords, coords)))
    best = two_best(w, x)
    assume(best is not None)
    s, t = best
    net = make(w, edges=chosen, ages=ages, novelty=NEVER_NOVEL, max_age=100)
    before = edge_map(net)
    assert net.learn(x) == s
    expected = {e: (a + 1 if s in e else a) for e, a in before.items()}
    expected[(min(s, t), max(s, t))] = 1
    assert edge_map(net) == expected


def test_over_age_edges_go_and_so_do_nodes_they_leave_unwired():
    # Node 0 is wired only to the winner 2, by an edge about to pass max_age; 1 is the second.
    w = [[9.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 9.0]]
    rec = Recorder()
    net = make(w, edges=[(0, 2), (1, 2), (1, 3)], ages=[5, 0, 5], max_age=5, listener=rec)
    net.novelty = NEVER_NOVEL
    index = net.learn(np.array([0.0, 0.1]))
    assert index == 1  # the winner, node id 2, now at index 1 after node 0 went
    np.testing.assert_array_equal(net.node_ids, [1, 2, 3])
    # Edge (1,3) is not the winner's: it keeps age 5 even though it equals max_age.
    assert edge_map(net) == {(0, 1): 1, (0, 2): 5}
    assert ("removed", 0) in rec.events
    assert rec.events.index(("removed", 0)) > rec.events.index(("updated", 2, 0.1))


def test_node_ids_are_never_reused():
    net = make([[9.0, 0.0], [1.0, 0.0], [0.0, 0.0]], edges=[(0, 2), (1, 2)], ages=[5, 0])
    d = net.state_dict()
    d["max_age"], d["novelty"], d["habituation"] = 5, 0.5, np.array([1.0, 1.0, 0.05])
    net = GrowWhenRequired.from_state_dict(d)
    net.learn(np.array([0.0, 0.0]))  # removes id 0
    assert list(net.node_ids) == [1, 2]
    net.learn(np.array([0.0, -5.0]))  # novel at a habituated winner: a new node
    assert list(net.node_ids) == [1, 2, 3]


# -- adaptation: moves and counters ---------------------------------------------------------------
@FAST
@given(
    h=st.lists(st.floats(0.05, 1.0), min_size=6, max_size=6),
    x=st.tuples(coords, coords),
)
def test_each_neighbour_moves_by_its_own_habituation_and_difference(h, x):
    # The winner is row 3, its neighbours rows 1 and 4: rows 0, 2 and 5 are not neighbours, which
    # catches both 'moved nodes 0..k-1' and 'moved neighbours by the winner's vector'.
    w = np.array([[-8.0, -8.0], [4.0, 1.0], [8.0, 8.0], [0.0, 0.0], [-3.0, 2.0], [8.0, -8.0]])
    x = np.asarray(x) / 10.0  # near node 3
    h = np.array(h)
    rec = Recorder()
    edges = [(1, 3), (3, 4), (0, 2)]
    net = make(w, h=h, edges=edges, novelty=NEVER_NOVEL, eps_b=0.3, eps_n=0.02, listener=rec)
    assert net.learn(x) == 3
    expected = w.copy()
    expected[3] = w[3] + 0.3 * h[3] * (x - w[3])
    for i in (1, 4):
        expected[i] = w[i] + 0.02 * h[i] * (x - w[i])
    np.testing.assert_allclose(net.weights, expected, rtol=1e-13, atol=1e-15)
    for i in (0, 2, 5):
        np.testing.assert_array_equal(net.weights[i], w[i])
    np.testing.assert_allclose(
        [r for *_, r in (e for e in rec.events if e[0] == "updated")],
        [0.3 * h[3], 0.02 * h[1], 0.02 * h[4]],
        rtol=1e-15,
    )


@FAST
@given(h=st.lists(st.floats(0.048, 1.0), min_size=4, max_size=4))
def test_winner_and_neighbours_habituate_by_the_euler_step(h):
    w = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [9.0, 9.0]]
    net = make(w, h=h, edges=[(0, 1), (0, 2)], novelty=NEVER_NOVEL)
    net.learn(np.array([0.1, 0.0]))
    alpha, h0 = 1.05, 1.0
    expected = [
        h[0] + (alpha * (h0 - h[0]) - 1.0) / 3.33,
        h[1] + (alpha * (h0 - h[1]) - 1.0) / 14.3,
        h[2] + (alpha * (h0 - h[2]) - 1.0) / 14.3,
        h[3],
    ]
    np.testing.assert_allclose(net.habituation, expected, rtol=1e-12)


def test_habituation_matches_the_reference_behaviour():
    """GWR.md: steady firing takes h to h0 - 1/alpha ~ 0.048; winner below 0.1 after ~10 firings,
    a neighbour after ~40. That ~10 is the closed form h(t); the Euler step (Marsland's code and
    ours) gets there in 8; the neighbour's 39 agrees with the closed form's 40."""
    net = make([[0.0, 0.0], [1.0, 0.0]], novelty=NEVER_NOVEL)
    x = np.array([0.0, 0.0])  # node 0 always wins, node 1 is always its neighbour
    below = {}
    for firing in range(1, 301):
        net.learn(x)
        for node in (0, 1):
            if node not in below and net.habituation[node] < 0.1:
                below[node] = firing
    closed = [1 - (1 - math.exp(-1.05 * t / 3.33)) / 1.05 for t in (9, 10)]
    assert closed[0] > 0.1 > closed[1]  # the closed form crosses at t = 10
    assert below[0] == 8 and 7 <= below[0] <= 11
    assert below[1] == 39 and 36 <= below[1] <= 44
    np.testing.assert_allclose(net.habituation, 1 - 1 / 1.05, rtol=1e-8)
    assert abs(net.habituation[0] - 0.0476) < 1e-3 and not net.attentive


# -- the marom variant: freezing and forgetting ----------------------------------------------------
def test_a_frozen_node_neither_moves_nor_dies():
    # Winner 1 (thawed) and neighbours 0 (frozen, wired only to 1 by an over-age edge) and 2.
    w = [[3.0, 0.0], [0.0, 0.0], [0.0, 1.0]]
    h = [0.05, 0.5, 0.5]
    common = dict(h=h, edges=[(0, 1), (1, 2)], ages=[50, 0], novelty=NEVER_NOVEL)
    marom = make(w, variant="marom", **common)
    assert list(marom.frozen) == [True, False, False]
    marom.learn(np.array([0.1, 0.0]))
    assert len(marom) == 3 and list(marom.node_ids) == [0, 1, 2]
    np.testing.assert_array_equal(marom.weights[0], w[0])  # frozen: not moved
    assert edge_map(marom) == {(1, 2): 1}  # its edge aged out and went; it stays, unwired
    assert marom.habituation[0] < 0.05  # it still habituates
    # The same step in the marsland variant moves node 0 and then removes it.
    marsland = make(w, variant="marsland", **common)
    assert not marsland.frozen.any()
    marsland.learn(np.array([0.1, 0.0]))
    assert list(marsland.node_ids) == [1, 2]


def test_a_frozen_winner_does_not_move_but_can_still_spawn():
    w = [[0.0, 0.0], [1.0, 0.0]]
    net = make(w, h=[0.05, 1.0], edges=[(0, 1)], variant="marom", novelty=NEVER_NOVEL)
    net.learn(np.array([0.2, 0.0]))
    np.testing.assert_array_equal(net.weights[0], [0.0, 0.0])
    assert net.weights[1][0] < 1.0  # the thawed neighbour did move
    d = net.state_dict()
    d["novelty"] = 0.9
    net = GrowWhenRequired.from_state_dict(d)
    assert net.learn(np.array([0.0, -2.0])) == 2


@pytest.mark.parametrize("rate", [0.25, 1.0])
def test_forgetting_makes_a_fully_habituated_network_attentive_again(rate):
    w = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    kw = dict(variant="marom", forget_every=5, forget_rate=rate, novelty=NEVER_NOVEL)
    net = make(w, h=[0.049, 0.05, 0.055], edges=[(0, 1), (0, 2)], steps=0, **kw)
    assert net.frozen.all() and not net.attentive
    for _ in range(4):
        net.learn(np.array([0.0, 0.0]))
    assert not net.attentive
    before = net.habituation.copy()
    net.learn(np.array([0.0, 0.0]))  # the 5th step: habituate, then forget
    stepped = before.copy()
    stepped[0] += (1.05 * (1 - stepped[0]) - 1) / 3.33
    stepped[1:] += (1.05 * (1 - stepped[1:]) - 1) / 14.3
    np.testing.assert_allclose(net.habituation, stepped + rate * (1 - stepped), rtol=1e-12)
    assert net.attentive and not net.frozen.any()


def test_marsland_neither_freezes_nor_forgets():
    net = make([[0.0], [1.0]], h=[0.05, 0.05], forget_every=1, steps=0)
    assert not net.frozen.any() and not net.attentive  # attentive: some h >= firing_threshold
    net.learn(np.array([0.0]))
    assert net.habituation.max() < 0.05 and net.weights[0, 0] == 0.0 and net.weights[1, 0] < 1.0


# -- recognise, determinism, saving ---------------------------------------------------------------
def trained(seed=0, steps=400, dim=3, **params) -> GrowWhenRequired:
    rng = np.random.default_rng(seed)
    params = {"novelty": 0.8, "firing_threshold": 0.5, "full_habituation": 0.2, **params}
    net = GrowWhenRequired(dim=dim, max_age=8, forget_every=50, capacity=2, **params)
    for x in rng.random((steps, dim)) * 3:
        net.learn(x)
    return net


@FAST
@given(x=st.tuples(coords, coords, coords), seed=st.integers(0, 3))
def test_recognise_changes_nothing(x, seed):
    net = trained(seed, steps=150)
    x = np.array(x)
    before = snapshot(net)
    index = net.recognise(x)
    assert snapshot(net) == before
    d = np.linalg.norm(net.weights - x, axis=1)
    best = int(d.argmin())
    if abs(math.exp(-d[best]) - net.novelty) > 1e-9:
        assert index == (best if math.exp(-d[best]) >= net.novelty else -1)
    assert net.activity(x) == pytest.approx(math.exp(-d[best]), rel=1e-9, abs=1e-12)


def test_recognise_answers_minus_one_for_novel_input_and_empty_network():
    assert GrowWhenRequired(dim=2).recognise(np.zeros(2)) == -1
    net = make([[0.0, 0.0], [1.0, 0.0]], novelty=0.5)
    assert net.recognise(np.array([0.1, 0.0])) == 0
    assert net.recognise(np.array([0.0, 5.0])) == -1


@pytest.mark.parametrize("variant", ["marom", "marsland"])
def test_same_seed_and_inputs_give_the_same_network_bit_for_bit(variant):
    a, b = trained(1, variant=variant), trained(1, variant=variant)
    assert len(a) > 5 and snapshot(a) == snapshot(b)


def test_state_dict_round_trip_is_exact_and_continues_identically(tmp_path):
    net = trained(2, steps=600)
    assert len(net) > 5 and len(net.edges) > 3
    copy = GrowWhenRequired.from_state_dict(net.state_dict())
    assert snapshot(copy) == snapshot(net)
    np.savez(tmp_path / "network.npz", **net.state_dict())
    with np.load(tmp_path / "network.npz") as f:
        loaded = GrowWhenRequired.from_state_dict(dict(f))
    assert snapshot(loaded) == snapshot(net)
    rng = np.random.default_rng(9)
    for x in rng.random((300, 3)) * 3:
        assert net.learn(x) == loaded.learn(x)
    assert snapshot(loaded) == snapshot(net)


def test_corrupt_state_is_refused():
    state = trained(3, steps=100).state_dict()
    bad = dict(state, edges=np.array([[1, 0]]), edge_ages=np.array([0]))
    with pytest.raises(ConfigError, match="edges"):
        GrowWhenRequired.from_state_dict(bad)
    with pytest.raises(ConfigError, match="lacks weights"):
        GrowWhenRequired.from_state_dict({k: v for k, v in state.items() if k != "weights"})


def test_views_are_read_only():
    net = trained(4, steps=50)
    with pytest.raises(ValueError):
        net.weights[0, 0] = 1.0
    with pytest.raises(ValueError):
        net.habituation[0] = 1.0


# -- listener --------------------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(
    xs=st.lists(st.tuples(coords, coords), min_size=1, max_size=80),
    variant=st.sampled_from(["marom", "marsland"]),
    novelty=st.sampled_from([0.2, 0.6, 0.95]),
    max_age=st.integers(1, 4),
)
def test_replaying_listener_events_reconstructs_the_nodes(xs, variant, novelty, max_age):
    rec = Recorder()
    net = GrowWhenRequired(
        dim=2,
        novelty=novelty,
        variant=variant,
        max_age=max_age,
        firing_threshold=1.0,  # spawn after a single firing, so short streams grow and shrink
        full_habituation=0.5,
        forget_every=7,
        capacity=2,
        listener=rec,
    )
    seen_ids: set[int] = set()
    for x in xs:
        before = len(rec.events)
        assert 0 <= net.learn(np.array(x)) < len(net)
        assert set(rec.nodes) == set(net.node_ids.tolist())
        for node_id, weight in zip(net.node_ids.tolist(), net.weights, strict=True):
            np.testing.assert_array_equal(rec.nodes[node_id], weight)
        new = [e[1] for e in rec.events[before:] if e[0] == "added"]
        assert not seen_ids.intersection(new)  # ids are never reused
        seen_ids.update(new)
    assert list(net.node_ids) == sorted(net.node_ids)
    edges = net.edges.tolist()
    assert edges == sorted(edges) and all(i < j < len(net) for i, j in edges)


def test_no_listener_no_calls_and_listener_gets_copies():
    rec = Recorder()
    net = make([[0.0, 0.0], [1.0, 0.0]], novelty=NEVER_NOVEL, listener=rec)
    net.learn(np.array([0.5, 0.0]))
    stored = rec.nodes.copy()
    net.learn(np.array([0.5, 0.0]))
    assert not np.array_equal(stored[0], net.weights[0])  # the first copy was not moved in place


# -- bad input -------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("x", "fragment"),
    [
        (np.zeros(4), "length 3"),
        (np.zeros((1, 3)), "shape (1, 3)"),
        (np.float64(1.0), "length 3"),
        (np.array([0.0, np.nan, 1.0]), "NaN at index 1"),
        (np.array([np.inf, 0.0, 1.0]), "inf at index 0"),
        (np.array([-np.inf, np.nan, 1.0]), "NaN at index 1 and inf at index 0"),
        (["a", "b", "c"], "real numbers"),
        (np.array([1j, 0, 0]), "real numbers"),
    ],
)
def test_bad_stimulus_is_refused_and_changes_nothing(x, fragment):
    net = make([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    before = snapshot(net)
    for call in (net.learn, net.recognise, net.activity):
        with pytest.raises(StimulusError) as info:
            call(x)
        assert isinstance(info.value, ValueError) and fragment in str(info.value)
    assert snapshot(net) == before


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_huge_finite_stimulus_is_not_mistaken_for_inf():
    net = make([[0.0, 0.0], [1.0, 0.0]])
    assert net.recognise(np.array([1e200, 0.0])) == -1


@pytest.mark.parametrize(
    ("params", "fragment"),
    [
        ({"novelty": 0.0}, "novelty"),
        ({"novelty": 1.0}, "novelty"),
        ({"novelty": float("nan")}, "novelty"),
        ({"novelty": "0.3"}, "novelty"),
        ({"eps_n": 0.1}, "eps_n < eps_b"),
        ({"eps_b": 1.0}, "eps_b"),
        ({"eps_n": 0.0}, "eps_n"),
        ({"tau_b": 0.0}, "tau_b must be a positive"),
        ({"tau_n": -1.0}, "tau_n must be a positive"),
        ({"tau_b": 0.5}, "tau_b must be >= alpha"),
        ({"alpha": 0.9}, "asymptote"),
        ({"h0": 0.0}, "h0"),
        ({"max_age": -1}, "max_age"),
        ({"max_age": 0}, "max_age"),
        ({"max_age": 2.5}, "max_age"),
        ({"variant": "gng"}, "variant must be one of marom, marsland"),
        ({"full_habituation": 0.04}, "full_habituation"),
        ({"full_habituation": 0.1}, "full_habituation"),
        ({"firing_threshold": 0.04}, "firing_threshold"),
        ({"forget_every": -1}, "forget_every"),
        ({"forget_rate": 0.0}, "forget_rate"),
        ({"forget_rate": 1.5}, "forget_rate"),
        ({"capacity": 1}, "capacity"),
        ({"seed": -1}, "seed"),
        ({"dim": 0}, "dim"),
        ({"dim": True}, "dim"),
    ],
)
def test_bad_parameters_are_refused_with_the_reason(params, fragment):
    params = {"dim": 3, **params}
    with pytest.raises(ConfigError) as info:
        GrowWhenRequired(**params)
    assert isinstance(info.value, ValueError) and fragment in str(info.value)


def test_parameters_are_fixed_but_novelty_may_change():
    net = GrowWhenRequired(dim=2)
    with pytest.raises(AttributeError, match="eps_b is fixed"):
        net.eps_b = 0.2
    net.novelty = 0.5
    assert net.novelty == 0.5 and net.state_dict()["novelty"] == 0.5
    with pytest.raises(ConfigError, match="novelty"):
        net.novelty = 1.5
    assert net.novelty == 0.5


def test_marsland_ignores_the_marom_only_parameters():
    net = GrowWhenRequired(dim=2, variant="marsland", firing_threshold=0.05, full_habituation=0.5)
    assert not net.frozen.any()
