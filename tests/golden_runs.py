"""Golden results: a reduced humanoid run and a reduced B21 run, so a change that should give the
same numbers (a speed-up, a refactoring) can be checked to.

    python -m tests.golden_runs --write   # (re)make the golden file: only from a trusted state
    python -m tests.golden_runs           # check the current code against it; exit 1 if not

``golden_reduced_runs.json`` holds, per run, ``metrics.json`` without its timings and paths, and
per array of ``recall_trace.npz`` and ``network.npz``: a SHA-256 of a discrete array (integers,
booleans: compared exactly), or a float array's shape, a sample of its values (at most
:data:`SAMPLE`, evenly spaced over the flattened array, the last included) and its sum, compared
to :data:`RTOL`.

Why floats get a tolerance: floating point is not bit for bit across x86-64 CPUs (another CPU's
libm, BLAS kernels and MuJoCo builds round differently in the last bits). Measured between two
machines of the project's kind: the same full fig5_6 equal in every discrete cell and to 4e-11 in
the continuous ones; the reduced humanoid run's wrist distance 1e-13 apart. :data:`RTOL` (1e-7) is
~1000x that. Comparisons within one process (compiled loop against Python loop, one seed twice)
stay bit for bit in their own tests.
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
VOLATILE = {"dataset", "duration_s", "config_hash"}
#: values kept of a float array (evenly spaced, flattened); the tolerance of its comparison
SAMPLE = 128
RTOL, ATOL = 1e-7, 1e-9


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
            out[name] = {k: _summary(z[k]) for k in sorted(z.files)}
    return out


def _summary(array: np.ndarray):
    """A discrete array's digest; a float array's shape, sampled values and sum."""
    if array.dtype.kind != "f":
        return _digest(array)
    flat = array.reshape(-1)
    picks = np.unique(np.linspace(0, flat.size - 1, min(SAMPLE, flat.size)).round().astype(int))
    sample = flat[picks] if flat.size else flat
    return {
        "dtype": array.dtype.str,
        "shape": list(array.shape),
        "values": np.where(np.isnan(sample), None, sample).tolist(),
        "sum": float(np.nansum(array)),
    }


def _close(a, b) -> bool:
    """Two summaries the same: discrete ones (and metrics that are no floats) exactly, floats to
    :data:`RTOL` / :data:`ATOL` (a NaN equals a NaN)."""
    if isinstance(a, dict) and isinstance(b, dict):
        if (a["dtype"], a["shape"]) != (b["dtype"], b["shape"]):
            return False
        x = np.array(a["values"], dtype=float) if a["values"] else np.zeros(0)
        y = np.array(b["values"], dtype=float) if b["values"] else np.zeros(0)
        return (
            x.shape == y.shape
            and _close(a["sum"], b["sum"])
            and bool(np.allclose(x, y, rtol=RTOL, atol=ATOL, equal_nan=True))
        )
    if isinstance(a, float) and isinstance(b, float):
        return bool(np.isclose(a, b, rtol=RTOL, atol=ATOL, equal_nan=True))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b, strict=True))
    return a == b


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
    """One line per metric or array that differs (empty: the same, discrete values exactly and
    floats to :data:`RTOL`). A metric the golden run did not have is an addition (a later
    measure, a new record of the config), not a difference; every array must match both ways."""
    lines = []
    for part in ("metrics", "recall_trace", "network"):
        a, b = expected.get(part, {}), actual.get(part, {})
        keys = set(a) if part == "metrics" else set(a) | set(b)
        for key in sorted(keys):
            if not _close(a.get(key), b.get(key)):
                lines.append(
                    f"{part}/{key}: expected {_short(a.get(key))}, got {_short(b.get(key))}"
                )
    return lines


def _short(value) -> str:
    if isinstance(value, dict):
        return f"{value['dtype']}{tuple(value['shape'])} summing to {value['sum']!r}"
    return repr(value)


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
        print(f"{name}: {'the same' if not diff else f'{len(diff)} differences'}")
        for line in diff[:20]:
            print("  " + line)
        bad += bool(diff)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
