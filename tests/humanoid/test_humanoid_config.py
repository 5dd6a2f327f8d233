"""Config defaults and validation."""

import pytest
from _mirrorsim_plugins.humanoid import HumanoidConfig, PIDConfig, ReachConfig

from mirrorsim.config import WorldConfig
from mirrorsim.errors import ConfigError


def test_defaults_are_the_papers():
    cfg = HumanoidConfig()
    assert isinstance(cfg, WorldConfig) and cfg.name == "humanoid"
    assert (cfg.learn.episodes, cfg.learn.steps) == (20, 3000)
    assert (cfg.recall.episodes, cfg.recall.steps) == (3, 3000)
    assert cfg.radius == 0.04 and cfg.record_seed == 0
    assert cfg.timestep * cfg.substeps * cfg.learn.steps == pytest.approx(6.0)
    assert PIDConfig().name == "humanoid_pid" and ReachConfig().name == "humanoid_reach"
    assert cfg.velocity_encoding == "raw"  # the paper's input: velocities as they are
    assert cfg.grip == "where"  # the glass welded where it is when the boundary condition fires
    assert cfg.conditions == "worded"  # the boundary conditions as the paper words them


@pytest.mark.parametrize(
    "option, value",
    [
        ("timestep", 0.0),
        ("timestep", 0.05),
        ("substeps", 0),
        ("posture_noise", -0.1),
        ("timing_noise", -1.0),
        ("proprio_noise", -0.01),
        ("proprio_vel_noise", -0.01),
        ("radius", 0.0),
        ("radius", 1.0),
        ("drink_steps", 0),
        ("bonus", -1.0),
        ("distance_window", 0),
        ("hold_posture", "wander"),
        ("grip", "fist"),
        ("conditions", "cube"),
        ("velocity_encoding", "log"),
        ("joint_velocity_scale", 0.0),
        ("glass_velocity_scale", -0.1),
        ("glass_angular_velocity_scale", 0.0),
    ],
)
def test_bad_values_fail_in_one_sentence(option, value):
    with pytest.raises(ConfigError) as info:
        HumanoidConfig(**{option: value})
    message = str(info.value)
    assert message.startswith(f"world.{option} ") and "\n" not in message


@pytest.mark.parametrize(
    "cls, option",
    [
        (PIDConfig, "hold_radius"),
        (ReachConfig, "hold_radius"),
        (ReachConfig, "grasp_distance"),
        (ReachConfig, "rearm_distance"),
    ],
)
@pytest.mark.parametrize("value", [0.0, 0.5])
def test_inverse_model_config_validated(cls, option, value):
    with pytest.raises(ConfigError, match=f"inverse_model.{option}"):
        cls(**{option: value})


def test_inverse_model_defaults():
    from dataclasses import fields

    # the paper's model has one option, what "the target shows the hand at the glass" means
    assert [f.name for f in fields(PIDConfig)] == ["name", "hold_radius"]
    assert PIDConfig().hold_radius == 0.04
    cfg = ReachConfig()
    assert (cfg.hold_radius, cfg.grasp_distance, cfg.rearm_distance) == (0.04, 0.02, 0.08)
    assert cfg.carry is False
    world = HumanoidConfig(velocity_encoding="tanh")
    assert (
        world.joint_velocity_scale,
        world.glass_velocity_scale,
        world.glass_angular_velocity_scale,
    ) == (0.1, 0.03, 0.2)


def test_world_accepts_an_omegaconf_node_or_a_mapping():
    from _mirrorsim_plugins.humanoid import HumanoidWorld, PIDInverseModel
    from omegaconf import OmegaConf

    node = OmegaConf.structured(HumanoidConfig)
    node.pid.kp_elbow = 100.0
    world = HumanoidWorld(node)
    assert isinstance(world.config, HumanoidConfig) and world.config.pid.kp_elbow == 100.0
    assert HumanoidWorld({"posture_noise": 0.0}).config.posture_noise == 0.0
    inverse = PIDInverseModel(OmegaConf.create({"hold_radius": 0.03}), world)
    assert inverse.config.hold_radius == 0.03
    with pytest.raises(ConfigError, match="world.radius"):
        HumanoidWorld({"radius": -1.0})
