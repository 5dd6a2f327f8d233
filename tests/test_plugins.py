"""Plug-in loading: built-ins like third parties, broken plug-ins named in one line, strict mode."""

from __future__ import annotations

import importlib.metadata
import sys

import pytest

from mirrorsim import hookimpl, plugins
from mirrorsim.errors import PluginError
from tests.conftest import run_command


def test_builtins_come_through_the_entry_point_group():
    reg = plugins.load()
    for name in ("attention_gwr", "schemas", "perception", "b21"):
        assert reg.info[name].source.startswith("entry point _mirrorsim_plugins.")
    assert "gwr" in reg.names("attention")
    assert {"single_target", "sequence"} <= set(reg.names("schema"))
    assert "minmax" in reg.names("perception")


def _write(folder, name, text):
    (folder / name).write_text(text)


BROKEN = {
    "syntax.py": "def oops(:\n",
    "misspelt.py": (
        "import mirrorsim\n@mirrorsim.hookimpl\ndef register_world(register):\n    pass\n"
    ),
    "badargs.py": (
        "import mirrorsim\n@mirrorsim.hookimpl\ndef on_step_end(run, phase, nonsense):\n    pass\n"
    ),
    "raises.py": "raise RuntimeError('boom at import')\n",
}


def test_each_broken_plugin_is_named_and_the_rest_still_load(tmp_path, plugin_dir, capsys):
    for name, text in BROKEN.items():
        _write(plugin_dir, name, text)
    reg = plugins.load([str(plugin_dir)])
    assert "circle" in reg.names("world")  # the good plug-in beside them still loaded
    failed = "\n".join(reg.failures)
    for stem in ("syntax", "misspelt", "badargs", "raises"):
        assert f"plug-in {stem!r}" in failed
    assert "register_world" in failed  # the misspelt hook is named
    assert all("\n" not in line for line in reg.failures)
    # loading says nothing itself: the command says each failure once (tests/test_output.py)
    assert capsys.readouterr().err == ""


def test_strict_makes_a_broken_plugin_fatal(plugin_dir):
    _write(plugin_dir, "misspelt.py", BROKEN["misspelt.py"])
    with pytest.raises(PluginError, match="misspelt"):
        plugins.load([str(plugin_dir)], strict=True)


def test_a_missing_folder_is_reported(tmp_path):
    reg = plugins.load([str(tmp_path / "nowhere")])
    assert any("does not exist" in f for f in reg.failures)


def test_a_broken_entry_point_is_reported_by_name(monkeypatch):
    real = importlib.metadata.entry_points

    def with_broken(**kw):
        eps = list(real(**kw))
        if kw.get("group") == plugins.ENTRY_POINT_GROUP:
            eps.append(importlib.metadata.EntryPoint("brokenpkg", "no_such_module_x", "mirrorsim"))
        return eps

    monkeypatch.setattr(importlib.metadata, "entry_points", with_broken)
    reg = plugins.load()
    assert any("'brokenpkg'" in f and "no_such_module_x" in f for f in reg.failures)
    assert "gwr" in reg.names("attention")


def test_folder_plugins_do_not_claim_top_level_names(plugin_dir):
    plugins.load([str(plugin_dir)])
    assert "circle" not in sys.modules
    assert any(
        m.startswith("mirrorsim.user_plugins.") and m.endswith(".circle") for m in sys.modules
    )


def test_register_and_unregister_from_code():
    class Extra:
        @hookimpl
        def register_schemas(self, register):
            register("extra_schema", lambda config: None)

    extra = Extra()
    plugins.register(extra, name="extra")
    try:
        assert "extra_schema" in plugins.load().names("schema")
    finally:
        plugins.unregister(extra)
    assert "extra_schema" not in plugins.load().names("schema")


def test_a_plugin_on_the_hooks_old_name_still_registers_and_is_warned():
    class Old:
        @hookimpl
        def register_schema_updates(self, register):
            register("old_schema", lambda config: None)

    old = Old()
    plugins.register(old, name="old")
    try:
        with pytest.warns(DeprecationWarning, match="register_schemas"):
            registry = plugins.load()
        assert "old_schema" in registry.names("schema")
    finally:
        plugins.unregister(old)


def test_two_plugins_claiming_one_name_is_an_error():
    class Dup:
        @hookimpl
        def register_schemas(self, register):
            register("single_target", lambda config: None)

    dup = Dup()
    plugins.register(dup, name="dup")
    try:
        with pytest.raises(PluginError, match="already registered"):
            plugins.load()
    finally:
        plugins.unregister(dup)


def test_mirrorsim_plugins_lists_sources_hooks_and_components(plugin_dir):
    proc = run_command(f"plugins.paths=[{plugin_dir}]", cwd=plugin_dir, command="mirrorsim-plugins")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert "circle\n  from:       path " in out
    assert "world=circle" in out and "inverse_model=circle_reach" in out
    assert "attention=gwr" in out
    assert "on_node_added" in out


RAISER = """
from mirrorsim import hookimpl


@hookimpl
def on_episode_end(run, phase, episode):
    if phase == "recall":
        raise RuntimeError("boom in recall")
"""


def test_a_hook_that_raises_ends_the_run_in_one_line_naming_its_plugin(in_tmp, plugin_dir):
    (plugin_dir / "raiser.py").write_text(RAISER)
    folder = in_tmp / "run"
    ran = run_command(
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "attention.novelty=0.9",
        f"hydra.run.dir={folder}",
        cwd=in_tmp,
    )
    assert ran.returncode == 2
    assert ran.stderr.strip().splitlines() == [
        "mirrorsim: error: plug-in 'raiser' raised in its on_episode_end hook: "
        "RuntimeError: boom in recall"
    ]
    assert not folder.exists()  # nothing half-written left


def _docs_perception() -> str:
    import re
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "plugins.md").read_text()
    section = text.split("## A perception plug-in", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def test_the_docs_perception_plugin_runs_and_the_network_sees_its_dim(in_tmp, plugin_dir):
    import numpy as np

    (plugin_dir / "my_perception.py").write_text(_docs_perception())
    folder = in_tmp / "run"
    ran = run_command(
        "+world=circle",
        f"plugins.paths=[{plugin_dir}]",
        "perception=zscore",
        "perception.keep=1",  # the circle's 2-D stimulus, one dimension of it seen
        "attention.novelty=0.3",
        "figures=false",
        f"hydra.run.dir={folder}",
        cwd=in_tmp,
    )
    assert ran.returncode == 0, ran.stderr
    with np.load(folder / "network.npz") as net:
        assert net["weights"].shape[1] == 1  # the network was built on the perception's dim
        assert net["schema_targets_world"].shape[1] == 2  # targets back in the world's units


def test_a_closed_output_ends_the_plugin_listing_quietly(tmp_path):
    from tests.conftest import run_with_closed_stdout, script

    proc = run_with_closed_stdout(script("mirrorsim-plugins"), cwd=tmp_path, timeout=120)
    assert proc.stderr == ""  # no BrokenPipeError traceback, nor "Exception ignored" at exit
    assert proc.returncode == 141


def test_on_run_end_gets_the_whole_record_that_metrics_json_holds(in_tmp, circle):
    """The hook sees the run's identity, timings and completion, not only the measures, and a
    key it adds is written with the rest."""
    import json

    import mirrorsim

    seen = {}

    class Observer:
        @hookimpl
        def on_run_end(self, run, metrics):
            seen.update(metrics)
            metrics["added_by_a_hook"] = 1

    observer = Observer()
    plugins.register(observer, name="observer")
    try:
        result = mirrorsim.run(
            ["+world=circle", "attention.novelty=0.9", "figures=false"], run_dir=in_tmp / "run"
        )
    finally:
        plugins.unregister(observer)
    # added after the scheduler's measures: these the hook did not see before
    for key in ("world", "seed", "novelty", "duration_s", "config_hash", "complete"):
        assert key in seen, key
    written = json.loads((result.run_dir / "metrics.json").read_text())
    assert written.pop("added_by_a_hook") == 1
    assert written == seen


def test_equal_config_nodes_give_equal_separate_objects_and_bad_ones_fail_every_time():
    """A sweep's jobs build equal configs again and again; each gets its own object (a change
    to one is not seen by the next), a changed value its own, and a failing check fails for
    every job, not only the first."""
    from dataclasses import dataclass, field

    from omegaconf import OmegaConf

    from mirrorsim.errors import ConfigError

    built = []

    @dataclass
    class Options:
        name: str = "x"
        rate: float = 0.5
        sizes: list = field(default_factory=lambda: [1, 2])

        def __post_init__(self):
            built.append(self.rate)
            if not 0 <= self.rate <= 1:
                raise ConfigError(f"rate must be in [0, 1], got {self.rate}")

    node = OmegaConf.create({"name": "x", "rate": 0.25, "sizes": [3, 4]})
    first = plugins.to_config_object("thing", Options, node)
    first.sizes.append(99)
    second = plugins.to_config_object("thing", Options, OmegaConf.create(dict(node)))
    assert second is not first and second.sizes == [3, 4] and second.rate == 0.25
    other = plugins.to_config_object("thing", Options, OmegaConf.create({"name": "x", "rate": 1}))
    assert other.rate == 1.0 and other.sizes == [1, 2]
    for _ in range(2):
        with pytest.raises(ConfigError, match=r"thing.rate must be in \[0, 1\], got 2"):
            plugins.to_config_object("thing", Options, OmegaConf.create({"name": "x", "rate": 2}))
    assert built.count(2.0) == 2  # checked each time
