"""What a component hands a world's compiled recall loop: its kernel, a typed record.

A world's compiled recall loop (``plugins/b21/fused.py``, ``plugins/humanoid/fused.py``) runs a
recall episode's steps in one compiled call. It is assembled from what the learner's components
*declare*, never from their types or private attributes: each component that can be compiled
offers a record of what the loop computes with, by an optional method of its interface, and a
component that offers none keeps the generic (Python) step loop, said once in the run's log.

=====================  ======================================  ===============================
 component             declares (optional method)              the record
=====================  ======================================  ===============================
 perception            ``kernel()``                            :class:`PerceptionKernel`
 attention network     ``kernel()``                            :class:`NetworkKernel`
 schema update         ``kernel(schemas, weights)``            each node's fixed target
 recaller              ``kernel(steps)``, ``resume(k, steps)``  :class:`RecallKernel`, or
                                                               one a world's loop takes (the
                                                               humanoid's takes the
                                                               ``ClonedTargetsKernel`` of
                                                               the cloned targets,
                                                               :mod:`mirrorsim.cloning.
                                                               drivers`)
 inverse model         ``kernel()``                            the world's own record (the
                                                               B21's ``rules.RulesKernel``,
                                                               the humanoid's ``PIDKernel``)
 a baseline's          ``kernel()`` (a cloned one's            the world's own (the B21's
 controller            ``resume(k, steps)`` too)               ``FollowerKernel``, its
                                                               wanderer), or the cloned
                                                               commands' ``ClonedKernel``
                                                               (:mod:`mirrorsim.cloning.
                                                               drivers`)
=====================  ======================================  ===============================

State is handed over and given back explicitly (Brax's ``step(state, action) -> state`` is the
model): a :class:`RecallKernel` carries its recaller's state in :attr:`RecallKernel.state` (one
record of :data:`RECALL_STATE`) and in its arrays; the loop changes them in place and, when the
episode is over, hands the kernel back, ``recaller.resume(kernel, steps)``, which takes the
state into the recaller as its own steps would have left it. :func:`imitator_kernels` asks an
imitator's components in the order the loops need (the recaller last: a recaller may draw the
episode's random numbers when it declares).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mirrorsim.compiled import records

#: :attr:`RecallKernel.mode`: a network recognises the perception (its winner's target), a table
#: of each step's target (a control that does not read the perception), or the ``nearest``
#: control's search of every learnt stimulus. A world's loop may number its own modes after these.
NETWORK, TABLE, NEAREST = range(3)

#: a recaller's state, as a compiled loop reads and writes it: the mirror system's last winner
#: and how long it has been winning (:func:`mirrorsim.engine.recognition.note_winner`); the
#: ``nearest`` control's last match, its searches this episode, and whether its index is built
RECALL_STATE = np.dtype(
    [(name, np.int64) for name in ("last_winner", "run_length", "nearest_last", "searched",
                                   "indexed")]
)  # fmt: skip


@dataclass(eq=False)
class PerceptionKernel:
    """A perception the loops compute: ``x = (s - lo) / span``, plus ``sd`` times one
    ``standard_normal(dim)`` draw of the learner's generator a step where ``sd > 0``; a stimulus
    holding a NaN or inf raises :class:`~mirrorsim.errors.StimulusError`. The arithmetic is the
    ``minmax`` perception's ``minmax_step`` (``plugins/perception.py``), which the loops call; a
    perception that declares this record promises that its ``__call__`` computes exactly that."""

    lo: np.ndarray
    span: np.ndarray
    sd: float

    def __post_init__(self) -> None:
        self.lo = np.ascontiguousarray(self.lo, dtype=float)
        self.span = np.ascontiguousarray(self.span, dtype=float)
        self.sd = float(self.sd)

    @property
    def dim(self) -> int:
        return int(self.lo.shape[0])


@dataclass(eq=False)
class NetworkKernel:
    """A network's recognition as :func:`mirrorsim.engine.recognition.recognise` computes it: the
    ``(N, dim)`` node weights (C-contiguous), ``0.5 ||w_i||^2`` per node and the squared novelty
    radius (:meth:`mirrorsim.gwr.GrowWhenRequired.recognition_arrays`). Valid while the network
    does not change (recall)."""

    weights: np.ndarray
    half_sq: np.ndarray
    novel_sq: float


@dataclass(eq=False)
class RecallKernel:
    """What turns a perception into a target in a compiled loop, for one recall episode, and the
    recaller's state, handed over and given back (:meth:`Recaller.resume`).

    Attributes:
        mode: :data:`NETWORK`, :data:`TABLE` or :data:`NEAREST`.
        targets: ``(K, dim)``, world units: each target a step may hand the inverse model (a
            network's: its nodes' ``coupling``-ed targets by node; a table's: its rows; the
            ``nearest`` control's: every learnt stimulus).
        novel_sq: the squared novelty radius (a network's, the ``nearest`` control's).
        weights, half_sq: the network's (:class:`NetworkKernel`), placeholders otherwise.
        coupling: node ``i``'s target is ``targets[coupling[i]]`` (at least one entry).
        rows: a table's target row of each step (at least one entry).
        nearest: the ``nearest`` control (its search and memo arrays: :attr:`search`,
            :attr:`memo`, :attr:`found`, :attr:`memo_steps`, :attr:`decided`), or None.
        state: one record of :data:`RECALL_STATE`, changed in place by the loop.
    """

    mode: int
    targets: np.ndarray
    novel_sq: float = 0.0
    weights: np.ndarray | None = None
    half_sq: np.ndarray | None = None
    coupling: np.ndarray | None = None
    rows: np.ndarray | None = None
    nearest: Any = None
    state: np.ndarray = field(default_factory=lambda: records(np.zeros(1, dtype=RECALL_STATE)))
    #: the ``nearest`` control's arrays (:mod:`mirrorsim.controls.nearest.step`; placeholders
    #: otherwise)
    search: tuple = ()
    memo: tuple = ()
    found: tuple = ()
    memo_steps: int = 0
    record_found: bool = False
    decided: np.ndarray = field(default_factory=lambda: np.array([-np.inf, np.inf]))

    def __post_init__(self) -> None:
        self.targets = np.ascontiguousarray(self.targets, dtype=float)
        dim = self.targets.shape[1]
        if self.weights is None:
            self.weights, self.half_sq = np.zeros((0, dim)), np.zeros(0)
        # read-only views whatever was given (a frozen network's are read-only, the placeholders
        # were not): numba types the two apart, and a loop would compile once for each
        self.weights = _read_only(np.ascontiguousarray(self.weights))
        self.half_sq = _read_only(np.ascontiguousarray(self.half_sq))
        n = len(self.weights)
        if self.coupling is None:
            self.coupling = np.arange(max(n, 1), dtype=np.int64)
        if self.rows is None:
            self.rows = np.zeros(1, dtype=np.int64)
        self.novel_sq = float(self.novel_sq)
        self.state[0]["last_winner"] = self.state[0]["nearest_last"] = -1
        if not self.search or not self.memo:  # placeholders (numba wants the same types)
            from mirrorsim.controls.nearest.step import memo_arrays, search_arrays

            if not self.search:
                self.search = search_arrays(None, dim)
            if not self.memo:
                self.memo, self.found, self.memo_steps = memo_arrays(None, 1, dim)

    @property
    def dim(self) -> int:
        return int(self.targets.shape[1])

    def target(self, k: int) -> np.ndarray:
        """Target row ``k`` (world units): what the inverse model is handed."""
        return self.targets[k]

    def rows_asked(self, winners: np.ndarray) -> np.ndarray:
        """The target row each step asked for, in step order, from the steps' winners (-1:
        none, then no target; a table's steps always ask)."""
        if self.mode == TABLE:
            return self.rows[: len(winners)]
        won = winners[winners >= 0]
        return self.coupling[won] if self.mode == NETWORK else won

    def index(self) -> tuple:
        """Build the ``nearest`` control's search index (a perception its memo does not
        answer), as its Python step builds it; its new search arrays (:attr:`search`)."""
        self.nearest.index  # noqa: B018 - built on first use
        from mirrorsim.controls.nearest.step import search_arrays

        self.search = search_arrays(self.nearest, self.dim)
        self.state[0]["indexed"] = 1
        return self.search


def declared(component: Any, *args: Any) -> Any:
    """``component.kernel(*args)``, or None for a component that declares none (no ``kernel``
    method, or it answers None)."""
    kernel = getattr(component, "kernel", None)
    return None if kernel is None else kernel(*args)


def _name(component: Any) -> str:
    return type(component).__name__


def imitator_kernels(
    learner: Any,
    steps: int,
    inverse_model_kernel: type,
    accept: Callable[[PerceptionKernel, Any], str | None] | None = None,
    recall_kernels: tuple[type, ...] = (RecallKernel,),
) -> tuple[PerceptionKernel, Any, Any] | str:
    """The kernels of an imitator's perception, inverse model and recaller for a compiled loop
    of ``steps`` steps, or what keeps the Python loop, in words: the first component that
    declares no kernel, or one this loop does not take (the inverse model's must be an
    ``inverse_model_kernel``, the recaller's one of ``recall_kernels``, a
    :class:`RecallKernel` unless the loop takes others; ``accept(perception's, inverse
    model's)`` says what else the world finds amiss, or None). The recaller is asked last, once
    nothing else can turn the loop down: its ``kernel`` may draw the episode's numbers
    (``snapshot``'s)."""
    perception, im, recaller = learner.perception, learner.inverse_model, learner.recaller
    pk = declared(perception)
    if not isinstance(pk, PerceptionKernel):
        return f"the perception {_name(perception)!r} declares no compiled kernel"
    ik = declared(im)
    if not isinstance(ik, inverse_model_kernel):
        return f"the inverse model {_name(im)!r} declares no compiled kernel for this world"
    amiss = None if accept is None else accept(pk, ik)
    if amiss is not None:
        return amiss
    rk = declared(recaller, steps) if getattr(recaller, "resume", None) is not None else None
    if not isinstance(rk, recall_kernels):
        undeclared = getattr(recaller, "undeclared", None)
        who = None if undeclared is None else undeclared()
        return f"{who or f'the recaller {_name(recaller)!r}'} declares no compiled kernel"
    return pk, ik, rk


def _read_only(array: np.ndarray) -> np.ndarray:
    """A read-only view of ``array`` (``array`` itself unchanged)."""
    view = array.view()
    view.flags.writeable = False
    return view
