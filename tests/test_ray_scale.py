"""A reduced fig5_6 on a local Ray cluster of 2 worker processes: it finishes, it resumes after a
worker is killed, and its summary is the joblib launcher's, cell for cell (issue 13, point 6).

The cluster is a real one, started apart from the sweep (``ray start --head --num-cpus=2``), and
the sweep joins it by its address as it would a cluster of machines. Slow, and it needs the
``ray`` extra (skipped without it). Linux: the worker to kill is found under ``/proc``.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from tests.conftest import run_command, script
from tests.test_sweep_equivalence import VOLATILE

pytest.importorskip("ray")
if sys.platform != "linux":  # pragma: no cover
    pytest.skip("finds Ray's workers under /proc", allow_module_level=True)
pytestmark = pytest.mark.slow

JOBS = 16
REDUCED = [
    "+experiment=fig5_6",
    "attention.novelty=0.3,0.5",
    f"seed=range(0,{JOBS // 2})",
    "world.learn.episodes=3",
    "world.learn.steps=1500",
    "world.recall.episodes=1",
    "world.recall.steps=1500",
]
#: per-run by nature: which job recorded the demonstration, and where the run lies
PER_RUN = VOLATILE | {"run_dir"}
#: a Ray worker's process title while it runs a batch (ray::<the remote function's name>)
BATCH_TITLE = b"ray::_mirrorsim_batch"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def cluster(monkeypatch):
    """A local Ray cluster of 2 worker processes (its head process, its address), stopped
    afterwards. Everything on the loopback address (Ray would otherwise give the machine's own
    address to every process), its files in a folder of its own (Ray's default folder would
    keep the address as that of "the cluster started last", which a later local Ray joins)."""
    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # one node: loopback only
    port = _free_port()
    # short: Ray's socket paths under it must stay within the 107 characters a socket may have
    temp = tempfile.mkdtemp(prefix="ray-", dir="/tmp")
    said = Path(temp) / "ray_start.log"  # a file, not a pipe: a pipe nobody reads fills up
    with said.open("w") as out:
        head = subprocess.Popen(
            [
                script("ray"),
                "start",
                "--head",
                "--node-ip-address=127.0.0.1",
                f"--port={port}",
                f"--temp-dir={temp}",
                "--num-cpus=2",
                "--include-dashboard=false",
                "--disable-usage-stats",
                "--block",
            ],
            stdout=out,
            stderr=subprocess.STDOUT,
        )
    try:
        deadline = time.monotonic() + 120
        # it says so once every process of the node runs
        while "Ray runtime started" not in said.read_text():
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start did not start: {said.read_text()[-2000:]}")
            time.sleep(0.2)
        yield head, f"127.0.0.1:{port}"
    finally:
        head.terminate()  # --block: the head stops the processes it started
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:  # the processes it started, then itself
            for pid in _children(head.pid):
                try:
                    os.kill(pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
            head.kill()
            head.wait()
        shutil.rmtree(temp, ignore_errors=True)


def _children(pid: int) -> list[int]:
    """Every process descending from ``pid`` (from ``/proc``)."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        parents.setdefault(ppid, []).append(int(entry.name))
    found, todo = [], [pid]
    while todo:
        for child in parents.get(todo.pop(), []):
            found.append(child)
            todo.append(child)
    return found


def _batch_workers(head_pid: int) -> list[int]:
    """The cluster's worker processes running a batch now."""
    pids = []
    for pid in _children(head_pid):
        try:
            if Path(f"/proc/{pid}/cmdline").read_bytes().startswith(BATCH_TITLE):
                pids.append(pid)
        except OSError:
            continue
    return pids


def _complete(folder: Path) -> dict[str, tuple[int, bytes]]:
    """Each finished job's metrics.json: (its modification time, its bytes), by job folder."""
    done = {}
    for path in folder.glob("runs/sweeps/*/*/metrics.json"):
        text = path.read_bytes()
        if json.loads(text).get("complete"):
            done[path.parent.name] = (path.stat().st_mtime_ns, text)
    return done


def _sweep(folder: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [script("mirrorsim"), "-m", *REDUCED, *extra],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _kill_a_worker(head_pid: int, proc: subprocess.Popen, folder: Path, after: int) -> int:
    """SIGKILL a worker of the cluster running a batch once ``after`` jobs are complete; its pid."""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        if len(_complete(folder)) >= after:
            workers = _batch_workers(head_pid)
            if workers:
                os.kill(workers[0], signal.SIGKILL)
                return workers[0]
        time.sleep(0.05)
    out, err = proc.communicate()
    pytest.fail(f"no batch to kill (status {proc.returncode}): {err[-2000:]}")


def _summary(folder: Path) -> dict[tuple[str, str], dict[str, str]]:
    (path,) = folder.glob("runs/sweeps/*/summary.csv")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    return {
        (r["novelty"], r["seed"]): {k: v for k, v in r.items() if k not in PER_RUN} for r in rows
    }


def test_ray_sweep_resumes_after_a_worker_is_killed(tmp_path, cluster):
    head, address = cluster
    ray_dir, joblib_dir = tmp_path / "ray", tmp_path / "joblib"
    ray_dir.mkdir()
    joblib_dir.mkdir()
    on_ray = ["hydra/launcher=mirrorsim_ray", f"hydra.launcher.ray.init.address={address}"]

    # 1. a worker dies and its batch is not run again (max_retries=0: a machine lost for good):
    # the other batches finish, the command says how far the sweep got
    first = _sweep(ray_dir, *on_ray, "hydra.launcher.ray.remote.max_retries=0")
    _kill_a_worker(head.pid, first, ray_dir, after=1)
    out, err = first.communicate(timeout=600)
    assert first.returncode == 1, err
    before = _complete(ray_dir)
    last = err.strip().splitlines()[-1]
    match = re.fullmatch(
        r"mirrorsim: 1 Ray batch\(es\) of (\d+) jobs lost: .+; (\d+) of 16 jobs done; "
        r"run the same command to finish",
        last,
    )
    assert match, last
    assert int(match[2]) == len(before) < JOBS
    assert "Traceback" not in err

    # 2. the same command resumes: the finished jobs are skipped (their metrics.json untouched);
    # a worker killed now is replaced by Ray (max_retries: Ray's default) and the sweep finishes
    second = _sweep(ray_dir, *on_ray)
    _kill_a_worker(head.pid, second, ray_dir, after=0)
    out, err = second.communicate(timeout=600)
    assert second.returncode == 0, err
    assert f"{len(before)} of 16 jobs already done, running {JOBS - len(before)}" in err
    after = _complete(ray_dir)
    assert len(after) == JOBS
    assert {k: after[k] for k in before} == before
    assert (next(ray_dir.glob("runs/sweeps/*")) / "index.html").is_file()

    # 3. the same sweep through the joblib launcher: the same summary, cell for cell
    proc = run_command(
        "-m",
        *REDUCED,
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        cwd=joblib_dir,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    on_ray_rows, on_joblib_rows = _summary(ray_dir), _summary(joblib_dir)
    assert len(on_ray_rows) == JOBS
    assert on_ray_rows == on_joblib_rows
