"""The ``nearest`` control's recaller: every learnt stimulus a node, the nearest one taken.

:class:`NearestRecall` takes each step with the functions of :mod:`mirrorsim.controls.nearest.step`,
the ones the worlds' compiled recall loops call (a loop hands its steps back:
:meth:`NearestRecall.record_compiled_steps`), so both give the same answers by construction.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mirrorsim.controls.nearest.memo import checked_memo
from mirrorsim.gwr import novelty_radius_sq


class NearestRecall:
    """Every learnt stimulus a node: the nearest one, if it is not novel (``-ln(novelty)``).

    ``winner`` is the stimulus' row in ``points``. The search is exact and compiled
    (:mod:`mirrorsim.controls.nearest.index`), and remembered: ``memo`` holds, per recall episode,
    the perceptions of an earlier recall with the same learnt stimuli and their nearest rows and
    squared distances (:meth:`memo_out`). A step whose perception equals the remembered one bit
    for bit takes the remembered answer; any other is searched. Where the perception does not
    depend on the imitator's actions (the humanoid watches the demonstrator) every job of a
    sweep with the same seed then shares one search, whatever its novelty threshold
    (:mod:`mirrorsim.controls.nearest.sharing`).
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
        self._decided = np.array([-math.inf, math.inf])
        self._out: dict[int, tuple[list, list, list]] = {}
        # the compiled step (imported with the first nearest control: numba is not imported with
        # this module) and numpy's BLAS, which it sums with (None where it is not confirmed)
        from mirrorsim.compiled import native
        from mirrorsim.controls.nearest import step

        self._step, self._blas = step, native.numpy_blas()
        dim = self.points.shape[1]
        # the compiled step's arrays (mirrorsim.controls.nearest.step): the search's, once the index
        # is built, and a placeholder for what a compiled loop records (this recall keeps lists)
        self._search = step.search_arrays(self, dim)
        self._found = (np.empty((1, dim)), np.zeros(1, dtype=np.int64), np.zeros(1))
        self.reset(0)

    @property
    def decided(self) -> tuple[float, float]:
        """The largest squared distance this recall accepted and the smallest it rejected: any
        threshold ``lo <= radius_sq < hi`` decides every step of it alike
        (:meth:`radius_sq_range`)."""
        return float(self._decided[0]), float(self._decided[1])

    @decided.setter
    def decided(self, value: tuple[float, float]) -> None:
        self._decided[:] = value

    @property
    def index(self) -> Any:
        """The search index of the learnt stimuli
        (:class:`~mirrorsim.controls.nearest.index.Index`), built the first time a step is not
        remembered (it takes a while for many stimuli)."""
        if self._index is None:
            from mirrorsim.controls.nearest.index import Index

            self._index = Index(self.points)
            self._search = self._step.search_arrays(self, self.points.shape[1])
        return self._index

    def reset(self, episode: int) -> None:
        self.last, self.t, self.episode = -1, 0, episode
        self._seen = tuple(self.memo.get(f"{k}/{episode}") for k in "xid")
        self._out[episode] = ([], [], [])
        self._memo, _, self._memo_steps = self._step.memo_arrays(self, 1, self.points.shape[1])

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        t = self.t
        self.t += 1
        x = np.ascontiguousarray(x, dtype=float)
        if self._blas is not None:  # the compiled loops' own step
            i, d2 = self._remembered_or_nearest(self._blas, x, t)
        else:  # where numpy's BLAS is not confirmed: the same in numpy
            i, d2 = self._remembered_or_nearest_numpy(x, t)
        if not self.memo:  # keep what a first recall found, for the next (memo_out)
            out = self._out[self.episode]
            out[0].append(x.copy())
            out[1].append(i)
            out[2].append(d2)
        self.last = i
        accepted = d2 <= self.radius_sq
        self._step.note_step(self._decided, self._found, False, t, x, i, d2, accepted)
        if not accepted:
            return -1, None
        return i, self.to_world(self.points[i])

    def _remembered_or_nearest(self, blas, x: np.ndarray, t: int) -> tuple[int, float]:
        """The step's row and squared distance by :func:`~mirrorsim.controls.nearest.step.
        remembered_or_nearest` (the index built where it must search and there is none yet)."""
        while True:
            i, d2, searched = self._step.remembered_or_nearest(
                blas, x, t, self._memo_steps, self._index is not None, self.last, self._search,
                self._memo,
            )  # fmt: skip
            if i != -2:
                break
            self.index  # noqa: B018 - built on first use
        if searched:
            self.searched += 1
        return int(i), float(d2)

    def _remembered_or_nearest_numpy(self, x: np.ndarray, t: int) -> tuple[int, float]:
        xs, rows, dists = self._seen
        if xs is not None and t < len(xs) and np.array_equal(xs[t], x):
            return int(rows[t]), float(dists[t])
        # the nearest of all (the threshold is applied after, so the answer serves every
        # threshold); no nearer point lies beyond the last step's match, which is usually
        # close: a tight start (a little past it: rounding)
        bound = math.inf
        if self.last >= 0:
            gap = self.points[self.last] - x
            bound = float(gap @ gap) * (1 + 1e-9)
        i, d2 = self.index.nearest(x, bound)
        self.searched += 1
        return int(i), float(d2)

    def kernel(self, steps: int):
        """This episode's recall for a compiled loop (:class:`mirrorsim.kernels.RecallKernel`,
        :data:`~mirrorsim.kernels.NEAREST`): every learnt stimulus a target (``to_world`` of all
        at once: the same elementwise operations, row by row), the search's and the memo's
        arrays (:mod:`mirrorsim.controls.nearest.step`) and this recall's state; :meth:`resume`
        takes it back."""
        from mirrorsim.kernels import NEAREST, RecallKernel

        dim = self.points.shape[1]
        memo, found, memo_steps = self._step.memo_arrays(self, steps, dim)
        kernel = RecallKernel(
            NEAREST,
            self.to_world(self.points),
            self.radius_sq,
            nearest=self,
            search=self._step.search_arrays(self, dim),
            memo=memo,
            found=found,
            memo_steps=memo_steps,
            record_found=not self.memo,
            decided=np.array(self.decided),
        )
        kernel.state[0]["nearest_last"] = self.last
        kernel.state[0]["indexed"] = self._index is not None
        return kernel

    def resume(self, kernel, steps: int) -> None:
        """The ``steps`` steps a compiled loop made with :meth:`kernel`'s record, as this
        recall's own (:meth:`record_compiled_steps`)."""
        state = kernel.state[0]
        self.record_compiled_steps(
            steps,
            int(state["nearest_last"]),
            int(state["searched"]),
            kernel.found if kernel.record_found else None,
            (float(kernel.decided[0]), float(kernel.decided[1])),
        )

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
