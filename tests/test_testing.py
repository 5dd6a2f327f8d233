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
