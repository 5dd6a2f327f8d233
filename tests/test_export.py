"""The Minari export (``mirrorsim export minari``): the recording's values bit for bit, the
actions the world was given, the registered environment, and one line for bad input."""

from __future__ import annotations

import importlib.util
import sys

import gymnasium
import numpy as np
import pytest

import mirrorsim
from mirrorsim import plugins
from mirrorsim.application import cli
from mirrorsim.errors import ConfigError
from mirrorsim.store import datasets
from mirrorsim.store import minari_export as export
from tests.conftest import run_command

needs_minari = pytest.mark.skipif(
    importlib.util.find_spec("minari") is None, reason="pip install 'mirrorsim[minari]'"
)

#: the smallest demonstrations of two episodes each world records in well under a second
SHORT = {
    "b21": ["+world=b21", "world.learn.episodes=2", "world.learn.steps=300"],
    "humanoid": ["+world=humanoid", "world.learn.episodes=2", "world.learn.steps=200"],
}


class _Commanded:
    """An observer plug-in: after every record step, the command the world's state says it
    was given (read from the world, not from the export): the B21's executed command and whether
    its obstacle avoidance overrode it; the humanoid demonstrator's PID targets and grasp wish."""

    def __init__(self) -> None:
        self.rows: dict[int, list] = {}

    @mirrorsim.hookimpl
    def on_step_end(self, run, phase, episode, step):
        if phase != "record":
            return
        world = run.world
        if world.name == "b21":
            trace = world.trace()
            row = (trace["command"], trace["avoidance"])
        else:
            target = world.bodies[0].pid.state[0]["target"]  # the demonstrator's own PID
            row = np.append(target, world.step_state[0]["desired"][0])
        self.rows.setdefault(episode, []).append(row)


@pytest.fixture
def commanded():
    observer = _Commanded()
    plugins.register(observer, name="commanded")
    yield observer
    plugins.unregister(observer)


def _check_dataset(world, done, commanded, monkeypatch):
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(done.folder))
    dataset = minari.load_dataset(export.dataset_id(world))
    steps = int(SHORT[world][-1].split("=")[1])
    assert (dataset.total_episodes, dataset.total_steps) == (2, 2 * steps)
    assert (done.episodes, done.steps) == (2, 2 * steps)
    recording = datasets.load(done.recording)  # the run's own file, through the project's API
    for episode in dataset.iterate_episodes():
        rows = recording.episode == episode.id
        assert len(episode) == steps
        assert np.array_equal(episode.observations[:-1], recording.stimuli[rows])
        assert np.array_equal(episode.infos["in_context"][:-1], recording.in_context[rows])
        assert episode.observations.shape == (steps + 1, recording.stimuli.shape[1])
        assert episode.truncations[-1] and not episode.truncations[:-1].any()
        kept = commanded.rows[episode.id]
        if world == "b21":
            executed = np.array([c for c, _ in kept])
            free = np.array([a == 0 for _, a in kept])
            assert free.sum() > steps // 2  # most steps are the follower's own
            assert np.array_equal(episode.actions[free], executed[free])
        else:
            assert np.array_equal(episode.actions, np.array(kept))
    meta = dataset.storage.metadata
    assert meta["mirrorsim"]["recording"] == str(done.recording.absolute())
    assert "in_context" in meta["description"]
    assert meta["mirrorsim"]["actions_privileged"] == (world == "humanoid")
    env = dataset.recover_environment()
    try:
        env_id = export.WORLDS[world].env_id
        assert env.spec.id == env_id and env_id in gymnasium.registry
        assert type(env.unwrapped).__name__ == {"b21": "B21Env", "humanoid": "HumanoidEnv"}[world]
        assert env.unwrapped.action == export.WORLDS[world].env_action
        obs, _ = env.reset()
        assert obs[: recording.stimuli.shape[1]].shape == recording.stimuli.shape[1:]
    finally:
        env.close()
    return dataset


@needs_minari
def test_b21_export_is_the_recording_and_the_followers_commands(in_tmp, commanded, monkeypatch):
    folder = in_tmp / "minari"
    done = export.to_minari(SHORT["b21"], folder)
    first = _check_dataset("b21", done, commanded, monkeypatch)
    actions = np.concatenate([e.actions for e in first.iterate_episodes()])
    assert set(np.unique(actions)) <= {-1, 0, 1, 2}
    with pytest.raises(ConfigError, match="exists"):
        export.to_minari(SHORT["b21"], folder)
    # again from the cached recording: the episodes stepped again give the same dataset
    commanded.rows.clear()
    done = export.to_minari(SHORT["b21"], folder, overwrite=True)
    again = _check_dataset("b21", done, commanded, monkeypatch)
    assert np.array_equal(actions, np.concatenate([e.actions for e in again.iterate_episodes()]))


@needs_minari
def test_humanoid_export_holds_the_demonstrators_targets_as_privileged_actions(
    in_tmp, commanded, monkeypatch
):
    done = export.to_minari(SHORT["humanoid"], in_tmp / "minari")
    dataset = _check_dataset("humanoid", done, commanded, monkeypatch)
    assert "PRIVILEGED" in dataset.storage.metadata["description"]
    assert dataset.observation_space.shape == (34,)


def test_without_minari_one_line_says_how_to_install_it(in_tmp, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "minari", None)  # an import of it fails, find_spec: None
    status = cli.main(["export", "minari", "+world=b21", "--out", str(in_tmp / "m")])
    err = capsys.readouterr().err
    assert status == 2
    assert err.strip().splitlines() == [f"mirrorsim: error: {export.MISSING}"]
    assert "pip install 'mirrorsim[minari]'" in err
    assert list(in_tmp.iterdir()) == []  # checked before any work


@pytest.mark.parametrize("bad", ["world", "folder", "exists"])
@needs_minari
def test_bad_input_is_one_line_and_exit_2_before_any_work(in_tmp, bad):
    out = in_tmp / "minari"
    world = "+world=nosuch" if bad == "world" else "+world=b21"
    if bad == "folder":
        out.write_text("a file where the folder should be")
    if bad == "exists":
        (out / export.dataset_id("b21")).mkdir(parents=True)
    ran = run_command("export", "minari", world, "world.learn.steps=50", "--out", str(out),
                      cwd=in_tmp)  # fmt: skip
    assert ran.returncode == 2, ran.stderr
    lines = ran.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("mirrorsim: error: "), ran.stderr
    assert {"world": "nosuch", "folder": "is a file", "exists": "--overwrite"}[bad] in lines[0]
    assert not (in_tmp / "runs").exists()  # nothing recorded
