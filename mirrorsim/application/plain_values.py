"""The one rule for moving a composed config to another job without composing it again.

Two jobs of a sweep whose overrides differ only in plain values (``attention.novelty=0.1`` against
``attention.novelty=0.2``, ``seed=3`` against ``seed=4``) have the same config but for those values:
the second job's config is the first's with them set (:func:`set_value`, as Hydra's config loader
sets a ``key=value`` override), without the compose. Any other difference (a config group's choice,
an addition, a deletion, a key of Hydra's own node, a list or a dict) changes what is composed: that
job is composed afresh.

The command's checks (:mod:`mirrorsim.application.overrides`: one config per swept value) and the
``mirrorsim`` launcher's batches (:mod:`mirrorsim.application.batch`: one config per batch, moved
from job to job) both decide with :func:`sets_plain_value`. It imports nothing of mirrorsim's.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from omegaconf import DictConfig, ListConfig, OmegaConf

_ABSENT = object()


def sets_plain_value(override: Any, cfg: DictConfig, groups: Collection[str]) -> bool:
    """Whether the parsed Hydra override ``override`` only sets a plain value of ``cfg``.

    That is: a change (``key=value``: no ``+``, ``++``, ``~`` or ``@package``), not a sweep, of a
    key outside Hydra's own node and not a config group (``groups``: the groups the composed
    config chose, its ``hydra.runtime.choices``; a key with a ``/`` is one too), to a string, a
    number or a bool (null, a list or a dict are merged into the node: Hydra's business), at a
    key that holds a value in ``cfg`` (not a node of others: an absent key is composed).
    """
    from hydra.core.override_parser.types import OverrideType

    if override.type != OverrideType.CHANGE or override.package is not None:
        return False
    if override.is_hydra_override() or override.is_sweep_override():
        return False
    key = override.key_or_group
    if "/" in key or key in groups:
        return False
    value = override.value()
    if value is None or not isinstance(value, (str, int, float, bool)):
        return False
    node = OmegaConf.select(cfg, key, default=_ABSENT, throw_on_missing=False)
    return node is not _ABSENT and not isinstance(node, (DictConfig, ListConfig))


def set_value(cfg: DictConfig, override: Any) -> None:
    """Set a plain-value ``override`` (:func:`sets_plain_value`) in ``cfg``, as Hydra's config
    loader applies it; the config's typed nodes check the value (an ``OmegaConfBaseException``)."""
    OmegaConf.update(cfg, override.key_or_group, override.value(), merge=True)
