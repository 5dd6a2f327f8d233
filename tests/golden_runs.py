"""Golden results: a reduced humanoid run and a reduced B21 run as the code before the speed work
(main at 7191932) made them, so every speed-up can be checked to give the same numbers bit for bit.

    python -m tests.golden_runs --write   # (re)make the golden file: only from a trusted state
    python -m tests.golden_runs           # check the current code against it; exit 1 if not

``golden_reduced_runs.json`` holds, per run, ``metrics.json`` without its timings and paths, and a
SHA-256 of every array (dtype, shape and bytes) of ``recall_trace.npz`` and ``network.npz``.
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).with_name("golden_reduced_runs.json")

#: The reduced runs: every control, two recall episodes; traces of the controls kept.
RUNS = {
    "humanoid": [
        "+world=humanoid",
        "attention.novelty=0.5",
        "seed=3",
        "world.learn.episodes=3",
        "world.recall.episodes=2",
        "world.recall.steps=1500",
        "figures=false",
        "render=false",  # drawing changes no number (tests/test_render.py); it costs time
        # the paper's outputs as they were: the mirror activation only adds its own measures and
        # trace keys (tests/test_mirror_activation.py checks that the rest stays bit for bit)
        "mirror_activation=false",
    ],
    "b21": [
        "+world=b21",
        "attention.novelty=0.3",
        "seed=2",
        "world.recall.episodes=2",
        "world.recall.steps=1500",
        "figures=false",
        "render=false",  # drawing changes no number (tests/test_render.py); it costs time
    ],
}
#: metrics that are timings or paths: not results
VOLATILE = {"dataset", "duration_s"}


def _digest(array: np.ndarray) -> str:
    a = np.ascontiguousarray(array)
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(a.tobytes())
    return h.hexdigest()[:24]


def fingerprint(run_dir: Path) -> dict:
    """What a run gave: its metrics (no timings, no paths) and a digest of each saved array."""
    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    out = {
        "metrics": {
            k: v for k, v in sorted(metrics.items()) if k not in VOLATILE and not k.endswith("_s")
        }
    }
    for name in ("recall_trace", "network"):
        with np.load(run_dir / f"{name}.npz") as z:
            out[name] = {k: _digest(z[k]) for k in sorted(z.files)}
    return out


def run_all(folder: Path, names=None) -> dict:
    """Run the reduced runs into ``folder`` (own recordings); their fingerprints by name."""
    import mirrorsim

    prints = {}
    for name in names or RUNS:
        result = mirrorsim.run(
            [*RUNS[name], f"datasets_dir={folder / 'datasets'}"], run_dir=folder / name
        )
        prints[name] = fingerprint(result.run_dir)
    return prints


def differences(expected: dict, actual: dict) -> list[str]:
    """One line per metric or array that differs (empty: bit for bit the same). A metric the
    golden run did not have is an addition (a later measure, a new record of the config), not a
    difference; every array must match both ways."""
    lines = []
    for part in ("metrics", "recall_trace", "network"):
        a, b = expected.get(part, {}), actual.get(part, {})
        keys = set(a) if part == "metrics" else set(a) | set(b)
        for key in sorted(keys):
            if a.get(key) != b.get(key):
                lines.append(f"{part}/{key}: expected {a.get(key)!r}, got {b.get(key)!r}")
    return lines


def main(argv: list[str]) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        prints = run_all(Path(tmp))
    if "--write" in argv:
        GOLDEN.write_text(json.dumps(prints, indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
        return 0
    golden = json.loads(GOLDEN.read_text())
    bad = 0
    for name, expected in golden.items():
        diff = differences(expected, prints[name])
        print(f"{name}: {'bit for bit the same' if not diff else f'{len(diff)} differences'}")
        for line in diff[:20]:
            print("  " + line)
        bad += bool(diff)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
