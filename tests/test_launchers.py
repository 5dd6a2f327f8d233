"""Sweeps on the cluster launchers, run locally: submitit's local executor and a local Ray.

Slow (each starts worker processes), and each needs its optional extra (`slurm`, `ray`).
"""

from __future__ import annotations

import json
import sys

import pytest

from tests.conftest import run_command

SHORT = ["world.learn.steps=800", "world.recall.steps=400", "figures=false"]


def _sweep(cwd, launcher):
    return run_command(
        "-m",
        "+world=b21",
        "attention.novelty=0.2,0.3",
        *SHORT,
        f"hydra/launcher={launcher}",
        cwd=cwd,
        timeout=600,
    )


def _novelties(cwd):
    return sorted(
        json.loads(p.read_text())["novelty"]
        for p in (cwd / "runs" / "sweeps").rglob("metrics.json")
    )


@pytest.mark.slow
def test_submitit_local(in_tmp):
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    proc = _sweep(in_tmp, "submitit_local")
    assert proc.returncode == 0, proc.stderr
    assert _novelties(in_tmp) == [0.2, 0.3]
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
    assert (sweep / "summary.csv").is_file()


@pytest.mark.slow
@pytest.mark.parametrize("launcher", ["ray_local", "mirrorsim_ray"])
def test_ray_local(in_tmp, monkeypatch, launcher):
    """Hydra's own Ray launcher (its preset: a local Ray of 2 workers) and mirrorsim's."""
    pytest.importorskip("hydra_plugins.hydra_ray_launcher" if launcher == "ray_local" else "ray")
    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # Ray on the loopback address
    proc = _sweep(in_tmp, launcher)
    assert proc.returncode == 0, proc.stderr
    assert _novelties(in_tmp) == [0.2, 0.3]
    (sweep,) = (in_tmp / "runs" / "sweeps").iterdir()
    assert (sweep / "summary.csv").is_file()
    for job in sweep.glob("*/metrics.json"):  # each job's record, as Hydra writes it
        assert {p.name for p in (job.parent / ".hydra").iterdir()} == {
            "config.yaml",
            "hydra.yaml",
            "overrides.yaml",
        }


def _hydra_config(*overrides: str):
    from hydra import compose, initialize_config_dir

    from mirrorsim.application.execute import conf_dir, registry

    registry()  # the plug-ins' configs (world/b21) go into Hydra's ConfigStore
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        return compose("config", overrides=["+world=b21", *overrides], return_hydra_config=True)


def test_mirrorsim_ray_composes_without_ray():
    """The ``mirrorsim_ray`` launcher's config (Ray's ``init`` and ``remote`` keys) is there
    whether or not Ray is installed, its usual keys set without ``+``."""
    cfg = _hydra_config(
        "hydra/launcher=mirrorsim_ray",
        "hydra.launcher.ray.init.address=auto",
        "hydra.launcher.ray.remote.max_retries=0",
        "hydra.launcher.batches_per_worker=2",
    )
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("MirrorsimRayLauncher")
    assert launcher.ray.init == {"address": "auto", "num_cpus": None}
    assert _hydra_config("hydra/launcher=mirrorsim_ray").hydra.launcher.ray.init.address == "local"
    assert launcher.ray.remote == {"max_retries": 0, "num_cpus": 1}
    assert launcher.batches_per_worker == 2


def test_mirrorsim_ray_needs_ray(in_tmp, monkeypatch, capsys):
    """Without the ``ray`` extra, choosing the launcher is one line and exit status 2, before
    anything runs."""
    from mirrorsim.application import cli

    monkeypatch.setitem(sys.modules, "ray", None)  # as if it were not installed
    status = cli.main(["-m", "+world=b21", "hydra/launcher=mirrorsim_ray"])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mirrorsim: error: hydra/launcher=mirrorsim_ray needs Ray: pip install 'mirrorsim[ray]'"
    ]
    assert not (in_tmp / "runs").exists()


def test_slurm_preset_composes():
    """The Slurm example config is valid for the submitit plug-in (when it is installed)."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    from hydra import compose, initialize_config_dir

    from mirrorsim.application.execute import conf_dir, registry

    registry()  # the plug-ins' configs (world/b21) go into Hydra's ConfigStore
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        cfg = compose(
            "config", overrides=["+world=b21", "hydra/launcher=slurm"], return_hydra_config=True
        )
    assert cfg.hydra.launcher.timeout_min == 30
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher")
