"""Where a run writes, checked before any work starts: a bad location costs no simulation.

A run folder, a sweep folder and the recordings' folder must each be a folder that exists or can
be made; :func:`check_folder` says in one sentence why one cannot (a file in the way, no write
permission, a filesystem that takes no folders such as ``/proc``), without leaving anything behind.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from mirrorsim.errors import ConfigError


def static_prefix(template: str) -> Path:
    """The part of a Hydra path template before its first interpolation (``runs/`` of
    ``runs/${hydra:runtime.choices.world}/${now:...}``), which is what can be checked early."""
    if "${" not in template:
        return Path(template)
    head = template.split("${", 1)[0]
    # the folders before the first interpolated name: "runs/x_${now:%H}" -> "runs"
    return Path(head.rsplit("/", 1)[0] or "/") if "/" in head else Path(".")


def check_folder(path: Path | str, what: str) -> None:
    """Raise :class:`ConfigError` unless ``path`` is, or can be made, a writable folder.

    Args:
        path: the folder.
        what: what it is for, for the message (``"the run folder"``).
    """
    path = Path(path).absolute()
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if not probe.is_dir():
        where = "it" if probe == path else str(probe)
        raise ConfigError(f"{what} {path} cannot be made: {where} is a file, not a folder")
    try:  # the only sure test of writing is to write: a folder made and removed at once
        tempfile.TemporaryDirectory(dir=probe, prefix=".mirrorsim-probe-").cleanup()
    except OSError as exc:
        reason = (exc.strerror or type(exc).__name__).lower()
        raise ConfigError(f"{what} {path} cannot be written: {reason} in {probe}") from None


def check_file_slot(path: Path | str, what: str) -> None:
    """Raise :class:`ConfigError` if a folder stands where the file ``path`` is to be written."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"{what} {path} is a folder; remove it or choose another datasets_dir")
