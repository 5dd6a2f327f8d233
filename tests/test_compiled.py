"""mirrorsim's numba kernels cache on disk; a caller's cache follows the files it inlines."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

CALLER = textwrap.dedent(
    """
    import callee
    from mirrorsim.compiled import njit

    @njit(depends=(callee.__file__,))
    def twice():
        return 2 * callee.value()

    print(twice())
    """
)


def _run(folder: Path) -> str:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(folder / "cache"), "PYTHONPATH": str(folder)}
    out = subprocess.run(
        [sys.executable, str(folder / "caller.py")], env=env, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_a_cached_caller_is_compiled_afresh_when_a_file_it_inlines_changes(tmp_path):
    # numba checks a cached function against its own file only: without ``depends`` the
    # caller would keep the old callee inlined and print 2 the second time
    (tmp_path / "caller.py").write_text(CALLER)
    callee = "from mirrorsim.compiled import njit\n\n@njit()\ndef value():\n    return {}\n"
    (tmp_path / "callee.py").write_text(callee.format(1))
    assert _run(tmp_path) == "2"
    assert _run(tmp_path) == "2"  # (from the cache)
    (tmp_path / "callee.py").write_text(callee.format(5))
    assert _run(tmp_path) == "10"
