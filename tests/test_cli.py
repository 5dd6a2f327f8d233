"""The command line as a user types it: one-line errors, runs, sweeps, the Python entry point."""

from __future__ import annotations

import json

import pytest

import mirrorsim
from mirrorsim.errors import ConfigError
from tests.conftest import run_command

mirrorsim_cli = run_command


def _in_process(args, capsys):
    """``mirrorsim <args>`` through the command's entry point in this process (the plug-ins
    registered from code): its exit status and what it printed, as a finished process's."""
    import subprocess

    from mirrorsim.application import cli

    status = cli.main(list(args))
    out, err = capsys.readouterr()
    return subprocess.CompletedProcess(["mirrorsim", *args], status, out, err)


def _one_line_error(proc):
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mirrorsim: error: ")
    assert "Traceback" not in proc.stderr + proc.stdout
    return lines[0]


def test_no_world_names_the_worlds(in_tmp, plugin_dir):
    line = _one_line_error(mirrorsim_cli(f"plugins.paths=[{plugin_dir}]", cwd=in_tmp))
    assert "+world=circle" in line and "+world=b21" in line


#: A case of an error test that runs as the user types it, the installed command in a process of
#: its own (what a process adds: the console's logging, warnings, the exit status): one for each
#: stage that checks a command line. The other cases call the same entry point in this process,
#: :func:`_in_process`: the same checks, one process start less each.
TYPED = pytest.mark.typed


def _as_typed(request, args, cwd):
    """``mirrorsim <args>`` in ``cwd``: the installed command for a case marked :data:`TYPED`
    (the README's plug-in loaded from a folder), else :func:`_in_process` (registered from
    code)."""
    if request.node.get_closest_marker("typed"):
        plugin_dir = request.getfixturevalue("plugin_dir")
        return mirrorsim_cli(*args, f"plugins.paths=[{plugin_dir}]", cwd=cwd)
    request.getfixturevalue("circle")
    return _in_process(args, request.getfixturevalue("capsys"))


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        pytest.param(["+world=nope"], "unknown world 'nope'", marks=TYPED),
        (["world=circle"], "+world=circle"),
        pytest.param(["+world=circle", "attention.novelty=abc"], "attention.novelty", marks=TYPED),
        (["+world=circle", "attention.novelty=1.5"], "attention.novelty"),
        (["+world=circle", "attention=nope"], "unknown attention 'nope'"),
        (["+world=circle", "world.radius=-1"], "world.radius must be positive"),
        (["+world=circle", "world.learn.steps=0"], "world.learn.steps must be at least 1"),
        pytest.param(
            ["+world=b21", "world.recall.mode=alone"],
            "world.recall.mode must be one of watch, solo, got 'alone'",
            marks=TYPED,
        ),
        (["+world=circle", "seed=abc"], "seed"),
        (["+world=circle", "seed=-1"], "seed must be a non-negative integer, got -1"),
        (
            ["+world=circle", "world.record_seed=-1"],
            "world.record_seed must be a non-negative integer, got -1",
        ),
        (["-m", "+world=circle", "seed=0,-2"], "seed must be a non-negative integer, got -2"),
        (["+world=circle", "no_such_option=1"], "no_such_option"),
        (["-m", "+world=circle", "attention.novelty=0.5,1.5"], "attention.novelty"),
        # an experiment's own sweep is checked value by value before anything is launched
        pytest.param(
            ["-m", "+experiment=fig9", 'hydra.sweeper.params.seed="0,abc"'], "seed", marks=TYPED
        ),
        # ... also when the command line sweeps a key of its own
        (
            [
                "-m",
                "+experiment=fig9",
                "attention.novelty=0.2,0.3",
                'hydra.sweeper.params.seed="0,abc"',
            ],
            "seed",
        ),
        pytest.param(
            ["-m", "+world=circle", "--cfg", "job"],
            "--cfg and --multirun cannot be combined",
            marks=TYPED,
        ),
    ],
)
def test_bad_input_is_one_line_and_nonzero(in_tmp, request, args, expected):
    line = _one_line_error(_as_typed(request, args, in_tmp))
    assert expected in line
    # checked before any work starts: no run folder, empty or not, is left behind
    assert not (in_tmp / "runs").exists() or not [
        p for p in (in_tmp / "runs").rglob("*") if p.is_dir() and p.name != "datasets"
    ]


def test_a_run_writes_into_runs_of_the_current_folder(in_tmp, plugin_dir):
    proc = mirrorsim_cli(
        "+world=circle", "attention.novelty=0.9", f"plugins.paths=[{plugin_dir}]", cwd=in_tmp
    )
    assert proc.returncode == 0, proc.stderr
    (metrics_file,) = (in_tmp / "runs" / "circle").glob("*/metrics.json")
    metrics = json.loads(metrics_file.read_text())
    assert metrics["world"] == "circle" and metrics["novelty"] == 0.9 and metrics["nodes"] >= 2
    assert f"nodes={metrics['nodes']}" in proc.stdout
    top = {p.name for p in in_tmp.iterdir()}
    assert top == {"runs", "my_plugins"} or top == {"runs"}  # nothing else in the cwd's root


#: each launcher's sweep: the basic launcher's jobs draw their figures in the command's process,
#: joblib's in its workers; the mirrorsim launcher's as the experiments that use it run them, with
#: no per-job figures (conf/experiment/)
_MULTIRUN = {
    "basic": ["figures=true"],
    "joblib": ["hydra.launcher.n_jobs=2", "figures=true"],
    "mirrorsim": ["hydra.launcher.n_jobs=2", "figures=false"],
}


@pytest.mark.parametrize(
    "launcher",
    [
        # ~8 s; in the default suite a sweep on the basic launcher (Hydra's default) runs each
        # value in test_report's test_a_sweep_leaves_summary_and_figures_and_a_rerun_skips_...
        # and draws per-job figures in test_output's test_the_same_sweep_started_twice_at_once_...
        pytest.param("basic", marks=pytest.mark.slow),
        "joblib",
        # ~9 s; test_sweep_equivalence sweeps on it (2 workers, 4 jobs), each job checked
        pytest.param("mirrorsim", marks=pytest.mark.slow),
    ],
)
def test_multirun_sweeps_each_value(in_tmp, plugin_dir, launcher):
    proc = mirrorsim_cli(
        "-m",
        "+world=circle",
        "attention.novelty=0.5,0.9",
        f"plugins.paths=[{plugin_dir}]",
        f"hydra/launcher={launcher}",
        *_MULTIRUN[launcher],
        cwd=in_tmp,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    found = sorted(
        json.loads(p.read_text())["novelty"]
        for p in (in_tmp / "runs" / "sweeps").rglob("metrics.json")
    )
    assert found == [0.5, 0.9]


def test_python_entry_point_returns_metrics_and_folder(circle, in_tmp):
    result = mirrorsim.run(["+world=circle", "attention.novelty=0.9", "seed=4"])
    assert result.metrics["seed"] == 4
    assert (result.run_dir / "metrics.json").is_file()
    assert result.run_dir.resolve().is_relative_to(in_tmp / "runs")


def test_python_entry_point_raises_one_sentence(circle, in_tmp):
    with pytest.raises(ConfigError, match="attention.novelty"):
        mirrorsim.run(["+world=circle", "attention.novelty=2"])


def test_readme_example_runs_through_the_cli_with_its_own_config(in_tmp, plugin_dir):
    # the plug-in's dataclass is its config group entry: a new field is settable, no YAML needed
    proc = mirrorsim_cli(
        "+world=circle",
        "world.period=100",
        "inverse_model=circle_reach",
        "inverse_model.gain=0.3",
        "attention.novelty=0.9",
        f"plugins.paths=[{plugin_dir}]",
        "figures=false",
        cwd=in_tmp,
    )
    assert proc.returncode == 0, proc.stderr
    (cfg,) = (in_tmp / "runs" / "circle").glob("*/.hydra/config.yaml")
    text = cfg.read_text()
    assert "period: 100" in text and "gain: 0.3" in text


NAN_WORLD = """
import numpy as np
import mirrorsim
from .circle import CircleConfig, CircleWorld


class NanWorld(CircleWorld):
    name = "nanworld"

    def observe(self):
        obs = super().observe()
        if self.t == 50:
            obs.stimulus[0] = np.nan
        return obs


@mirrorsim.hookimpl
def register_worlds(register):
    register("nanworld", NanWorld, config=CircleConfig)
"""


def test_nan_in_a_stimulus_is_one_line_and_leaves_no_metrics(in_tmp, plugin_dir):
    (plugin_dir / "nanworld.py").write_text(NAN_WORLD)
    proc = mirrorsim_cli("+world=nanworld", f"plugins.paths=[{plugin_dir}]", cwd=in_tmp)
    line = _one_line_error(proc)
    assert "NaN" in line
    assert not list((in_tmp / "runs").rglob("metrics.json"))


def test_yaml_presets_extend_a_plugins_config(circle, in_tmp):
    import numpy as np

    res = mirrorsim.run(
        [
            "+world=circle",
            "attention=gwr_marsland",
            "perception=minmax_clean",
            "attention.novelty=0.9",
            "figures=false",
        ]
    )
    cfg = (res.run_dir / "metrics.json").read_text()
    assert '"attention": "gwr"' in cfg
    with np.load(res.run_dir / "network.npz") as net:
        assert not net["frozen"].any()  # marsland's variant never freezes a node


def test_options_of_the_worlds_own_inverse_model_need_no_naming(circle, in_tmp):
    res = mirrorsim.run(["+world=circle", "inverse_model.gain=0.05", "attention.novelty=0.9"])
    text = (res.run_dir / ".hydra" / "config.yaml").read_text()
    assert "name: circle_reach" in text and "gain: 0.05" in text
    assert res.metrics["inverse_model"] == "circle_reach"


def test_a_corrupt_cached_recording_is_recorded_again_not_used(in_tmp, plugin_dir):
    args = [
        "+world=circle",
        "attention.novelty=0.9",
        f"plugins.paths=[{plugin_dir}]",
        "figures=false",
    ]
    mirrorsim.run(args)  # the first run, from Python: it records what the command then finds
    (cached,) = (in_tmp / "runs" / "datasets").glob("circle-*.npz")
    cached.write_bytes(b"this is not a recording")
    proc = mirrorsim_cli(*args, cwd=in_tmp)
    assert proc.returncode == 0, proc.stderr
    assert "is corrupt or not a recording" in proc.stderr and "recording it again" in proc.stderr
    runs = sorted((in_tmp / "runs" / "circle").glob("*/metrics.json"))
    first, second = (json.loads(p.read_text()) for p in runs[-2:])
    assert second["dataset_recorded"] is True and second["distance"] == first["distance"]


@pytest.mark.parametrize(
    ("setup", "args", "expected"),
    [
        pytest.param(
            None,
            ["hydra.run.dir=/proc/mirrorsim"],
            "the run folder's location /proc/mirrorsim",
            marks=TYPED,
        ),
        (None, ["datasets_dir=/proc/mirrorsim"], "datasets_dir) /proc/mirrorsim cannot be"),
        ("runs", [], "runs cannot be made: it is a file, not a folder"),
        ("runs/datasets", [], "datasets cannot be made: it is a file, not a folder"),
        (None, ["-m", "seed=0,1", "hydra.sweep.dir=/proc/x"], "the sweep folder's location"),
        pytest.param("runs", ["-m", "seed=0,1"], "runs/sweeps cannot be made: /", marks=TYPED),
    ],
)
def test_an_unusable_output_location_is_one_line_before_any_work(
    in_tmp, request, setup, args, expected
):
    if setup:  # a file where a folder must go
        (in_tmp / setup).parent.mkdir(parents=True, exist_ok=True)
        (in_tmp / setup).write_text("")
    proc = _as_typed(request, ["+world=circle", *args], in_tmp)
    assert proc.returncode == 2
    assert expected in _one_line_error(proc)
    # (the plug-in's own folder, or its bytecode where it was imported in this process)
    mine = {"my_plugins", "__pycache__"}
    made = [p for p in in_tmp.rglob("*") if p.is_dir() and not mine & set(p.parts)]
    assert made == [] or made == [in_tmp / "runs"]  # nothing was run, nothing left behind


def test_a_folder_where_the_recording_goes_is_one_line(in_tmp, plugin_dir):
    args = ["+world=circle", f"plugins.paths=[{plugin_dir}]", "attention.novelty=0.9"]
    mirrorsim.run([*args, "figures=false"])  # (from Python) its recording: where it goes
    (recording,) = (in_tmp / "runs" / "datasets").glob("circle-*.npz")
    recording.unlink()
    recording.mkdir()
    proc = mirrorsim_cli(*args, cwd=in_tmp)
    assert proc.returncode == 2
    assert f"the recording {recording.relative_to(in_tmp)} is a folder" in _one_line_error(proc)


def test_the_fixed_part_of_an_output_template_is_what_is_checked():
    from mirrorsim.store.locations import static_prefix

    assert str(static_prefix("runs/${hydra:runtime.choices.world}/${now:%Y}")) == "runs"
    assert str(static_prefix("runs/x_${now:%H}")) == "runs"
    assert str(static_prefix("out_${now:%H}")) == "."
    assert str(static_prefix("/proc/foo")) == "/proc/foo"


@pytest.mark.parametrize("swept", ["attention.novelty=0.8,0.9", "seed=range(0,3)"])
def test_a_sweep_given_to_one_run_is_refused_in_one_line(in_tmp, plugin_dir, swept):
    ran = run_command("+world=circle", f"plugins.paths=[{plugin_dir}]", swept, cwd=in_tmp)
    assert ran.returncode == 2
    assert ran.stderr.strip().splitlines() == [
        f"mirrorsim: error: {swept!r} gives several values to one run: add -m to sweep over them"
    ]
    assert not (in_tmp / "runs").exists()  # nothing written


def test_mirrorsim_run_refuses_a_sweep_and_a_multirun_flag(tmp_path, circle):
    for overrides, said in (
        (["+world=circle", "attention.novelty=0.8,0.9"], "gives several values to one run"),
        (["-m", "+world=circle"], "runs one job and takes no -m"),
    ):
        with pytest.raises(ConfigError, match=said):
            mirrorsim.run(overrides, run_dir=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_a_launcher_option_that_is_no_launcher_is_one_line(in_tmp, plugin_dir):
    ran = run_command(
        "-m", "+world=circle", f"plugins.paths=[{plugin_dir}]", "hydra.launcher=nope", cwd=in_tmp
    )
    assert ran.returncode == 2
    (line,) = ran.stderr.strip().splitlines()
    assert line.startswith("mirrorsim: error: hydra.launcher=nope is no launcher config")


def test_an_unknown_world_whose_plugin_failed_to_load_says_why(in_tmp, plugin_dir):
    (plugin_dir / "sandbox.py").write_text("raise RuntimeError('no display here')\n")
    ran = run_command("+world=sandbox", f"plugins.paths=[{plugin_dir}]", cwd=in_tmp)
    assert ran.returncode == 2
    error = ran.stderr.strip().splitlines()[-1]
    assert error.startswith("mirrorsim: error: unknown world 'sandbox' (plug-in 'sandbox' ")
    assert "failed to import: RuntimeError: no display here" in error


def test_python_dash_m_is_the_command(in_tmp):
    """``python -m mirrorsim`` (where the script is not on PATH) is the same command: the same
    composed config, the same one-line error and exit status."""
    import subprocess
    import sys

    def both(*args):
        typed = mirrorsim_cli(*args, cwd=in_tmp)
        module = subprocess.run(
            [sys.executable, "-m", "mirrorsim", *args],
            cwd=in_tmp, capture_output=True, text=True, timeout=300,
        )  # fmt: skip
        return typed, module

    typed, module = both("+world=b21", "attention.novelty=0.3", "--cfg", "job")
    assert module.returncode == typed.returncode == 0, module.stderr
    assert "novelty: 0.3" in module.stdout and module.stdout == typed.stdout
    typed, module = both("+world=nowhere")
    assert module.returncode == typed.returncode == 2
    assert _one_line_error(module) == _one_line_error(typed)
