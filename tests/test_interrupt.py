"""Ctrl-C, SIGTERM, SIGHUP: one line, exit status 130 / 143 / 129, no traceback, nothing
half-written kept; a re-run finishes.

The command runs in a process group of its own and gets SIGINT on the whole group, as a
terminal's Ctrl-C sends it (to the command and, in a sweep, every loky worker); SIGTERM and SIGHUP
go to the group (``timeout``, Slurm, a closed terminal) or to the command alone (``kill PID``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from mirrorsim.application import interrupt
from tests.conftest import run_command, script

LINE = "mirrorsim: interrupted: {} of {} jobs done; run the same command to finish"
#: the line of a sweep ended by another signal than Ctrl-C
SIGNAL_LINE = "mirrorsim: interrupted by {}: {} of {} jobs done; run the same command to finish"


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    """The installed command in a new session, taking SIGINT as a terminal's command does.

    A process started with SIGINT ignored or blocked (a background job of a shell script, some
    CI runners) passes that on to its children, which then would never see the Ctrl-C: the
    test's own state is not passed on.
    """
    blocked = signal.pthread_sigmask(signal.SIG_UNBLOCK, set(interrupt.SIGNALS))
    handlers = {sig: signal.getsignal(sig) for sig in interrupt.SIGNALS}
    for sig, handler in handlers.items():
        if handler == signal.SIG_IGN:
            default = signal.default_int_handler if sig == signal.SIGINT else signal.SIG_DFL
            signal.signal(sig, default)
    try:
        return subprocess.Popen(
            [script("mirrorsim"), *args],
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _ctrl_c_once(
    proc: subprocess.Popen,
    ready: Callable[[], bool],
    limit: float = 240,
    sig: int = signal.SIGINT,
    group: bool = True,
):
    """Wait until ``ready()``, send ``sig`` (SIGINT: Ctrl-C) to the command's process group (or,
    not ``group``, to the command alone); its output."""
    start = time.monotonic()
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < limit, "the command never got there"
        time.sleep(0.05)
    if group:
        os.killpg(proc.pid, sig)
    else:
        os.kill(proc.pid, sig)
    out, err = proc.communicate(timeout=120)
    return out, err


def _unfinished_jobs(sweeps: Path) -> list[Path]:
    """The job folders under ``sweeps`` (``runs/sweeps``) without a complete metrics.json."""

    def complete(folder: Path) -> bool:
        try:
            return bool(json.loads((folder / "metrics.json").read_text()).get("complete"))
        except (OSError, ValueError):
            return False

    return [
        d
        for sweep in sweeps.iterdir()
        for d in sweep.iterdir()
        if d.is_dir() and d.name != "datasets" and not complete(d)
    ]


def _group_is_gone(pgid: int) -> bool:
    """True once no process of the group is left (no worker outlives the command)."""
    for _ in range(100):
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def _lines(text: str) -> list[str]:
    return [line for line in text.splitlines() if line.strip()]


def test_ctrl_c_during_a_run_is_one_line_and_leaves_no_half_written_folder(in_tmp, plugin_dir):
    args = [
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.9",
        "world.recall.steps=3000000",  # minutes: it is interrupted long before
    ]
    proc = _start(*args, cwd=in_tmp)

    def recording_done() -> bool:
        logs = list((in_tmp / "runs" / "circle").glob("*/mirrorsim.log"))
        return bool(logs) and "record:" in logs[0].read_text()

    out, err = _ctrl_c_once(proc, recording_done)
    assert proc.returncode == interrupt.EXIT_STATUS, err
    assert "Traceback" not in out + err
    (line,) = _lines(err)
    assert line.startswith("mirrorsim: interrupted during the ")
    assert "no result; removed the unfinished run folder " in line
    assert line.endswith("; the recorded demonstration stays in runs/datasets")
    assert _group_is_gone(proc.pid)
    assert list((in_tmp / "runs" / "circle").iterdir()) == []  # no half-written run folder
    assert list((in_tmp / "runs" / "datasets").glob("circle-*.npz"))  # what is left, as said


SWALLOWER = """
import ctypes
import os
import signal

from mirrorsim import hookimpl


@ctypes.CFUNCTYPE(None)
def _callback():  # as numba's LLVM object cache calls back into Python while it compiles
    os.kill(os.getpid(), signal.SIGINT)
    for _ in range(10000):  # the handler runs here; ctypes prints its exception and drops it
        pass


@hookimpl
def on_step_end(run, phase, episode, step):
    if phase == "recall" and step == 5:
        _callback()
"""


def test_a_ctrl_c_swallowed_by_a_ctypes_callback_still_ends_the_run(in_tmp, plugin_dir):
    """The CI failure: a Ctrl-C landing while numba compiled (inside a ctypes callback) was
    dropped there, "Exception ignored" printed, and the run went on for minutes. The request
    stays, and the scheduler ends the run at its next step, in one line."""
    (plugin_dir / "swallower.py").write_text(SWALLOWER)
    proc = _start(
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.9",
        "world.recall.steps=3000000",  # minutes, were the Ctrl-C lost
        cwd=in_tmp,
    )
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == interrupt.EXIT_STATUS, err
    assert "Traceback" not in out + err and "Exception ignored" not in err
    (line,) = _lines(err)
    assert line.startswith(
        "mirrorsim: interrupted during the recall phase: no result; removed the unfinished "
    )
    assert list((in_tmp / "runs" / "circle").iterdir()) == []


def test_a_worker_of_a_sweep_starts_with_ctrl_c_blocked():
    """Only the command takes a Ctrl-C (or SIGTERM, SIGHUP): loky's workers start with them
    blocked."""
    from joblib import Parallel, delayed
    from joblib.externals.loky import get_reusable_executor

    assert interrupt.shield_workers()
    get_reusable_executor().shutdown(wait=True)  # workers started before would not be shielded
    # two jobs: joblib runs a single one in this process
    masks = Parallel(n_jobs=2, backend="loky")(
        delayed(signal.pthread_sigmask)(signal.SIG_BLOCK, []) for _ in range(2)
    )
    assert all(set(interrupt.SIGNALS) <= mask for mask in masks)
    assert not set(interrupt.SIGNALS) & signal.pthread_sigmask(signal.SIG_BLOCK, [])  # the command


def test_the_interrupted_line_counts_the_finished_jobs(tmp_path, monkeypatch):
    # no run of this process has finished
    monkeypatch.setattr(interrupt.command, "finished", None)
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "metrics.json").write_text('{"complete": true, "world": "w"}')
    (tmp_path / "b").mkdir()  # a job that had not finished: no metrics.json
    closed = []
    interrupt.sweep_started(tmp_path, 5, on_stop=lambda: closed.append(True))
    try:
        assert interrupt.message(KeyboardInterrupt()) == LINE.format(1, 5).removeprefix(
            "mirrorsim: "
        )
        assert closed == [True]  # the progress bar is closed before the line
    finally:
        interrupt.sweep_ended()
    assert interrupt.message(KeyboardInterrupt()) == "interrupted before the run started"
    interrupt.run_finished(tmp_path / "a")  # (undone by monkeypatch)
    assert interrupt.message(KeyboardInterrupt()).startswith(
        "interrupted once the run was complete"
    )


def test_discarding_an_unfinished_run_keeps_what_was_there_before(tmp_path):
    run = tmp_path / "run"
    (run / ".hydra").mkdir(parents=True)
    (run / ".hydra" / "config.yaml").write_text("x")
    (run / "notes.txt").write_text("the user's own")
    (run / "network.npz").write_bytes(b"half")
    assert not interrupt.discard_unfinished(run, {"notes.txt", ".hydra"})
    assert sorted(p.name for p in run.iterdir()) == ["notes.txt"]
    (run / "notes.txt").unlink()
    (run / "mirrorsim.log").write_text("")
    assert interrupt.discard_unfinished(run, {"mirrorsim.log"}) and not run.exists()


@pytest.mark.slow
def test_ctrl_c_during_a_parallel_sweep_is_one_line_and_the_same_command_finishes(
    in_tmp, plugin_dir
):
    args = [
        "-m",
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.9",
        "seed=range(0,6)",
        "world.recall.steps=40000",  # ~1-2 s a job
        "controls=[]",
        "figures=false",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
    ]
    proc = _start(*args, cwd=in_tmp)
    done = lambda: list((in_tmp / "runs" / "sweeps").glob("*/*/metrics.json"))  # noqa: E731
    out, err = _ctrl_c_once(proc, lambda: len(done()) >= 1)
    assert proc.returncode == interrupt.EXIT_STATUS, err
    assert "Traceback" not in out + err, err
    assert _group_is_gone(proc.pid)  # the workers were stopped with it
    finished = len(done())
    assert 1 <= finished < 6, "the sweep ended before the Ctrl-C: make its jobs longer"
    said = [line for line in _lines(err) if not line.startswith("mirrorsim: sweep of")]
    assert said == [LINE.format(finished, 6)]
    assert _unfinished_jobs(in_tmp / "runs" / "sweeps") == []  # the killed workers' jobs too

    again = run_command(*args, cwd=in_tmp)
    assert again.returncode == 0, again.stderr
    assert f"{finished} of 6 jobs already done, running {6 - finished}" in again.stderr
    assert len(done()) == 6
    assert list((in_tmp / "runs" / "sweeps").glob("*/summary.csv"))


def test_a_second_ctrl_c_during_the_clean_up_is_held_and_the_handler_comes_back():
    before = signal.getsignal(signal.SIGINT)
    with interrupt.held():
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        os.kill(os.getpid(), signal.SIGINT)  # ignored: no KeyboardInterrupt here
    assert signal.getsignal(signal.SIGINT) == before


def test_discarding_with_nothing_known_removes_only_hydras_record(tmp_path):
    (tmp_path / ".hydra").mkdir()
    (tmp_path / "mirrorsim.log").write_text("")
    (tmp_path / "data.csv").write_text("the user's own")  # e.g. hydra.run.dir=.
    assert not interrupt.discard_unfinished(tmp_path, None)
    assert [p.name for p in tmp_path.iterdir()] == ["data.csv"]


# SIGTERM and SIGHUP (issue 22, item 8): as Ctrl-C, with their own exit status

_CIRCLE = ("+world=circle", "attention.novelty=0.9", "controls=[]", "figures=false")
_SIGNALS = [
    pytest.param(signal.SIGTERM, True, id="SIGTERM-to-the-group"),
    pytest.param(signal.SIGHUP, False, id="SIGHUP-to-the-command"),
]


@pytest.mark.parametrize(
    "sig, group",
    [_SIGNALS[0], pytest.param(*_SIGNALS[1].values, id=_SIGNALS[1].id, marks=pytest.mark.slow)],
)
def test_sigterm_or_sighup_during_a_run_is_one_line_and_the_same_command_runs_it(
    in_tmp, plugin_dir, sig, group
):
    args = [*_CIRCLE, f"plugins.paths=[{plugin_dir}]", "world.recall.steps=40000"]  # ~2 s
    proc = _start(*args, cwd=in_tmp)
    runs = in_tmp / "runs" / "circle"

    def recording_done() -> bool:
        logs = list(runs.glob("*/mirrorsim.log"))
        return bool(logs) and "record:" in logs[0].read_text()

    out, err = _ctrl_c_once(proc, recording_done, sig=sig, group=group)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in out + err, err
    (line,) = _lines(err)
    name = signal.Signals(sig).name
    assert line.startswith(f"mirrorsim: interrupted by {name} during the "), line
    assert "no result; removed the unfinished run folder " in line
    assert _group_is_gone(proc.pid)
    assert list(runs.iterdir()) == []  # no half-written run folder

    again = run_command(*args, cwd=in_tmp)
    assert again.returncode == 0, again.stderr
    (run,) = runs.iterdir()
    assert json.loads((run / "metrics.json").read_text())["complete"]


def _sweep_args(plugin_dir: Path, seeds: int, *launcher: str) -> list[str]:
    return [
        "-m",
        *_CIRCLE,
        f"plugins.paths=[{plugin_dir}]",
        f"seed=range(0,{seeds})",
        "world.recall.steps=40000",  # ~1-2 s a job
        *launcher,
    ]


def _interrupt_a_sweep(in_tmp: Path, args: list[str], jobs: int, sig: int, group: bool) -> int:
    """Run the sweep ``args``, send ``sig`` once its first job is done; check the one line, the
    exit status, that no worker and no unfinished job folder is left, and that the same command
    then finishes. How many jobs were done when it stopped."""
    sweeps = in_tmp / "runs" / "sweeps"
    done = lambda: list(sweeps.glob("*/*/metrics.json"))  # noqa: E731
    proc = _start(*args, cwd=in_tmp)
    out, err = _ctrl_c_once(proc, lambda: len(done()) >= 1, sig=sig, group=group)
    assert proc.returncode == 128 + sig, err
    assert "Traceback" not in out + err, err
    assert _group_is_gone(proc.pid)  # the workers were stopped with it
    finished = len(done())
    assert 1 <= finished < jobs, "the sweep ended before the signal: make its jobs longer"
    said = [line for line in _lines(err) if not line.startswith("mirrorsim: sweep of")]
    if sig == signal.SIGINT:
        assert said == [LINE.format(finished, jobs)]
    else:
        assert said == [SIGNAL_LINE.format(signal.Signals(sig).name, finished, jobs)]
    assert _unfinished_jobs(sweeps) == []

    again = run_command(*args, cwd=in_tmp)
    assert again.returncode == 0, again.stderr
    assert f"{finished} of {jobs} jobs already done, running {jobs - finished}" in again.stderr
    assert len(done()) == jobs
    assert list(sweeps.glob("*/summary.csv"))
    return finished


@pytest.mark.slow  # ~19 s; a single run's SIGTERM (above) stays in the default suite
@pytest.mark.parametrize(
    "sig, group",
    [_SIGNALS[0], pytest.param(*_SIGNALS[1].values, id=_SIGNALS[1].id, marks=pytest.mark.slow)],
)
def test_sigterm_or_sighup_during_a_sequential_sweep_is_one_line_and_the_same_command_finishes(
    in_tmp, plugin_dir, sig, group
):
    args = _sweep_args(plugin_dir, 3, "hydra/launcher=basic")
    _interrupt_a_sweep(in_tmp, args, 3, sig, group)


@pytest.mark.slow
@pytest.mark.parametrize(
    "sig, group",
    [
        # issue 22, item 4: loky's KeyError traceback once the workers were killed with batches
        # still queued (the mirrorsim launcher queues every batch), a killed job's folder left
        pytest.param(signal.SIGINT, True, id="ctrl-c"),
        *_SIGNALS,
    ],
)
def test_a_signal_during_a_parallel_batched_sweep_is_one_line_and_the_same_command_finishes(
    in_tmp, plugin_dir, sig, group
):
    args = _sweep_args(
        plugin_dir, 12, "hydra/launcher=mirrorsim", "hydra.launcher.n_jobs=2"
    )  # 12 seeds: 9 batches, 6 of them still queued when the first job is done
    _interrupt_a_sweep(in_tmp, args, 12, sig, group)


def test_loky_drops_the_queued_tasks_quietly_when_joblib_aborts(tmp_path):
    """Issue 22, item 4: joblib's abort (``shutdown(kill_workers=True)``) with tasks still queued
    made loky's manager thread die of ``KeyError``, its traceback printed (once the workers had
    taken their first tasks off the call queue: room there for a queued one)."""
    from joblib.externals.loky import get_reusable_executor

    assert interrupt.shield_workers()
    died: list[BaseException] = []
    hook = threading.excepthook
    threading.excepthook = lambda args: died.append(args.exc_value)
    task = lambda path: (path.touch(), time.sleep(5))  # noqa: E731 (pickled by value)
    try:
        executor = get_reusable_executor(max_workers=2, reuse=False)
        # 12 tasks: 2 running, 5 in the call queue, 5 left in the queue of ids
        futures = [executor.submit(task, tmp_path / str(i)) for i in range(12)]
        deadline = time.monotonic() + 60
        while len(list(tmp_path.iterdir())) < 2:  # both workers in a task
            assert time.monotonic() < deadline
            time.sleep(0.02)
        executor.shutdown(wait=True, kill_workers=True)
    finally:
        threading.excepthook = hook
    assert died == []
    assert all(f.done() for f in futures)


def test_an_interrupted_sweep_removes_the_folders_of_its_unfinished_jobs(tmp_path):
    sweep = tmp_path / "sweep"
    for name, metrics in (("a", {"complete": True}), ("b", None), ("c", {"complete": False})):
        (sweep / name / ".hydra").mkdir(parents=True)
        if metrics is not None:
            (sweep / name / "metrics.json").write_text(json.dumps(metrics))
    (sweep / "b" / "network.npz").write_bytes(b"half")  # a killed worker's half-written file
    (sweep / "nested" / "d").mkdir(parents=True)  # a hydra.sweep.subdir with a /
    (sweep / "nested" / "d" / "mirrorsim.log").write_text("")
    (sweep / "datasets").mkdir()  # the recordings stay
    (sweep / "datasets" / "x.npz").write_bytes(b"")
    (sweep / "multirun.yaml").write_text("")
    removed = interrupt.discard_unfinished_jobs(sweep)
    assert sorted(p.relative_to(sweep).as_posix() for p in removed) == ["b", "c", "nested/d"]
    assert sorted(p.name for p in sweep.iterdir()) == ["a", "datasets", "multirun.yaml"]
    assert (sweep / "datasets" / "x.npz").is_file()


def test_sigterm_and_sighup_end_the_command_as_ctrl_c_does_and_their_handlers_come_back():
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGTERM, signal.SIGHUP)}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        with interrupt.signals():
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), sig)
                time.sleep(1)  # the handler runs at the next bytecode
            assert interrupt.exit_status() == 128 + sig
            assert interrupt.message(KeyboardInterrupt()).startswith(
                f"interrupted by {signal.Signals(sig).name} "
            )
        assert {s: signal.getsignal(s) for s in before} == before
    with interrupt.signals():
        assert interrupt.exit_status() == interrupt.EXIT_STATUS  # Ctrl-C, until another comes
