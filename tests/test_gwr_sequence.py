"""``learn_sequence`` (the compiled loop) builds the same network as ``learn`` step by step."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mirrorsim.errors import StimulusError
from mirrorsim.gwr import GrowWhenRequired


class AddRemove:
    """A listener like the default mirror system's: it needs no node_updated events."""

    wants_updates = False

    def __init__(self):
        self.events: list[tuple] = []
        self.sizes: list[int] = []
        self.net: GrowWhenRequired | None = None

    def node_added(self, node_id, weight, x):
        self.events.append(("added", node_id, weight.tobytes(), np.asarray(x).tobytes()))
        self._look()

    def node_removed(self, node_id):
        self.events.append(("removed", node_id))
        self._look()

    def _look(self):
        # what an observer sees of the network at the event (node ids, edges)
        if self.net is not None:
            self.sizes.append((len(self.net), tuple(map(tuple, self.net.edges.tolist()))))


class Everything(AddRemove):
    wants_updates = True

    def node_updated(self, node_id, weight, x, rate):
        self.events.append(("updated", node_id, weight.tobytes(), rate))


def state(net) -> dict:
    """The saved state as bytes (weights, counters, ids, edges, ages, steps), bit for bit."""
    return {
        k: (v.dtype.str, v.shape, v.tobytes()) if isinstance(v, np.ndarray) else v
        for k, v in net.state_dict().items()
    }


def stream(seed: int, steps: int, dim: int, ties: bool) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.normal(scale=0.4, size=(steps, dim)), axis=0) % 3.0
    return np.round(x, 1) if ties else x  # rounding makes exactly tied distances common


params = st.fixed_dictionaries(
    {
        "novelty": st.floats(0.05, 0.95),
        "max_age": st.integers(1, 30),
        "variant": st.sampled_from(["marom", "marsland"]),
        "forget_every": st.integers(0, 200),
        "firing_threshold": st.sampled_from([0.1, 0.5, 1.0]),
        "capacity": st.just(2),  # so the arrays grow during the loop
    }
)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    p=params,
    seed=st.integers(0, 10_000),
    steps=st.integers(1, 600),
    dim=st.integers(1, 6),
    ties=st.booleans(),
)
def test_learn_sequence_equals_learn_step_by_step(p, seed, steps, dim, ties):
    if p["variant"] == "marom":
        p["full_habituation"] = 0.06 if p["firing_threshold"] == 0.1 else 0.08
    X = stream(seed, steps, dim, ties)
    a_events, b_events = AddRemove(), AddRemove()
    a = GrowWhenRequired(dim, listener=a_events, **p)
    b = GrowWhenRequired(dim, listener=b_events, **p)
    a_events.net, b_events.net = a, b
    winners = [a.learn(x) for x in X]
    np.testing.assert_array_equal(b.learn_sequence(X), winners)
    assert state(b) == state(a)
    assert b_events.events == a_events.events  # same nodes added and removed, in order
    assert b_events.sizes == a_events.sizes  # and the listener saw the same network each time


@pytest.mark.parametrize("variant", ["marom", "marsland"])
def test_sequences_and_single_steps_mix(variant):
    X = stream(3, 900, 3, ties=False)
    kw = dict(novelty=0.7, max_age=6, forget_every=40, variant=variant, capacity=2)
    a = GrowWhenRequired(3, **kw)
    for x in X:
        a.learn(x)
    b = GrowWhenRequired(3, **kw)
    b.learn_sequence(X[:300])
    edges_midway = b.edges.copy()  # reading the graph between calls is fine
    for x in X[300:500]:
        b.learn(x)
    b.learn_sequence(X[500:])
    assert state(b) == state(a)
    assert len(edges_midway)


def test_a_network_restored_from_its_state_continues_identically():
    X = stream(5, 800, 4, ties=False)
    a = GrowWhenRequired(4, novelty=0.6, max_age=10)
    a.learn_sequence(X[:400])
    b = GrowWhenRequired.from_state_dict(a.state_dict())
    a.learn_sequence(X[400:])
    for x in X[400:]:
        b.learn(x)
    assert state(b) == state(a)


def test_a_listener_that_wants_updates_gets_every_one():
    X = stream(1, 300, 2, ties=False)
    kw = dict(novelty=0.8, max_age=5, forget_every=30)
    a_events, b_events = Everything(), Everything()
    a = GrowWhenRequired(2, listener=a_events, **kw)
    b = GrowWhenRequired(2, listener=b_events, **kw)
    for x in X:
        a.learn(x)
    b.learn_sequence(X)
    assert any(e[0] == "updated" for e in b_events.events)
    assert b_events.events == a_events.events and state(b) == state(a)


def test_changing_novelty_between_sequences_takes_effect():
    X = stream(2, 600, 3, ties=False)
    a = GrowWhenRequired(3, novelty=0.3)
    b = GrowWhenRequired(3, novelty=0.3)
    a.learn_sequence(X[:300])
    b.learn_sequence(X[:300])
    a.novelty = b.novelty = 0.9
    a.learn_sequence(X[300:])
    for x in X[300:]:
        b.learn(x)
    assert state(b) == state(a)


@pytest.mark.parametrize(
    ("X", "fragment"),
    [
        (np.zeros((5, 4)), "shape (steps, 3)"),
        (np.zeros(3), "shape (steps, 3)"),
        (np.array([[0.0, 0, 0], [0, np.nan, 0]]), "stimulus 1: the stimulus holds NaN at index 1"),
        (np.array([[np.inf, 0, 0]]), "stimulus 0: the stimulus holds inf at index 0"),
        ([["a", "b", "c"]], "real numbers"),
    ],
)
def test_bad_stimuli_are_refused_before_anything_is_learnt(X, fragment):
    net = GrowWhenRequired(3)
    net.learn_sequence(np.eye(3))
    before = state(net)
    with pytest.raises(StimulusError) as info:
        net.learn_sequence(X)
    assert fragment in str(info.value)
    assert state(net) == before


def test_empty_sequence_learns_nothing():
    net = GrowWhenRequired(3)
    assert net.learn_sequence(np.zeros((0, 3))).shape == (0,)
    assert len(net) == 0 and net.steps == 0


def test_the_compiled_loop_is_installed():
    # numba is a dependency; without it learn_sequence still works, ~10x slower
    from mirrorsim.gwr import kernel as _gwr_kernel

    assert callable(_gwr_kernel.learn)


def test_learn_sequence_names_each_rows_node_by_id_through_removals():
    rng = np.random.default_rng(4)
    X = np.concatenate([c + 0.2 * rng.standard_normal((60, 3)) for c in rng.uniform(0, 2, (6, 3))])
    a = GrowWhenRequired(dim=3, novelty=0.6, max_age=3, seed=1)
    b = GrowWhenRequired(dim=3, novelty=0.6, max_age=3, seed=1)
    step_by_step = []
    for x in X:
        index = a.learn(x)
        step_by_step.append(int(a.node_ids[index]))
    ids = b.learn_sequence(X, ids=True)
    assert ids.tolist() == step_by_step
    assert np.array_equal(a.weights, b.weights)
    assert len(set(step_by_step) - set(a.node_ids.tolist())) > 0  # some rows' nodes were removed
