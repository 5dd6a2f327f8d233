"""Ctrl-C, SIGTERM, SIGHUP: one line and exit status 128 + the signal (130, 143, 129), never a
traceback, and nothing half-written kept.

A terminal's Ctrl-C sends SIGINT to every process of the foreground process group: the command
and, in a sweep on the joblib launcher, every loky worker. Were the workers to take it, each
would raise :class:`KeyboardInterrupt` wherever it is (in a job, waiting for one, starting up)
and some of those print a traceback of their own. So the workers are started with SIGINT blocked
(:func:`shield_workers`; a blocked signal stays blocked across ``exec``) and only the command
takes it: joblib's ``Parallel`` then aborts, killing the workers, and :func:`message` says how
many jobs are done. A job a worker had not finished leaves no ``metrics.json``; the same command
runs it again.

A single run interrupted discards its unfinished run folder (:func:`discard_unfinished`) and
says what is left: the recorded demonstration episodes, which the next run reuses. An interrupted
sweep removes the folders of the jobs it had not finished (:func:`discard_unfinished_jobs`: a
killed worker cannot clean up after itself).

SIGTERM and SIGHUP (what ``timeout``, Slurm and a closed terminal send) end the command the same
way (:func:`signals`): their handler raises :class:`KeyboardInterrupt` where the command is, the
workers start with them blocked as with SIGINT, and the exit status says which signal it was
(:func:`exit_status`). The handler also leaves the request in :mod:`mirrorsim.engine.stop_request`,
which the scheduler checks between steps: the handler raises nothing while numba compiles (cut
short, LLVM can crash the process on its way out), and a ``KeyboardInterrupt`` raised inside a
``ctypes`` callback is dropped there (its "Exception ignored" report kept quiet).

loky kills its workers when joblib aborts, and its manager thread then fails on the tasks that were
still queued (a ``KeyError`` traceback of its own, printed by the thread):
:func:`shield_workers` also makes that thread drop them quietly (:func:`_quiet_loky_shutdown`).
"""

from __future__ import annotations

import os
import queue
import shutil
import signal
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mirrorsim.engine import stop_request
from mirrorsim.store import finished, run_lock
from mirrorsim.store.datasets import episode_path

#: The exit status of a command ended by Ctrl-C, as a shell reports it (128 + SIGINT).
EXIT_STATUS = 128 + signal.SIGINT

#: The signals that end a command as Ctrl-C does (SIGTERM: ``timeout``, Slurm, ``kill``; SIGHUP:
#: the terminal closed, Slurm).
SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@dataclass
class _Sweep:
    folder: Path
    total: int | None
    on_stop: Callable[[], None] | None


@dataclass
class CommandState:
    """What the line that ends this process's command needs to know, as the command goes: the
    signal that ended it, the sweep running (:func:`sweep_started`), the folder of its finished
    run (:func:`run_finished`). One per command: :func:`signals` starts it afresh. (The stop
    request a signal leaves for the scheduler is :mod:`mirrorsim.engine.stop_request`'s.)"""

    received: int = signal.SIGINT
    sweep: _Sweep | None = None
    finished: Path | None = None

    def reset(self) -> None:
        self.received, self.sweep, self.finished = signal.SIGINT, None, None


#: The running command's state (module-level: the Hydra callback that starts a sweep and the
#: command that prints the line share it, and Hydra gives them nothing else in common).
command = CommandState()


def exit_status() -> int:
    """The exit status of the command ended by a signal: 128 + the signal, as a shell reports a
    command the signal killed (130 for Ctrl-C, 143 for SIGTERM, 129 for SIGHUP)."""
    return 128 + int(command.received)


def _interrupted() -> str:
    """The line's first word: "interrupted", with the signal where it was not Ctrl-C."""
    if command.received == signal.SIGINT:
        return "interrupted"
    return f"interrupted by {signal.Signals(command.received).name}"


def _as_ctrl_c(signum: int, frame: Any) -> None:
    """The handler of :data:`SIGNALS`: ``KeyboardInterrupt`` where the command is, as Python's
    own Ctrl-C handler raises, and the request remembered (:mod:`mirrorsim.engine.stop_request`),
    with which signal it was.

    Inside numba's compiler (or llvmlite) nothing is raised: cut short there, LLVM's state is
    left half-built (the process was seen to die of SIGSEGV on its way out), and a raise inside
    its ``ctypes`` callbacks is dropped anyway. The scheduler takes the request at its next step.
    """
    command.received = signum
    stop_request.request(signum)
    if not _compiling(frame):
        raise KeyboardInterrupt(signal.Signals(signum).name)


_COMPILERS = tuple(f"{os.sep}{name}{os.sep}" for name in ("numba", "llvmlite"))


def _compiling(frame: Any) -> bool:
    """True when ``frame`` or a caller of it is numba's or llvmlite's code."""
    while frame is not None:
        if any(part in frame.f_code.co_filename for part in _COMPILERS):
            return True
        frame = frame.f_back
    return False


@contextmanager
def signals() -> Iterator[None]:
    """While the block runs (the ``mirrorsim`` command), Ctrl-C, SIGTERM and SIGHUP end it
    (:func:`_as_ctrl_c`); the handlers before it are back afterwards. The command's state
    (:data:`command`) starts afresh."""
    command.reset()
    stop_request.clear()
    previous_hook = sys.unraisablehook

    def unraisable(info: Any) -> None:
        # the raise of a signal that landed in a ctypes callback, dropped there: the request
        # stays (stop_request), and the command's one line says the rest
        if isinstance(info.exc_value, KeyboardInterrupt) and stop_request.requested is not None:
            return
        previous_hook(info)

    sys.unraisablehook = unraisable
    try:
        with _handling(SIGNALS, _as_ctrl_c):
            yield
    finally:
        sys.unraisablehook = previous_hook
        stop_request.clear()


@contextmanager
def _handling(sigs, handler) -> Iterator[None]:
    """``handler`` for each of ``sigs`` while the block runs; the handlers before it are back
    afterwards. Off the main thread Python handles no signal: nothing is changed there."""
    previous = {}
    for sig in sigs:
        try:
            previous[sig] = signal.signal(sig, handler)
        except ValueError:  # not the main thread
            break
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C during a run; ``message`` says where, and what is left."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass
class Whereabouts:
    """How far a run got (:func:`mirrorsim.application.execute.execute` keeps it up to date): what
    the line of an interrupted run tells."""

    run: Any = None  # the mirrorsim.engine.scheduler.Run, once built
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
        line = f"{_interrupted()} during {stage}: no result; {gone}"
        path = self.recording
        if path is None:
            return line
        if path.is_file():
            return f"{line}; the recorded demonstration stays in {path.parent}"
        kept = sum(episode_path(path, ep).is_file() for ep in range(self.episodes))
        if kept:
            return (
                f"{line}; {kept} of {self.episodes} demonstration episodes recorded so far stay "
                f"in {path.parent} for the next run"
            )
        return line


def sweep_started(
    folder: Path, total: int | None, on_stop: Callable[[], None] | None = None
) -> None:
    """Remember the running sweep (its folder, its number of jobs) for :func:`message`;
    ``on_stop`` (e.g. closing its progress bar) is called before the line is printed."""
    command.sweep = _Sweep(Path(folder), total, on_stop)


def sweep_ended() -> None:
    command.sweep = None


def run_finished(run_dir: Path) -> None:
    """Remember that the command's run is complete (a Ctrl-C now loses nothing of it)."""
    command.finished = Path(run_dir)


def sweep_stopped() -> str | None:
    """The running sweep stopped early: its progress bar closed, and ``"N of M jobs done"``
    (None when no sweep runs)."""
    sweep = command.sweep
    if sweep is None:
        return None
    if sweep.on_stop is not None:
        try:
            sweep.on_stop()
        except Exception:  # a progress bar that cannot close must not hide the line
            pass
    done = finished.count(sweep.folder)
    total = "?" if sweep.total is None else sweep.total
    return f"{done} of {total} jobs done"


def message(exc: BaseException) -> str:
    """The one line that ends an interrupted command (a sweep's unfinished job folders removed
    first)."""
    if command.sweep is not None:
        with held():
            discard_unfinished_jobs(command.sweep.folder)
    stopped = sweep_stopped()
    word = _interrupted()
    if stopped is not None:
        return f"{word}: {stopped}; run the same command to finish"
    if isinstance(exc, RunInterrupted):
        return exc.message
    if command.finished is not None:
        return f"{word} once the run was complete: {command.finished} holds it"
    return f"{word} before the run started"


def ignore_further() -> None:
    """A second Ctrl-C (or SIGTERM, SIGHUP) while the command ends changes nothing."""
    for sig in SIGNALS:
        try:
            signal.signal(sig, signal.SIG_IGN)
        except ValueError:  # not the main thread
            return


@contextmanager
def held() -> Iterator[None]:
    """A second Ctrl-C (or SIGTERM, SIGHUP) while the block runs (the first one's clean-up)
    changes nothing; the handlers before it are back afterwards (a notebook's kernel still takes
    the next Ctrl-C)."""
    with _handling(SIGNALS, signal.SIG_IGN):
        yield


def shield_workers() -> bool:
    """Start joblib's (loky's) worker processes with SIGINT, SIGTERM and SIGHUP blocked, so only
    the command takes them (and stops the workers); True when loky is there to shield.

    loky starts each worker with ``fork_exec`` (its resource tracker with ``spawnv_passfds``: it
    ignores SIGINT and SIGTERM itself, not SIGHUP); the signal mask is blocked around those calls
    only (in whichever thread spawns), so the command itself still takes the signals. loky's
    manager thread also drops quietly the tasks still queued when joblib aborts
    (:func:`_quiet_loky_shutdown`).
    """
    try:
        from joblib.externals.loky.backend import fork_exec as module
        from joblib.externals.loky.backend import resource_tracker
    except ImportError:
        return False
    _quiet_loky_shutdown()
    for owner, name in ((module, "fork_exec"), (resource_tracker, "spawnv_passfds")):
        spawn = getattr(owner, name, None)
        if spawn is None or getattr(spawn, "_mirrorsim_shielded", False):
            continue
        setattr(owner, name, _shielded(spawn))
    return True


def _shielded(spawn: Callable) -> Callable:
    """``spawn`` with :data:`SIGNALS` blocked while it starts its process (the child keeps the
    mask across ``exec``)."""

    def shielded(*args, **kwargs):
        old = signal.pthread_sigmask(signal.SIG_BLOCK, set(SIGNALS))
        try:
            return spawn(*args, **kwargs)
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)

    shielded._mirrorsim_shielded = True  # type: ignore[attr-defined]
    shielded.__wrapped__ = spawn  # type: ignore[attr-defined]
    return shielded


def _quiet_loky_shutdown() -> None:
    """loky's manager thread, when joblib aborts (``shutdown(kill_workers=True)``: a Ctrl-C in
    the command, a job that raised), drops every pending task but not their ids in its queue of
    ids: the next ``add_call_item_to_queue`` looks the first id up and dies of ``KeyError``,
    its traceback printed by the thread (seen with more tasks queued than the workers hold: the
    ``mirrorsim`` launcher queues every batch). Here those ids are dropped as well, only in that
    case (the executor shutting down with its workers killed); any other ``KeyError`` is loky's
    to raise."""
    try:
        from joblib.externals.loky import process_executor
    except ImportError:
        return
    manager = getattr(process_executor, "_ExecutorManagerThread", None)
    add = getattr(manager, "add_call_item_to_queue", None)
    if add is None or getattr(add, "_mirrorsim_quiet", False):
        return

    def add_call_item_to_queue(self):
        try:
            return add(self)
        except KeyError:
            flags = getattr(self, "executor_flags", None)
            if not (getattr(flags, "kill_workers", False) and not self.pending_work_items):
                raise
            while True:  # the cancelled tasks' ids: nothing is left to run of them
                try:
                    self.work_ids_queue.get(block=False)
                except queue.Empty:
                    return

    add_call_item_to_queue._mirrorsim_quiet = True  # type: ignore[attr-defined]
    add_call_item_to_queue.__wrapped__ = add  # type: ignore[attr-defined]
    manager.add_call_item_to_queue = add_call_item_to_queue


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


def discard_unfinished_jobs(sweep_dir: Path) -> list[Path]:
    """Remove the folders of the sweep's jobs that had not finished (no complete
    ``metrics.json``): a job folder is one holding Hydra's record of the job (``.hydra``) or its
    log; the sweep's ``datasets`` (the recordings, which the next run reuses) stay. The folders
    removed.

    Called once the workers are stopped: a job the command ran itself removed its own
    (:func:`discard_unfinished`), a job on a killed worker could not.
    """
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        return []
    removed = []

    def visit(folder: Path) -> None:
        try:
            entries = [e for e in folder.iterdir() if e.is_dir() and not e.is_symlink()]
        except OSError:
            return
        for entry in entries:
            if folder == sweep_dir and entry.name == "datasets":
                continue
            if any((entry / name).exists() for name in HYDRA_FILES):
                # a job another mirrorsim is running now (the same sweep, started twice) is theirs
                if finished.read_complete(entry) is None and not run_lock.busy(entry):
                    shutil.rmtree(entry, ignore_errors=True)
                    removed.append(entry)
                continue
            before = len(removed)  # a folder above job folders (a hydra.sweep.subdir with a /)
            visit(entry)
            if len(removed) > before:
                try:
                    entry.rmdir()  # emptied by the removal: it held unfinished jobs only
                except OSError:
                    pass

    visit(sweep_dir)
    return removed


def print_line(line: str) -> None:
    """Print the interrupted command's line (stderr, like every other problem; a terminal that
    hung up takes nothing)."""
    try:
        print(f"mirrorsim: {line}", file=sys.stderr, flush=True)
    except (OSError, ValueError):
        pass
