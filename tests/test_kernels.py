"""What the built-in components declare to a compiled recall loop (:mod:`mirrorsim.kernels`),
what a subclass that changes the declared arithmetic declares (nothing), and the state a recall
kernel hands over and takes back."""

from __future__ import annotations

import numpy as np
from _mirrorsim_plugins.perception import MinMaxConfig, MinMaxPerception
from _mirrorsim_plugins.schemas import SequenceConfig, SequenceTargets, SingleTarget

from mirrorsim import controls
from mirrorsim.engine.mirror import MirrorSystem
from mirrorsim.gwr import GrowWhenRequired
from mirrorsim.kernels import (
    NETWORK,
    TABLE,
    NetworkKernel,
    PerceptionKernel,
    RecallKernel,
    declared,
    imitator_kernels,
)


def _mirror(schema=None) -> tuple[GrowWhenRequired, MirrorSystem]:
    net = GrowWhenRequired(dim=2, novelty=0.5, seed=0)
    mirror = MirrorSystem(net, schema or SingleTarget())
    for x in ([0.0, 0.0], [1.0, 0.0]) * 20:
        mirror.learn(np.array(x))
    return net, mirror


def _perception() -> MinMaxPerception:
    p = MinMaxPerception(MinMaxConfig(noise=0.1), 2)
    p.fit(np.array([[0.0, 1.0], [2.0, 5.0]]))
    return p


def test_the_minmax_perception_declares_its_scaling_and_a_subclass_of_its_own_none():
    p = _perception()
    k = declared(p)
    assert isinstance(k, PerceptionKernel)
    assert np.array_equal(k.lo, p.lo) and np.array_equal(k.span, p.span) and k.sd == 0.1

    class Theirs(MinMaxPerception):
        def __call__(self, stimulus, rng):
            return super().__call__(stimulus, rng) * 2

    assert declared(Theirs(MinMaxConfig(), 2)) is None
    assert declared(object()) is None  # no kernel method at all


def test_the_gwr_and_single_targets_declare_theirs_a_sequence_schema_none():
    net, mirror = _mirror()
    k = declared(net)
    assert isinstance(k, NetworkKernel) and len(k.weights) == len(net)
    assert mirror.undeclared() is None
    _, sequence = _mirror(SequenceTargets(SequenceConfig()))
    assert sequence.recall_kernel(None, lambda v: v) is None
    assert sequence.undeclared() == "the schema update 'SequenceTargets'"


def test_the_mirror_recall_hands_its_winner_bookkeeping_over_and_takes_it_back():
    net, mirror = _mirror()
    p = _perception()
    recaller = controls.MirrorRecall(mirror, p, coupling=np.arange(len(net))[::-1].copy())
    mirror.recall(np.array([0.0, 0.0]))
    mirror.recall(np.array([0.0, 0.0]))
    k = recaller.kernel(10)
    assert isinstance(k, RecallKernel) and k.mode == NETWORK
    assert (k.state[0]["last_winner"], k.state[0]["run_length"]) == mirror.recall_state()
    assert mirror.recall_state()[1] == 1
    # node i's target is the coupled node's, in world units, as the Python recall gives it
    for i in range(len(net)):
        _, target = recaller(net.weights[i])
        assert np.array_equal(k.targets[k.coupling[i]], target)
    k.state[0]["last_winner"], k.state[0]["run_length"] = 0, 7
    recaller.resume(k, 10)
    assert mirror.recall_state() == (0, 7)
    assert list(k.rows_asked(np.array([-1, 0, 1, -1]))) == [k.coupling[0], k.coupling[1]]


def test_the_table_controls_declare_their_steps_targets():
    stimuli = np.arange(10.0).reshape(5, 2)
    drawn = controls.SnapshotRecall(stimuli, lambda ep: np.random.default_rng(ep))
    python = controls.SnapshotRecall(stimuli, lambda ep: np.random.default_rng(ep))
    k = drawn.kernel(20)
    assert k.mode == TABLE
    for t in range(20):  # the same stream: the same targets, step by step
        assert np.array_equal(k.target(k.rows[t]), python(None)[1])
    constant = controls.ConstantRecall(np.array([1.0, 2.0])).kernel(3)
    assert list(constant.rows_asked(np.full(3, -1))) == [0, 0, 0]


def test_every_recall_kernel_hands_a_loop_the_same_types():
    """A network's kernel (its frozen weights, read-only) and a table's (placeholders) give a
    compiled loop arrays of one numba type each, so the loop compiles once for both (it
    compiled twice on a fresh cache: a first run took a few seconds more), and the network's
    own arrays stay as they were."""
    import numba

    net, mirror = _mirror()
    network = controls.MirrorRecall(mirror, _perception()).kernel(10)
    table = controls.SnapshotRecall(np.arange(10.0).reshape(5, 2), np.random.default_rng).kernel(5)
    handed = [(k.weights, k.half_sq, k.coupling, k.rows, k.state) for k in (network, table)]
    assert [numba.typeof(a) for a in handed[0]] == [numba.typeof(a) for a in handed[1]]
    assert not network.weights.flags.writeable and not table.weights.flags.writeable
    before = net.weights.copy()
    given = np.ones((2, 2))
    RecallKernel(NETWORK, np.zeros((2, 2)), weights=given, half_sq=np.ones(2))
    assert given.flags.writeable  # (a view is made read-only, not the caller's array)
    assert np.array_equal(net.weights, before)


def test_what_keeps_the_python_loop_is_said_by_name():
    class Learner:
        perception = _perception()
        inverse_model = object()
        recaller = controls.ConstantRecall(np.zeros(2))

    assert imitator_kernels(Learner, 5, tuple) == (
        "the inverse model 'object' declares no compiled kernel for this world"
    )

    class Kernelled:
        def kernel(self):
            return ()

    Learner.inverse_model = Kernelled()
    pk, ik, rk = imitator_kernels(Learner, 5, tuple)
    assert isinstance(pk, PerceptionKernel) and ik == () and rk.mode == TABLE
    Learner.recaller = lambda x: (-1, None)
    assert imitator_kernels(Learner, 5, tuple) == (
        "the recaller 'function' declares no compiled kernel"
    )
    Learner.perception = object()
    assert imitator_kernels(Learner, 5, tuple) == (
        "the perception 'object' declares no compiled kernel"
    )
