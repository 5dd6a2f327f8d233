"""Recordings: exact round trip, verified reads, one clear sentence for a bad file."""

from __future__ import annotations

import numpy as np
import pytest

from mirrorsim.errors import DatasetError
from mirrorsim.store import datasets


def _recording(n=50, d=3, seed=0):
    rng = np.random.default_rng(seed)
    return datasets.Recording(
        rng.normal(size=(n, d)), rng.random(n) > 0.3, np.repeat([0, 1], n // 2), {"world": "w"}
    )


def test_round_trip_is_exact(tmp_path):
    rec = _recording()
    path = datasets.save(tmp_path / "r.npz", rec)
    back = datasets.load(path, expect={"world": "w"})
    assert np.array_equal(back.stimuli, rec.stimuli)
    assert np.array_equal(back.in_context, rec.in_context)
    assert np.array_equal(back.episode, rec.episode)
    assert back.meta == {"world": "w"}
    assert np.array_equal(back.learnable, rec.stimuli[rec.in_context])


@pytest.mark.parametrize("damage", ["truncate", "garbage", "flip"])
def test_a_corrupt_file_is_refused_in_one_sentence(tmp_path, damage):
    path = datasets.save(tmp_path / "r.npz", _recording())
    data = bytearray(path.read_bytes())
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = bytearray(b"not a zip file at all")
    else:  # a valid archive whose arrays no longer match the checksum
        rec = _recording(seed=1)
        import json

        bad = datasets.save(tmp_path / "other.npz", rec)
        with np.load(path) as good, np.load(bad) as other:
            header = json.loads(bytes(good["header"]).decode())
            np.savez(
                path,
                stimuli=other["stimuli"],
                in_context=other["in_context"],
                episode=other["episode"],
                header=np.frombuffer(json.dumps(header).encode(), dtype=np.uint8),
            )
        data = bytearray(path.read_bytes())
    path.write_bytes(bytes(data))
    with pytest.raises(DatasetError) as info:
        datasets.load(path)
    assert str(path) in str(info.value)
    assert "\n" not in str(info.value)


def test_a_mismatched_recording_is_refused(tmp_path):
    path = datasets.save(tmp_path / "r.npz", _recording())
    with pytest.raises(DatasetError, match="world='w'"):
        datasets.load(path, expect={"world": "other"})


def test_load_or_record_records_once_then_reuses(tmp_path):
    calls = []

    def record():
        calls.append(1)
        return _recording()

    path = tmp_path / "cache.npz"
    a, fresh_a = datasets.load_or_record(path, {"world": "w"}, record)
    b, fresh_b = datasets.load_or_record(path, {"world": "w"}, record)
    assert (fresh_a, fresh_b) == (True, False) and len(calls) == 1
    assert np.array_equal(a.stimuli, b.stimuli)


def test_load_or_record_replaces_a_corrupt_cache(tmp_path):
    path = tmp_path / "cache.npz"
    path.write_bytes(b"junk")
    rec, fresh = datasets.load_or_record(path, {"world": "w"}, _recording)
    assert fresh
    assert np.array_equal(datasets.load(path).stimuli, rec.stimuli)


def test_no_temporary_files_are_left_behind(tmp_path):
    datasets.save(tmp_path / "r.npz", _recording())
    assert [p.name for p in tmp_path.iterdir()] == ["r.npz"]


def test_written_files_get_the_usual_permissions(tmp_path):
    import os

    path = datasets.save(tmp_path / "r.npz", _recording())
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask


def test_the_learners_own_commands_round_trip_and_count_in_the_checksum(tmp_path):
    rec = _recording()
    commands = [None if i % 7 == 0 else i % 3 for i in range(len(rec.stimuli))]
    rec.actions = datasets.actions_of(commands)
    assert rec.actions.shape == (len(commands), 1)
    assert np.isnan(rec.actions[0, 0]) and rec.actions[1, 0] == 1.0
    back = datasets.load(datasets.save(tmp_path / "r.npz", rec), expect={"world": "w"})
    assert np.array_equal(back.actions, rec.actions, equal_nan=True)
    without = _recording()
    assert without.checksum() != rec.checksum()
    assert datasets.load(datasets.save(tmp_path / "n.npz", without)).actions is None
    assert datasets.actions_of([None, None]) is None
