"""One process at a time in a run folder: two identical sweeps (or runs) started together do
each job once.

A run takes an exclusive ``flock`` on ``<run folder>/.mirrorsim.lock`` before it looks at what
the folder holds and keeps it until the folder is complete (or discarded); the file goes with the
lock. A second process waits for the first, then finds the job finished and reads it back. The
lock is the kernel's: a process that dies (a killed worker, SIGKILL) lets go of it at once. On a
platform without ``fcntl`` (Windows) runs are not locked.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

log = logging.getLogger("mirrorsim")

#: the lock's file in a run folder
NAME = ".mirrorsim.lock"


@contextmanager
def held(run_dir: Path) -> Iterator[None]:
    """Hold the run folder's lock while the block runs (waiting, with one line in the log, while
    another process holds it); the lock's file is removed afterwards."""
    if fcntl is None:
        yield
        return
    run_dir = Path(run_dir)
    path = run_dir / NAME
    said = False
    while True:
        run_dir.mkdir(parents=True, exist_ok=True)  # (again: a failed holder removes its folder)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if not said:
                log.info("%s: another mirrorsim is running this job; waiting for it", run_dir)
                said = True
            fcntl.flock(fd, fcntl.LOCK_EX)
        # the holder before us removes the file as it lets go: a lock on the removed file
        # guards nothing, so take the file that is there now
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)
    try:
        yield
    finally:
        try:
            path.unlink(missing_ok=True)
        except OSError:
            pass
        os.close(fd)


def busy(run_dir: Path) -> bool:
    """True when another process holds the run folder's lock (it is running that job now)."""
    path = Path(run_dir) / NAME
    if fcntl is None or not path.is_file():
        return False
    try:
        fd = os.open(path, os.O_RDWR)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing lets go of a lock taken here
    return False
