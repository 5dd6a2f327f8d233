"""Sweep reports: ``summary.csv`` and the paper's sweep figures, from a sweep folder.

Run at the end of every multirun (the Hydra callback :class:`ReportCallback`, configured in
``conf/config.yaml``) and on demand::

    mirrorsim-report runs/sweeps/fig9-1a2b3c4d

A sweep folder holds one sub-folder per job; a job is done when its ``metrics.json`` exists (it is
written last, atomically). The report works on whatever is done and says how many jobs are missing.
Each figure plots a world's measure (its :attr:`~mirrorsim.world.World.sweep_figures`) against
network size: every run as a faint point, and per network-size bin the mean with its 95% interval.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import sys
import threading
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from hydra.experimental.callback import Callback

from mirrorsim import atomic, interrupt
from mirrorsim.controls import PER_RUN
from mirrorsim.errors import MirrorsimError
from mirrorsim.progress import SweepProgress, sweep_jobs
from mirrorsim.world import SweepFigure

FIRST_COLUMNS = ("world", "novelty", "seed", "nodes", "edges")


@dataclass
class Report:
    """What :func:`make_report` found and wrote."""

    rows: list[dict[str, Any]]
    expected: int | None
    written: list[Path]

    @property
    def missing(self) -> int | None:
        return None if self.expected is None else max(self.expected - len(self.rows), 0)

    def describe(self) -> str:
        done = len(self.rows)
        if self.expected is None:
            return f"{done} runs"
        return f"{done} of {self.expected} jobs done" + (
            f", {self.missing} missing" if self.missing else ""
        )


def collect(sweep_dir: Path) -> list[dict[str, Any]]:
    """Every complete run's metrics under ``sweep_dir``, in a stable order."""
    rows = []
    for path in sorted(Path(sweep_dir).rglob("metrics.json")):
        try:
            metrics = json.loads(path.read_text())
        except (OSError, ValueError):
            continue  # not a finished run
        if metrics.get("complete"):
            metrics["run_dir"] = str(path.parent.relative_to(sweep_dir))
            rows.append(metrics)
    return rows


def expected_jobs(sweep_dir: Path) -> int | None:
    """How many jobs the sweep launched, from Hydra's ``multirun.yaml`` (None if unknown)."""
    path = Path(sweep_dir) / "multirun.yaml"
    if not path.is_file():
        return None
    from omegaconf import OmegaConf

    try:
        return sweep_jobs(OmegaConf.load(path))
    except (OSError, ValueError):
        return None


def _scalar(value: Any) -> bool:
    return isinstance(value, int | float | str | bool) or value is None


def summary_csv(rows: Sequence[dict[str, Any]]) -> str:
    """One row per run: novelty, seed, nodes, edges, then every other scalar measure."""
    keys = sorted({k for row in rows for k, v in row.items() if _scalar(v)})
    columns = [k for k in FIRST_COLUMNS if k in keys] + [k for k in keys if k not in FIRST_COLUMNS]
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in sorted(rows, key=lambda r: (r.get("novelty") or 0, r.get("seed") or 0)):
        writer.writerow({k: row.get(k, "") for k in columns})
    return out.getvalue()


def size_bins(nodes: np.ndarray, target: int = 15) -> list[tuple[int, int]]:
    """Bins of network size: one per size when there are few sizes, else ~``target`` equal ones."""
    sizes = np.unique(nodes)
    if len(sizes) <= target:
        return [(int(s), int(s)) for s in sizes]
    width = math.ceil((sizes.max() - sizes.min() + 1) / target)
    edges = range(int(sizes.min()), int(sizes.max()) + 1, width)
    return [(lo, lo + width - 1) for lo in edges if ((nodes >= lo) & (nodes < lo + width)).any()]


def mean_interval(values: np.ndarray) -> tuple[float, float]:
    """Mean and the half-width of its 95% confidence interval (Student's t)."""
    n = len(values)
    mean = float(np.mean(values))
    if n < 2:
        return mean, 0.0
    try:
        from scipy.stats import t

        q = float(t.ppf(0.975, n - 1))
    except ImportError:  # scipy is optional for the engine; the normal quantile is close enough
        q = 1.96
    return mean, q * float(np.std(values, ddof=1)) / math.sqrt(n)


def sweep_figure(path: Path, rows: Sequence[dict[str, Any]], spec: SweepFigure, note: str) -> Path:
    """One measure against network size, with the raw runs, bin means and 95% intervals."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    usable = [r for r in rows if isinstance(r.get(spec.measure), int | float)]
    nodes = np.array([r["nodes"] for r in usable], dtype=int)
    values = np.array([r[spec.measure] for r in usable], dtype=float) * spec.scale
    fig = Figure(figsize=(10, 4.8), layout="constrained")
    ax = fig.subplots()
    rng = np.random.default_rng(0)  # jitter only spreads overlapping raw points, seeded
    ax.scatter(
        nodes + rng.uniform(-0.2, 0.2, len(nodes)),
        values,
        s=10,
        color="C0",
        alpha=0.3,
        lw=0,
        label=f"runs (n={len(values)})",
    )
    bins = size_bins(nodes)
    _binned_curve(ax, bins, nodes, values, "C0", "o-", "mean per network size, 95% interval")
    colour = 1
    for key, label, per_run in figure_references(rows, spec):
        if per_run:  # it depends on the network: a curve against size like the learned one
            sel = [r for r in usable if isinstance(r.get(key), int | float)]
            if sel:
                n = np.array([r["nodes"] for r in sel], dtype=int)
                v = np.array([r[key] for r in sel], dtype=float) * spec.scale
                _binned_curve(ax, size_bins(n), n, v, f"C{colour}", "s--", label)
        else:  # the same for every run of a seed: one value per seed, a level with its interval
            per_seed = {
                (r.get("seed"), r[key]) for r in rows if isinstance(r.get(key), int | float)
            }
            ref = np.array([v for _, v in sorted(per_seed)], dtype=float) * spec.scale
            if len(ref):
                m, h = mean_interval(ref)
                ax.axhline(m, color=f"C{colour}", lw=1.5, label=f"{label} (mean)")
                ax.axhspan(m - h, m + h, color=f"C{colour}", alpha=0.15, lw=0)
        colour += 1
    ax.set_xlabel("network size (nodes)")
    ax.set_ylabel(spec.label)
    if spec.from_zero:  # from zero, or lower where a control goes below it
        ax.set_ylim(bottom=min(0.0, ax.get_ylim()[0]))
    ax.set_title(f"{spec.title}\n{note}" if spec.title else note, fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside right upper")
    ax.grid(alpha=0.3)
    return atomic.save_figure(path, fig, dpi=130)


def _binned_curve(ax, bins, nodes, values, colour, style, label) -> None:
    """Mean and 95% interval of ``values`` per network-size bin."""
    centres, means, halves = [], [], []
    for lo, hi in bins:
        sel = (nodes >= lo) & (nodes <= hi)
        m, h = mean_interval(values[sel])
        centres.append(float(np.mean(nodes[sel])))
        means.append(m)
        halves.append(h)
    if centres:
        centres, means, halves = map(np.asarray, (centres, means, halves))
        ax.fill_between(centres, means - halves, means + halves, color=colour, alpha=0.2, lw=0)
        ax.plot(centres, means, style, color=colour, ms=4, label=label)


#: How the sweep figures name each built-in control.
CONTROL_LABELS = {
    "shuffled": "control: shuffled node-schema coupling",
    "nearest": "control: nearest learnt stimulus (no network)",
    "snapshot": "control: random snapshot targets (no network)",
}


def figure_references(
    rows: Sequence[dict[str, Any]], spec: SweepFigure
) -> list[tuple[str, str, bool]]:
    """What a sweep figure draws beside the learned runs: ``(metrics key, label, per_run)`` for
    the world's references (its baselines), then every control the runs hold for the figure's
    measure, in run order. ``per_run`` controls depend on the network and are drawn against
    network size; the rest are the same for every run of a seed and are drawn as levels."""
    names: list[str] = []
    for row in rows:
        for name in row.get("controls") or ():
            if name not in names and f"{spec.measure}_{name}" in row:
                names.append(name)
    controls = [
        (
            f"{spec.measure}_{n}",
            CONTROL_LABELS.get(n, f"control: constant target '{n}'"),
            n in PER_RUN,
        )
        for n in names
    ]
    return [*((key, label, False) for key, label in spec.references), *controls]


def _world_figures(world: str) -> dict[str, SweepFigure]:
    try:
        from mirrorsim.app import registry

        # the command has said which plug-ins failed already
        return dict(registry(announce=False).get("world", world).factory.sweep_figures)
    except (MirrorsimError, AttributeError):
        return {}


def make_report(sweep_dir: Path, quiet: bool = False) -> Report:
    """Write ``summary.csv`` and the sweep figures into ``sweep_dir``; return what was found."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise MirrorsimError(f"sweep folder {sweep_dir} does not exist")
    rows = collect(sweep_dir)
    report = Report(rows, expected_jobs(sweep_dir), [])
    if not rows:
        if not quiet:
            print(f"mirrorsim-report: {sweep_dir}: no finished runs yet ({report.describe()})")
        return report
    report.written.append(atomic.write_bytes(sweep_dir / "summary.csv", summary_csv(rows).encode()))
    for world in sorted({r["world"] for r in rows}):
        mine = [r for r in rows if r["world"] == world]
        for stem, spec in _world_figures(world).items():
            note = f"{world}: {report.describe()}"
            report.written.append(sweep_figure(sweep_dir / f"{stem}.png", mine, spec, note))
    if not quiet:
        names = ", ".join(p.name for p in report.written)
        print(f"mirrorsim-report: {sweep_dir}: {report.describe()}; wrote {names}")
    return report


def _stop_idle_workers() -> None:
    """Stop the joblib launcher's workers now that every job is done.

    joblib keeps its worker processes for reuse until the interpreter exits, and then waits for
    each to tear down mujoco, numba and the rest (~0.7 s after the report). They are idle here.
    """
    loky = sys.modules.get("joblib.externals.loky.reusable_executor")
    executor = getattr(loky, "_executor", None)
    if executor is not None:
        executor.shutdown(wait=False, kill_workers=True)


def _import_for_report() -> None:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.figure  # noqa: F401
        import scipy.stats  # noqa: F401
    except ImportError:  # pragma: no cover - scipy is optional; the report then says so
        pass


class ReportCallback(Callback):
    """Hydra callback: a progress bar while a multirun runs, the report when it ends (even when it
    ends early: a partial sweep is reported with what is missing)."""

    progress: SweepProgress | None = None

    def __getstate__(self) -> dict:
        # launchers pickle the callbacks along with each job; the progress thread stays home
        return {k: v for k, v in self.__dict__.items() if k != "progress"}

    def on_multirun_start(self, config: Any, **kwargs: Any) -> None:
        # The report's imports (matplotlib, scipy.stats: ~0.6 s) load while the jobs run, in a
        # process that only waits for them: the report at the end then draws at once.
        threading.Thread(target=_import_for_report, daemon=True).start()
        sweep_dir = Path(config.hydra.sweep.dir)
        total = sweep_jobs(config)
        jobs = f"{total} jobs" if total is not None else "jobs"
        done = len(collect(sweep_dir)) if sweep_dir.is_dir() else 0
        resumed = ""
        if done:
            left = f", running {total - done}" if total is not None else ""
            resumed = f": {done} of {jobs} already done{left}"
        print(f"mirrorsim: sweep of {jobs} into {sweep_dir}{resumed}", file=sys.stderr)
        self.progress = SweepProgress(sweep_dir, total)
        interrupt.sweep_started(sweep_dir, total, on_stop=self.progress.close)

    def on_multirun_end(self, config: Any, **kwargs: Any) -> None:
        if self.progress is not None:
            self.progress.close()
            self.progress = None
        _stop_idle_workers()
        try:
            make_report(Path(config.hydra.sweep.dir))
        except MirrorsimError as exc:
            print(f"mirrorsim-report: error: {exc}", file=sys.stderr)
        # a Ctrl-C during the report still counts the jobs (all done: the same command
        # writes the report)
        interrupt.sweep_ended()


def main(argv: Iterable[str] | None = None) -> int:
    """Entry point of ``mirrorsim-report SWEEP_DIR [SWEEP_DIR ...]``."""
    parser = argparse.ArgumentParser(
        prog="mirrorsim-report", description="Summarise sweep folders: summary.csv and figures."
    )
    parser.add_argument("sweep_dirs", nargs="+", type=Path, help="sweep folder(s)")
    args = parser.parse_args(list(argv) if argv is not None else None)
    try:
        for folder in args.sweep_dirs:
            make_report(folder)
    except MirrorsimError as exc:
        print(f"mirrorsim-report: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
