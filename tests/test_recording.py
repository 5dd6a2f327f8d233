"""Recording a demonstration: episodes are independent, so processes can share the work."""

from __future__ import annotations

import multiprocessing
import os
import time

import numpy as np
import pytest

from mirrorsim.application import execute as app
from mirrorsim.store import datasets

SMALL = {
    "b21": ["+world=b21", "world.learn.episodes=3", "world.learn.steps=400"],
    "humanoid": ["+world=humanoid", "world.learn.episodes=3", "world.learn.steps=300"],
}


def _run(world: str):
    reg = app.registry()  # first: the plug-ins bring their config groups
    return app.build_run(app.compose(SMALL[world]), reg)


def _same(a: datasets.Recording, b: datasets.Recording) -> None:
    for key in ("stimuli", "in_context", "episode"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)


@pytest.mark.parametrize("world", ["b21", "humanoid"])
def test_episodes_recorded_in_any_order_make_the_same_recording(world):
    run = _run(world)
    try:
        whole = run.record()
        backwards = [run.record_episode(ep) for ep in (2, 1, 0)][::-1]
    finally:
        run.world.close()
    again = datasets.Recording(
        np.concatenate([p.stimuli for p in backwards]),
        np.concatenate([p.in_context for p in backwards]),
        np.concatenate([p.episode for p in backwards]),
    )
    _same(whole, again)
    assert list(np.unique(whole.episode)) == [0, 1, 2]


def _episode(ep: int) -> datasets.Recording:
    rng = np.random.default_rng(ep)
    return datasets.Recording(rng.normal(size=(20, 3)), rng.random(20) > 0.2, np.full(20, ep))


def _share(path, log, delay):
    def record(ep):
        with open(log, "a") as f:
            f.write(f"{os.getpid()} {ep}\n")
        time.sleep(delay)
        return _episode(ep)

    rec, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, record, 6)
    assert recorded >= 0 and len(rec.stimuli) == 120


def test_parallel_processes_share_the_episodes_and_record_each_once(tmp_path):
    path, log = tmp_path / "rec.npz", tmp_path / "log.txt"
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_share, args=(path, log, 0.3)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0, 0]
    lines = [line.split() for line in log.read_text().splitlines()]
    assert sorted(int(ep) for _, ep in lines) == list(range(6))  # each episode once
    assert len({pid for pid, _ in lines}) == 2  # and both processes recorded some
    whole = datasets.load(path, {"world": "w"})
    parts = [_episode(ep) for ep in range(6)]
    np.testing.assert_array_equal(whole.stimuli, np.concatenate([p.stimuli for p in parts]))
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == ["log.txt", "rec.npz", "rec.npz.episodes.lock", "rec.npz.lock"]


def test_an_episode_left_torn_by_a_dead_recorder_is_recorded_again(tmp_path):
    path = tmp_path / "rec.npz"
    datasets.episode_path(path, 1).write_bytes(b"half a file")
    datasets.save(
        datasets.episode_path(path, 0),
        datasets.Recording(**_fields(0), meta={"world": "w", "episode": 0}),
    )
    calls = []

    def record(ep):
        calls.append(ep)
        return _episode(ep)

    rec, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, record, 3)
    assert calls == [1, 2] and recorded == 2  # episode 0 was whole and kept
    _same(rec, datasets.load(path))
    again, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, record, 3)
    assert recorded == 0 and calls == [1, 2]


def _fields(ep):
    e = _episode(ep)
    return {"stimuli": e.stimuli, "in_context": e.in_context, "episode": e.episode}


def test_a_corrupt_whole_recording_is_recorded_again_with_a_notice(tmp_path, caplog):
    path = tmp_path / "rec.npz"
    path.write_bytes(b"junk")
    rec, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, _episode, 2)
    # a warning (the console shows it, and the run's mirrorsim.log keeps it)
    assert recorded == 2 and "recording it again" in caplog.text
    _same(rec, datasets.load(path, {"world": "w"}))


def test_a_recording_replaced_after_it_was_read_is_read_and_verified_again(tmp_path, caplog):
    path = tmp_path / "rec.npz"
    first, _ = datasets.load_or_record_episodes(path, {"world": "w"}, _episode, 2)
    again, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, _episode, 2)
    assert recorded == 0
    _same(first, again)
    with pytest.raises(ValueError):
        again.stimuli[0, 0] = 1.0  # shared by the jobs of a process: read-only
    path.write_bytes(b"junk")  # replaced by something else
    _, recorded = datasets.load_or_record_episodes(path, {"world": "w"}, _episode, 2)
    assert recorded == 2 and "recording it again" in caplog.text
    # what another world expects is not answered from the one remembered
    rec, recorded = datasets.load_or_record_episodes(path, {"world": "other"}, _episode, 2)
    assert recorded == 2 and rec.meta["world"] == "other"
