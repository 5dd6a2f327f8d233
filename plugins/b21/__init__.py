"""The B21 wall-following world (paper section 5) on pymunk, and its rule inverse model.

Registers the world ``b21`` (:class:`~.world.B21World`, options :class:`~.config.B21Config`) and
the inverse models ``b21_rules`` (:class:`~.rules.RuleInverseModel`, options
:class:`~.config.RulesConfig`: the rules on the target's state), ``b21_rules_continuous`` (the
same rules on the target's own wall distance and angle, options
:class:`~.config.ContinuousRulesConfig`) and ``b21_explored``
(:class:`~.explored.ExploredInverseModel`, options :class:`~.explored.ExploredConfig`: learned
by self-exploration, beyond the paper).
See ``README.md`` in this folder for the energy and the rules.
"""

from mirrorsim import hookimpl

from .config import B21Config, B21RecallConfig, ContinuousRulesConfig, RulesConfig
from .explored import ExploredConfig, ExploredInverseModel
from .rules import RuleInverseModel, state_label
from .world import B21World

__all__ = [
    "B21Config",
    "B21RecallConfig",
    "B21World",
    "ContinuousRulesConfig",
    "ExploredConfig",
    "ExploredInverseModel",
    "RuleInverseModel",
    "RulesConfig",
    "state_label",
]


@hookimpl
def register_worlds(register):
    register("b21", B21World, config=B21Config)


@hookimpl
def register_inverse_models(register):
    register("b21_rules", RuleInverseModel, config=RulesConfig)
    register("b21_rules_continuous", RuleInverseModel, config=ContinuousRulesConfig)
    register("b21_explored", ExploredInverseModel, config=ExploredConfig)
