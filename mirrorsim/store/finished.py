"""Which runs are finished: a run folder's ``metrics.json`` says so (``"complete": true``).

The file is written last and atomically (:func:`mirrorsim.store.atomic.write_json`), so a folder
holds a finished run exactly when it holds that file, readable and complete. Read here for every
reader of it: the report (:func:`collect`), a re-run deciding whether a folder's run is done
(:func:`read_complete`), and a Ctrl-C's clean-up and its line (which of a sweep's job folders are
unfinished, how many are done), which must not import the report to count.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from mirrorsim.errors import MirrorsimError

METRICS = "metrics.json"


def read_complete(folder: Path) -> dict[str, Any] | None:
    """The metrics of the finished run in ``folder``, or None: no ``metrics.json``, one that does
    not read (not JSON, not an object) or one of a run that is not complete."""
    try:
        metrics = json.loads((Path(folder) / METRICS).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(metrics, dict) or not metrics.get("complete"):
        return None
    return metrics


def collect(sweep_dir: Path, strict: bool = False) -> list[dict[str, Any]]:
    """Every complete run's metrics under ``sweep_dir``, in a stable order, each with its
    ``run_dir`` (relative to ``sweep_dir``).

    A ``metrics.json`` that does not read as a run's (not JSON, not a JSON object, or complete
    without a world's name) is skipped, as an unfinished job is; with ``strict`` it raises.

    Raises:
        MirrorsimError: (``strict``) naming the first such file.
    """
    rows = []
    for path in sorted(Path(sweep_dir).rglob(METRICS)):
        try:
            metrics = json.loads(path.read_text())
        except (OSError, ValueError) as exc:  # written atomically: a torn file is damage
            if strict:
                why = exc.strerror if isinstance(exc, OSError) else "it is not JSON"
                raise MirrorsimError(f"{path} does not read as a run's metrics: {why}") from None
            continue
        if not isinstance(metrics, dict):
            if strict:
                raise MirrorsimError(
                    f"{path} is not a run's metrics: it holds a JSON {_json_kind(metrics)}, "
                    "not an object"
                )
            continue
        if metrics.get("complete"):
            if not isinstance(metrics.get("world"), str):
                if strict:
                    raise MirrorsimError(f"{path} is not a run's metrics: it names no world")
                continue
            metrics["run_dir"] = str(path.parent.relative_to(sweep_dir))
            rows.append(metrics)
    return rows


def count(sweep_dir: Path) -> int:
    """How many finished runs ``sweep_dir`` holds (0 when it does not exist)."""
    return len(collect(sweep_dir)) if Path(sweep_dir).is_dir() else 0


def _json_kind(value: Any) -> str:
    kinds = {list: "list", str: "string", bool: "boolean", type(None): "null"}
    return kinds.get(type(value), "number")
