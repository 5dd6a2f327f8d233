"""The ``mirrorsim_ray`` launcher: the ``mirrorsim`` launcher's batches as Ray tasks.

``hydra/launcher=mirrorsim_ray`` runs a sweep on a Ray cluster (the ``ray`` extra): the jobs
cut into batches (a seed's jobs together), about ``batches_per_worker`` for each CPU the
cluster has, each batch one Ray task that composes its config once and moves it from job to job
(:mod:`mirrorsim.application.batch`, as the ``mirrorsim`` launcher's worker processes do). The job
folders, their ``.hydra/`` records, the logs and the callbacks are the same. ``ray.init`` and
``ray.remote`` take the keys of Hydra's own Ray launcher (``hydra/launcher=ray``), which
composes every job in the launching process instead (:mod:`mirrorsim.application.ray_launch` says
why that caps a large sweep). The module imports without Ray; Ray is needed only to launch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.utils import JobReturn
from omegaconf import DictConfig

from hydra_plugins.mirrorsim_launcher.mirrorsim_launcher import BatchLauncher


@dataclass
class MirrorsimRayConf:
    #: ``ray.init``'s arguments (null ones left out): ``address: local`` starts a Ray of the
    #: command's own on this machine (``num_cpus``: its worker processes; null: one per core),
    #: ``address: auto`` joins the cluster this machine belongs to (``ray start``; or
    #: ``RAY_ADDRESS``), ``<head>:6379`` the one there; other keys with ``+``
    init: dict[str, Any] = field(default_factory=lambda: {"address": "local", "num_cpus": None})
    #: ``ray.remote``'s options for each batch's task: ``max_retries``, how often a batch whose
    #: worker died runs again (Ray's default; its finished jobs are skipped), ``num_cpus``, the
    #: CPUs a batch holds
    remote: dict[str, Any] = field(default_factory=lambda: {"max_retries": 3, "num_cpus": 1})


@dataclass
class MirrorsimRayLauncherConf:
    _target_: str = "hydra_plugins.mirrorsim_launcher.mirrorsim_ray_launcher.MirrorsimRayLauncher"
    #: batches a worker (a CPU of the cluster) gets over the sweep
    batches_per_worker: int = 4
    ray: MirrorsimRayConf = field(default_factory=MirrorsimRayConf)


ConfigStore.instance().store(
    group="hydra/launcher",
    name="mirrorsim_ray",
    node=MirrorsimRayLauncherConf,
    provider="mirrorsim",
)


class MirrorsimRayLauncher(BatchLauncher):
    """A Hydra launcher: a sweep's batches as Ray tasks
    (:func:`mirrorsim.application.ray_launch.launch`)."""

    def __init__(self, ray: DictConfig | dict, batches_per_worker: int = 4) -> None:
        super().__init__(batches_per_worker)
        self.ray_cfg = ray

    def launch(
        self, job_overrides: Sequence[Sequence[str]], initial_job_idx: int
    ) -> Sequence[JobReturn]:
        from mirrorsim.application import ray_launch

        return ray_launch.launch(self, job_overrides, initial_job_idx)

    def __repr__(self) -> Any:
        return f"MirrorsimRayLauncher(batches_per_worker={self.batches_per_worker})"
