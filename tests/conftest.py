"""Shared fixtures: the README's example plug-in, registered and unregistered around a test."""

from __future__ import annotations

import importlib.util
import os
import re
import sys
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "disable")

ROOT = Path(__file__).resolve().parent.parent


def readme_plugin_source() -> str:
    """The python block of the README's 'Writing a plug-in' section."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Writing a plug-in", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def load_readme_plugin(folder: Path, name: str):
    """The README's example plug-in written into ``folder`` and imported as module ``name``,
    registered with mirrorsim as ``circle`` (the caller unregisters it and drops the module)."""
    from mirrorsim import plugins

    path = folder / f"{name}.py"
    path.write_text(readme_plugin_source())
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    plugins.register(module, name="circle")
    return module


@pytest.fixture
def plugin_dir(tmp_path: Path) -> Path:
    """A folder holding the README's example plug-in as ``circle.py``."""
    folder = tmp_path / "my_plugins"
    folder.mkdir()
    (folder / "circle.py").write_text(readme_plugin_source())
    return folder


@pytest.fixture
def circle(tmp_path: Path):
    """The README's example plug-in, registered from code for the test (llm-style fixture)."""
    from mirrorsim import plugins

    module = load_readme_plugin(tmp_path, "circle_plugin")
    yield module
    plugins.unregister(module)
    sys.modules.pop("circle_plugin", None)


@pytest.fixture
def in_tmp(tmp_path: Path, monkeypatch) -> Path:
    """Run the test from an empty folder, so ``runs/`` lands there."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def script(name: str) -> str:
    """The installed console script ``name`` of this interpreter's environment."""
    import shutil

    beside = Path(sys.executable).parent / name
    return str(beside) if beside.exists() else (shutil.which(name) or name)


@pytest.fixture(autouse=True)
def _isolated_plugin_path(monkeypatch):
    """Loading a plug-in folder exports it in MIRRORSIM_PLUGIN_PATH; keep that inside one test.
    (Set, then removed: monkeypatch undoes only what it did, and a ``delenv`` of a variable that
    is not there does nothing to undo, so a folder the test exported would outlive it.)"""
    monkeypatch.setenv("MIRRORSIM_PLUGIN_PATH", "")
    monkeypatch.delenv("MIRRORSIM_PLUGIN_PATH")


def run_command(*args: str, cwd: Path, timeout: float = 300, command: str = "mirrorsim"):
    """Run an installed mirrorsim command as a user types it; stdout and stderr captured as text."""
    import subprocess

    return subprocess.run(
        [script(command), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


#: A short humanoid run: 2 demonstrations of 600 steps, 1 recall episode of 600
HUMANOID_SHORT = [
    "+world=humanoid",
    "world.learn.episodes=2",
    "world.learn.steps=600",
    "world.recall.episodes=1",
    "world.recall.steps=600",
]


@pytest.fixture(scope="session")
def typed_humanoid_run(tmp_path_factory):
    """``mirrorsim +world=humanoid`` (:data:`HUMANOID_SHORT`) typed once, in a folder of its own,
    without OpenGL (``MUJOCO_GL=disable``, as the CI runs): the folder and the finished command,
    for the tests that read what it wrote and said (none changes it)."""
    folder = tmp_path_factory.mktemp("typed_humanoid")
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("MUJOCO_GL", "disable")
        patch.delenv("MIRRORSIM_PLUGIN_PATH", raising=False)  # (no test's plug-in folders)
        proc = run_command(*HUMANOID_SHORT, cwd=folder)
    return folder, proc


def run_with_closed_stdout(*command: str, cwd: Path, timeout: float = 300):
    """Run ``command`` with its standard output a pipe whose reader has gone (``| head -1``
    done): every write to it fails with EPIPE. Its stderr captured as text."""
    import os
    import subprocess

    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run(
            list(command), cwd=cwd, stdout=write, stderr=subprocess.PIPE, text=True,
            timeout=timeout,
        )  # fmt: skip
    finally:
        os.close(write)


def count_compiled(monkeypatch, fused) -> list[bool]:
    """Per recall episode, whether the compiled loop of module ``fused`` (a world's
    ``fused.py``) ran it (its ``recall_episode`` answered, not None)."""
    calls: list[bool] = []
    original = fused.recall_episode

    def counted(*args):
        out = original(*args)
        calls.append(out is not None)
        return out

    monkeypatch.setattr(fused, "recall_episode", counted)
    return calls


def python_loop_lines(caplog) -> list[str]:
    """The log's lines saying a recall runs in the Python loop (a component declared no kernel)."""
    return [r.getMessage() for r in caplog.records if "Python loop" in r.getMessage()]


#: The checked config of each command line :func:`learnt_run_of` was given: composing and checking
#: one (Hydra's compose, several times) costs more than recording and learning a reduced run, and
#: the compiled loops' tests build the same run again and again (one for each loop they compare).
_CHECKED: dict[tuple[str, ...], object] = {}


def learnt_run_of(args: list[str]):
    """The :class:`~mirrorsim.engine.scheduler.Run` that ``mirrorsim <args>`` builds, its
    demonstration recorded and learnt (not recalled). The config is checked once per command
    line; each run gets a copy of it, and its own world, recording and network."""
    import copy

    from mirrorsim.application import execute as app
    from mirrorsim.application.cli import check_overrides, name_inverse_model

    reg = app.registry(*app.plugin_options(args))
    key = tuple(args)
    if key not in _CHECKED:
        _CHECKED[key] = check_overrides(name_inverse_model(list(args), reg), reg)
    run = app.build_run(copy.deepcopy(_CHECKED[key]), reg)
    run.learn(run.record())
    return run
