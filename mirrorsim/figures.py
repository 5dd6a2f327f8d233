"""The figures every world shares: the network on its first two principal components (the
paper's Figs 3a and 8a) and the winning node per recall step (Figs 3b and 8b)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from mirrorsim import atomic  # noqa: E402


def principal_components(points: np.ndarray, k: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Project ``points`` on their first ``k`` principal components.

    Returns the (N, k) projection and the fraction of variance each component explains.
    """
    centred = points - points.mean(axis=0)
    if len(points) < 2 or not np.any(centred):
        return np.zeros((len(points), k)), np.zeros(k)
    _, s, vt = np.linalg.svd(centred, full_matrices=False)
    var = s**2
    frac = var / var.sum()
    comps = vt[:k]
    proj = centred @ comps.T
    if proj.shape[1] < k:  # fewer points or dimensions than components
        proj = np.pad(proj, ((0, 0), (0, k - proj.shape[1])))
        frac = np.pad(frac, (0, k - len(frac)))
    return proj, frac[:k]


def network_figure(
    path: Path,
    weights: np.ndarray,
    edges: np.ndarray,
    labels: Sequence[str] | None = None,
    title: str = "",
) -> Path:
    """The network's nodes and edges on the first two principal components, with node ids.

    When many nodes crowd one spot of the projection (the humanoid's table phases do), a second
    panel shows that spot enlarged, so their ids can be read.
    """
    proj, frac = principal_components(np.asarray(weights, dtype=float))
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    crowd = _crowded_box(proj)
    fig = Figure(figsize=(11.5 if crowd else 6.4, 5.2), layout="constrained")
    axes = fig.subplots(1, 2 if crowd else 1, squeeze=False)[0]
    for ax in axes:
        _draw_network(ax, proj, edges, labels)
        ax.set_xlabel(f"PC 1 ({100 * frac[0]:.0f}% of variance)")
        ax.set_ylabel(f"PC 2 ({100 * frac[1]:.0f}% of variance)")
    axes[0].set_title(title or f"attention network: {len(proj)} nodes, {len(edges)} edges")
    axes[0].legend(loc="best", fontsize=8)
    if crowd:
        (x0, x1), (y0, y1) = crowd
        axes[1].set_xlim(x0, x1)
        axes[1].set_ylim(y0, y1)
        axes[1].set_title("close-up of the crowded region (dashed box)")
        axes[0].add_patch(
            Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=0.8, color="0.3")
        )
    return atomic.save_figure(path, fig, dpi=120)


def _draw_network(ax, proj: np.ndarray, edges: np.ndarray, labels) -> None:
    for i, j in edges:
        ax.plot(proj[[i, j], 0], proj[[i, j], 1], color="0.7", lw=0.8, zorder=1)
    if labels is None:
        ax.scatter(proj[:, 0], proj[:, 1], s=36, color="C0", zorder=2, label="node")
    else:
        for k, state in enumerate(sorted(set(labels))):
            mask = np.array([lab == state for lab in labels])
            ax.scatter(proj[mask, 0], proj[mask, 1], s=36, color=f"C{k}", zorder=2, label=state)
    for i, (x, y) in enumerate(proj):
        ax.annotate(str(i), (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7)


def _crowded_box(proj: np.ndarray, radius: float = 0.12, crowd: int = 8):
    """The box around the densest spot, if at least ``crowd`` nodes lie within ``radius`` (a
    fraction of the projection's span) of one node; else None."""
    if len(proj) < 2 * crowd:
        return None
    span = float(np.ptp(proj, axis=0).max()) or 1.0
    near = np.linalg.norm(proj[:, None] - proj[None], axis=-1) < radius * span
    centre = int(near.sum(1).argmax())
    members = proj[near[centre]]
    if len(members) < crowd:
        return None
    lo, hi = members.min(0), members.max(0)
    pad = 0.25 * max(float((hi - lo).max()), 1e-9)
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def activation_figure(
    path: Path, winners: Sequence[np.ndarray], title: str = "", zoom: int = 600
) -> Path:
    """The winning node per recall step (-1: no node matched): the whole recall, episode after
    episode, above a close-up of its first ``zoom`` steps where the sequence can be read."""
    fig = Figure(figsize=(8.5, 5.6), layout="constrained")
    whole, close = fig.subplots(2, 1, height_ratios=(1, 1.3))
    offset = 0
    for ep, w in enumerate(winners):
        steps = np.arange(offset, offset + len(w))
        whole.plot(steps, w, drawstyle="steps-post", lw=0.6, color="C0")
        if ep:
            whole.axvline(offset, color="0.5", ls="--", lw=0.8)
        offset += len(w)
    first = np.asarray(winners[0])[:zoom] if len(winners) else np.zeros(0)
    close.plot(np.arange(len(first)), first, drawstyle="steps-post", lw=0.9, color="C0")
    close.scatter(np.arange(len(first)), first, s=4, color="C0")
    for ax in (whole, close):
        ax.axhline(-1, color="C3", lw=0.6, ls=":")
        ax.set_ylabel("winning node\n(-1: none)")
        top = max(int(np.max(np.concatenate(winners))) if len(winners) else 0, 0)
        ax.set_ylim(-1.8, top + 0.8)
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    episodes = f"{len(winners)} episodes; dashed lines: a new one" if len(winners) > 1 else ""
    whole.set_xlabel(f"recall step ({episodes})" if episodes else "recall step")
    close.set_xlabel(f"recall step, the first {len(first)} of episode 0")
    whole.set_title(title or "node activation in recall")
    return atomic.save_figure(path, fig, dpi=120)
