"""What the command says: one line per problem, and each run's mirrorsim.log holds what it said."""

from __future__ import annotations

import re
import subprocess

import pytest

import mirrorsim
from tests.conftest import run_command, script

BROKEN = "raise RuntimeError('boom at import')\n"
TIMED = re.compile(r"^\[\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3}\]\[(INFO|WARNING|ERROR)\] ")


def _circle(plugin_dir, *extra):
    return ["+world=circle", f"plugins.paths=[{plugin_dir}]", "attention.novelty=0.9", *extra]


@pytest.mark.slow  # ~19 s: a run, then a parallel sweep of two jobs
def test_a_failed_plugin_is_said_once_by_a_run_and_by_a_parallel_sweep(in_tmp, plugin_dir):
    (plugin_dir / "broken.py").write_text(BROKEN)
    one = run_command(*_circle(plugin_dir, "figures=false"), cwd=in_tmp)
    assert one.returncode == 0, one.stderr
    said = one.stdout + one.stderr
    assert said.count("'broken'") == 1, said
    assert "mirrorsim: warning: plug-in 'broken' from path " in one.stderr
    (log,) = (in_tmp / "runs" / "circle").glob("*/mirrorsim.log")
    assert log.read_text().count("[WARNING] plug-in 'broken'") == 1
    listed = run_command(f"plugins.paths=[{plugin_dir}]", cwd=in_tmp, command="mirrorsim-plugins")
    assert (listed.stdout + listed.stderr).count("'broken'") == 1  # its FAILED line only

    # a sweep on loky workers: each worker loads the plug-ins again, and says nothing of it
    sweep = run_command(
        "-m",
        *_circle(plugin_dir, "figures=false", "seed=0,1", "controls=[]"),
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        cwd=in_tmp,
    )
    assert sweep.returncode == 0, sweep.stderr
    said = sweep.stdout + sweep.stderr
    assert said.count("'broken'") == 1, said
    # the jobs' lines never run into each other, though two processes print them at once
    assert all(line.startswith("mirrorsim") for line in said.splitlines() if line), said
    logs = sorted((in_tmp / "runs" / "sweeps").glob("*/*/mirrorsim.log"))
    assert len(logs) == 2
    for job_log in logs:  # each job's log has the warning, once
        assert job_log.read_text().count("[WARNING] plug-in 'broken'") == 1


def test_mirrorsim_log_holds_the_phases_with_their_times_and_the_summary(in_tmp, plugin_dir):
    proc = run_command(*_circle(plugin_dir, "figures=false"), cwd=in_tmp)
    assert proc.returncode == 0, proc.stderr
    (log,) = (in_tmp / "runs" / "circle").glob("*/mirrorsim.log")
    lines = log.read_text().splitlines()
    assert lines and all(TIMED.match(line) for line in lines), lines
    said = [TIMED.sub("", line) for line in lines]
    phases = [line.split(":", 1)[0] for line in said[:-1]]
    assert phases == ["record", "learn", "recall", "controls", "baselines", "outputs"]
    assert re.search(r"^record: 2 episodes x 400 steps recorded in \d+\.\d{3} s", said[0])
    assert re.search(r"^learn: 760 in-context steps of 800 in \d+\.\d{3} s: \d+ nodes", said[1])
    assert re.search(r"^controls: shuffled, nearest, snapshot, centre in \d+\.\d{3} s", said[3])
    # the last line is the summary the console showed
    (summary,) = [line for line in proc.stdout.splitlines() if line.startswith("mirrorsim: /")]
    assert said[-1] == summary.removeprefix("mirrorsim: ")

    # run again (from Python: the same run, one process start less), it reads the recording
    again = mirrorsim.run(_circle(plugin_dir, "figures=false"))
    newest = max((in_tmp / "runs" / "circle").glob("*/mirrorsim.log"), key=lambda p: p.parent)
    assert newest == again.run_dir / "mirrorsim.log"
    assert ", recorded before: runs/datasets/circle-" in newest.read_text()


def test_a_run_from_python_keeps_the_same_log(circle, in_tmp):
    result = mirrorsim.run(["+world=circle", "attention.novelty=0.9", "figures=false"])
    lines = (result.run_dir / "mirrorsim.log").read_text().splitlines()
    said = [TIMED.sub("", line) for line in lines]
    assert [line.split(":", 1)[0] for line in said[:6]] == [
        "record",
        "learn",
        "recall",
        "controls",
        "baselines",
        "outputs",
    ]
    assert said[-1].startswith(f"{result.run_dir}: world=circle, seed=0, novelty=0.9, nodes=")


def test_a_rerun_into_a_folder_of_another_config_refuses_and_of_the_same_reads_it(
    in_tmp, plugin_dir
):
    folder = in_tmp / "one"
    first = run_command(
        *_circle(plugin_dir, "figures=false", f"hydra.run.dir={folder}"), cwd=in_tmp
    )
    assert first.returncode == 0, first.stderr
    before = (folder / "metrics.json").read_text()
    hydra_before = (folder / ".hydra" / "config.yaml").read_text()
    other = run_command(
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.8",
        "figures=false",
        f"hydra.run.dir={folder}",
        cwd=in_tmp,
    )
    assert other.returncode == 2
    assert other.stderr.strip().splitlines() == [
        f"mirrorsim: error: {folder} holds a finished run of another config; choose another folder "
        "(hydra.run.dir=...) or remove that one"
    ]
    assert (folder / "metrics.json").read_text() == before  # nothing of it touched
    assert (folder / ".hydra" / "config.yaml").read_text() == hydra_before
    # the same config again: the finished run read back, not run again (nor from Python)
    again = mirrorsim.run(_circle(plugin_dir, "figures=false"), run_dir=folder)
    assert again.reused and (folder / "metrics.json").read_text() == before


def test_a_run_that_fails_leaves_no_half_written_folder(in_tmp):
    folder = in_tmp / "failed"
    ran = run_command("+world=b21", "world.learn.steps=1", f"hydra.run.dir={folder}", cwd=in_tmp)
    assert ran.returncode == 2
    assert ran.stderr.strip().splitlines() == [
        "mirrorsim: error: the demonstration gave 1 in-context steps; learning needs at least 2"
    ]
    assert not folder.exists()


def test_a_full_disk_is_one_sentence_and_no_half_written_folder(tmp_path, circle, monkeypatch):
    import errno

    from mirrorsim.errors import RunError
    from mirrorsim.store import atomic

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(atomic, "write_json", full)  # the run's last file, metrics.json
    folder = tmp_path / "run"
    with pytest.raises(RunError) as caught:
        mirrorsim.run(["+world=circle", "attention.novelty=0.9", "figures=false"], run_dir=folder)
    said = str(caught.value)
    assert "No space left on device" in said and "removed its unfinished folder" in said
    assert "\n" not in said
    assert not folder.exists()


COUNTER = """
from pathlib import Path

from mirrorsim import hookimpl


@hookimpl
def on_run_end(run, metrics):
    with open(Path({path!r}), "a") as out:
        out.write(f"{{metrics['novelty']}}\\n")
"""


def test_the_same_sweep_started_twice_at_once_runs_each_job_once(in_tmp, plugin_dir):
    """Two identical sweeps into one folder: each job is run by one of them, the other waits
    for it and reads it back (a job folder is one process's at a time); both end complete."""
    ran = in_tmp / "ran.txt"
    (plugin_dir / "counter.py").write_text(COUNTER.format(path=str(ran)))
    args = [
        script("mirrorsim"),
        "-m",
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.5,0.7,0.9",
        "hydra/launcher=basic",
        "hydra.sweep.dir=runs/sweeps/twice",
    ]
    procs = [
        subprocess.Popen(
            args, cwd=in_tmp, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    assert sorted(ran.read_text().split()) == ["0.5", "0.7", "0.9"]  # each job run once
    jobs = sorted((in_tmp / "runs" / "sweeps" / "twice").glob("*/metrics.json"))
    assert len(jobs) == 3
    assert not list((in_tmp / "runs" / "sweeps" / "twice").rglob(".mirrorsim.lock"))
