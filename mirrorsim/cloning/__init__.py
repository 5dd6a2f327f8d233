"""Behaviour-cloning baselines (issue 23): ``bc_knn`` and ``bc_mlp``, beyond the paper.

Beside the world's own baselines (the B21's ``handcrafted`` and ``random``), two learners are
trained on the very steps the mirror system learns from (the recording's in-context steps, as the
learn phase perceived them: the same min-max scaling and noise) and recalled under the same
protocol, seeds and inverse model (:mod:`.pairs`, :mod:`.models`, :mod:`.drivers`):

==========  ==========================================================================
 world       what is cloned, and how it acts
==========  ==========================================================================
 b21         perception -> the learner's own command while it followed the human; the
             command drives the robot (the world's interrupts and avoidance as ever)
 humanoid    perception -> the demonstrated state ``cloning.lead`` steps ahead (from
             observation only, as the paper's learner); the target goes to the same
             inverse model a node's target goes to
==========  ==========================================================================

Their measures land in ``metrics.json`` as ``<measure>_bc_knn`` and ``<measure>_bc_mlp``. They
depend on the seed (the learn phase's perception noise, the MLP's initial weights, the recall's
noise) but not on the network, so they are computed once per seed and shared by a sweep's jobs,
as the world's baselines are. ``baselines=[...]`` chooses which run (``world``: all the world's;
the default, behaviour cloning being an option: ``pip install 'mirrorsim[cloning]'``).
"""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable, Sequence
from typing import Any

from mirrorsim.errors import ConfigError

#: The behaviour-cloning baselines, in the order they run (after the world's).
NAMES = ("bc_knn", "bc_mlp")
#: In ``baselines=[...]``: every baseline the world names.
WORLD_BASELINES = "world"


def resolve(names: Iterable[str], world_baselines: Sequence[str]) -> list[str]:
    """The baselines ``names`` asks for, in run order (the world's, then :data:`NAMES`),
    ``world`` standing for all the world's.

    Raises:
        ConfigError: for a name that is neither the world's nor a behaviour-cloning one.
    """
    known = [*world_baselines, *NAMES]
    wanted = set()
    for name in names:
        if name == WORLD_BASELINES:
            wanted.update(world_baselines)
        elif name in known:
            wanted.add(name)
        else:
            choices = ", ".join([*known, WORLD_BASELINES])
            raise ConfigError(f"baselines: unknown baseline {name!r}; available: {choices}")
    chosen = [n for n in known if n in wanted]
    if any(n in NAMES for n in chosen) and importlib.util.find_spec("sklearn") is None:
        cloned = ", ".join(n for n in chosen if n in NAMES)
        raise ConfigError(
            f"baselines: {cloned} need scikit-learn, not installed here: "
            "pip install 'mirrorsim[cloning]'"
        )
    return chosen


def options(node: Any) -> Any:
    """The run config's ``cloning`` node as its :class:`~mirrorsim.config.CloningConfig` (its
    range checks run), or the defaults where there is none.

    Raises:
        ConfigError: a value out of range, in one sentence.
    """
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from mirrorsim.config import CloningConfig

    if node is None:
        return CloningConfig()
    try:
        return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(CloningConfig), node))
    except OmegaConfBaseException as exc:
        cause = exc.__cause__
        if isinstance(cause, ConfigError):
            raise cause from None
        raise ConfigError(f"cloning: {str(exc).splitlines()[0]}") from None


def declared_names(world_type: type) -> tuple[str, ...] | None:
    """The names of a world class's own baselines where the class says them without being
    built (``baseline_names``, or the base class's none), else None."""
    from mirrorsim.world import World

    names = getattr(world_type, "baseline_names", None)
    if names is not None:
        return tuple(names)
    if getattr(world_type, "baselines", None) is World.baselines:
        return ()
    return None


def build(name: str, run: Any, recording: Any, options: Any) -> Any:
    """Baseline ``name``'s driver for ``run``, learnt from ``recording`` as the run perceived it
    (``run.learnt``): a :class:`~.drivers.ClonedCommands` controller or a
    :class:`~.drivers.ClonedTargets` recaller.

    Args:
        options: the run's ``cloning`` config (:class:`~mirrorsim.config.CloningConfig`).
    """
    from .drivers import ClonedCommands, ClonedTargets
    from .models import fit
    from .pairs import training_pairs

    pairs = training_pairs(recording, run.learnt, int(options.lead))
    seed = int(run.rng(f"baselines/{name}").integers(2**31 - 1))
    learner = fit(
        name.removeprefix("bc_"),
        pairs.inputs,
        pairs.outputs,
        pairs.classify,
        k=int(options.k),
        hidden=int(options.hidden),
        epochs=int(options.epochs),
        seed=seed,
    )
    if pairs.classify:
        return ClonedCommands(learner, pairs.commands, run.perception)
    return ClonedTargets(learner, run.perception)


def shared_name(name: str, options: Any) -> str:
    """The name baseline ``name``'s per-seed result is shared under: its options and the
    scikit-learn that fits it are part of it (the code is in the shared key already)."""
    from importlib.metadata import version  # (importing scikit-learn takes seconds)

    from mirrorsim.store.datasets import config_hash

    plain = {key: int(getattr(options, key)) for key in ("k", "hidden", "epochs", "lead")}
    return f"{name}-{config_hash({**plain, 'sklearn': version('scikit-learn')})}"
