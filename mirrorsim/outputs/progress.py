"""Progress lines: one per run, one per sweep, each with an ETA; silent when not on a terminal.

tqdm does the drawing (``disable=None`` turns a bar off when its stream is not a TTY), so logs and
CI output get no bars at all. A sweep's bar counts finished jobs by watching the sweep folder for
``metrics.json`` files, which works the same whatever the launcher (in-process, joblib workers,
submitit jobs), as long as the sweep folder is shared, which every launcher needs anyway.
"""

from __future__ import annotations

import sys
import threading
from pathlib import Path
from typing import Any

from tqdm import tqdm

from mirrorsim.application import hydra_internals


def on_terminal() -> bool:
    return sys.stderr.isatty()


class RunProgress:
    """A single run's bar over all its steps (record, learn, recall, baselines)."""

    def __init__(self, label: str, enabled: bool | None = None) -> None:
        self.label = label
        self.enabled = on_terminal() if enabled is None else enabled
        self.bar: tqdm | None = None

    def start(self, total: int) -> None:
        if self.enabled:
            self.bar = tqdm(
                total=total,
                desc=self.label,
                unit="step",
                unit_scale=True,
                leave=False,
                dynamic_ncols=True,
                file=sys.stderr,
            )

    def advance(self, steps: int, phase: str) -> None:
        if self.bar is not None:
            self.bar.set_postfix_str(phase, refresh=False)
            self.bar.update(steps)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


class SweepProgress:
    """A sweep's bar over its jobs, fed by a thread counting finished runs in the sweep folder."""

    def __init__(self, sweep_dir: Path, total: int | None, interval: float = 1.0) -> None:
        self.sweep_dir = Path(sweep_dir)
        self.interval = interval
        self._stop = threading.Event()
        self._bar = tqdm(
            total=total,
            desc="sweep",
            unit="job",
            dynamic_ncols=True,
            file=sys.stderr,
            disable=None,  # None: off when stderr is not a terminal
        )
        self._done = self._count()
        self._bar.update(self._done)
        self._thread = threading.Thread(target=self._watch, name="mirrorsim-sweep", daemon=True)
        self._thread.start()

    def _count(self) -> int:
        return (
            sum(1 for _ in self.sweep_dir.rglob("metrics.json")) if self.sweep_dir.is_dir() else 0
        )

    def _refresh(self) -> None:
        done = self._count()
        if done > self._done:
            self._bar.update(done - self._done)
            self._done = done

    def _watch(self) -> None:
        while not self._stop.wait(self.interval):
            self._refresh()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5)
        self._refresh()
        self._bar.close()


def sweep_jobs(config: Any) -> int | None:
    """The number of jobs a multirun config will launch (None if its sweeper is unusual)."""
    try:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        params = [f"{k}={v}" for k, v in (config.hydra.sweeper.get("params") or {}).items()]
        overrides = OverridesParser.create().parse_overrides(
            [*params, *config.hydra.overrides.task]
        )
        return hydra_internals.basic_sweep_jobs(overrides)
    except Exception:  # the count is a nicety, never a reason to fail a sweep
        return None
