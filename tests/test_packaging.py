"""Packaging: the wheel ships conf/ and plugins/ under private names, never as `plugins`/`conf`."""

from __future__ import annotations

import csv
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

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
    assert "mirrorsim/gwr/__init__.py" in names
    tops = {n.split("/", 1)[0] for n in names}
    assert not tops & {"plugins", "conf", "tests", "benchmarks", "runs"}
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "mirrorsim = mirrorsim.application.cli:main" in text and "[mirrorsim]" in text


#: What a copy of the repository leaves out: local environments, build outputs, run outputs.
_NOT_SOURCE = (".git", ".venv", "venv", "runs", "build", "dist", "*.egg-info", "__pycache__")
_NOT_SOURCE += (".pytest_cache", ".ruff_cache", ".hypothesis")
#: Reduced lengths: a run of each world in seconds.
_SHORT = {
    "b21": ["world.learn.steps=300", "world.recall.steps=200"],
    "humanoid": [
        "world.learn.episodes=1",
        "world.learn.steps=300",
        "world.recall.episodes=1",
        "world.recall.steps=300",
    ],
}
#: Developing needs only: none of them may come with a plain install.
_DEV_ONLY = ("pytest", "hypothesis", "ruff")


def _command(venv, name, *args, cwd):
    proc = subprocess.run(
        [str(venv / "bin" / name), *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MUJOCO_GL": "disable"},
    )
    assert proc.returncode == 0, f"{name} {' '.join(args)}:\n{proc.stderr[-3000:]}"
    assert "Traceback" not in proc.stdout + proc.stderr
    return proc


def _readme_commands_run(venv, work):
    """The README's commands, each world's run and a 2-job paper experiment, from ``work``."""
    work.mkdir()
    _command(venv, "mirrorsim", "+world=b21", "attention.novelty=0.3", *_SHORT["b21"], cwd=work)
    (b21,) = (work / "runs" / "b21").iterdir()
    assert (b21 / "metrics.json").is_file() and (b21 / "fig8a_network.png").is_file()
    assert "learn:" in (b21 / "mirrorsim.log").read_text()
    _command(
        venv, "mirrorsim", "+world=humanoid", "attention.novelty=0.5", *_SHORT["humanoid"], cwd=work
    )
    assert list((work / "runs" / "humanoid").glob("*/metrics.json"))
    # the paper's experiments run on the joblib launcher: it comes with a plain install
    sweep = _command(
        venv,
        "mirrorsim",
        "-m",
        "+experiment=fig9",
        "attention.novelty=0.2,0.5",
        "seed=0",
        *_SHORT["b21"],
        cwd=work,
    )
    (folder,) = (work / "runs" / "sweeps").iterdir()
    with (folder / "summary.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert sorted(r["novelty"] for r in rows) == ["0.2", "0.5"]
    assert (folder / "fig9_energy.png").is_file()
    assert "2 of 2 jobs done" in sweep.stdout
    _command(venv, "mirrorsim-report", str(folder), cwd=work)
    listed = _command(venv, "mirrorsim-plugins", cwd=work).stdout
    assert "b21" in listed and "humanoid" in listed and "FAILED" not in listed
    plugins_import = subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import plugins"], cwd=work, capture_output=True
    )
    assert plugins_import.returncode != 0


def _fresh_venv(venv, *install):
    """A new venv with ``pip install <install>`` and nothing else; the environment's own pip
    configuration applies (its indexes and cache: a registry mirror set up there is used)."""
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    python = str(venv / "bin" / "python")
    subprocess.run(
        [python, "-m", "pip", "install", "-q", *install],
        check=True,
        timeout=1500,
        capture_output=True,
    )
    freeze = subprocess.run(
        [python, "-m", "pip", "list", "--format=freeze"], check=True, capture_output=True, text=True
    ).stdout.lower()
    installed = {line.split("==", 1)[0] for line in freeze.splitlines()}
    assert not installed & set(_DEV_ONLY), "an install without extras brought a dev-only package"


def _imported_from(venv, cwd) -> str:
    return subprocess.run(
        [str(venv / "bin" / "python"), "-c", "import mirrorsim; print(mirrorsim.__file__)"],
        cwd=cwd,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()


@pytest.mark.slow
@pytest.mark.parametrize("editable", [False, True], ids=["pip install .", "pip install -e ."])
def test_an_install_without_extras_runs_the_readme_commands(tmp_path, editable):
    """``pip install .`` (or ``-e .``) with no extras, into a fresh venv, from a copy of the
    repository (a build leaves nothing in the repository itself); then the README's commands,
    each world's run and a 2-job paper experiment, from an unrelated folder."""
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*_NOT_SOURCE))
    venv = tmp_path / "venv"
    _fresh_venv(venv, *(["-e"] if editable else []), str(src))
    where = _imported_from(venv, tmp_path)
    inside = where.startswith(str(src))
    assert inside if editable else not inside and "site-packages" in where, where
    _readme_commands_run(venv, tmp_path / "elsewhere")


@pytest.mark.slow
def test_an_editable_install_over_a_used_regular_one_imports_the_source(tmp_path):
    """``pip install .``, a run (which compiles and caches the kernels), then ``pip install -e .``
    over it: the editable install is what ``import mirrorsim`` finds. (numba's cache used to sit
    in site-packages/mirrorsim/, which pip's uninstall left as an empty namespace package.)"""
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(*_NOT_SOURCE))
    venv = tmp_path / "venv"
    _fresh_venv(venv, str(src))
    work = tmp_path / "work"
    work.mkdir()
    _command(venv, "mirrorsim", "+world=b21", "attention.novelty=0.3", *_SHORT["b21"], cwd=work)
    site = Path(_imported_from(venv, work)).parent
    assert not list(site.rglob("*.nbi")), "numba cached its kernels inside the installed package"
    subprocess.run(
        [str(venv / "bin" / "python"), "-m", "pip", "install", "-q", "-e", str(src)],
        check=True,
        timeout=1500,
        capture_output=True,
    )
    assert _imported_from(venv, work).startswith(str(src))
    _command(venv, "mirrorsim", "+world=b21", "attention.novelty=0.3", *_SHORT["b21"], cwd=work)
