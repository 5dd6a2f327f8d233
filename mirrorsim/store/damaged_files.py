"""What a damaged shared-results file is, and how it is given up: said once, removed, made again.

The per-seed shared results (:class:`mirrorsim.controls.SharedResults`) and the ``nearest``
control's remembered search (:mod:`mirrorsim.controls.nearest.memo`) read files other jobs wrote;
one that does not read is never an error of the run, only a result to compute again. Both apply the
rules here, so a file is removed only if no other job has replaced it since it was read.
"""

from __future__ import annotations

import logging
import zipfile
import zlib
from pathlib import Path

# the shared results' logger, as before these rules had a module of their own
log = logging.getLogger("mirrorsim.controls")

#: What reading a damaged ``.npz`` raises: truncated (``BadZipFile``), empty (``EOFError``), not an
#: archive or a member's bytes damaged (``ValueError``, ``zlib.error``, ``BadZipFile`` for a bad
#: CRC), a member or header key missing (``KeyError``), a header of another shape.
UNREADABLE = (
    OSError, EOFError, ValueError, KeyError, IndexError, TypeError, AttributeError,
    zipfile.BadZipFile, zlib.error, UnicodeDecodeError,
)  # fmt: skip


def identity(path: Path) -> tuple[int, int] | None:
    """The file's identity (inode, modification time), or None where it is gone: files are only
    ever replaced whole, so an unchanged identity means unchanged contents."""
    try:
        st = path.stat()
    except OSError:
        return None
    return st.st_ino, st.st_mtime_ns


def discard(
    path: Path, known: tuple[int, int] | None, exc: BaseException, warn: bool = True
) -> None:
    """Warn (``warn``) that the cached ``path`` does not read and remove it, unless another job has
    replaced it since it was read (its :func:`identity` then is no longer ``known``)."""
    if warn:
        log.warning("shared result %s does not read (%s); computing it again", path, why(exc))
    if known is not None and identity(path) == known:
        try:
            path.unlink()
        except OSError:  # gone already, or a read-only cache: computed all the same
            pass


def why(exc: BaseException) -> str:
    """``exc`` in a few words: its type (``zlib.error``, not ``error``) and first line."""
    kind = type(exc)
    name = kind.__name__ if kind.__module__ == "builtins" else f"{kind.__module__}.{kind.__name__}"
    text = str(exc).strip().splitlines()
    return f"{name}: {text[0]}" if text else name
