"""Every use mirrorsim makes of Hydra beyond its public API, each in one named function.

Hydra offers no public way to do these three things; each is kept to what it needs and was
checked against hydra-core 1.3.8 (the version the tests run on; pyproject asks for >= 1.3.2,
whose sources of these names were not compared). A Hydra release that moves one of them breaks
it here, in one place: the tests of the sweeps (``tests/test_batch.py``, ``tests/test_cli.py``)
go through each.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any


def overrides_dirname(
    overrides: Sequence[Any], exclude_keys: Sequence[str], item_sep: str, kv_sep: str
) -> str:
    """``hydra.job.override_dirname`` of a job from its parsed overrides, as Hydra's config
    loader computes it (:mod:`mirrorsim.application.batch` moves a config to the next job without
    Hydra's loader: the job's folder name must be the one Hydra would give it, byte for byte).

    Hydra's own function, ``hydra._internal.config_loader_impl.get_overrides_dirname``: no public
    API computes it apart from a full compose.
    """
    from hydra._internal.config_loader_impl import get_overrides_dirname

    return get_overrides_dirname(
        overrides=list(overrides), exclude_keys=list(exclude_keys), item_sep=item_sep, kv_sep=kv_sep
    )


def basic_sweep_jobs(overrides: Sequence[Any]) -> int:
    """How many jobs Hydra's basic sweeper makes of the parsed ``overrides`` (the product of the
    swept values), by the sweeper's own ``split_arguments`` (its class lives in
    ``hydra._internal.core_plugins.basic_sweeper``: no public import of it)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    return len(BasicSweeper.split_arguments(list(overrides), None)[0])


def validate_first_job_only() -> None:
    """Make Hydra's sweepers check one job of each batch before launching it, not every job.

    ``Sweeper.validate_batch_is_legal`` composes every job of a batch in the launching process
    before any of them starts; for a paper sweep that keeps the machine idle for a long while.
    The ``mirrorsim`` command has composed and checked one job per distinct swept value before
    (:func:`mirrorsim.application.overrides.check_overrides`, command line and experiment alike),
    and every job composes its own config again where it runs, so the first job of each batch is
    enough.

    Hydra has no option or hook for this: the method is replaced on ``Sweeper`` (its signature and
    its ``hydra_context.config_loader`` / ``config`` attributes as in hydra-core 1.3.8). Called
    by the command only (:func:`mirrorsim.application.cli.main`), not by ``import mirrorsim``.
    """
    from hydra.plugins.sweeper import Sweeper

    Sweeper.validate_batch_is_legal = _validate_first_job


def _validate_first_job(self: Any, batch: Sequence[Sequence[str]]) -> None:
    """``Sweeper.validate_batch_is_legal`` for :func:`validate_first_job_only`."""
    if batch:
        self.hydra_context.config_loader.load_sweep_config(
            master_config=self.config, sweep_overrides=list(batch[0])
        )
