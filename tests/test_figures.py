"""The shared figures' node ids: each beside its node, none over another (fig3a / fig8a)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from mirrorsim.outputs.figures import place_labels  # noqa: E402


def _boxes(ax, points, texts, offsets, fontsize=7):
    xy = ax.transData.transform(points) * 72.0 / ax.figure.dpi
    out = []
    for (x, y), text, (dx, dy) in zip(xy, texts, offsets, strict=True):
        w = 0.6 * fontsize * len(text)
        out.append((x + dx, y + dy, x + dx + w, y + dy + fontsize))
    return np.array(out)


def test_ids_of_nodes_that_nearly_coincide_go_to_different_sides():
    # pairs of nodes a hair apart (the humanoid's repeated postures): drawn plainly at the upper
    # right, their ids would lie on top of each other
    points = np.array([[0.0, 0.0], [0.001, 0.0], [1.0, 1.0], [1.0, 1.001], [0.5, 0.5], [0.2, 0.8]])
    texts = [str(10 + i) for i in range(len(points))]
    fig = Figure(figsize=(4, 4))
    ax = fig.subplots()
    ax.scatter(points[:, 0], points[:, 1])
    ax.set_xlim(-0.3, 1.3)
    ax.set_ylim(-0.3, 1.3)
    fig.draw_without_rendering()
    offsets = place_labels(ax, points, texts)
    boxes = _boxes(ax, points, texts, offsets)
    for i in range(len(boxes)):
        for j in range(i + 1, len(boxes)):
            a, b = boxes[i], boxes[j]
            apart = a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
            assert apart, (texts[i], texts[j])
    # and every id stays beside its own node: within a label's size of it
    assert np.all(np.abs(np.array(offsets)) < 20)


def test_empty_texts_are_not_drawn():
    fig = Figure()
    ax = fig.subplots()
    fig.draw_without_rendering()
    offsets = place_labels(ax, np.array([[0.2, 0.2], [0.5, 0.5]]), ["", "7"])
    assert np.isnan(offsets[0][0]) and not np.isnan(offsets[1][0])
    assert [t.get_text() for t in ax.texts] == ["7"]
