"""Sweeps on the cluster launchers, run locally: submitit's local executor and a local Ray.

Slow (each starts worker processes), and each needs its optional extra (`slurm`, `ray`).
"""

from __future__ import annotations

import json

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
def test_ray_local(in_tmp):
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")
    proc = _sweep(in_tmp, "ray")
    assert proc.returncode == 0, proc.stderr
    assert _novelties(in_tmp) == [0.2, 0.3]


def test_slurm_preset_composes():
    """The Slurm example config is valid for the submitit plug-in (when it is installed)."""
    pytest.importorskip("hydra_plugins.hydra_submitit_launcher")
    from hydra import compose, initialize_config_dir

    from mirrorsim.app import conf_dir, registry

    registry()  # the plug-ins' configs (world/b21) go into Hydra's ConfigStore
    with initialize_config_dir(config_dir=str(conf_dir()), version_base=None):
        cfg = compose(
            "config", overrides=["+world=b21", "hydra/launcher=slurm"], return_hydra_config=True
        )
    assert cfg.hydra.launcher.timeout_min == 30
    assert cfg.hydra.launcher._target_.endswith("SlurmLauncher")
