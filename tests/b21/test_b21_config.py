"""The B21 config: contract names, defaults, range checks; the plug-in's registrations."""

import _mirrorsim_plugins.b21 as plugin
import pytest
from _mirrorsim_plugins.b21 import (
    B21Config,
    B21RecallConfig,
    B21World,
    ContinuousRulesConfig,
    ExploredConfig,
    ExploredInverseModel,
    RuleInverseModel,
    RulesConfig,
)
from omegaconf import OmegaConf

from mirrorsim.config import PhaseLengths, WorldConfig
from mirrorsim.errors import ConfigError


def test_contract_names_and_paper_defaults():
    c = B21Config()
    assert isinstance(c, WorldConfig)
    assert isinstance(c.learn, PhaseLengths) and isinstance(c.recall, B21RecallConfig)
    assert (c.learn.episodes, c.learn.steps) == (1, 10000)
    assert (c.recall.episodes, c.recall.steps, c.recall.interrupt_every) == (1, 6000, 1000)
    assert c.record_seed == 0
    assert c.arena_size == 5.0 and c.sonar_count == 20
    assert 10000 * c.dt / 60 == pytest.approx(40, abs=1)  # 10000 steps ~ 40 minutes


@pytest.mark.parametrize(
    "field, value",
    [
        ("sonar_noise", -0.1),
        ("sonar_model", "laser"),
        ("robot_radius", 0.0),
        ("dt", -1.0),
        ("sonar_count", 4),
        ("camera_fov_deg", 400.0),
        ("camera_miss_prob", 1.0),
        ("avoid_release", 0.1),
        ("energy_band_max", 0.05),
        ("energy_angle_deg", 95.0),
        ("wander_forward_prob", 1.5),
        ("wander_max_steps", 1),
        ("human_change_max_steps", 10),
        ("human_cross_prob", -0.2),
        ("wall_distance", 0.1),
        ("arena_size", 2.0),
        ("turn_forward_speed", 1.0),
        ("avoidance_penalty", -1.0),
    ],
)
def test_a_bad_value_names_its_option(field, value):
    with pytest.raises(ConfigError, match=f"^{field} "):
        B21Config(**{field: value})


def test_bad_phase_lengths():
    with pytest.raises(ConfigError, match="^recall.interrupt_every "):
        B21RecallConfig(interrupt_every=0)
    with pytest.raises(ConfigError):
        B21RecallConfig(steps=0)


def test_bad_rules_config():
    with pytest.raises(ConfigError, match="^far "):
        RulesConfig(far=2.0)
    with pytest.raises(ConfigError, match="^tolerance_deg "):
        RulesConfig(tolerance_deg=0.0)
    with pytest.raises(ConfigError, match="^target must be one of state, continuous, got 'x'$"):
        RulesConfig(target="x")
    for hold in (0.15, 0.5, 0.6):  # inside the good band (near, far) only
        with pytest.raises(ConfigError, match="^hold_distance must lie between near"):
            RulesConfig(hold_distance=hold)
    with pytest.raises(ConfigError, match="^hold_distance "):
        RulesConfig(far=0.3)  # (the default 0.325 then lies outside the band)
    assert ContinuousRulesConfig(far=0.3).far == 0.3  # (continuous reads no hold_distance)


def test_the_rules_read_states_by_default_and_continuous_by_name():
    rules = RulesConfig()
    assert (rules.target, rules.hold_distance) == ("state", 0.325)
    assert rules.hold_distance == pytest.approx((rules.near + rules.far) / 2)  # the good band's
    assert ContinuousRulesConfig().target == "continuous"
    assert isinstance(ContinuousRulesConfig(), RulesConfig)


def test_omegaconf_structured_round_trip_and_checks():
    node = OmegaConf.structured(B21Config(name="b21"))
    node.recall.interrupt_every = 500
    node.learn.steps = 200
    obj = OmegaConf.to_object(node)
    assert isinstance(obj, B21Config) and isinstance(obj.recall, B21RecallConfig)
    assert (obj.recall.interrupt_every, obj.learn.steps) == (500, 200)
    bad = OmegaConf.merge(OmegaConf.structured(B21Config(name="b21")), {"sonar_noise": -1.0})
    with pytest.raises(Exception) as info:
        OmegaConf.to_object(bad)
    err = info.value
    assert isinstance(err, ConfigError) or isinstance(err.__cause__, ConfigError)


def test_the_plugin_registers_the_world_and_the_inverse_model():
    worlds, models = [], []
    plugin.register_worlds(register=lambda *a, **k: worlds.append((a, k)))
    plugin.register_inverse_models(register=lambda *a, **k: models.append((a, k)))
    assert worlds == [(("b21", B21World), {"config": B21Config})]
    assert models == [
        (("b21_rules", RuleInverseModel), {"config": RulesConfig}),
        (("b21_rules_continuous", RuleInverseModel), {"config": ContinuousRulesConfig}),
        (("b21_explored", ExploredInverseModel), {"config": ExploredConfig}),
    ]
    world = B21World(B21Config())
    assert isinstance(RuleInverseModel(RulesConfig(), world), RuleInverseModel)
