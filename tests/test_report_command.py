"""``mirrorsim-report`` as a user types it on folders that are not what it summarises: a single
run's folder, a ``metrics.json`` that is no run's, an output closed under it (issue 22, item 10)."""

from __future__ import annotations

import csv
import json
import shutil
import subprocess

import pytest

from tests.conftest import run_command, run_with_closed_stdout, script


@pytest.fixture(scope="module")
def one_run(tmp_path_factory):
    """A circle run made by the command into ``runs/circle/<stamp>`` of a folder of its own."""
    from tests.conftest import readme_plugin_source

    base = tmp_path_factory.mktemp("report")
    (base / "my_plugins").mkdir()
    (base / "my_plugins" / "circle.py").write_text(readme_plugin_source())
    made = run_command(
        "+world=circle", "plugins.paths=[my_plugins]", "attention.novelty=0.9", "figures=false",
        cwd=base,
    )  # fmt: skip
    assert made.returncode == 0, made.stderr
    (run,) = (base / "runs" / "circle").iterdir()
    return run


def _report(*args, cwd):
    return run_command(*args, cwd=cwd, command="mirrorsim-report")


def _listing(folder):
    return sorted((p.relative_to(folder), p.stat().st_mtime_ns) for p in folder.rglob("*"))


def _sweep_of(run, where, jobs=2):
    """A sweep folder of ``jobs`` copies of ``run`` (job0, job1, ...)."""
    sweep = where / "sweep"
    for i in range(jobs):
        shutil.copytree(run, sweep / f"job{i}")
    return sweep


def test_a_single_runs_folder_is_refused_in_one_line_and_left_as_it_was(one_run):
    before = _listing(one_run)
    proc = _report(str(one_run), cwd=one_run.parent)
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert "is a run folder, not a sweep folder" in line and one_run.name in line
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    assert _listing(one_run) == before  # no summary.csv, no figure, no page rewritten
    helped = " ".join(_report("--help", cwd=one_run.parent).stdout.split())
    assert "A single run's folder is refused" in helped


def test_a_folder_that_holds_runs_is_summarised(one_run):
    """What a user would expect of ``mirrorsim-report runs/circle``: the runs in it summarised."""
    runs = one_run.parent
    proc = _report("--no-render", str(runs), cwd=runs.parent)
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader((runs / "summary.csv").open()))
    assert [r["run_dir"] for r in rows] == [one_run.name]
    for name in ("summary.csv", "index.html"):
        (runs / name).unlink()


@pytest.mark.parametrize(
    "text, said",
    [
        ("[]", "it holds a JSON list, not an object"),
        ('"done"', "it holds a JSON string, not an object"),
        ('{"complete": true}', "it names no world"),
        ('{"complete": tr', "it is not JSON"),
    ],
)
def test_a_metrics_file_that_is_no_runs_is_one_line_and_nothing_is_written(
    one_run, tmp_path, text, said
):
    sweep = _sweep_of(one_run, tmp_path)
    bad = sweep / "job1" / "metrics.json"
    bad.write_text(text)
    before = _listing(sweep)
    proc = _report("--no-render", str(sweep), cwd=tmp_path)
    assert proc.returncode == 2
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("mirrorsim-report: error: ") and str(bad.relative_to(tmp_path)) in line
    assert said in line
    assert "Traceback" not in proc.stderr
    assert _listing(sweep) == before
    assert not (sweep / "summary.csv").exists()
    # the same folder, the file mended, is reported
    bad.write_text(json.dumps(json.loads((sweep / "job0" / "metrics.json").read_text())))
    assert _report("--no-render", str(sweep), cwd=tmp_path).returncode == 0
    assert (sweep / "summary.csv").is_file()


def test_a_closed_output_ends_the_report_quietly(one_run, tmp_path):
    sweep = _sweep_of(one_run, tmp_path)
    proc = run_with_closed_stdout(
        script("mirrorsim-report"), "--no-render", str(sweep), cwd=tmp_path
    )
    assert proc.stderr == ""  # no BrokenPipeError traceback, nor "Exception ignored" at exit
    assert proc.returncode == 141
    assert (sweep / "summary.csv").is_file()  # the report was made: only its line was lost


def test_report_piped_into_head_says_its_line(one_run, tmp_path):
    sweep = _sweep_of(one_run, tmp_path)
    shell = f"{script('mirrorsim-report')} --no-render {sweep} {sweep} | head -1"
    proc = subprocess.run(
        ["bash", "-o", "pipefail", "-c", shell], capture_output=True, text=True, timeout=300
    )
    assert proc.stdout.startswith("mirrorsim-report: ") and proc.stdout.count("\n") == 1
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr
    assert proc.returncode in (0, 141)  # 141 where head had gone before the second line
