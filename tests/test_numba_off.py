"""``NUMBA_DISABLE_JIT=1``, numba's own debugging switch: every compiled function then runs as
Python, the compiled recall loops (whose native calls cannot) give way to the Python loop, and a
run gives the same numbers as with the JIT on."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

from tests.conftest import script

SMALL = {
    "b21": ["+world=b21", "world.learn.steps=2000", "world.recall.steps=500"],
    "humanoid": [
        "+world=humanoid",
        "attention.novelty=0.8",
        "world.learn.episodes=2",
        "world.learn.steps=1000",
        "world.recall.episodes=1",
        "world.recall.steps=500",
    ],
}


def _metrics(tmp_path, world: str, jit: bool) -> dict:
    env = {**os.environ, "MUJOCO_GL": "disable"}
    env.pop("NUMBA_DISABLE_JIT", None)
    if not jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    tag = "jit" if jit else "python"
    folder = tmp_path / tag
    ran = subprocess.run(
        [script("mirrorsim"), *SMALL[world], "figures=false", "render=false",
         f"hydra.run.dir={folder}", f"datasets_dir={tmp_path / f'datasets-{tag}'}"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert ran.returncode == 0, ran.stderr
    metrics = json.loads((folder / "metrics.json").read_text())
    # (the config differs in datasets_dir: its hash is no result)
    volatile = ("dataset", "config_hash")
    return {k: v for k, v in metrics.items() if not k.endswith("_s") and k not in volatile}


@pytest.mark.parametrize(
    "world",
    [pytest.param("b21", marks=pytest.mark.slow), "humanoid"],  # b21: ~15 s more
)
def test_a_run_with_numbas_jit_off_gives_the_same_numbers(tmp_path, world):
    assert _metrics(tmp_path, world, jit=False) == _metrics(tmp_path, world, jit=True)
