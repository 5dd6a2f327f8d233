"""The B21 world's own figure: the recall trajectory seen from above, in the arena.

One panel per recall episode (up to four): the path coloured by time (a colour bar says the
step), the steps that earned energy in green, the interrupts' onsets as blue diamonds, the
obstacle-avoidance triggers as red crosses, and the start (circle) and end (square) of the path.
Episodes are numbered from 1, as the recall video's caption numbers them. For a sweep,
:func:`trajectory_pair` draws a good and a poor run's first recall episode side by side, each
titled with its network size and energy.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

MAX_PANELS = 4


def trajectory_figure(
    path: Path, traces: list[dict[str, np.ndarray]], config, metrics: Mapping[str, float]
) -> Path:
    """Write the top-down trajectory PNG to ``path`` (atomically); return ``path``."""
    path = Path(path)
    panels = max(1, min(MAX_PANELS, len(traces)))
    fig = Figure(figsize=(4.6 * panels, 5.4))
    FigureCanvasAgg(fig)
    size = config.arena_size
    for k in range(panels):
        ax = fig.add_subplot(1, panels, k + 1)
        _draw_arena(ax, size)
        if k < len(traces):
            _draw_episode(ax, traces[k], config.robot_radius)
        ax.set_title(f"recall episode {k + 1} of {len(traces)}", fontsize=9)
    energy = metrics.get("energy")
    title = "B21 recall trajectory"
    if energy is not None:
        triggers = metrics.get("avoidance_triggers", 0.0)
        title += f"\nmean energy {energy:.0f}, avoidance triggers {triggers:.1f}"
    fig.suptitle(title, fontsize=10)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return _save(fig, path)


def pair_title(letter: str, role: str, metrics: Mapping[str, float]) -> str:
    """The title of one panel of the sweep's pair: its network size and its energy."""
    energy = metrics.get("energy", float("nan"))
    triggers = metrics.get("avoidance_triggers", float("nan"))
    return (
        f"({letter}) the sweep's {role} run: {metrics.get('nodes', '?')} nodes, "
        f"energy {energy:.0f}\n(avoidance triggers {triggers:.0f}; novelty "
        f"{metrics.get('novelty')}, seed {metrics.get('seed')}; recall episode 1)"
    )


def trajectory_pair(
    path: Path, runs: Sequence[tuple[str, Mapping[str, float], Mapping[str, np.ndarray]]], config
) -> Path:
    """A good and a poor run's recall trajectory side by side (each ``(role, metrics, first
    recall episode's trace)``), in the arena of ``config``; write ``path`` atomically."""
    path = Path(path)
    fig = Figure(figsize=(5.4 * len(runs), 6.0))
    FigureCanvasAgg(fig)
    for k, (role, metrics, trace) in enumerate(runs):
        ax = fig.add_subplot(1, len(runs), k + 1)
        _draw_arena(ax, config.arena_size)
        _draw_episode(ax, trace, config.robot_radius)
        ax.set_title(pair_title("ab"[k], role, metrics), fontsize=9)
    handles, labels = fig.axes[0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle("B21 recall trajectories: a good and a poor run of the sweep", fontsize=10)
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    fig.savefig(tmp, format="png", dpi=110)
    os.replace(tmp, path)
    return path


def _draw_arena(ax, size: float) -> None:
    ax.plot([0, size, size, 0, 0], [0, 0, size, size, 0], color="black", lw=2)
    ax.set_xlim(-0.1, size + 0.1)
    ax.set_ylim(-0.1, size + 0.1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _draw_episode(ax, trace: Mapping[str, np.ndarray], radius: float) -> None:
    """The episode's path coloured by time (its colour bar beside the panel) and its events."""
    x = np.asarray(trace["x"], dtype=float)
    y = np.asarray(trace["y"], dtype=float)
    if len(x) == 0:
        return
    points = np.stack([x, y], axis=1)
    segments = np.stack([points[:-1], points[1:]], axis=1)
    lines = LineCollection(segments, cmap="viridis", lw=0.8, alpha=0.8)
    lines.set_array(np.arange(len(segments)))
    ax.add_collection(lines)
    bar = ax.figure.colorbar(lines, ax=ax, fraction=0.04, pad=0.02)
    bar.set_label("recall step (the path's colour)", fontsize=8)
    bar.ax.tick_params(labelsize=7)
    energy = np.asarray(trace.get("energy", np.zeros_like(x))) > 0
    ax.scatter(x[energy], y[energy], s=1.5, color="tab:green", label="energy", zorder=2)
    for key, marker, colour, label in (
        ("interrupt_onset", "D", "tab:blue", "interrupt"),
        ("avoidance_onset", "x", "tab:red", "avoidance"),
    ):
        onsets = np.flatnonzero(np.asarray(trace.get(key, np.zeros_like(x))) > 0)
        ax.scatter(x[onsets], y[onsets], marker=marker, s=30, color=colour, label=label, zorder=3)
    ax.scatter(x[:1], y[:1], marker="o", s=40, facecolor="none", edgecolor="black", label="start")
    ax.scatter(x[-1:], y[-1:], marker="s", s=40, facecolor="none", edgecolor="black", label="end")
