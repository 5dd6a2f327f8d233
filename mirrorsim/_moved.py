"""Old module paths of mirrorsim, kept importable after the package was laid out by concern.

``import mirrorsim.scheduler`` (and every other name in :data:`MOVED`) still works: it gives the
module at its new path, the very same object, with a :class:`DeprecationWarning` that says where
it lives now. Nothing inside mirrorsim imports an old path (``tests/test_layout.py``).
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

#: old module path -> the module's path now
MOVED = {
    f"mirrorsim.{old}": f"mirrorsim.{new}"
    for old, new in {
        "scheduler": "engine.scheduler",
        "agent": "engine.agent",
        "mirror": "engine.mirror",
        "recognition": "engine.recognition",
        "mirror_activation": "engine.mirror_activation",
        "stop_request": "engine.stop_request",
        "_gwr_kernel": "gwr.kernel",
        "nearest": "controls.nearest",
        "nearest.index": "controls.nearest.index",
        "nearest.memo": "controls.nearest.memo",
        "nearest.recaller": "controls.nearest.recaller",
        "nearest.sharing": "controls.nearest.sharing",
        "nearest.step": "controls.nearest.step",
        "_nearest_kernel": "controls.nearest.index",
        "native": "compiled.native",
        "_recall_kernel": "compiled.recall_steps",
        "datasets": "store.datasets",
        "atomic": "store.atomic",
        "damaged_files": "store.damaged_files",
        "finished": "store.finished",
        "run_lock": "store.run_lock",
        "locations": "store.locations",
        "figures": "outputs.figures",
        "mirror_figure": "outputs.mirror_figure",
        "render": "outputs.render",
        "frames": "outputs.frames",
        "video": "outputs.video",
        "pages": "outputs.pages",
        "report": "outputs.report",
        "logs": "outputs.logs",
        "progress": "outputs.progress",
        "app": "application.execute",
        "cli": "application.cli",
        "assembly": "application.assembly",
        "overrides": "application.overrides",
        "plain_values": "application.plain_values",
        "hydra_internals": "application.hydra_internals",
        "batch": "application.batch",
        "ray_launch": "application.ray_launch",
        "interrupt": "application.interrupt",
        "export": "store.minari_export",
    }.items()
}


class MovedModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """A finder, first on :data:`sys.meta_path` (before the parent package's own path finds a
    second copy of a moved submodule), that answers an old path with the new module."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        new = MOVED[spec.name]
        warnings.warn(
            f"{spec.name} is now {new}; import it from there", DeprecationWarning, stacklevel=2
        )
        # the module itself, not a copy: its classes, caches and numba functions are the same
        return importlib.import_module(new)

    def exec_module(self, module) -> None:
        """Nothing to run: :meth:`create_module` gave an already executed module."""


def install() -> None:
    """Put :class:`MovedModules` on :data:`sys.meta_path` once."""
    if not any(isinstance(f, MovedModules) for f in sys.meta_path):
        sys.meta_path.insert(0, MovedModules())
