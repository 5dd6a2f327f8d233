"""The ``nearest`` control's memo: an earlier recall's perceptions and their nearest stimuli.

A seed's first ``nearest`` recall keeps, per episode, what it perceived and found
(:meth:`~mirrorsim.controls.nearest.recaller.NearestRecall.memo_out`); the seed's later jobs read it
from their shared results (:mod:`mirrorsim.controls.nearest.sharing`) and take each step whose
perception is the remembered one bit for bit without searching. :func:`checked_memo` makes sure a
memo read from disk fits the learnt stimuli before anything (a compiled loop, unchecked) indexes
with it.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from mirrorsim.store.damaged_files import UNREADABLE, discard, identity


def checked_memo(memo: Mapping[str, np.ndarray] | None, points: np.ndarray) -> dict:
    """``memo`` (:meth:`NearestRecall.memo_out` of an earlier recall, read from its shared file)
    as a dict, or an empty one when it does not read or does not fit ``points``: every episode's
    perceptions ``(T, dim)``, rows ``(T,)`` of ``points`` and squared distances ``(T,)`` (the
    compiled recall loops index ``points`` with those rows unchecked). A shared file that does
    not fit is removed (said in a warning); a memo given in memory raises ``ValueError``."""
    if not memo:
        return {}
    path = getattr(memo, "path", None)
    known = None if path is None else identity(path)
    try:
        out = {name: np.asarray(memo[name]) for name in memo}
        for name, xs in out.items():
            kind, _, ep = name.partition("/")
            if kind != "x":
                if kind not in ("i", "d") or f"x/{ep}" not in out:
                    raise KeyError(f"{name} without x/{ep}")
                continue
            rows, dists = out[f"i/{ep}"], out[f"d/{ep}"]
            n = len(xs)
            if (
                xs.ndim != 2
                or xs.shape[1] != points.shape[1]
                or rows.shape != (n,)
                or dists.shape != (n,)
                or not np.issubdtype(xs.dtype, np.floating)
                or not np.issubdtype(rows.dtype, np.integer)
                or not np.issubdtype(dists.dtype, np.floating)
                or (n and (rows.min() < 0 or rows.max() >= len(points)))
            ):
                raise ValueError(f"episode {ep} does not fit the {len(points)} learnt stimuli")
    except UNREADABLE as exc:
        if path is None:
            raise ValueError(f"the nearest control's memo does not fit: {exc}") from None
        discard(Path(path), known, exc)
        return {}
    return out
