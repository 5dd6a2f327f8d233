"""The measured effect of each switchable deviation from the paper: a reduced paper sweep with the
deviation off (the paper's model, the default) and on, side by side.

    python benchmarks/deviations.py                  # every deviation, 5 seeds each
    python benchmarks/deviations.py --only reach     # one of them
    python benchmarks/deviations.py --seeds 3

Each sweep is an ordinary ``mirrorsim -m +experiment=...`` command (printed), so its folder,
``summary.csv`` and figures stay for a closer look; a second call reuses the finished jobs.
The table gives, per network-size bin, the headline measure's mean with the deviation off and on.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from paper_findings import load  # beside this script


@dataclass(frozen=True)
class Deviation:
    name: str
    what: str
    experiment: str
    novelty: str  # the thresholds of the reduced sweep (the same for off and on)
    on: tuple[str, ...]
    off: tuple[str, ...] = ()
    #: a different set of thresholds for the "on" sweep, where it changes the network sizes
    novelty_on: str | None = None


#: ~6-58 nodes under the default per-quantity scaling (issue 20; was 0.2-0.52 per dimension)
HUMANOID = "0.4,0.58,0.68,0.74,0.78,0.815"
B21 = "0.05,0.1,0.2,0.3,0.4,0.5"
DEVIATIONS = [
    Deviation(
        "reach",
        "humanoid: inverse kinematics steers the free wrist onto the imitator's own glass "
        "(inverse_model=humanoid_reach)",
        "fig5_6",
        HUMANOID,
        on=("inverse_model=humanoid_reach",),
    ),
    Deviation(
        "tanh",
        "humanoid: velocities perceived as tanh(v / scale), a direction-of-motion percept "
        "(world.velocity_encoding=tanh)",
        "fig5_6",
        HUMANOID,
        on=("world.velocity_encoding=tanh",),
        novelty_on="0.11,0.15,0.2,0.25,0.28,0.3",  # chosen under per-dimension scaling
    ),
    Deviation(
        "grip",
        "humanoid: at attach the glass snaps into one fixed grip in the hand (world.grip=hand); "
        "the default welds it where it is",
        "fig5_6",
        HUMANOID,
        on=("world.grip=hand",),
    ),
    Deviation(
        "noise-free",
        "b21: no perception noise at replay (perception=minmax_clean): the paper's B21 runs all "
        "learnt from one dataset, their repetitions' difference unstated; ours add fresh noise",
        "fig9",
        B21,
        on=("perception=minmax_clean",),
    ),
]


def sweep(dev: Deviation, seeds: int, on: bool) -> Path:
    from mirrorsim.application.execute import sweep_name

    novelty = (dev.novelty_on or dev.novelty) if on else dev.novelty
    overrides = [
        f"+experiment={dev.experiment}",
        f"attention.novelty={novelty}",
        f"seed=range(0,{seeds})",
        *(dev.on if on else dev.off),
    ]
    print("$ mirrorsim -m " + " ".join(overrides), flush=True)
    subprocess.run(["mirrorsim", "-m", *overrides], check=True, stdout=subprocess.DEVNULL)
    return Path("runs") / "sweeps" / sweep_name(overrides)


def rows(folder: Path) -> list[dict]:
    return load(folder, seeds=10**9)  # every run of the reduced sweep


HEADLINE = {"fig5_6": ("scaled_score", "wrist_distance"), "fig9": ("energy",)}
BINS = ((1, 9), (10, 19), (20, 29), (30, 44), (45, 1000))


def _fmt(v: float) -> str:
    return f"{v:.0f}" if abs(v) >= 100 else f"{v:.3f}"


def table(dev: Deviation, off: list[dict], on: list[dict]) -> None:
    print(f"\n{dev.name}: {dev.what}")
    measures = HEADLINE[dev.experiment]
    head = " | ".join(f"{m} off / on" for m in measures)
    print(f"| nodes | runs off / on | {head} |")
    for lo, hi in BINS:
        a = [r for r in off if lo <= r["nodes"] <= hi]
        b = [r for r in on if lo <= r["nodes"] <= hi]
        if not a and not b:
            continue
        cells = []
        for m in measures:
            va = np.mean([r[m] for r in a]) if a else float("nan")
            vb = np.mean([r[m] for r in b]) if b else float("nan")
            cells.append(f"{_fmt(va)} / {_fmt(vb)}")
        label = f"{lo}-{hi}" if hi < 1000 else f"{lo}+"
        print(f"| {label} | {len(a)} / {len(b)} | " + " | ".join(cells) + " |")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", action="append", choices=[d.name for d in DEVIATIONS])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args(argv)
    for dev in DEVIATIONS:
        if args.only and dev.name not in args.only:
            continue
        off, on = rows(sweep(dev, args.seeds, False)), rows(sweep(dev, args.seeds, True))
        table(dev, off, on)
    return 0


if __name__ == "__main__":
    sys.exit(main())
