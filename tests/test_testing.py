"""mirrorsim.testing catches the contract breaks a plug-in author is likely to make."""

from __future__ import annotations

import _mirrorsim_plugins.attention_gwr as attention_gwr
import _mirrorsim_plugins.perception as perception
import _mirrorsim_plugins.schemas as schemas
import numpy as np
import pytest

from mirrorsim.testing import ContractError, check_attention, check_plugin, check_world


@pytest.mark.parametrize("module", [attention_gwr, perception, schemas])
def test_builtin_plugins_pass(module):
    check_plugin(module)


def test_the_readme_plugin_passes(circle):
    check_plugin(circle)


def test_a_world_with_unseeded_noise_fails(circle):
    class Noisy(circle.CircleWorld):
        def observe(self):
            obs = super().observe()
            obs.stimulus = obs.stimulus + np.random.default_rng().normal(size=2)  # not from rng
            return obs

    with pytest.raises(ContractError, match="not deterministic"):
        check_world(Noisy(circle.CircleConfig(name="circle")))


def test_a_world_with_a_wrong_stimulus_shape_fails(circle):
    class Short(circle.CircleWorld):
        stimulus_dim = 3

    with pytest.raises(ContractError, match=r"shape \(2,\), expected \(3,\)"):
        check_world(Short(circle.CircleConfig(name="circle")))


def test_a_world_whose_self_view_is_not_a_stimulus_fails(circle):
    class Wrong(circle.CircleWorld):
        def self_stimulus(self):
            return np.zeros(3)

    with pytest.raises(ContractError, match=r"self_stimulus\(\) must be a finite vector"):
        check_world(Wrong(circle.CircleConfig(name="circle")))

    class Right(circle.CircleWorld):
        def self_stimulus(self):
            return self.learner.copy()

    check_world(Right(circle.CircleConfig(name="circle")))


def test_a_world_whose_constant_control_is_not_a_stimulus_fails(circle):
    class Wrong(circle.CircleWorld):
        def constant_target(self, name):
            return np.zeros(3)

    with pytest.raises(ContractError, match=r"constant_target\('centre'\) must be a finite"):
        check_world(Wrong(circle.CircleConfig(name="circle")))

    class Clash(circle.CircleWorld):
        constant_controls = ("snapshot",)

    with pytest.raises(ContractError, match="name of a built-in control"):
        check_world(Clash(circle.CircleConfig(name="circle")))

    class Unmeasured(circle.CircleWorld):
        headline_measures = ("energy",)

    with pytest.raises(ContractError, match="headline measure 'energy' is not measured"):
        check_world(Unmeasured(circle.CircleConfig(name="circle")))

    class Misranked(circle.CircleWorld):
        pair_ranking = (("distance", False), ("score", True))

    with pytest.raises(ContractError, match="pair_ranking measure 'score' is not measured"):
        check_world(Misranked(circle.CircleConfig(name="circle")))


def test_a_network_that_forgets_to_report_nodes_fails():
    from mirrorsim.gwr import GrowWhenRequired

    class Silent(GrowWhenRequired):
        @property
        def listener(self):
            return None

        @listener.setter
        def listener(self, value):
            pass  # drops the mirror system: schemas would never follow nodes

    with pytest.raises(ContractError, match="node events disagree"):
        check_attention(lambda dim, seed: Silent(dim=dim, novelty=0.9, seed=seed), dim=3)


def test_a_network_whose_learn_sequence_is_not_learn_fails():
    from mirrorsim.gwr import GrowWhenRequired

    class Hasty(GrowWhenRequired):
        def learn_sequence(self, stimuli):
            return np.array([self.learn(x) for x in stimuli[::2]])  # skips every other row

    with pytest.raises(ContractError, match="learn_sequence"):
        check_attention(lambda dim, seed: Hasty(dim=dim, novelty=0.9, seed=seed), dim=3)


def test_a_misspelt_hook_fails():
    import types

    import mirrorsim

    module = types.ModuleType("typo")

    @mirrorsim.hookimpl
    def register_world(register):  # missing "s"
        pass

    module.register_world = register_world
    with pytest.raises(ContractError, match="register_world"):
        check_plugin(module)


def test_rollout_takes_a_world_class_with_its_config(circle):
    from mirrorsim.testing import rollout

    built = circle.CircleWorld(circle.CircleConfig(name="circle", radius=2.0))
    by_instance = rollout(built, "record", steps=60, seed=3)
    by_class = rollout(circle.CircleWorld, "record", 60, seed=3, config=built.config)
    for key in ("stimulus", "in_context", "demo", "learner"):
        assert np.array_equal(by_class[key], by_instance[key]), key
    assert np.abs(by_class["demo"]).max() == pytest.approx(2.0)  # that config, not the default
    # the README's example marks its first `start` steps out of social context
    start = built.config.start
    assert not by_class["in_context"][:start].any() and by_class["in_context"][start:].all()
    # a registered world's class alone: the defaults of the config it is registered with
    by_default = rollout(circle.CircleWorld, "record", 60, seed=3)
    assert np.abs(by_default["demo"]).max() == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (
            lambda c: (c.CircleWorld(c.CircleConfig(name="circle")), c.CircleConfig()),
            "and a config",
        ),
        (lambda c: (c.CircleConfig, None), "not the class CircleConfig"),
        (lambda c: ("circle", None), "not str"),
        (
            lambda c: (type("Unregistered", (c.CircleWorld,), {"name": "nowhere"}), None),
            "needs its config",
        ),
    ],
)
def test_rollout_refuses_what_it_cannot_step_in_one_line(circle, make, expected):
    from mirrorsim.testing import rollout

    world, config = make(circle)
    with pytest.raises(TypeError, match=expected) as err:
        rollout(world, "record", 10, config=config)
    assert "\n" not in str(err.value)


def test_the_docs_example_plugin_is_the_readmes(circle):
    from tests.conftest import ROOT, readme_plugin_source

    assert (ROOT / "docs" / "example_plugin.py").read_text() == readme_plugin_source()


def test_a_sequence_schema_whose_perceived_target_is_misshapen_fails():
    """The check tells a schema update each learning stimulus and reads its target for a
    perception, as the mirror system does with the optional parts (docs/plugins.md)."""
    from mirrorsim.testing import check_schema_update

    class Broken(schemas.SequenceTargets):
        def target(self, schema, step, weight, x=None):
            good = super().target(schema, step, weight, x)
            return good if x is None else good[:-1]  # drops a dimension when it reads x

    check_schema_update(schemas.SequenceTargets(schemas.SequenceConfig()), 4)
    with pytest.raises(ContractError, match="shape"):
        check_schema_update(Broken(schemas.SequenceConfig()), 4)
