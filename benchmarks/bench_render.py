"""Benchmark rendering: what drawing a run's pictures adds to one run of each world.

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_render.py [--repeats 2]

For the README's one run of each world (``+world=humanoid attention.novelty=0.5``,
``+world=b21 attention.novelty=0.3``, the paper's lengths, the recording cached as for every run
after the first), prints the run's duration with ``render=false``, the same run's with
``render=true``, the rendering's own time (``render_s``: the demonstration stepped again, Fig 2 or
Fig 7, ``recall.mp4``) and its cost as a ratio of the run without it (the target: at most 1.0).
Best of ``--repeats``. Sets ``MUJOCO_GL=egl`` unless it is set (the humanoid needs OpenGL).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mirrorsim  # noqa: E402

RUNS = {
    "humanoid": ["+world=humanoid", "attention.novelty=0.5"],
    "b21": ["+world=b21", "attention.novelty=0.3"],
}


def timed(overrides: list[str], folder: Path, name: str) -> dict:
    return mirrorsim.run(overrides, run_dir=folder / name).metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    print(f"MUJOCO_GL={os.environ['MUJOCO_GL']}, best of {args.repeats}")
    print(f"{'world':9} {'run (s)':>8} {'with render (s)':>16} {'render_s':>9} {'ratio':>6}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for world, base in RUNS.items():
            overrides = [*base, f"datasets_dir={folder / 'datasets'}"]
            timed([*overrides, "render=false"], folder, f"{world}-warm")  # record, compile
            plain, drawn, render = [], [], []
            for k in range(args.repeats):
                plain.append(timed([*overrides, "render=false"], folder, f"{world}-p{k}"))
                m = timed(overrides, folder, f"{world}-r{k}")
                drawn.append(m["duration_s"])
                render.append(m.get("render_s", float("nan")))
            run = min(m["duration_s"] for m in plain)
            cost = min(render)
            print(
                f"{world:9} {run:8.2f} {min(drawn):16.2f} {cost:9.2f} {cost / run:6.2f}"
                f"   (with render - without: {min(drawn) - run:+.2f} s)"
            )


if __name__ == "__main__":
    main()
