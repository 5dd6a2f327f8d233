"""The ``mirrorsim`` launcher: Hydra's joblib launcher's processes, a batch of jobs per task.

``hydra/launcher=mirrorsim`` (the paper's experiments choose it): ``n_jobs`` worker processes
(-1: one per core), each given batches of jobs (about ``batches_per_worker`` each; a seed's
jobs together, :func:`mirrorsim.application.batch.by_seed`), composing the config once per batch and
deriving each job's from it (:mod:`mirrorsim.application.batch`).
The job folders, their ``.hydra/`` records, the logs and the callbacks are Hydra's own.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn
from hydra.plugins.launcher import Launcher
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig


@dataclass
class MirrorsimLauncherConf:
    _target_: str = "hydra_plugins.mirrorsim_launcher.mirrorsim_launcher.MirrorsimLauncher"
    #: worker processes; -1: one per core, 1: every job in the launching process
    n_jobs: int = -1
    #: the first batch is 1 / (n_jobs x this) of the sweep; with whole seeds a batch, each next
    #: one that share of the jobs left, down to one seed (``mirrorsim.application.batch.batches``)
    batches_per_worker: int = 4


ConfigStore.instance().store(
    group="hydra/launcher", name="mirrorsim", node=MirrorsimLauncherConf, provider="mirrorsim"
)


class BatchLauncher(Launcher):
    """What the ``mirrorsim`` launchers share: Hydra's context kept at ``setup`` for the batches.

    Abstract (``launch`` is the subclass's), so Hydra's plug-in discovery passes it over."""

    def __init__(self, batches_per_worker: int = 4) -> None:
        self.batches_per_worker = batches_per_worker
        self.config: DictConfig | None = None
        self.task_function: TaskFunction | None = None
        self.hydra_context: HydraContext | None = None

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        self.config, self.task_function, self.hydra_context = config, task_function, hydra_context


class MirrorsimLauncher(BatchLauncher):
    """A Hydra launcher running a sweep's jobs in batches
    (:func:`mirrorsim.application.batch.launch`)."""

    def __init__(self, n_jobs: int = -1, batches_per_worker: int = 4) -> None:
        super().__init__(batches_per_worker)
        self.n_jobs = n_jobs

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        from mirrorsim.application import batch

        return batch.launch(self, job_overrides, initial_job_idx)

    def __repr__(self) -> Any:
        return f"MirrorsimLauncher(n_jobs={self.n_jobs})"
