"""The ``nearest`` control's recaller: every learnt stimulus a node, the nearest one taken.

The Python recall's side of the control (:class:`NearestRecall`); a compiled recall loop takes
its steps with :mod:`mirrorsim.nearest.step` and hands them back
(:meth:`NearestRecall.record_compiled_steps`), so the control ends as the Python calls would
have left it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mirrorsim.gwr import novelty_radius_sq
from mirrorsim.nearest.memo import checked_memo


class NearestRecall:
    """Every learnt stimulus a node: the nearest one, if it is not novel (``-ln(novelty)``).

    ``winner`` is the stimulus' row in ``points``. The search is exact and compiled
    (:mod:`mirrorsim.nearest.index`), and remembered: ``memo`` holds, per recall episode, the
    perceptions of an earlier recall with the same learnt stimuli and their nearest rows and
    squared distances (:meth:`memo_out`). A step whose perception equals the remembered one bit
    for bit takes the remembered answer; any other is searched. Where the perception does not
    depend on the imitator's actions (the humanoid watches the demonstrator) every job of a
    sweep with the same seed then shares one search, whatever its novelty threshold
    (:mod:`mirrorsim.nearest.sharing`).
    """

    def __init__(
        self, points: np.ndarray, novelty: float, perception, memo: dict | None = None
    ) -> None:
        self.points = np.ascontiguousarray(points, dtype=float)
        self._index: Any = None  # built at the first search (a memo may answer every step)
        self.radius_sq = novelty_radius_sq(novelty)
        self.to_world = perception.to_world
        self.memo = checked_memo(memo, self.points)
        self.searched = 0  # steps this recall had to search (not remembered)
        #: the largest squared distance this recall accepted and the smallest it rejected: any
        #: threshold ``lo <= radius_sq < hi`` decides every step of it alike
        #: (:meth:`radius_sq_range`)
        self.decided = (-math.inf, math.inf)
        self._out: dict[int, tuple[list, list, list]] = {}
        self.reset(0)

    @property
    def index(self) -> Any:
        """The search index of the learnt stimuli (:class:`~mirrorsim.nearest.index.Index`),
        built the first time a step is not remembered (it takes a while for many stimuli)."""
        if self._index is None:
            from mirrorsim.nearest.index import Index

            self._index = Index(self.points)
        return self._index

    def reset(self, episode: int) -> None:
        self.last, self.t, self.episode = -1, 0, episode
        self._seen = tuple(self.memo.get(f"{k}/{episode}") for k in "xid")
        self._out[episode] = ([], [], [])

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        t = self.t
        self.t += 1
        xs, rows, dists = self._seen
        if xs is not None and t < len(xs) and np.array_equal(xs[t], x):
            i, d2 = int(rows[t]), float(dists[t])
        else:
            # the nearest of all (the threshold is applied below, so the answer serves every
            # threshold); no nearer point lies beyond the last step's match, which is usually
            # close: a tight start (a little past it: rounding)
            bound = math.inf
            if self.last >= 0:
                gap = self.points[self.last] - x
                bound = float(gap @ gap) * (1 + 1e-9)
            i, d2 = self.index.nearest(x, bound)
            self.searched += 1
        if not self.memo:  # keep what a first recall found, for the next (memo_out)
            out = self._out[self.episode]
            out[0].append(np.array(x, dtype=float))
            out[1].append(i)
            out[2].append(d2)
        self.last = int(i)
        lo, hi = self.decided
        if not d2 <= self.radius_sq:
            self.decided = (lo, min(hi, d2))
            return -1, None
        self.decided = (max(lo, d2), hi)
        return self.last, self.to_world(self.points[i])

    def radius_sq_range(self) -> tuple[float, float]:
        """The thresholds (squared radii ``lo <= r < hi``) that would make this recall, so far,
        step for step: each step's nearest row and distance depend only on the steps before, so
        a threshold on the same side of every distance met accepts the same steps and meets the
        same ones next."""
        return self.decided

    def record_compiled_steps(
        self,
        steps: int,
        last: int,
        searched: int,
        found=None,
        decided: tuple[float, float] | None = None,
    ) -> None:
        """An episode's steps made elsewhere (a compiled recall loop: ``steps`` calls, the last
        match ``last``, ``searched`` of them searched, where this recall keeps what it found,
        ``found``: its ``(T, dim)`` perceptions, rows and squared distances, and ``decided``: the
        recall's :attr:`decided` after them), as the calls would have left this control."""
        self.t += steps
        self.last = last
        self.searched += searched
        if decided is not None:
            self.decided = decided
        if found is not None and not self.memo:
            out = self._out[self.episode]
            out[0].extend(found[0])
            out[1].extend(int(i) for i in found[1])
            out[2].extend(float(d) for d in found[2])

    #: deprecated names, kept for the worlds' compiled loops and older callers
    kept = record_compiled_steps
    within = radius_sq_range

    def memo_out(self) -> dict[str, np.ndarray]:
        """What this recall perceived and found, per episode: the next recall's ``memo``
        (empty for a recall that was given one: a memo is made once)."""
        arrays = {}
        for ep, (xs, rows, dists) in self._out.items():
            if xs:
                arrays[f"x/{ep}"] = np.stack(xs)
                arrays[f"i/{ep}"] = np.asarray(rows, dtype=np.int64)
                arrays[f"d/{ep}"] = np.asarray(dists, dtype=float)
        return arrays
