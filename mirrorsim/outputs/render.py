"""Rendering a run: the demonstration's figure, the environment's, and the recall as a video.

With ``render=true`` (the default; the paper's sweeps turn it off) :func:`keeper` gives the run a
:class:`~mirrorsim.outputs.frames.FrameKeeper` before its recall, so the mirror system's recall
keeps a frame every ``world.render_every["recall"]`` steps (the controls' and baselines' recalls
keep none), and :func:`write` then replays the demonstration's first episode (from the record seed:
the same episode the recording holds, cached or not) keeping its frames, and hands everything to the
world's :meth:`~mirrorsim.world.World.render`. A world that cannot draw here (the humanoid without
OpenGL) says so in one warning line and the run goes on without its pictures.

:func:`render_run` renders a finished run folder again from its saved config: it learns from the
same recording with the same seed, recalls keeping frames, checks that the recall is the saved
one step for step, and draws.
"""

from __future__ import annotations

import contextlib
import json
import logging
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf

from mirrorsim.application import assembly
from mirrorsim.engine.scheduler import Observers
from mirrorsim.errors import MirrorsimError
from mirrorsim.outputs import pages
from mirrorsim.outputs.frames import EnoughFrames, FrameKeeper, Rendering
from mirrorsim.store import datasets

log = logging.getLogger(__name__)


def keeper(world: Any) -> FrameKeeper | None:
    """A frame keeper for the mirror system's recall in ``world``, or None (with one line on
    stderr saying why) when the world cannot draw here; None, silently, when it draws nothing."""
    every = dict(world.render_every)
    if not every:
        return None
    problem = world.render_unavailable()
    if problem:
        log.warning("%s rendering skipped: %s", world.name, problem)
        return None
    return FrameKeeper({k: v for k, v in every.items() if k == "recall"})


@contextlib.contextmanager
def _aside(run: Any):
    """Step ``run`` again without telling anyone: no observer hooks, no progress, no timings."""
    saved = run.hooks, run.progress, dict(run.timings), run.frames
    run.hooks, run.progress = Observers(None), None
    try:
        yield
    finally:
        run.hooks, run.progress, run.frames = saved[0], saved[1], saved[3]
        run.timings.clear()
        run.timings.update(saved[2])


#: How many of the demonstration's episodes :func:`demonstration` tries for one that shows the
#: whole task (each costs one episode of physics).
DEMONSTRATION_TRIES = 3


def demonstration(run: Any) -> tuple[list, np.ndarray]:
    """The frames and stimuli of a demonstration episode, stepped again from the record seed (an
    episode is fixed by its seed and index, so it is the recorded one): the first of the first
    :data:`DEMONSTRATION_TRIES` in which the world says the demonstrator did the whole task
    (:meth:`~mirrorsim.world.World.demonstration_complete`), else the first. A world whose
    pictures need only the start of it (``render_record_steps``) gets the first episode's
    start, without its stimuli."""
    world = run.world
    every = world.render_every.get("record")
    none = np.zeros((0, world.stimulus_dim))
    if every is None:
        return [], none
    until = {} if world.render_record_steps is None else {"record": world.render_record_steps}
    first = None
    for episode in range(min(DEMONSTRATION_TRIES, run.lengths.learn_episodes)):
        frames = FrameKeeper({"record": int(every)}, episodes={"record": (episode,)}, until=until)
        with _aside(run):
            run.frames = frames
            try:
                stimuli = run.record_episode(episode).stimuli
            except EnoughFrames:  # the pictures need no more of the episode
                return frames.frames, none
        if world.demonstration_complete():
            return frames.frames, stimuli
        first = first or (frames.frames, stimuli)
    return first


def write(run_dir: Path, run: Any, metrics: dict) -> list[Path]:
    """Draw ``run``'s kept frames (and its demonstration's) into ``run_dir``; return the paths.

    Adds ``render_s`` (the drawing's wall time) to ``metrics``. Nothing is drawn when the run
    kept no frames (no keeper: ``render=false``, or a world that cannot draw here).
    """
    if run.frames is None:
        return []
    t0 = time.perf_counter()
    recall_frames = run.frames.of("recall")
    run.frames = None
    demo_frames, stimuli = demonstration(run)
    world, net = run.world, run.network
    labels = None
    if len(net):
        labels = world.node_labels(run.perception.to_world(net.weights))
    rendering = Rendering(demo_frames, stimuli, recall_frames, run.traces, metrics, labels)
    try:
        paths = list(world.render(Path(run_dir), rendering))
    except Exception as exc:  # the run's results stand without its pictures: say so, go on
        first = (str(exc).strip().splitlines() or [""])[0]
        log.warning(
            "%s rendering failed (%s: %s); the run's results are complete without its pictures",
            world.name,
            type(exc).__name__,
            first,
        )
        return []
    metrics["render_s"] = round(time.perf_counter() - t0, 3)
    log.info("render: %s in %.3f s", ", ".join(p.name for p in paths), metrics["render_s"])
    return paths


def render_run(run_dir: Path | str) -> list[Path]:
    """Render the finished run in ``run_dir`` again, from its saved config; return the paths.

    The run is learnt and recalled again (the same recording, seed and config give the same
    network and recall); the recall's winners are checked against the saved
    ``recall_trace.npz`` before anything is drawn, and the run's ``index.html`` is written again
    to show what was drawn. The recording is read from where the run found it (or its sweep's
    ``datasets/``), or recorded again into a temporary folder when it is gone.

    Raises:
        MirrorsimError: the folder holds no complete run, its config cannot be read, or the
            recall no longer matches the saved one (the code changed since).
    """
    run_dir = Path(run_dir)
    try:
        metrics = json.loads((run_dir / "metrics.json").read_text())
        cfg = OmegaConf.load(run_dir / ".hydra" / "config.yaml")
    except (OSError, ValueError) as exc:
        raise MirrorsimError(f"{run_dir} holds no finished run to render: {exc}") from None
    if not metrics.get("complete"):
        raise MirrorsimError(f"{run_dir} holds no finished run to render (metrics incomplete)")
    paths = cfg.get("plugins", {}).get("paths", []) or []
    reg = assembly.registry(tuple(paths), bool(cfg.get("plugins", {}).get("strict", False)))
    run = assembly.build_run(cfg, reg)
    try:
        frames = keeper(run.world)
        if frames is None:
            return []
        w = run.world.config
        expect = {
            "world": run.world.name,
            "config_hash": assembly.world_hash(cfg.world, type(run.world)),
            "record_seed": int(w.record_seed),
        }
        with tempfile.TemporaryDirectory() as spare:
            path = Path(str(metrics.get("dataset", "")))
            if not path.is_file():  # a relative path from elsewhere: a sweep keeps it beside
                path = run_dir.parent / "datasets" / path.name
            if not path.is_file():
                path = datasets.cache_path(
                    Path(spare), run.world.name, expect["config_hash"], expect["record_seed"]
                )
            recording, _ = datasets.load_or_record_episodes(
                path, expect, run.record_episode, int(w.learn.episodes)
            )
        run.learn(recording)
        run.frames = frames
        run.traces = run.recall()
        _check_same_recall(run_dir, run.traces)
        paths = write(run_dir, run, dict(metrics))
    finally:
        run.world.close()
    if paths:
        pages.run_page(run_dir)  # the run's page shows the pictures it has now
    return paths


def _check_same_recall(run_dir: Path, traces: list[dict]) -> None:
    saved = run_dir / "recall_trace.npz"
    if not saved.is_file():
        return
    with np.load(saved) as data:
        winners = data["winner"] if "winner" in data.files else None
    again = np.stack([t["winner"] for t in traces])
    if winners is not None and (winners.shape != again.shape or (winners != again).any()):
        raise MirrorsimError(
            f"{run_dir}: the recall run again differs from the saved one (the code or the "
            "recording changed since the run); run it again instead of rendering it"
        )
