"""Mirror activation (issue 12.1): the imitator's self-view, the mirror measures, a whole run."""

import os

os.environ.setdefault("MUJOCO_GL", "disable")

import json  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from _mirrorsim_plugins.humanoid import HumanoidConfig, HumanoidWorld  # noqa: E402
from _mirrorsim_plugins.humanoid import model as M  # noqa: E402

from mirrorsim.application import execute as app  # noqa: E402
from mirrorsim.engine import mirror_activation
from mirrorsim.gwr import GrowWhenRequired  # noqa: E402

NJ = M.NJ
GLASS_Q = GLASS_V = NJ  # a body's glass's qpos and dof addresses in its own model


def _same_state(world, rng):
    """Both bodies in one random state: joints, glass pose (each at its own place) and motion."""
    demo, imit = (body.data for body in world.bodies)
    q = rng.uniform(-0.6, 0.6, NJ)
    v = rng.normal(0.0, 1.0, NJ)
    demo.qpos[:NJ] = imit.qpos[:NJ] = q
    demo.qvel[:NJ] = imit.qvel[:NJ] = v
    lift = np.array([0.02, -0.03, 0.15])
    shift = M.base_position("imit") - M.base_position("demo")
    demo.qpos[GLASS_Q : GLASS_Q + 3] += lift
    imit.qpos[GLASS_Q : GLASS_Q + 3] = demo.qpos[GLASS_Q : GLASS_Q + 3] + shift
    quat = rng.normal(size=4)
    demo.qpos[GLASS_Q + 3 : GLASS_Q + 7] = imit.qpos[GLASS_Q + 3 : GLASS_Q + 7] = (
        quat / np.linalg.norm(quat)
    )
    motion = rng.normal(0.0, 0.5, 6)
    demo.qvel[GLASS_V : GLASS_V + 6] = imit.qvel[GLASS_V : GLASS_V + 6] = motion
    for body in world.bodies:
        mujoco.mj_forward(body.model, body.data)


@pytest.mark.parametrize("encoding", ["raw", "tanh"])
def test_the_self_view_is_the_demonstrators_view_when_both_bodies_are_in_one_state(encoding):
    world = HumanoidWorld(HumanoidConfig(velocity_encoding=encoding))
    try:
        # a record episode: the demonstrator's view live (a recall replays its performance)
        world.initialize_episode("record", 0, np.random.default_rng(0))
        rng = np.random.default_rng(3)
        for _ in range(3):
            _same_state(world, rng)
            seen = world.observe().stimulus
            own = world.self_stimulus()
            np.testing.assert_allclose(own, seen, rtol=0, atol=1e-12)
            assert np.ptp(own[22:25]) > 0 and np.abs(own[28:34]).max() > 0  # glass posed, moving
        # the imitator's own joints move its self-view, not its view of the demonstrator
        imit = world.bodies[1]
        imit.data.qpos[4] += 0.3
        imit.data.qpos[GLASS_Q + 2] += 0.05
        mujoco.mj_forward(imit.model, imit.data)
        changed = np.flatnonzero(~np.isclose(world.self_stimulus(), seen, atol=1e-12, rtol=0))
        assert list(changed) == [4, 24]
        np.testing.assert_allclose(world.observe().stimulus, seen, rtol=0, atol=1e-12)
    finally:
        world.close()


def test_the_humanoid_world_keeps_the_contract_with_its_self_view():
    from mirrorsim.testing import check_world

    world = HumanoidWorld(HumanoidConfig())
    try:
        check_world(world, steps=20)
    finally:
        world.close()


def test_mirror_index_counts_the_same_node_and_never_two_nones():
    own = [np.array([0, 1, 1, -1, 2])]
    demo = [np.array([0, 1, 2, -1, -1])]
    assert mirror_activation.mirror_index(own, demo) == pytest.approx(2 / 5)
    # with a lag of 1 the own node 1 at step 2 matches the demonstrator's node of step 1
    assert mirror_activation.mirror_index(own, demo, lag=1) == pytest.approx(3 / 5)
    # step 4: 2 at step 2
    assert mirror_activation.mirror_index(own, demo, lag=4) == pytest.approx(4 / 5)
    # two episodes: the lag does not reach across them
    two = mirror_activation.mirror_index(
        [np.array([5, 5]), np.array([3, 4])], [np.array([5, 3]), np.array([4, 3])], 1
    )
    assert two == pytest.approx(3 / 4)


def test_chance_index_is_the_overlap_of_the_node_frequencies():
    own = [np.array([0, 0, 0, 0])]
    demo = [np.array([0, 1, 0, -1])]
    assert mirror_activation.chance_index(own, demo) == pytest.approx(0.5)
    assert mirror_activation.chance_index([np.array([-1, -1])], [np.array([-1, -1])]) == 0.0


def test_tracking_lag_finds_a_known_delay_and_agrees_with_the_direct_sum():
    rng = np.random.default_rng(0)
    demo = np.cumsum(rng.normal(size=(700, 5)), axis=0)
    delay = 37
    own = np.vstack([np.repeat(demo[:1], delay, axis=0), demo[:-delay]])
    own += 0.1 * rng.normal(size=own.shape)
    assert mirror_activation.tracking_lag([own], [demo], max_lag=120) == delay
    # the FFT sums are the direct sums: the same argmin on noise alone
    a, b = rng.normal(size=(200, 3)), rng.normal(size=(200, 3))
    direct = [((a[40:] - b[40 - k : 200 - k]) ** 2).sum() for k in range(41)]
    assert mirror_activation.tracking_lag([a], [b], max_lag=40) == int(np.argmin(direct))


def test_recognise_many_is_recognise_row_by_row():
    rng = np.random.default_rng(1)
    net = GrowWhenRequired(6, novelty=0.4, seed=0)
    net.learn_sequence(rng.uniform(size=(400, 6)))
    X = np.vstack([rng.uniform(size=(300, 6)), rng.uniform(3.0, 4.0, size=(5, 6))])
    many = net.recognise_many(X)
    assert list(many) == [net.recognise(x) for x in X]
    assert (many[-5:] == -1).all() and (many[:300] >= 0).any()


RUN = [
    "+world=humanoid",
    "attention.novelty=0.5",
    "world.learn.episodes=2",
    "world.learn.steps=1500",
    "world.recall.episodes=1",
    "world.recall.steps=1500",
    "render=false",
    "controls=[shuffled]",
]


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    """One short humanoid run with the mirror activation and one without (same seed)."""
    root = tmp_path_factory.mktemp("mirror")
    data = f"datasets_dir={root / 'datasets'}"
    on = app.run([*RUN, data], root / "on")
    off = app.run([*RUN, data, "mirror_activation=false", "figures=false"], root / "off")
    return on, off


def test_a_run_measures_the_mirror_activation_and_changes_nothing_else(two_runs):
    on, off = two_runs
    m_on = json.loads((on.run_dir / "metrics.json").read_text())
    m_off = json.loads((off.run_dir / "metrics.json").read_text())
    extra = {k for k in m_on if k not in m_off and not k.endswith("_s")}
    assert {
        "mirror_index",
        "mirror_index_lag",
        "mirror_lag_steps",
        "mirror_index_shuffled",
    } <= extra
    assert all("mirror" in k for k in extra)
    for key, value in m_off.items():  # the paper's measures, bit for bit
        if not key.endswith("_s") and key not in ("dataset_recorded", "config_hash"):
            assert m_on[key] == value, key
    assert 0 <= m_on["mirror_lag_steps"] <= mirror_activation.MAX_LAG
    assert m_on["mirror_index"] <= m_on["mirror_index_lag"] <= 1
    trace = np.load(on.run_dir / "recall_trace.npz")
    own, demo = trace["self_winner"], trace["demo_node"]
    assert own.shape == demo.shape == trace["winner"].shape
    np.testing.assert_array_equal(demo, trace["winner"])  # the learned recall's own winner
    assert mirror_activation.mirror_index(list(own), list(demo)) == m_on["mirror_index"]
    assert "shuffled/self_winner" in trace
    assert (on.run_dir / "fig3c_mirror.png").is_file()
    assert "self_winner" not in np.load(off.run_dir / "recall_trace.npz")


def test_the_learned_coupling_mirrors_more_than_the_shuffled_one(two_runs):
    m = json.loads((two_runs[0].run_dir / "metrics.json").read_text())
    assert m["mirror_index_lag"] > m["mirror_index_lag_shuffled"]
    assert m["mirror_index"] > m["mirror_index_chance"]


def test_the_episode_recognised_at_once_is_the_episode_recognised_step_by_step():
    from _mirrorsim_plugins.perception import MinMaxConfig, MinMaxPerception

    rng = np.random.default_rng(2)
    net = GrowWhenRequired(34, novelty=0.3, seed=0)
    net.learn_sequence(rng.uniform(size=(500, 34)))
    perception = MinMaxPerception(MinMaxConfig(noise=0.05), 34)
    perception.fit(rng.uniform(size=(100, 34)))
    own = list(rng.uniform(size=(60, 34)))

    class Learner:
        perceived = None

    learner = Learner()
    rec = mirror_activation.SelfRecognition(
        net, perception, np.random.default_rng(7), learner, False, True
    )
    views = iter(own)
    keep_own, keep_seen = rec.keepers(lambda: next(views))
    seen = rng.uniform(size=(60, 34))
    for x in seen:
        keep_own()
        learner.perceived = x
        keep_seen()
    out = rec.finish(np.full(60, 99))
    step_rng = np.random.default_rng(7)
    expected = [net.recognise(perception(v, step_rng)) for v in own]
    assert list(out["self_winner"]) == expected
    assert list(out["demo_node"]) == [net.recognise(x) for x in seen]  # not the winners given
    assert rec.views[0].shape == rec.views[1].shape == (60, 34)
