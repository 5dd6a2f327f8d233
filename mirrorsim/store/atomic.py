"""Atomic file writes: a temporary file in the same folder, then ``os.replace``.

A killed run therefore leaves either the previous file or the complete new one, never half a file.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return _write(Path(path), lambda f: f.write(data))


def write_json(path: Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON, atomically."""
    text = json.dumps(obj, indent=2, sort_keys=True, default=_jsonable) + "\n"
    return write_bytes(path, text.encode())


def savez(path: Path, compress: bool = True, **arrays: np.ndarray) -> Path:
    """``numpy.savez_compressed`` (or ``savez`` without ``compress``) to ``path``, atomically.

    Compressed at zlib's level 1, not numpy's 6: a run's float traces shrink as much (within
    0.5 %) in two thirds of the time (31 against 50 ms for a humanoid run's ``recall_trace.npz``).
    The file is an ``.npz`` as numpy writes it; ``numpy.load`` reads it as any other."""
    if not compress:
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        return write_bytes(path, buffer.getvalue())

    def fill(f) -> None:
        with zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as archive:
            for name, value in arrays.items():
                with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                    np.lib.format.write_array(member, np.asanyarray(value), allow_pickle=False)

    return _write(Path(path), fill)


def save_figure(path: Path, figure: Any, **kwargs: Any) -> Path:
    """Save a matplotlib figure atomically (format from the suffix)."""
    path = Path(path)
    kwargs.setdefault("format", path.suffix.lstrip(".") or "png")
    return _write(path, lambda f: figure.savefig(f, **kwargs))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


#: mkstemp makes its file private (0600); a result file gets the usual permissions instead.
_MODE = 0o666 & ~_umask()


def _write(path: Path, fill: Callable[[Any], Any]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, _MODE)
        with os.fdopen(fd, "wb") as f:
            fill(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")
