"""The package under which plug-ins from folders are imported.

A folder ``F`` named in ``plugins.paths`` becomes the package ``mirrorsim.user_plugins.<tag>``
(``<tag>`` is a hash of its absolute path), so its modules never shadow anything top-level — a
user's ``plugins/`` folder is not the module ``plugins``. The folders are also exported in
``MIRRORSIM_PLUGIN_PATH``, which worker processes inherit: objects from such a plug-in (its config
dataclasses) can be unpickled in a joblib or submitit worker, because importing this package there
finds the same folders again.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import os
import sys
from pathlib import Path

PATH_ENV = "MIRRORSIM_PLUGIN_PATH"
_folders: dict[str, Path] = {}


def tag(folder: Path) -> str:
    """The package name of ``folder`` under this namespace."""
    return "p" + hashlib.sha1(str(Path(folder).resolve()).encode()).hexdigest()[:12]


def add_folder(folder: Path) -> str:
    """Make ``folder`` importable here (and in child processes); return its package name."""
    folder = Path(folder).resolve()
    name = tag(folder)
    _folders[name] = folder
    known = [p for p in os.environ.get(PATH_ENV, "").split(os.pathsep) if p]
    if str(folder) not in known:
        os.environ[PATH_ENV] = os.pathsep.join([*known, str(folder)])
    return f"{__name__}.{name}"


def _from_environment() -> None:
    for entry in os.environ.get(PATH_ENV, "").split(os.pathsep):
        if entry:
            _folders.setdefault(tag(Path(entry)), Path(entry).resolve())


class _FolderFinder(importlib.abc.MetaPathFinder):
    """Finds ``mirrorsim.user_plugins.<tag>`` as a namespace package over its folder."""

    def find_spec(self, fullname, path=None, target=None):
        prefix = __name__ + "."
        if not fullname.startswith(prefix) or "." in fullname[len(prefix) :]:
            return None  # modules inside a folder are found through its __path__ as usual
        folder = _folders.get(fullname[len(prefix) :])
        if folder is None:
            _from_environment()
            folder = _folders.get(fullname[len(prefix) :])
        if folder is None:
            return None
        spec = importlib.machinery.ModuleSpec(fullname, None, is_package=True)
        spec.submodule_search_locations = [str(folder)]
        return spec


if not any(isinstance(f, _FolderFinder) for f in sys.meta_path):
    sys.meta_path.append(_FolderFinder())
