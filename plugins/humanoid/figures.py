"""The humanoid world's own figure: the paper's Fig. 4 (right-wrist trajectories in 3-D).

Both wrists are drawn in their own torso frames, so the two trajectories share one set of axes:
the demonstrator's bold, the imitator's normal, with black spheres round the subgoals (the glass on
its table spot, the mouth) whose radii are the boundary conditions. Beside it, the two distances
the paper measures, step by step: wrist to wrist, and with the short-term memory window (to the
nearest of the demonstrator's last W positions), with the steps at which each goal was reached.
For a sweep, :func:`wrist_pair` draws the paper's (a) and (b): a successful run beside a less
successful one, on the same axes. Matplotlib's Agg backend; no display needed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np


def _sphere(ax, centre, radius, **kw):
    u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
    x = centre[0] + radius * np.cos(u) * np.sin(v)
    y = centre[1] + radius * np.sin(u) * np.sin(v)
    z = centre[2] + radius * np.cos(v)
    return ax.plot_wireframe(x, y, z, color="black", linewidth=0.5, **kw)


def wrist_trajectories(
    out_dir: Path,
    trace: Mapping[str, np.ndarray],
    spot: np.ndarray,
    radius: float,
    name: str = "fig4_wrist_trajectories.png",
    window: int = 100,
) -> Path:
    """Fig. 4 for one recall episode's stacked trace, with its distances per step (``window``:
    the short-term memory window, steps); returns the PNG's path."""
    plt = _pyplot()
    fig = plt.figure(figsize=(11, 5))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    draw_trajectories(ax, trace, spot, radius, _limits([trace], spot, radius), legend=False)
    ax.set_title("Right-wrist trajectories in one recall episode")
    # the legend under the 3-D panel, beside the distances' own: inside, it hides the mouth
    fig.legend(
        *ax.get_legend_handles_labels(),
        loc="lower center",
        bbox_to_anchor=(0.26, 0.0),
        ncol=3,
        fontsize=8,
    )
    side = fig.add_subplot(1, 2, 2)
    draw_distances(side, trace, window)
    side.set_title(
        "Distances per step; goals reached (dotted: demonstrator, dashed: imitator)", fontsize=9
    )
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return _save(fig, Path(out_dir) / name)


def pair_title(letter: str, role: str, metrics: Mapping[str, float]) -> str:
    """The title of one panel of the sweep's pair: its network size and its scores."""
    return (
        f"({letter}) the sweep's {role} run: {metrics.get('nodes', '?')} nodes, "
        f"scaled score {metrics.get('scaled_score', float('nan')):.2f}, "
        f"wrist distance {100 * metrics.get('wrist_distance', float('nan')):.1f} cm\n"
        f"(novelty {metrics.get('novelty')}, seed {metrics.get('seed')}; recall episode 1)"
    )


def wrist_pair(
    path: Path,
    runs: Sequence[tuple[str, Mapping[str, float], Mapping[str, np.ndarray]]],
    spot: np.ndarray,
    radius: float,
    window: int = 100,
) -> Path:
    """The paper's Fig 4 (a) and (b): two runs' wrist trajectories side by side on the same axes
    (each ``(role, metrics, first recall episode's trace)``), their distances per step beneath."""
    plt = _pyplot()
    fig = plt.figure(figsize=(6.2 * len(runs), 9.6))
    limits = _limits([trace for _, _, trace in runs], spot, radius)
    top = 0.0
    for k, (role, metrics, trace) in enumerate(runs):
        ax = fig.add_subplot(2, len(runs), k + 1, projection="3d")
        draw_trajectories(ax, trace, spot, radius, limits, legend=False)
        ax.set_title(pair_title("ab"[k], role, metrics), fontsize=9)
        side = fig.add_subplot(2, len(runs), len(runs) + k + 1)
        draw_distances(side, trace, window)
        side.set_title(
            "distances per step; goals reached (dotted: demonstrator, dashed: imitator)", fontsize=8
        )
        top = max(top, side.get_ylim()[1])
    for ax in fig.axes[1::2]:
        ax.set_ylim(0, top)  # one scale: the two runs' distances compare at a glance
    # one legend for both 3-D panels, above them: inside, it would hide the mouth's sphere
    fig.legend(*fig.axes[0].get_legend_handles_labels(), loc="upper center", ncol=3, fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    return _save(fig, Path(path))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3-D projection)

    return plt


def _limits(traces, spot, radius) -> tuple[np.ndarray, float]:
    """The centre and half-width of one cube holding every trajectory and the glass spot."""
    points = np.concatenate(
        [np.asarray(t[k], float) for t in traces for k in ("demo_wrist", "imit_wrist")] + [[spot]]
    )
    centre = (points.max(0) + points.min(0)) / 2
    return centre, float((points.max(0) - points.min(0)).max() / 2 + radius)


def draw_trajectories(
    ax, trace, spot, radius, limits: tuple[np.ndarray, float], legend: bool = True
) -> None:
    """Both right wrists in 3-D, the subgoal spheres, into a 3-D axes (``limits``: its cube)."""
    demo = np.asarray(trace["demo_wrist"], float)
    imit = np.asarray(trace["imit_wrist"], float)
    ax.plot(*demo.T, color="black", linewidth=2.5, label="demonstrator")
    ax.plot(*imit.T, color="tab:blue", linewidth=1.0, label="imitator")
    _sphere(ax, spot, radius, label=f"subgoals (glass, mouth); radius {100 * radius:g} cm")
    if "demo_mouth" in trace and "demo_glass" in trace:
        mouth = np.asarray(trace["demo_mouth"], float)
        glass = np.asarray(trace["demo_glass"], float)
        # the mouth where the demonstrator's glass came closest to it (where it drank)
        _sphere(ax, mouth[np.argmin(np.linalg.norm(glass - mouth, axis=1))], radius)
    ax.set_xlabel("x forward (m)")
    ax.set_ylabel("y left (m)")
    ax.set_zlabel("z up (m)")
    ax.set_box_aspect((1, 1, 1))
    centre, half = limits
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    if legend:
        ax.legend(loc="upper left", fontsize=8)


def draw_distances(side, trace, window: int) -> None:
    """The wrist distance per step, plain and windowed, with the steps each goal was reached."""
    from .score import distances, windowed_distances

    demo = np.asarray(trace["demo_wrist"], float)
    imit = np.asarray(trace["imit_wrist"], float)
    steps = np.arange(len(demo))
    plain = distances(demo, imit)
    side.plot(
        steps,
        100 * plain,
        color="tab:blue",
        lw=1,
        label=f"wrist to wrist (mean {100 * plain.mean():.1f} cm)",
    )
    windowed = windowed_distances(demo, imit, window)
    side.plot(
        steps,
        100 * windowed,
        color="tab:orange",
        lw=1,
        label=f"within a {window}-step window (mean {100 * windowed.mean():.1f} cm)",
    )
    for who, style in (("demo", "k"), ("imit", "tab:blue")):
        goals = np.asarray(trace.get(f"{who}_goals", np.zeros((0, 3))), bool)
        for k, goal in enumerate("ABC"):
            hit = np.flatnonzero(goals[:, k]) if len(goals) else []
            if len(hit):
                side.axvline(hit[0], color=style, ls="--" if who == "imit" else ":", lw=0.8)
                side.annotate(
                    f"{goal} ({'demonstrator' if who == 'demo' else 'imitator'})",
                    (hit[0], 1.0),
                    xycoords=("data", "axes fraction"),
                    rotation=90,
                    va="top",
                    ha="right",
                    fontsize=7,
                    color=style,
                )
    side.set_xlabel("recall step")
    side.set_ylabel("distance (cm)")
    side.set_ylim(bottom=0)
    side.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8)
    side.grid(alpha=0.3)


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=120)
    plt.close(fig)
    tmp.replace(path)
    return path
