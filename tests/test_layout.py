"""The package laid out by concern (issue 21): the old module paths still import, as the same
modules, with a warning that says where they live now; nothing of mirrorsim's own uses them; and
the top of the package holds only what a plug-in author imports."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

from mirrorsim._moved import MOVED

ROOT = Path(__file__).resolve().parents[1]

#: the plug-in API, the package's top: everything else lives in a folder of its concern
TOP = {
    "__init__", "__main__", "_moved", "components", "config", "errors", "hookspecs", "kernels",
    "plugins", "testing", "world",
}  # fmt: skip
CONCERNS = {
    "application", "cloning", "compiled", "controls", "engine", "envs", "gwr", "outputs", "store",
    "user_plugins",
}  # fmt: skip

OLD_PATHS = """
import importlib, json, sys, warnings
from mirrorsim._moved import MOVED
out = {}
for old, new in MOVED.items():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        module = importlib.import_module(old)
    out[old] = {
        "same": module is importlib.import_module(new),
        "warned": [str(w.message) for w in caught if w.category is DeprecationWarning],
    }
print(json.dumps(out))
"""


def test_every_old_path_imports_the_moved_module_itself_with_a_deprecation_warning():
    done = subprocess.run(
        [sys.executable, "-c", OLD_PATHS], capture_output=True, text=True, check=True
    )
    found = json.loads(done.stdout)
    assert set(found) == set(MOVED)
    for old, new in MOVED.items():
        assert found[old]["same"], f"{old} is a second copy of {new}"
        assert any(new in message for message in found[old]["warned"]), old


def test_a_from_import_of_an_old_path_gives_the_same_class():
    code = (
        "import warnings; warnings.simplefilter('ignore')\n"
        "from mirrorsim.scheduler import Run\n"
        "from mirrorsim.nearest.recaller import NearestRecall\n"
        "from mirrorsim.engine.scheduler import Run as R\n"
        "from mirrorsim.controls.nearest.recaller import NearestRecall as N\n"
        "print(Run is R and NearestRecall is N)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.stdout.strip() == "True", done.stderr


def _imported_names(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def test_nothing_of_mirrorsims_own_imports_an_old_path():
    folders = ("mirrorsim", "plugins", "tests", "benchmarks", "hydra_plugins")
    old = set(MOVED)
    found = {
        str(path.relative_to(ROOT)): sorted(_imported_names(path) & old)
        for folder in folders
        for path in (ROOT / folder).rglob("*.py")
        if path.name != "test_layout.py"
    }
    assert {k: v for k, v in found.items() if v} == {}


def test_the_top_of_the_package_is_its_plugin_api_and_the_rest_is_laid_out_by_concern():
    package = ROOT / "mirrorsim"
    modules = {p.stem for p in package.glob("*.py")}
    folders = {p.name for p in package.iterdir() if (p / "__init__.py").is_file()}
    assert modules == TOP
    assert folders == CONCERNS
    # a moved module's new home is one of the concerns
    assert {new.split(".")[1] for new in MOVED.values()} <= CONCERNS
