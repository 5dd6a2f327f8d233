"""``mirrorsim.policy(run_dir)`` on a run folder whose files are damaged: one sentence naming the
file, never a raw ``BadZipFile`` (issue 22, item 10)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import mirrorsim
from mirrorsim.errors import DatasetError, MirrorsimError

SMALL_B21 = [
    "+world=b21",
    "world.learn.steps=400",
    "world.recall.steps=300",
    "world.recall.episodes=1",
    "world.recall.interrupt_every=100",
    "controls=[]",
    "figures=false",
]


@pytest.fixture(scope="module")
def b21_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("b21")
    result = mirrorsim.run([*SMALL_B21, f"datasets_dir={base / 'datasets'}"], run_dir=base / "run")
    return result.run_dir


def _damaged(run_dir, where, name, data: bytes | None):
    moved = where / name
    shutil.copytree(run_dir, moved)
    network = moved / "network.npz"
    if data is None:
        network.unlink()
    else:
        network.write_bytes(data)
    return moved


def test_a_truncated_empty_or_foreign_network_file_is_one_sentence_naming_it(b21_run, tmp_path):
    whole = (b21_run / "network.npz").read_bytes()
    other = tmp_path / "other.npz"
    np.savez(other, something=np.zeros(3))  # an .npz, but not a network's
    cases = {
        "truncated": whole[: len(whole) // 2],
        "empty": b"",
        "not an npz": b"hello, I am a text file\n",
        "keys missing": other.read_bytes(),
        "gone": None,
    }
    for name, data in cases.items():
        moved = _damaged(b21_run, tmp_path, name, data)
        with pytest.raises(DatasetError) as failed:
            mirrorsim.policy(moved)
        message = str(failed.value)
        assert str(moved / "network.npz") in message, name
        assert "\n" not in message and "Traceback" not in message, name
        assert ("missing" if data is None else "truncated or corrupt") in message, name
    # and the whole file still gives the run's policy
    policy = mirrorsim.policy(_damaged(b21_run, tmp_path, "whole", whole))
    policy.close()


def test_a_metrics_file_that_is_no_object_is_one_sentence(b21_run, tmp_path):
    moved = tmp_path / "run"
    shutil.copytree(b21_run, moved)
    (moved / "metrics.json").write_text("[]\n")
    with pytest.raises(MirrorsimError, match="metrics.json is not a JSON object"):
        mirrorsim.policy(moved)
