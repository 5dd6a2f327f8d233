"""The node <-> schema coupling: one schema per node, for life, whatever the stream."""

from __future__ import annotations

import numpy as np
from _mirrorsim_plugins.schemas import SequenceConfig, SequenceTargets, SingleTarget
from hypothesis import given, settings
from hypothesis import strategies as st

from mirrorsim.gwr import GrowWhenRequired
from mirrorsim.mirror import MirrorSystem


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


def test_sequence_schema_plays_its_targets_in_order():
    seq = SequenceTargets(SequenceConfig(length=3, spacing=0.5, hold=2))
    schema = seq.create(np.zeros(1), np.zeros(1))
    for x in (1.0, 2.0):  # each far from the last target: appended while there is room
        schema = seq.update(schema, np.zeros(1), np.array([x]), 0.1)
    played = [float(seq.target(schema, s, np.zeros(1))[0]) for s in range(8)]
    assert played == [0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0]
    assert len(schema) == 3
    # a full schema refines its nearest target instead of growing
    schema = seq.update(schema, np.zeros(1), np.array([3.0]), 0.5)
    assert len(schema) == 3 and np.isclose(schema[2][0], 2.5)
