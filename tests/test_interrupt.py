"""Ctrl-C: one line, exit status 130, no traceback, nothing half-written kept; a re-run finishes.

The command runs in a process group of its own and gets SIGINT on the whole group, as a
terminal's Ctrl-C sends it (to the command and, in a sweep, every loky worker).
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from mirrorsim import interrupt
from tests.conftest import run_command, script

LINE = "mirrorsim: interrupted: {} of {} jobs done; run the same command to finish"


def _start(*args: str, cwd: Path) -> subprocess.Popen:
    """The installed command in a new session, taking SIGINT as a terminal's command does.

    A process started with SIGINT ignored or blocked (a background job of a shell script, some
    CI runners) passes that on to its children, which then would never see the Ctrl-C: the
    test's own state is not passed on.
    """
    blocked = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    handler = signal.getsignal(signal.SIGINT)
    if handler == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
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
        signal.signal(signal.SIGINT, handler)
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)


def _ctrl_c_once(proc: subprocess.Popen, ready: Callable[[], bool], limit: float = 240):
    """Wait until ``ready()``, send SIGINT to the command's process group; its output."""
    start = time.monotonic()
    while not ready():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - start < limit, "the command never got there"
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return out, err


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


def test_a_worker_of_a_sweep_starts_with_ctrl_c_blocked():
    """Only the command takes a Ctrl-C: loky's workers start with SIGINT blocked."""
    from joblib import Parallel, delayed
    from joblib.externals.loky import get_reusable_executor

    assert interrupt.shield_workers()
    get_reusable_executor().shutdown(wait=True)  # workers started before would not be shielded
    # two jobs: joblib runs a single one in this process
    masks = Parallel(n_jobs=2, backend="loky")(
        delayed(signal.pthread_sigmask)(signal.SIG_BLOCK, []) for _ in range(2)
    )
    assert all(signal.SIGINT in mask for mask in masks)
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # not the command


def test_the_interrupted_line_counts_the_finished_jobs(tmp_path, monkeypatch):
    monkeypatch.setattr(interrupt, "_finished", None)  # no run of this process has finished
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
