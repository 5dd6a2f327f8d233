"""A learnt run's recall, timed per step: what ``bench_humanoid.py`` and ``bench_b21.py`` set
beside their world's bare physics step.

The run is the one ``mirrorsim +world=<world> <overrides>`` makes (the same components, the
recording cached in a temporary folder), learnt once; then its mirror recall (``Run.recall``,
every episode of the world's recall length) is timed, best of ``repeats``.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from mirrorsim.application import execute as app
from mirrorsim.engine.scheduler import Run
from mirrorsim.store import datasets


def learnt_run(overrides: list[str], folder: Path) -> Run:
    """The run ``overrides`` describe, its demonstration recorded into ``folder`` and learnt."""
    from mirrorsim.application.cli import check_overrides, name_inverse_model

    reg = app.registry(*app.plugin_options(overrides))
    cfg = check_overrides(name_inverse_model(list(overrides), reg), reg)
    run = app.build_run(cfg, reg)
    w = run.world.config
    path = datasets.cache_path(
        folder, run.world.name, app.world_hash(cfg.world, type(run.world)), w.record_seed
    )
    expect = {
        "world": run.world.name,
        "config_hash": app.world_hash(cfg.world, type(run.world)),
        "record_seed": int(w.record_seed),
    }
    recording, _ = datasets.load_or_record_episodes(
        path, expect, run.record_episode, int(w.learn.episodes)
    )
    run.learn(recording)
    return run


def recall_step_us(overrides: list[str], repeats: int = 3) -> tuple[float, int, Run]:
    """(best microseconds per recall step, steps per recall, the run) of a learnt run."""
    with tempfile.TemporaryDirectory() as tmp:
        run = learnt_run(overrides, Path(tmp))
    steps = run.lengths.recall_episodes * run.lengths.recall_steps
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        run.recall()
        best = min(best, time.perf_counter() - t0)
    return best / steps * 1e6, steps, run


def same_as_before(world: str) -> bool:
    """Whether a reduced run of ``world`` gives the metrics, traces and network of the code
    before the speed work, bit for bit (``tests/golden_runs.py``); prints the answer."""
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from tests import golden_runs

    expected = golden_runs.json.loads(golden_runs.GOLDEN.read_text())[world]
    with tempfile.TemporaryDirectory() as tmp:
        actual = golden_runs.run_all(Path(tmp), [world])[world]
    diff = golden_runs.differences(expected, actual)
    print(
        f"a reduced {world} run, against the code before the speed work (main 7191932): "
        + ("the same bit for bit" if not diff else f"{len(diff)} DIFFERENCES, e.g. {diff[0]}")
    )
    return not diff
