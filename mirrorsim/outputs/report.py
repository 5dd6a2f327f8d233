"""Sweep reports: ``summary.csv`` and the paper's sweep figures, from a sweep folder.

Run at the end of every multirun (the Hydra callback :class:`ReportCallback`, configured in
``conf/config.yaml``) and on demand::

    mirrorsim-report runs/sweeps/fig9-1a2b3c4d

A sweep folder holds one sub-folder per job; a job is done when its ``metrics.json`` exists (it is
written last, atomically). The report works on whatever is done and says how many jobs are missing.
A single run's folder (its own ``metrics.json`` or ``.hydra/`` at the top, no ``multirun.yaml``) is
refused in one line, never given sweep files; a folder that merely holds runs (``runs/b21``) is
summarised as a sweep. A ``metrics.json`` that does not read as a run's (not JSON, not an object,
no world) is named in one line and nothing is written.
Each figure plots a world's measure (its :attr:`~mirrorsim.world.World.sweep_figures`) against
network size: every run as a point, and per bin of network sizes (each bin holding at least two
runs, its edges in the caption) the mean with its 95% interval. The world's pair figure (the
paper's Fig 4 a and b) sets the sweep's best run beside a poor one (:func:`pick_pair`), and the
folder gets a page (``index.html``, :mod:`mirrorsim.outputs.pages`) linking every run's own page.
"""

from __future__ import annotations

import argparse
import csv
import io
import logging
import math
import sys
import threading
from collections.abc import Iterable, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from hydra.experimental.callback import Callback

from mirrorsim.application import interrupt
from mirrorsim.application.assembly import registry
from mirrorsim.cloning import NAMES as CLONING_NAMES
from mirrorsim.controls import PER_RUN
from mirrorsim.errors import MirrorsimError, quiet_on_closed_pipe
from mirrorsim.outputs import pages
from mirrorsim.outputs.progress import SweepProgress, sweep_jobs
from mirrorsim.outputs.render import log as render_log
from mirrorsim.outputs.render import render_run
from mirrorsim.plugins import to_config_object
from mirrorsim.store import atomic
from mirrorsim.store.finished import collect
from mirrorsim.world import PairRun, SweepFigure

FIRST_COLUMNS = ("world", "novelty", "seed", "nodes", "edges")


@dataclass
class Report:
    """What :func:`make_report` found and wrote."""

    rows: list[dict[str, Any]]
    expected: int | None
    written: list[Path]
    #: per world, the (best, poor) rows :func:`pick_pair` picked (their ``run_dir`` is relative
    #: to the sweep folder); with rendering on, they get their pictures and video
    pairs: dict[str, tuple[dict[str, Any], dict[str, Any]]] = field(default_factory=dict)
    #: the files drawn into the picked runs' folders (each run's pictures and recall video)
    rendered: list[Path] = field(default_factory=list)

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


def _protocol(rows: list[dict[str, Any]]) -> str:
    """What of the recall protocol differs from the paper's in ``rows``, for a figure's subtitle:
    ``", solo recall, sequence schema"`` (every run alike), ``""`` for the paper's own."""
    parts = []
    modes = {r.get("recall_mode", "watch") for r in rows}
    if modes != {"watch"}:
        parts.append("solo recall" if modes == {"solo"} else "watch and solo recalls")
    schemas = {r.get("schema", "single_target") for r in rows}
    if schemas != {"single_target"}:
        parts.append(f"{'/'.join(sorted(schemas))} schema")
    return "".join(f", {p}" for p in parts)


def is_run_folder(folder: Path) -> bool:
    """Whether ``folder`` is one run's own folder (``mirrorsim ... hydra.run.dir=folder``): its
    ``metrics.json`` or Hydra's ``.hydra/`` at the top, and no ``multirun.yaml`` (a sweep's)."""
    folder = Path(folder)
    if (folder / "multirun.yaml").is_file():
        return False
    return (folder / "metrics.json").exists() or (folder / ".hydra").is_dir()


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


def summary_columns(rows: Sequence[dict[str, Any]], run_dir: bool = False) -> list[str]:
    """The summary's columns: world, novelty, seed, nodes, edges, then every other scalar measure
    (sorted by name), ``run_dir`` (the job's folder in the sweep) among them when asked for."""
    keys = sorted(
        {k for row in rows for k, v in row.items() if _scalar(v) and (run_dir or k != "run_dir")}
    )
    return [k for k in FIRST_COLUMNS if k in keys] + [k for k in keys if k not in FIRST_COLUMNS]


def summary_order(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The runs in the summary's order: by novelty, then seed."""
    return sorted(rows, key=lambda r: (r.get("novelty") or 0, r.get("seed") or 0))


def summary_csv(rows: Sequence[dict[str, Any]]) -> str:
    """One row per run: novelty, seed, nodes, edges, then every other scalar measure and the
    job's folder (``run_dir``)."""
    columns = summary_columns(rows, run_dir=True)
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in summary_order(rows):
        writer.writerow({k: row.get(k, "") for k in columns})
    return out.getvalue()


def size_bins(nodes: np.ndarray, min_runs: int = 2, target: int = 15) -> list[tuple[int, int]]:
    """Bins of network size, ``(lo, hi)`` inclusive, each holding at least ``min_runs`` runs.

    It starts from one bin per size when there are at most ``target`` sizes, else ~``target``
    equal-width ones, and merges each bin with too few runs into its nearer neighbour (by the gap
    in nodes; the smaller one on a tie) until every bin has ``min_runs`` (or one bin is left): a
    single run never passes for a mean, and a small sweep does not zigzag from size to size.
    """
    nodes = np.asarray(nodes, dtype=int)
    if not len(nodes):
        return []
    sizes = np.unique(nodes)
    if len(sizes) <= target:
        bins = [[int(s), int(s)] for s in sizes]
    else:
        width = math.ceil((sizes.max() - sizes.min() + 1) / target)
        starts = range(int(sizes.min()), int(sizes.max()) + 1, width)
        bins = [[lo, lo + width - 1] for lo in starts]
    counts = [int(((nodes >= lo) & (nodes <= hi)).sum()) for lo, hi in bins]
    bins = [b for b, n in zip(bins, counts, strict=True) if n]
    counts = [n for n in counts if n]
    while len(bins) > 1:
        short = [k for k, n in enumerate(counts) if n < min_runs]
        if not short:
            break
        k = short[0]
        left = bins[k][0] - bins[k - 1][1] if k > 0 else math.inf
        right = bins[k + 1][0] - bins[k][1] if k + 1 < len(bins) else math.inf
        if left == right:  # equally near: into the neighbour with fewer runs
            left, right = counts[k - 1], counts[k + 1]
        j = k - 1 if left <= right else k + 1
        a, b = sorted((k, j))
        bins[a : b + 1] = [[bins[a][0], bins[b][1]]]
        counts[a : b + 1] = [counts[a] + counts[b]]
    return [(lo, hi) for lo, hi in bins]


def bin_caption(bins: Sequence[tuple[int, int]], nodes: np.ndarray, min_runs: int = 2) -> str:
    """The bins in words, for a figure's caption: ``"8-9 (2 runs), 45 (3), 47-60 (12)"``."""
    nodes = np.asarray(nodes, dtype=int)
    parts = []
    for k, (lo, hi) in enumerate(bins):
        n = int(((nodes >= lo) & (nodes <= hi)).sum())
        span = f"{lo}" if lo == hi else f"{lo}\u2013{hi}"
        # a no-break space: a wrapped caption keeps each bin's count beside its edges
        parts.append(
            f"{span}\u00a0({n} run{'s' if n != 1 else ''})" if k == 0 else f"{span}\u00a0({n})"
        )
    few = f" (there are fewer than {min_runs} runs)" if len(nodes) < min_runs else ""
    return f"bins of network size (nodes), each of at least {min_runs} runs{few}: " + ", ".join(
        parts
    )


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
    """One measure against network size: every run, the mean and 95% interval per bin of network
    sizes (shaded alternately, the bins' edges in the caption), the controls beside it."""
    import textwrap

    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    usable = [r for r in rows if isinstance(r.get(spec.measure), int | float)]
    nodes = np.array([r["nodes"] for r in usable], dtype=int)
    values = np.array([r[spec.measure] for r in usable], dtype=float) * spec.scale
    bins = size_bins(nodes)
    fig = Figure(figsize=(10, 5.4), layout="constrained")
    ax = fig.subplots()
    for k, (lo, hi) in enumerate(bins):
        if k % 2 == 0:  # every other bin shaded: where each bin begins and ends
            ax.axvspan(lo - 0.5, hi + 0.5, color="0.5", alpha=0.12, lw=0, zorder=0)
    rng = np.random.default_rng(0)  # jitter only spreads overlapping raw points, seeded
    ax.scatter(
        nodes + rng.uniform(-0.2, 0.2, len(nodes)),
        values,
        s=16,
        color="C0",
        alpha=0.6,
        lw=0,
        zorder=4,
        label=f"runs (n={len(values)})",
    )
    seen = [values]  # what the y axis must show: the runs, the means, the levels (not the bands)
    seen.append(  # on top of everything: a control at the same level must not hide it
        _binned_curve(
            ax, bins, nodes, values, "C0", "o-", "mean per bin of network size, 95% interval", 6
        )
    )
    colour = 1
    for key, label, per_run in figure_references(rows, spec):
        if per_run:  # it depends on the network: a curve against size like the learned one
            sel = [r for r in usable if isinstance(r.get(key), int | float)]
            if sel:
                n = np.array([r["nodes"] for r in sel], dtype=int)
                v = np.array([r[key] for r in sel], dtype=float) * spec.scale
                seen.append(
                    _binned_curve(ax, bins, n, v, f"C{colour}", "s--", f"{label} (per bin)")
                )
        else:  # the same for every run of a seed: one value per seed, a level with its interval
            per_seed = {
                (r.get("seed"), r[key]) for r in rows if isinstance(r.get(key), int | float)
            }
            ref = np.array([v for _, v in sorted(per_seed)], dtype=float) * spec.scale
            if len(ref):
                m, h = mean_interval(ref)
                ax.axhline(
                    m, color=f"C{colour}", lw=1.5, label=f"{label} (mean over seeds)", zorder=2
                )
                ax.axhspan(m - h, m + h, color=f"C{colour}", alpha=0.08, lw=0, zorder=1)
                seen.append(np.array([m]))
        colour += 1
    ax.set_xlabel("network size (nodes)")
    ax.set_ylabel(spec.label)
    # A 95% interval of two runs is wide (t = 12.7): the axis spans what was measured and the
    # means, and an interval reaching beyond it is cut at the frame.
    shown = np.concatenate([np.ravel(a) for a in seen])
    shown = shown[np.isfinite(shown)]
    if len(shown):
        lo, hi = float(shown.min()), float(shown.max())
        if spec.from_zero:  # from zero, or lower where a control goes below it
            lo = min(0.0, lo)
        pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 0.1
        # padded below too: a level at zero (a control that earns nothing) stays visible
        ax.set_ylim(lo - pad, hi + pad)
    ax.set_title(f"{spec.title}\n{note}" if spec.title else note, fontsize=10)
    fig.legend(*ax.get_legend_handles_labels(), fontsize=8, loc="outside right upper")
    ax.grid(alpha=0.3)
    caption = (
        f"Points: each run. Solid line and band: the mean of the runs in each bin with its 95% "
        f"interval (Student's t; grey shading marks every other bin); {bin_caption(bins, nodes)}. "
        "Dashed lines with squares: the controls that depend on the network, binned alike; "
        "horizontal lines: those that depend only on the seed, the mean over seeds with its 95% "
        "interval. The axis spans the runs and the means; an interval reaching beyond it is cut."
    )
    fig.supxlabel(textwrap.fill(caption, 150), fontsize=8, x=0.01, ha="left")
    return atomic.save_figure(path, fig, dpi=130)


def _binned_curve(ax, bins, nodes, values, colour, style, label, zorder=3) -> np.ndarray:
    """Mean and 95% interval of ``values`` per network-size bin (empty bins left out), drawn at
    ``zorder``; returns the means."""
    centres, means, halves = [], [], []
    for lo, hi in bins:
        sel = (nodes >= lo) & (nodes <= hi)
        if not sel.any():
            continue
        m, h = mean_interval(values[sel])
        centres.append(float(np.mean(nodes[sel])))
        means.append(m)
        halves.append(h)
    if centres:
        centres, means, halves = map(np.asarray, (centres, means, halves))
        ax.fill_between(
            centres, means - halves, means + halves, color=colour, alpha=0.18, lw=0, zorder=1
        )
        ax.plot(centres, means, style, color=colour, ms=4, label=label, zorder=zorder)
    return np.asarray(means, dtype=float)


#: How the sweep figures name each built-in control.
CONTROL_LABELS = {
    "shuffled": "control: shuffled node-schema coupling",
    "nearest": "control: nearest learnt stimulus (no network)",
    "snapshot": "control: random snapshot targets (no network)",
}


#: How the sweep figures name the behaviour-cloning baselines (:mod:`mirrorsim.cloning`).
BASELINE_LABELS = {
    "bc_knn": "baseline: behaviour cloning, k nearest neighbours",
    "bc_mlp": "baseline: behaviour cloning, perceptron",
}


def figure_references(
    rows: Sequence[dict[str, Any]], spec: SweepFigure
) -> list[tuple[str, str, bool]]:
    """What a sweep figure draws beside the learned runs: ``(metrics key, label, per_run)`` for
    the world's references (its baselines), the behaviour-cloning baselines the runs hold, then
    every control the runs hold for the figure's measure, in run order. ``per_run`` controls
    depend on the network and are drawn against network size; the rest are the same for every
    run of a seed and are drawn as levels."""
    cloned: list[tuple[str, str, bool]] = []
    for name in CLONING_NAMES:
        key = f"{spec.measure}_{name}"
        if any(key in row for row in rows) and key not in dict(spec.references):
            cloned.append((key, BASELINE_LABELS[name], False))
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
    chance = f"{spec.measure}_chance"  # a measure's chance level, where the runs hold one
    if any(chance in row for row in rows):
        controls.append((chance, "chance: independent sequences, the same node frequencies", True))
    return [*((key, label, False) for key, label in spec.references), *cloned, *controls]


def _world_class(world: str) -> Any:
    try:
        # the command has said which plug-ins failed already
        return registry(announce=False).get("world", world).factory
    except MirrorsimError:
        return None


def _world_figures(world: str) -> dict[str, SweepFigure]:
    return dict(getattr(_world_class(world), "sweep_figures", None) or {})


def pick_pair(
    rows: Sequence[dict[str, Any]], ranking: Sequence[tuple[str, bool]] | None = None
) -> tuple[dict[str, Any], dict[str, Any]] | None:
    """The sweep's best run and a poor one, for the pair figure (the paper's Fig 4 a and b).

    Args:
        rows: the runs' metrics (as :func:`collect` gives them), of one world.
        ranking: ``(metrics key, higher is better)`` pairs, the first deciding, the next breaking
            its ties (the run folder's name breaks the last ties); None: the world's own
            :attr:`~mirrorsim.world.World.pair_ranking` (humanoid: scaled score, then wrist
            distance).

    Returns:
        ``(best, poor)``: the first and the last run in that order, among the runs that hold
        every key as a finite number; None when fewer than two do, or the world ranks nothing.
    """
    if ranking is None:
        worlds = {r.get("world") for r in rows}
        if len(worlds) != 1:
            return None
        ranking = getattr(_world_class(str(worlds.pop())), "pair_ranking", ())
    if not ranking:
        return None

    def finite(value: Any) -> bool:
        return (
            isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        )

    usable = [r for r in rows if all(finite(r.get(key)) for key, _ in ranking)]
    if len(usable) < 2:
        return None
    ordered = sorted(
        usable,
        key=lambda r: (
            *(-r[key] if higher else r[key] for key, higher in ranking),
            str(r.get("run_dir", "")),
        ),
    )
    return ordered[0], ordered[-1]


def load_traces(run_dir: Path) -> list[dict[str, np.ndarray]]:
    """A run's recall traces from its ``recall_trace.npz``: one dict per recall episode (the
    learned recall's; the controls' ``<name>/`` arrays are left out). Empty when there is none."""
    path = Path(run_dir) / "recall_trace.npz"
    try:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files if "/" not in k}
    except (OSError, ValueError):
        return []
    episodes = min((len(a) for a in arrays.values()), default=0)
    return [{k: a[e] for k, a in arrays.items()} for e in range(episodes)]


def run_world_config(run_dir: Path, world: str) -> Any:
    """The world's config of a run, from its ``.hydra/config.yaml`` (the registered dataclass;
    its defaults when the file is missing or unreadable)."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException
    from yaml import YAMLError

    reg = registry(announce=False).get("world", world)  # said by the command already
    try:
        node = OmegaConf.load(Path(run_dir) / ".hydra" / "config.yaml").get("world")
        if node is not None:
            return to_config_object("world", reg.config, node)
    except (OSError, ValueError, YAMLError, OmegaConfBaseException, MirrorsimError):
        pass  # the defaults draw as well
    return reg.config(name=world)


def pair_figure(sweep_dir: Path, world: str, pair: Sequence[dict[str, Any]]) -> Path | None:
    """Draw the world's pair figure of two picked runs into the sweep folder (None: the world
    draws none, or a run's recall trace is missing)."""
    cls = _world_class(world)
    if cls is None:
        return None
    runs = []
    for role, row in zip(("best", "poor"), pair, strict=True):
        folder = Path(sweep_dir) / row["run_dir"]
        traces = load_traces(folder)
        if not traces:
            return None
        metrics = {k: v for k, v in row.items() if k != "run_dir"}
        runs.append(PairRun(role, metrics, traces, run_world_config(folder, world)))
    name = dict(cls.figure_names).get("pair", "pair")
    return cls.pair_figure(Path(sweep_dir) / f"{name}.png", runs)


def _page_columns(rows: Sequence[dict[str, Any]]) -> list[str]:
    """The summary's columns for the sweep's page: the measures its figures plot come right after
    the first five, where a reader looks first."""
    columns = summary_columns(rows)
    plotted = [
        spec.measure
        for world in sorted({r["world"] for r in rows})
        for spec in _world_figures(world).values()
    ]
    first = [c for c in columns if c in FIRST_COLUMNS]
    lead = [c for c in dict.fromkeys(plotted) if c in columns and c not in first]
    return first + lead + [c for c in columns if c not in first and c not in lead]


def make_report(sweep_dir: Path, quiet: bool = False, render: bool = True) -> Report:
    """Write ``summary.csv``, the sweep figures, the pair figure and the pages (the sweep's and
    every run's ``index.html``) into ``sweep_dir``; return what was found.

    Raises:
        MirrorsimError: ``sweep_dir`` is missing or is a single run's folder
            (:func:`is_run_folder`), or a ``metrics.json`` in it does not read as a run's
            (:func:`collect`, strict); nothing is written then.

    With ``render`` the pair's two runs of each world get their pictures and recall video
    (:func:`mirrorsim.outputs.render.render_run`, once: a run that has its video is left as it is),
    as the sweep's jobs draw none themselves."""
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise MirrorsimError(f"sweep folder {sweep_dir} does not exist")
    if is_run_folder(sweep_dir):
        raise MirrorsimError(
            f"{sweep_dir} is a run folder, not a sweep folder: its results are its own "
            "metrics.json and index.html; give the sweep's folder (runs/sweeps/...) or one "
            "that holds runs"
        )
    rows = collect(sweep_dir, strict=True)
    report = Report(rows, expected_jobs(sweep_dir), [])
    if not rows:
        if not quiet:
            print(f"mirrorsim-report: {sweep_dir}: no finished runs yet ({report.describe()})")
        return report
    report.written.append(atomic.write_bytes(sweep_dir / "summary.csv", summary_csv(rows).encode()))
    figures = []
    for world in sorted({r["world"] for r in rows}):
        mine = [r for r in rows if r["world"] == world]
        for stem, spec in _world_figures(world).items():
            if not any(isinstance(r.get(spec.measure), int | float) for r in mine):
                continue  # no run measured it (an option that was off: mirror_activation=false)
            note = f"{world}{_protocol(mine)}: {report.describe()}"
            figures.append(sweep_figure(sweep_dir / f"{stem}.png", mine, spec, note))
        pair = pick_pair(mine)
        if pair is not None:
            report.pairs[world] = pair
            drawn = pair_figure(sweep_dir, world, pair)
            if drawn is not None:
                figures.append(drawn)
    report.written.extend(figures)
    if render:  # before the pages list the runs' files
        with _said_once("mirrorsim-report", quiet):
            for pair in report.pairs.values():
                for row in pair:
                    report.rendered.extend(_render_picked(sweep_dir / row["run_dir"], quiet))
    report.written.append(
        pages.sweep_page(
            sweep_dir,
            summary_order(rows),
            _page_columns(rows),
            figures,
            report.describe(),
            picked={w: [r["run_dir"] for r in pair] for w, pair in report.pairs.items()},
        )
    )
    for row in rows:  # each run's page again: it now links back to the sweep's
        pages.run_page(sweep_dir / row["run_dir"])
    if not quiet:
        names = ", ".join(p.name for p in report.written)
        runs = len({p.parent for p in report.rendered})
        drawn = sorted({p.name for p in report.rendered})
        more = f"; drew {', '.join(drawn)} of the {runs} picked runs" if runs else ""
        print(f"mirrorsim-report: {sweep_dir}: {report.describe()}; wrote {names}{more}")
    return report


@contextmanager
def _said_once(who: str, quiet: bool):
    """The drawing's warnings while the block runs, each distinct one said once on stderr as
    ``<who>: warning: ...`` (two picked runs of a world without OpenGL: one line, not two)."""
    said: list[str] = []

    class Once(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            text = " ".join(record.getMessage().split())
            if record.levelno >= logging.WARNING and text not in said:
                said.append(text)
                if not quiet:
                    print(f"{who}: warning: {text}", file=sys.stderr)

    handler, propagate, level = Once(), render_log.propagate, render_log.level
    render_log.addHandler(handler)
    render_log.propagate = False
    render_log.setLevel(logging.WARNING)  # the files drawn are in the report's own line
    try:
        yield
    finally:
        render_log.removeHandler(handler)
        render_log.propagate = propagate
        render_log.setLevel(level)


def _render_picked(run_dir: Path, quiet: bool) -> list[Path]:
    """Draw a picked run's pictures and video unless it has them; a run that cannot be drawn
    again is said in one line and left as it is (the report goes on)."""
    if (run_dir / "recall.mp4").is_file():
        return []
    try:
        return render_run(run_dir)
    except MirrorsimError as exc:
        if not quiet:
            print(f"mirrorsim-report: warning: not rendered: {exc}", file=sys.stderr)
        return []


def _stop_idle_workers() -> None:
    """Stop the joblib launcher's workers now that every job is done.

    joblib keeps its worker processes for reuse until the interpreter exits, and then waits for
    each to tear down mujoco, numba and the rest, after the report. They are idle here.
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


@quiet_on_closed_pipe
def main(argv: Iterable[str] | None = None) -> int:
    """Entry point of ``mirrorsim-report SWEEP_DIR [SWEEP_DIR ...]``.

    Exits 0 when every folder was reported, 2 (one line on stderr) for a folder that is missing,
    is a single run's folder (refused: a run's results are its own ``metrics.json`` and page;
    no sweep file is written into it), holds a ``metrics.json`` that does not read, or cannot be
    written into; 141, quietly, when its output is closed under it (``| head -1``)."""
    parser = argparse.ArgumentParser(
        prog="mirrorsim-report",
        description=(
            "Summarise sweep folders (those of `mirrorsim -m ...`, one sub-folder per job, or any "
            "folder holding runs): summary.csv, the sweep figures and pages. A single run's "
            "folder is refused: its results are its own metrics.json and index.html."
        ),
    )
    parser.add_argument(
        "sweep_dirs", nargs="+", type=Path, help="sweep folder(s), not a single run's folder"
    )
    parser.add_argument(
        "--no-render",
        action="store_true",
        help="draw no pictures or video of the picked runs (they are drawn once, by default)",
    )
    args = parser.parse_args(list(argv) if argv is not None else None)
    try:
        for folder in args.sweep_dirs:
            make_report(folder, render=not args.no_render)
    except MirrorsimError as exc:
        print(f"mirrorsim-report: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # its output closed (| head -1): quiet_on_closed_pipe ends it
        raise
    except OSError as exc:  # a sweep folder it may read but not write (its pages, its figures)
        where = getattr(exc, "filename2", None) or exc.filename  # os.replace: the target second
        print(f"mirrorsim-report: error: cannot write {where}: {exc.strerror}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
