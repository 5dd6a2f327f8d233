"""A recall step's recognition, written once: which node wins a perception, and for how long.

The Python recall (:meth:`mirrorsim.gwr.GrowWhenRequired.recognise`,
:meth:`mirrorsim.engine.mirror.MirrorSystem.recall`) and the worlds' compiled recall loops
(``plugins/*/fused.py``) call these same compiled functions, so the two give the same winners by
construction, not by keeping two copies alike. Products are summed by numpy's own BLAS
(:mod:`mirrorsim.compiled.native`): :func:`recognise` gives numpy's ``weights.dot(x)`` bits, and so
:meth:`~mirrorsim.gwr.GrowWhenRequired.recognise`'s numpy form where that BLAS is not found.
"""

from __future__ import annotations

from mirrorsim.compiled import native, njit

#: the files of the compiled functions this module inlines; a loop that calls them names these
#: and this file in its own ``njit(depends=...)``
DEPENDS = (native.__file__,)


@njit(nogil=True, depends=DEPENDS)
def recognise(blas, weights, half_sq, novel_sq, x, scores):  # pragma: no cover - compiled
    """The winner of perception ``x`` among the nodes ``weights`` (``(N, dim)``, C-contiguous),
    or -1 where it is novel: the first node minimising ``half_sq_i - w_i . x`` (numpy's
    ``weights.dot(x)``: its BLAS), novel where ``x . x + 2 score`` is past ``novel_sq``
    (:func:`mirrorsim.gwr.novelty_radius_sq`). ``half_sq``: ``0.5 ||w_i||^2``; ``scores``:
    scratch of at least the nodes' count. (:meth:`~mirrorsim.gwr.GrowWhenRequired.
    recognition_arrays` gives a network's.)"""
    n = weights.shape[0]
    if n == 0:
        return -1
    xx = native.dot(blas, x, x)
    native.matvec(blas, weights, x, scores)
    best = 0
    for i in range(n):
        scores[i] = half_sq[i] - scores[i]
        if scores[i] < scores[best]:
            best = i
    return -1 if xx + 2.0 * scores[best] > novel_sq else best


@njit(nogil=True, depends=DEPENDS)
def recognise_rows(blas, weights, half_sq, novel_sq, stimuli, scores, out):  # pragma: no cover
    """:func:`recognise` of every row of ``stimuli`` (``(T, dim)``, C-contiguous) into ``out``."""
    for r in range(stimuli.shape[0]):
        out[r] = recognise(blas, weights, half_sq, novel_sq, stimuli[r], scores)


@njit(nogil=True)
def note_winner(last_winner, run_length, winner):  # pragma: no cover - compiled
    """The mirror system's bookkeeping of a recall step won by ``winner`` (-1: none), from the
    last step's winner (-1: none) and how many steps running it had won since it began
    (``run_length``, 0 on its first): this step's two, ``(last_winner, run_length)``. A schema's
    target may depend on the run length (:meth:`~mirrorsim.components.SchemaUpdate.target`'s
    ``step``)."""
    if winner < 0:
        return -1, 0
    if winner == last_winner:
        return winner, run_length + 1
    return winner, 0
