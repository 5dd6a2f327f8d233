"""``fig3c_mirror.png``: the node recognised from the demonstrator and from the imitator's own
body, step by step on one time axis (:mod:`mirrorsim.engine.mirror_activation`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mirrorsim.store import atomic


def busiest_window(nodes: np.ndarray, width: int, stride: int = 50) -> int:
    """The first step of the ``width``-step window (starts ``stride`` apart) in which ``nodes``
    visits the most distinct nodes (a flicker between two counts as two: the sequence reads)."""
    if len(nodes) <= width:
        return 0
    starts = range(0, len(nodes) - width + 1, stride)
    counts = [len(np.unique(nodes[s : s + width][nodes[s : s + width] >= 0])) for s in starts]
    return int(starts[int(np.argmax(counts))])


def mirror_figure(
    path: Path,
    demo_nodes: np.ndarray,
    self_nodes: np.ndarray,
    lag: int,
    index: float,
    index_lag: float,
    title: str = "",
    zoom: int = 600,
) -> Path:
    """Both activation sequences of one recall episode: the whole of it, then the ``zoom`` steps
    in which the demonstrator's node changes most; steps where the two are the same node are
    marked below each panel."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from mirrorsim.outputs.figures import node_axis

    demo, own = np.asarray(demo_nodes), np.asarray(self_nodes)
    same = (demo == own) & (own >= 0)
    start = busiest_window(demo, zoom)
    fig = Figure(figsize=(9, 6.6), layout="constrained")
    whole, close = fig.subplots(2, 1, height_ratios=(1, 1.2))
    top = max(int(max(demo.max(initial=0), own.max(initial=0))), 0)
    for ax, lo, hi in ((whole, 0, len(demo)), (close, start, min(start + zoom, len(demo)))):
        steps = np.arange(lo, hi)
        ax.plot(
            steps,
            demo[lo:hi],
            drawstyle="steps-post",
            lw=1.1,
            color="C0",
            label="node recognised from the demonstrator (drives the action)",
        )
        ax.plot(
            steps,
            own[lo:hi],
            drawstyle="steps-post",
            lw=0.8,
            color="C1",
            alpha=0.85,
            label="node recognised from the imitator's own body",
        )
        hit = steps[same[lo:hi]]
        ax.scatter(
            hit,
            np.full(len(hit), -2.2),
            marker="|",
            s=30,
            color="C2",
            lw=0.6,
            label="the same node",
        )
        ax.axhline(-1, color="C3", lw=0.6, ls=":")
        ax.set_ylim(-3, top + 0.8)
        node_axis(ax, top, "node")
        ax.grid(alpha=0.25)
    whole.axvspan(start, start + zoom, color="0.5", alpha=0.12, lw=0)
    whole.set_xlabel("recall step, episode 1 (shaded: the close-up below)")
    close.set_xlabel(f"recall step: the {zoom} steps with the most distinct demonstrator nodes")
    summary = (
        f"mirror index {index:.2f} (the same step); {index_lag:.2f} within the measured "
        f"tracking lag, {lag} steps"
    )
    fig.suptitle(f"{title}\n{summary}" if title else summary, fontsize=10)
    handles, labels = whole.get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=8, loc="outside lower center", ncols=3)
    return atomic.save_figure(path, fig, dpi=120)
