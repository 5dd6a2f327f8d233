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

from mirrorsim.store import atomic  # noqa: E402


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
    panel shows that spot enlarged, so their ids can be read; the overview then leaves the ids
    inside that spot to the close-up. Each id is put beside its node where it overlaps no other
    id and no node (:func:`place_labels`).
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
    shown = [np.ones(len(proj), bool)]
    if crowd:
        (x0, x1), (y0, y1) = crowd
        axes[1].set_xlim(x0, x1)
        axes[1].set_ylim(y0, y1)
        axes[1].set_title("close-up of the crowded region (dashed box): its node ids")
        axes[0].add_patch(
            Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=0.8, color="0.3")
        )
        inside = (proj[:, 0] >= x0) & (proj[:, 0] <= x1) & (proj[:, 1] >= y0) & (proj[:, 1] <= y1)
        shown = [~inside, inside]
    fig.draw_without_rendering()  # the layout first: the ids are placed in display space
    for ax, mask in zip(axes, shown, strict=True):
        place_labels(ax, proj, [str(i) if m else "" for i, m in enumerate(mask)])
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


#: Where an id may go beside its node: the offset of its box's lower-left corner from the node,
#: in units of (the box's width, the box's height), plus a fixed gap; the first that overlaps
#: nothing wins, in this order of preference (upper right first, as matplotlib's own annotations).
_SPOTS = ((0, 0), (0, -1), (-1, 0), (-1, -1), (0, -0.5), (-1, -0.5), (-0.5, 0), (-0.5, -1))


def place_labels(
    ax, points: np.ndarray, texts: Sequence[str], fontsize: float = 7, marker: float = 6
) -> list[tuple[float, float]]:
    """Annotate each of ``points`` (data coordinates) with its text, beside the point.

    Greedy: the most crowded points first, each text at the first spot round its point (upper
    right, lower right, upper left, ...) whose box overlaps no text placed before it, no other
    point's marker (``marker``: its diameter, points) and stays inside the axes; where every
    spot overlaps something, the spot that overlaps least. Call it once the figure's layout is
    done (``fig.draw_without_rendering()``). Empty texts are skipped.

    Returns:
        The offset (points) of each text's lower-left corner from its point, ``(nan, nan)`` for
        the skipped ones.
    """
    fig = ax.figure
    scale = 72.0 / fig.dpi  # display pixels -> points
    xy = ax.transData.transform(np.asarray(points, float).reshape(-1, 2)) * scale
    box = ax.get_window_extent()
    frame = np.array([box.x0, box.y0, box.x1, box.y1]) * scale
    gap, r = 2.0, marker / 2
    markers = np.concatenate([xy - r, xy + r], axis=1)
    placed: list[np.ndarray] = []
    offsets = [(np.nan, np.nan)] * len(xy)
    dense = np.linalg.norm(xy[:, None] - xy[None], axis=-1) < 4 * fontsize
    for i in np.argsort(-dense.sum(1), kind="stable"):
        if not texts[i]:
            continue
        w, h = 0.6 * fontsize * len(texts[i]), fontsize
        best, best_cost = None, np.inf
        for fx, fy in _SPOTS:
            dx = fx * w + (gap + r if fx == 0 else -gap - r if fx == -1 else 0)
            dy = fy * h + (gap if fy == 0 else -gap if fy == -1 else 0)
            if fx == -0.5:  # above or below the point: clear its marker
                dy += r if fy == 0 else -r
            x0, y0 = xy[i, 0] + dx, xy[i, 1] + dy
            rect = np.array([x0, y0, x0 + w, y0 + h])
            others = np.delete(markers, i, axis=0)
            cost = _overlap(rect, others) + sum(_overlap(rect, p[None]) for p in placed)
            inside = _overlap(rect, frame[None])
            cost += 10 * (w * h - inside)  # sticking out of the axes is worst
            if cost < best_cost - 1e-9:
                best, best_cost = (dx, dy, rect), cost
            if cost <= 0:
                break
        dx, dy, rect = best
        placed.append(rect)
        offsets[i] = (float(dx), float(dy))
        ax.annotate(
            texts[i],
            points[i],
            xytext=(dx, dy),
            textcoords="offset points",
            fontsize=fontsize,
            ha="left",
            va="bottom",
            annotation_clip=True,
        )
    return offsets


def _overlap(rect: np.ndarray, boxes: np.ndarray) -> float:
    """Total area by which ``rect`` (x0, y0, x1, y1) overlaps each of ``boxes``."""
    if not len(boxes):
        return 0.0
    w = np.minimum(rect[2], boxes[:, 2]) - np.maximum(rect[0], boxes[:, 0])
    h = np.minimum(rect[3], boxes[:, 3]) - np.maximum(rect[1], boxes[:, 1])
    return float((np.clip(w, 0, None) * np.clip(h, 0, None)).sum())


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


def node_axis(ax, top: int, label: str) -> None:
    """A y axis of node ids ``0..top`` in integer ticks, with ``-1`` ticked and named ``none``
    (the steps in which no node matched)."""
    ticks = [t for t in MaxNLocator(integer=True).tick_values(0, max(top, 1)) if 0 <= t <= top]
    ax.set_yticks([-1, *ticks], ["none", *(str(int(t)) for t in ticks)])
    ax.set_ylabel(label)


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
        top = max(int(np.max(np.concatenate(winners))) if len(winners) else 0, 0)
        ax.set_ylim(-1.8, top + 0.8)
        node_axis(ax, top, "winning node")
    episodes = f"{len(winners)} episodes; dashed lines: a new one" if len(winners) > 1 else ""
    whole.set_xlabel(f"recall step ({episodes})" if episodes else "recall step")
    close.set_xlabel(f"recall step, the first {len(first)} of episode 1")
    whole.set_title(title or "node activation in recall")
    return atomic.save_figure(path, fig, dpi=120)
