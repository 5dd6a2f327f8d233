"""The engine's steps the worlds' compiled recall loops (``plugins/*/fused.py``) call, in one
place; each lives where its Python counterpart does, written once for both:

* :func:`recognise`: :mod:`mirrorsim.engine.recognition` (the GWR's winner search, with
  :func:`~mirrorsim.engine.recognition.note_winner`, the mirror system's bookkeeping);
* :func:`remembered_or_nearest`, :func:`note_step`, :func:`search_arrays`, :func:`memo_arrays`:
  :mod:`mirrorsim.controls.nearest.step` (the ``nearest`` control's step).

:data:`DEPENDS` names the files of all of them, for a loop's ``njit(depends=...)``.
"""

from __future__ import annotations

from mirrorsim.controls.nearest import step as nearest_step
from mirrorsim.controls.nearest.step import (
    memo_arrays,
    note_step,
    remembered_or_nearest,
    search_arrays,
)
from mirrorsim.engine import recognition
from mirrorsim.engine.recognition import note_winner, recognise

__all__ = [
    "DEPENDS", "memo_arrays", "note_step", "note_winner", "recognise", "remembered_or_nearest",
    "search_arrays",
]  # fmt: skip

#: the files of the compiled functions re-exported here (and of those they inline); a loop that
#: calls them names these and this file in its own ``njit(depends=...)``
DEPENDS = tuple(
    dict.fromkeys(
        (recognition.__file__, *recognition.DEPENDS, nearest_step.__file__, *nearest_step.DEPENDS)
    )
)
