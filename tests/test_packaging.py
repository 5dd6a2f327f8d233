"""Packaging: the wheel ships conf/ and plugins/ under private names, never as `plugins`/`conf`."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import pytest

from tests.conftest import ROOT


@pytest.mark.parametrize("name", ["plugins", "conf", "tests"])
def test_no_top_level_module_named_like_a_repo_folder(tmp_path, name):
    proc = subprocess.run(
        [sys.executable, "-c", f"import {name}"], cwd=tmp_path, capture_output=True, text=True
    )
    assert proc.returncode != 0 and "ModuleNotFoundError" in proc.stderr


def test_the_wheel_carries_config_and_plugins_privately(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("mirrorsim-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    shipped = {n.split("/", 1)[1] for n in names if n.startswith("_mirrorsim_conf/")}
    for yaml in (ROOT / "conf").rglob("*.yaml"):
        assert str(yaml.relative_to(ROOT / "conf")) in shipped, yaml
    assert "_mirrorsim_plugins/b21/__init__.py" in names
    assert "mirrorsim/gwr.py" in names
    tops = {n.split("/", 1)[0] for n in names}
    assert not tops & {"plugins", "conf", "tests", "benchmarks", "runs"}
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "mirrorsim = mirrorsim.cli:main" in text and "[mirrorsim]" in text


@pytest.mark.slow
def test_a_regular_install_runs_from_any_folder(tmp_path):
    """`pip install .` (not editable, no extras) into a fresh venv, then a run and a 2-job paper
    experiment from an unrelated folder."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = venv / "bin" / "pip"
    subprocess.run([str(pip), "install", "-q", str(ROOT)], check=True, timeout=1200)
    work = tmp_path / "elsewhere"
    work.mkdir()
    proc = subprocess.run(
        [
            str(venv / "bin" / "mirrorsim"),
            "+world=b21",
            "world.learn.steps=300",
            "world.recall.steps=200",
            "figures=false",
        ],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert list((work / "runs").rglob("metrics.json"))
    # the paper's experiments run on the joblib launcher: it comes with a plain install
    sweep = subprocess.run(
        [
            str(venv / "bin" / "mirrorsim"),
            "-m",
            "+experiment=fig9",
            "attention.novelty=0.3",
            "seed=range(0,2)",
            "world.learn.steps=300",
            "world.recall.steps=200",
        ],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert sweep.returncode == 0, sweep.stderr
    assert len(list((work / "runs" / "sweeps").rglob("metrics.json"))) == 2
    plugins_import = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import plugins"], cwd=work, capture_output=True
    )
    assert plugins_import.returncode != 0
