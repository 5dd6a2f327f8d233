"""The compiled loops' driver: numba's ``njit(cache=True)``, with its cache kept out of the
installed package (here); C functions called by address (:mod:`.native`); the engine's steps
the worlds' recall loops call (:mod:`.recall_steps`).

numba caches a compiled function beside its source (``__pycache__``) when that folder is
writable, so a regular install leaves files in ``site-packages/mirrorsim/`` that pip does not
know of; uninstalling keeps them, and the leftover folder then shadows a later editable install
(``import mirrorsim`` finds an empty namespace package). The kernels here cache in the user's
cache folder instead (``$XDG_CACHE_HOME/mirrorsim/numba``, or ``~/.cache/...``), keyed by the
source file's full path as numba does, so an editable and a regular install never share
entries. ``NUMBA_CACHE_DIR``, where set, is respected; where the cache folder is unwritable,
numba's own fallbacks apply.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np


def records(array: np.ndarray) -> np.ndarray:
    """``array``, of a record dtype, as a :class:`numpy.recarray`: the same memory and the same
    numba type, its elements read and written by attribute (``lp.step``) in Python as in compiled
    code, so the compiled functions that do so also run as Python (``NUMBA_DISABLE_JIT=1``)."""
    return array.view(np.recarray)


def cache_dir() -> str:
    """Where mirrorsim's kernels are cached: ``NUMBA_CACHE_DIR`` if set, else the user's cache."""
    given = os.environ.get("NUMBA_CACHE_DIR")
    if given:
        return given
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return str(Path(base) / "mirrorsim" / "numba")


def njit(depends: Sequence[str | Path] = (), **options) -> Callable[[Callable], Callable]:
    """``numba.njit(cache=True, **options)``, caching in :func:`cache_dir`.

    numba picks a function's cache folder when it is decorated, from ``numba.config.CACHE_DIR``;
    it is set for that moment only, so other numba users in the process are not affected.

    Args:
        depends: the source files of the compiled functions this one calls from other modules.
            numba checks a cached function against its own file only, so a changed callee
            would leave the caller's cache stale (its old code inlined); a hash of these files
            names the cache's subfolder instead, so a change in any of them compiles afresh.
    """
    import numba

    def decorate(func: Callable) -> Callable:
        before = numba.config.CACHE_DIR
        folder = cache_dir()
        if depends:
            folder = os.path.join(folder, f"with-{_files_hash(tuple(map(str, depends)))}")
        numba.config.CACHE_DIR = folder
        try:
            return numba.njit(cache=True, **options)(func)
        finally:
            numba.config.CACHE_DIR = before

    return decorate


@functools.cache
def _files_hash(files: tuple[str, ...]) -> str:
    h = hashlib.sha256()
    for name in sorted(files):
        h.update(Path(name).read_bytes())
    return h.hexdigest()[:16]
