"""The World contract as the B21 keeps it: observations, phases, traces, measures, figures."""

from pathlib import Path

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World

from mirrorsim.components import InverseModel
from mirrorsim.testing import rollout as run_episode
from mirrorsim.world import Observation, World


def test_class_attributes():
    assert issubclass(B21World, World)
    assert B21World.name == "b21" and B21World.stimulus_dim == 20
    assert B21World.default_inverse_model == "b21_rules"
    assert B21World.has_demonstrator_in_recall is False


def test_record_phase_observation():
    world = B21World(B21Config())
    world.initialize_episode("record", 0, np.random.default_rng(0))
    obs = world.observe()
    assert isinstance(obs, Observation)
    assert obs.stimulus.shape == (20,) and obs.stimulus.dtype == np.float64
    assert np.all((obs.stimulus >= 0) & (obs.stimulus <= world.config.sonar_max_range))
    assert isinstance(obs.in_context, bool)
    np.testing.assert_array_equal(obs.state["ranges"], obs.stimulus)
    assert world.demonstrator("record") is not None
    assert world.innate_behaviour("record") is not None


def test_recall_phase_is_alone():
    world = B21World(B21Config())
    world.initialize_episode("recall", 0, np.random.default_rng(0))
    assert world.demonstrator("recall") is None and world.innate_behaviour("recall") is None
    assert world.observe().in_context is False
    assert np.isnan(world.trace()["human_x"])
    assert set(world.baselines()) == {"handcrafted", "random"}


def test_the_inverse_model_keeps_its_protocol():
    from _mirrorsim_plugins.b21 import RuleInverseModel

    assert isinstance(RuleInverseModel(None, B21World(B21Config())), InverseModel)


def test_step_before_initialize_is_an_error():
    with pytest.raises(RuntimeError):
        B21World(B21Config()).step()


def test_traces_measures_and_figure(tmp_path):
    world = B21World(B21Config())
    traces = [
        run_episode(world, "recall", 1200, seed=s, controller=world.baselines()["handcrafted"])
        for s in (0, 1)
    ]
    row = world.trace()
    assert {"x", "y", "heading", "energy", "avoidance", "interrupt"} <= set(row)
    assert all(isinstance(v, float) for v in row.values())
    for t in traces:
        t["winner"] = np.full(len(t["x"]), -1)
    metrics = world.measure(traces)
    assert {"energy", "avoidance_triggers", "energy_steps_fraction"} <= set(metrics)
    assert all(isinstance(v, float) for v in metrics.values())
    paths = world.figures(tmp_path, None, traces, metrics)
    assert [p.name for p in paths] == ["b21_trajectory.png"]
    data = Path(paths[0]).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    assert list(tmp_path.iterdir()) == [paths[0]]  # no temp file left behind


def test_the_plugin_passes_mirrorsims_conformance_checks():
    import _mirrorsim_plugins.b21 as plugin

    from mirrorsim.testing import check_plugin

    check_plugin(plugin)


def test_a_short_run_through_the_whole_engine(tmp_path):
    """Record, learn, recall and the baselines through ``mirrorsim.run``, shortened."""
    import json

    import mirrorsim

    result = mirrorsim.run(
        [
            "+world=b21",
            "world.learn.steps=1500",
            "world.recall.steps=1200",
            "world.recall.interrupt_every=400",
            f"datasets_dir={tmp_path}/datasets",
        ],
        run_dir=tmp_path / "run",
    )
    m = result.metrics
    for key in ("energy", "energy_handcrafted", "energy_random", "avoidance_triggers"):
        assert np.isfinite(m[key])
    assert m["interrupts"] == 2.0 and m["record_steps"] == 1500
    assert m["energy_handcrafted"] > m["energy_random"]
    assert (tmp_path / "run" / "b21_trajectory.png").exists()
    assert json.loads((tmp_path / "run" / "metrics.json").read_text())["world"] == "b21"


def test_the_constant_controls_are_the_states_they_are_named_after():
    from _mirrorsim_plugins.b21.rules import state_name

    world = B21World()
    assert state_name(world.constant_target("nowall")) == "no-wall"
    assert state_name(world.constant_target("wallleft")) == "wall-left/good/parallel"
