"""The node <-> schema coupling: one schema per node, for life, whatever the stream."""

from __future__ import annotations

import numpy as np
from _mirrorsim_plugins.schemas import SequenceConfig, SequenceTargets, SingleTarget
from hypothesis import given, settings
from hypothesis import strategies as st

from mirrorsim.engine.mirror import MirrorSystem
from mirrorsim.gwr import GrowWhenRequired


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    novelty=st.floats(0.3, 0.95),
    max_age=st.integers(2, 30),
    variant=st.sampled_from(["marom", "marsland"]),
    schema=st.sampled_from(["single", "sequence"]),
)
def test_schemas_are_exactly_the_nodes_after_every_step(seed, novelty, max_age, variant, schema):
    rng = np.random.default_rng(seed)
    net = GrowWhenRequired(dim=3, novelty=novelty, max_age=max_age, variant=variant, seed=seed)
    update = SingleTarget() if schema == "single" else SequenceTargets(SequenceConfig())
    events = {"added": 0, "removed": 0}
    mirror = MirrorSystem(
        net,
        update,
        on_added=lambda **kw: events.__setitem__("added", events["added"] + 1),
        on_removed=lambda **kw: events.__setitem__("removed", events["removed"] + 1),
    )
    centres = rng.uniform(0, 2, size=(4, 3))
    for step in range(400):
        # a drifting, clustered stream: nodes are made, moved and (with small max_age) deleted
        x = centres[(step // 50) % 4] + 0.2 * rng.standard_normal(3)
        mirror.learn(x)
        assert set(mirror.schemas) == {int(i) for i in net.node_ids}
    assert events["added"] - events["removed"] == len(net)


def test_single_target_schema_stays_the_node_vector():
    rng = np.random.default_rng(1)
    net = GrowWhenRequired(dim=4, novelty=0.5, seed=0)
    mirror = MirrorSystem(net, SingleTarget())
    for _ in range(500):
        mirror.learn(rng.uniform(size=4))
    targets = mirror.targets()
    assert np.allclose(targets, net.weights, atol=1e-12)


def test_recall_returns_the_winners_target_and_none_when_novel():
    net = GrowWhenRequired(dim=2, novelty=0.5, seed=0)
    mirror = MirrorSystem(net, SingleTarget())
    for x in ([0.0, 0.0], [1.0, 0.0]) * 20:
        mirror.learn(np.array(x))
    winner, target = mirror.recall(np.array([0.05, 0.0]))
    assert winner == net.recognise(np.array([0.05, 0.0])) >= 0
    assert np.array_equal(target, net.weights[winner])
    assert mirror.recall(np.array([50.0, 50.0])) == (-1, None)


def _feed(update, stream):
    """Tell ``update`` that each (schema, x) of ``stream`` was a learning step, in order."""
    for schema, x in stream:
        update.observed(schema, np.array([x], dtype=float))


def test_sequence_schema_holds_the_stimulus_lead_steps_later():
    seq = SequenceTargets(SequenceConfig(length=4, spacing=0.17, lead=2))
    a, b = seq.create(np.zeros(1), np.zeros(1)), seq.create(np.zeros(1), np.zeros(1))
    # node a wins 0.0 .. 0.3, then node b 0.4 .. 0.6: a's last stimuli are followed by b's
    _feed(seq, [(a, 0.0), (a, 0.1), (a, 0.2), (a, 0.3), (b, 0.4), (b, 0.5), (b, 0.6)])
    # a: keys 0.0 (with 0.1, 0.2 within spacing: means 0.1, successor means 0.3) and 0.3 -> 0.5
    assert np.allclose(a.keys[:, 0], [0.1, 0.3]) and np.allclose(a.targets[:, 0], [0.3, 0.5])
    assert np.allclose(a.counts, [3, 1])
    # b's 0.5 and 0.6 wait for what follows them; a new episode drops them
    assert np.allclose(b.keys[:, 0], [0.4]) and np.allclose(b.targets[:, 0], [0.6])
    seq.begin_sequence()
    _feed(seq, [(a, 5.0), (a, 5.0)])
    assert len(b) == 1 and len(a) == 2


def test_sequence_schema_next_target_is_the_nearest_keys_successor():
    seq = SequenceTargets(SequenceConfig(length=8, spacing=0.05, lead=3))
    s = seq.create(np.zeros(1), np.zeros(1))
    _feed(seq, [(s, 0.1 * t) for t in range(10)])
    # every key (0.0 .. 0.6) has the stimulus 0.3 ahead of it
    assert np.allclose(s.targets - s.keys, 0.3)
    w = np.zeros(1)
    assert np.isclose(seq.target(s, 0, w, np.array([0.21]))[0], 0.5)
    # with no perception given: the successor of the key nearest the node's vector
    assert np.isclose(seq.target(s, 0, np.array([0.6]))[0], 0.9)


def test_sequence_schema_plays_on_while_its_node_keeps_winning():
    seq = SequenceTargets(SequenceConfig(length=8, spacing=0.05, lead=3, hold=4))
    s = seq.create(np.zeros(1), np.zeros(1))
    _feed(seq, [(s, 0.1 * t) for t in range(10)])
    x, w = np.array([0.0]), np.zeros(1)
    played = [round(float(seq.target(s, step, w, x)[0]), 6) for step in (0, 3, 4, 8)]
    # 0.3 ahead of the perception, then one successor further every 4 steps, to 0.9 (the last
    # key's successor: where the schema's sequence ends)
    assert played == [0.3, 0.3, 0.6, 0.9]
    # a successor already reached is passed over: perceived at 0.3, the next target is not 0.3
    assert np.isclose(seq.target(s, 0, w, np.array([0.3]))[0], 0.6)


def test_sequence_schema_with_no_lead_targets_the_state_itself():
    """lead 0: the successor is the stimulus itself (the control: nothing says where next)."""
    seq = SequenceTargets(SequenceConfig(length=4, spacing=0.05, lead=0))
    s = seq.create(np.zeros(1), np.zeros(1))
    _feed(seq, [(s, 0.1 * t) for t in range(4)])
    assert np.allclose(s.targets, s.keys)


def test_mirror_system_tells_the_sequence_schema_each_stimulus_of_its_nodes_chunk():
    """On a ramp (x_t = c t), every successor is its key plus c * lead: the schema saw, for
    each of its node's stimuli, exactly the stimulus ``lead`` steps later in the same episode."""
    lead, c = 5, 0.01
    net = GrowWhenRequired(dim=1, novelty=0.9, seed=0)
    mirror = MirrorSystem(net, SequenceTargets(SequenceConfig(length=50, spacing=0.02, lead=lead)))
    for _ in range(3):  # three episodes of the same ramp
        mirror.learn_sequence((c * np.arange(200.0))[:, None])
    schemas = [mirror.schemas[int(i)] for i in net.node_ids]
    assert sum(len(s) for s in schemas) > len(schemas)  # keys along the chunks
    for s in schemas:
        if len(s):
            assert np.allclose(s.targets - s.keys, c * lead)
    # the episode's last ``lead`` stimuli have no successor: no key stands at or past them
    keys = np.concatenate([s.keys[:, 0] for s in schemas if len(s)])
    assert keys.max() < c * (200 - lead)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 10_000), max_age=st.integers(2, 12))
def test_a_sequence_learnt_at_once_gives_the_schemas_of_step_by_step(seed, max_age):
    """The compiled network names each row's node by id (nodes are removed meanwhile): the
    schemas are those of telling each stimulus as it is learnt, bit for bit."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 2, size=(4, 3))
    stream = np.array([centres[(t // 40) % 4] + 0.2 * rng.standard_normal(3) for t in range(400)])
    mirrors = []
    for at_once in (True, False):
        net = GrowWhenRequired(dim=3, novelty=0.6, max_age=max_age, seed=seed)
        mirror = MirrorSystem(net, SequenceTargets(SequenceConfig(length=4, spacing=0.2, lead=7)))
        for part in (stream[:250], stream[250:]):  # two episodes
            if at_once:
                mirror.learn_sequence(part)
            else:
                mirror.begin_sequence()
                for x in part:
                    mirror.learn(x)
        mirrors.append(mirror)
    a, b = mirrors
    assert np.array_equal(a.attention.weights, b.attention.weights)
    assert set(a.schemas) == set(b.schemas)
    for node_id, s in a.schemas.items():
        t = b.schemas[node_id]
        assert np.array_equal(s.keys, t.keys) and np.array_equal(s.targets, t.targets)
        assert np.array_equal(s.counts, t.counts)
