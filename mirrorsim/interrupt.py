"""Ctrl-C: one line and exit status 130, never a traceback, and nothing half-written kept.

A terminal's Ctrl-C sends SIGINT to every process of the foreground process group: the command
and, in a sweep on the joblib launcher, every loky worker. Were the workers to take it, each
would raise :class:`KeyboardInterrupt` wherever it is (in a job, waiting for one, starting up)
and some of those print a traceback of their own. So the workers are started with SIGINT blocked
(:func:`shield_workers`; a blocked signal stays blocked across ``exec``) and only the command
takes it: joblib's ``Parallel`` then aborts, killing the workers, and :func:`message` says how
many jobs are done. A job a worker had not finished leaves no ``metrics.json``; the same command
runs it again.

A single run interrupted discards its unfinished run folder (:func:`discard_unfinished`) and
says what is left: the recorded demonstration episodes, which the next run reuses.
"""

from __future__ import annotations

import shutil
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: The exit status of a command ended by Ctrl-C, as a shell reports it (128 + SIGINT).
EXIT_STATUS = 128 + signal.SIGINT


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; ``message`` says where, and what is left."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass
class _Sweep:
    folder: Path
    total: int | None
    on_stop: Callable[[], None] | None


@dataclass
class Whereabouts:
    """How far a run got (:func:`mirrorsim.app.execute` keeps it up to date): what the line of
    an interrupted run tells."""

    run: Any = None  # the mirrorsim.scheduler.Run, once built
    stage: str = ""  # set outside the run's own phases
    recording: Path | None = None
    episodes: int = 0

    def describe(self, run_dir: Path, removed: bool) -> str:
        """The line: where the run was, that nothing of it is kept, and what is left."""
        run = self.run
        if self.stage or run is None:
            stage = self.stage or "setting up"
        elif run.phase == "recall" and run.driver != "mirror":
            stage = f"the recall phase (driven by {run.driver})"
        else:
            stage = f"the {run.phase} phase"
        gone = (
            f"removed the unfinished run folder {run_dir}"
            if removed
            else f"removed what it wrote into {run_dir}"
        )
        line = f"interrupted during {stage}: no result; {gone}"
        path = self.recording
        if path is None:
            return line
        if path.is_file():
            return f"{line}; the recorded demonstration stays in {path.parent}"
        from mirrorsim.datasets import episode_path

        kept = sum(episode_path(path, ep).is_file() for ep in range(self.episodes))
        if kept:
            return (
                f"{line}; {kept} of {self.episodes} demonstration episodes recorded so far stay "
                f"in {path.parent} for the next run"
            )
        return line


_sweep: _Sweep | None = None
_finished: Path | None = None  # the run folder of the command's run, once it is complete


def sweep_started(
    folder: Path, total: int | None, on_stop: Callable[[], None] | None = None
) -> None:
    """Remember the running sweep (its folder, its number of jobs) for :func:`message`;
    ``on_stop`` (e.g. closing its progress bar) is called before the line is printed."""
    global _sweep
    _sweep = _Sweep(Path(folder), total, on_stop)


def sweep_ended() -> None:
    global _sweep
    _sweep = None


def run_finished(run_dir: Path) -> None:
    """Remember that the command's run is complete (a Ctrl-C now loses nothing of it)."""
    global _finished
    _finished = Path(run_dir)


def sweep_stopped() -> str | None:
    """The running sweep stopped early: its progress bar closed, and ``"N of M jobs done"``
    (None when no sweep runs)."""
    if _sweep is None:
        return None
    if _sweep.on_stop is not None:
        try:
            _sweep.on_stop()
        except Exception:  # a progress bar that cannot close must not hide the line
            pass
    from mirrorsim.report import collect

    done = len(collect(_sweep.folder)) if _sweep.folder.is_dir() else 0
    total = "?" if _sweep.total is None else _sweep.total
    return f"{done} of {total} jobs done"


def message(exc: BaseException) -> str:
    """The one line that ends an interrupted command."""
    stopped = sweep_stopped()
    if stopped is not None:
        return f"interrupted: {stopped}; run the same command to finish"
    if isinstance(exc, RunInterrupted):
        return exc.message
    if _finished is not None:
        return f"interrupted once the run was complete: {_finished} holds it"
    return "interrupted before the run started"


def ignore_further() -> None:
    """A second Ctrl-C while the command ends (after the first) changes nothing."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        pass


@contextmanager
def held() -> Iterator[None]:
    """A second Ctrl-C while the block runs (the first one's clean-up) changes nothing; the
    handler before it is back afterwards (a notebook's kernel still takes the next one)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals go to the main thread anyway
        previous = None
    try:
        yield
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def shield_workers() -> bool:
    """Start joblib's (loky's) worker processes with SIGINT blocked, so only the command takes
    a Ctrl-C; True when loky is there to shield.

    loky starts each worker with ``fork_exec``; the signal mask is blocked around that call only
    (in whichever thread spawns), so the command itself still takes SIGINT.
    """
    try:
        from joblib.externals.loky.backend import fork_exec as module
    except ImportError:
        return False
    if getattr(module.fork_exec, "_mirrorsim_shielded", False):
        return True
    spawn = module.fork_exec

    def fork_exec(*args, **kwargs):
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            return spawn(*args, **kwargs)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)

    fork_exec._mirrorsim_shielded = True  # type: ignore[attr-defined]
    module.fork_exec = fork_exec
    return True


#: What Hydra writes into a run folder before the run starts (its config record and the log).
HYDRA_FILES = (".hydra", "mirrorsim.log")


def discard_unfinished(run_dir: Path, existing: Iterable[str] | None) -> bool:
    """Remove what an unfinished run wrote into ``run_dir``: every entry not in ``existing``
    (the folder's entries before the run began; None: not known, so only Hydra's record of the
    run) and Hydra's record of the run; then the folder itself if that empties it. True when the
    folder is gone."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        return True
    keep = None if existing is None else set(existing) - set(HYDRA_FILES)
    for entry in run_dir.iterdir():
        if entry.name not in HYDRA_FILES if keep is None else entry.name in keep:
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
    try:
        run_dir.rmdir()
    except OSError:  # something the run did not write is still there: leave it
        return False
    return True


def say(line: str) -> None:
    """Print the interrupted command's line (stderr, like every other problem)."""
    print(f"mirrorsim: {line}", file=sys.stderr, flush=True)
