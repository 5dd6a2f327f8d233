"""The Grow When Required network (Marsland, Shapiro & Nehmzow 2002), and the paper's variant.

The attention system of the mirror system: an online, growing self-organising network that turns a
stream of perception vectors into nodes. See ``GWR.md`` for the equations; in short, for each input
``x`` after the first two (which become the two start nodes):

1. ``s``, ``t`` = best and second-best matching nodes (Euclidean);
2. the edge ``(s, t)`` is created if missing and its age set to 0;
3. activity ``a = exp(-||x - w_s||)``;
4. if ``a < novelty`` and ``h_s < firing_threshold``, a node ``r`` is inserted halfway between
   ``w_s`` and ``x``, wired to ``s`` and ``t``, and the edge ``(s, t)`` is removed;
5. otherwise ``s`` and each neighbour ``i`` of ``s`` move towards ``x`` by ``eps * h_i`` of their
   own distance, every edge of ``s`` ages by one, ``s`` and its neighbours habituate, edges older
   than ``max_age`` are removed and nodes left without an edge are removed.

``variant="marom"`` (the default, the paper's) adds frozen nodes and forgetting;
``variant="marsland"`` is the 2002 algorithm, for comparison with public implementations.

Storage is array based so one step costs a few numpy calls, whatever the network size: weights
live in a ``(capacity, dim)`` array that doubles when full, each row's half squared norm is cached
so all distances come from one matrix-vector product, and edges are stored per node *id* (stable
for life), so compacting the arrays after a deletion never has to rewrite the graph.
``learn_sequence`` runs the same rules over many inputs in one compiled loop
(:mod:`mirrorsim.gwr.kernel`); the learning phase of a run uses it.
"""

from __future__ import annotations

import math
from numbers import Integral, Real
from typing import Any

import numpy as np

from mirrorsim.errors import ConfigError, StimulusError

__all__ = ["GrowWhenRequired", "VARIANTS", "novelty_radius_sq"]

VARIANTS = ("marom", "marsland")


def novelty_radius_sq(novelty: float) -> float:
    """The squared distance past which a stimulus is novel for the activity threshold ``a_T``
    (``novelty``): ``exp(-d) < a_T`` exactly where ``d^2 > (ln a_T)^2`` (GWR.md, rule 4). Every
    recognition compares squared distances with this one number (the network's, the ``nearest``
    control's, the compiled loops')."""
    return math.log(novelty) ** 2


_STATE_VERSION = 1
# Parameters saved in state_dict (listener is not state; it is set again by whoever loads).
_PARAMS = (
    "dim",
    "novelty",
    "firing_threshold",
    "eps_b",
    "eps_n",
    "tau_b",
    "tau_n",
    "alpha",
    "h0",
    "max_age",
    "variant",
    "full_habituation",
    "forget_every",
    "forget_rate",
    "seed",
    "capacity",
)


class _Parameter:
    """A constructor parameter: readable, fixed once the network is built.

    Derived constants (rates per slot, thresholds) are computed from the parameters at
    construction, so changing one afterwards would silently do nothing; it raises instead.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name, self.private = name, "_" + name

    def __get__(self, net: Any, owner: type | None = None) -> Any:
        return self if net is None else getattr(net, self.private)

    def __set__(self, net: Any, value: Any) -> None:
        raise AttributeError(
            f"{self.name} is fixed when the network is built; build a new one, e.g. "
            f"GrowWhenRequired.from_state_dict({{**net.state_dict(), {self.name!r}: value}})."
        )


class GrowWhenRequired:
    """A Grow When Required network with habituation, novelty detection, freezing and forgetting.

    Args:
        dim: Length of the input vectors (a positive integer).
        novelty: The activity (novelty) threshold ``a_T`` in (0, 1). An input whose activity
            ``exp(-||x - w_s||)`` at its winner is below it is novel: it adds a node (if the winner
            is habituated), and ``recognise`` answers -1 for it. ``a < 0.3`` means the input lies
            more than ``-ln 0.3 = 1.2`` from every node. Default 0.3, the value the project's
            command line, docs and plug-in config use. On inputs min-max scaled to [0, 1] per
            dimension in 20 to 34 dimensions (diameter ``sqrt(dim)``, 4.5 to 5.8) 1.2 is a
            coarse grain; the paper sweeps this threshold to get networks of 5 to 60 nodes.
            Values closer to 1 give more nodes.
        firing_threshold: ``h_T``. A winner may spawn a node only once its counter is below this,
            i.e. once it has fired enough to be trusted. Must lie in ``(h0 - 1/alpha, h0]``, or no
            counter ever gets below it and the network never grows. Default 0.1 (Marsland).
        eps_b: Learning rate of the winner, in (0, 1). Default 0.1.
        eps_n: Learning rate of the winner's neighbours, ``0 < eps_n < eps_b``. Default 0.01.
        tau_b: Habituation time constant of the winner. Default 3.33 (Marsland).
        tau_n: Habituation time constant of the neighbours. Default 14.3 (Marsland).
        alpha: Habituation recovery rate. Default 1.05 (Marsland). The counters obey Marsland's
            Euler step ``h <- h + (alpha * (h0 - h) - S) / tau`` with ``S = 1`` for a node that
            fires, which decays to the asymptote ``h0 - 1/alpha`` (0.048 by default). Both time
            constants must be ``>= alpha`` so that the step decays monotonically instead of
            overshooting, and ``alpha * h0`` must exceed 1 so that the asymptote is positive
            (a negative counter would push nodes away from their inputs).
        h0: Resting value of a counter (a fresh node). Default 1.0.
        max_age: ``a_max``: an edge whose age exceeds it is removed. An integer >= 1 (the fresh
            winner-second edge has age 1 at the end of its step, see below). Default 50.
        variant: ``"marom"`` (default: the paper's, with freezing and forgetting) or
            ``"marsland"`` (the 2002 algorithm: neither).
        full_habituation: ``h_F``, marom only: a node whose counter is below it is fully habituated,
            i.e. frozen: it no longer moves and is not deleted when it loses its edges (its edges
            still age and can be removed). Must lie in ``(h0 - 1/alpha, firing_threshold)``: below
            the asymptote no node ever freezes. Default 0.06: with the default constants a steadily
            firing winner crosses ``h_T`` after 8 firings and freezes after 12 (a neighbour after
            39 and 57), so a node can still adapt for a while after it may spawn.
        forget_every: Marom only: every this many ``learn`` calls (counting every call, the two
            seeding ones included), all counters recover towards ``h0`` (see ``forget_rate``),
            which thaws frozen nodes and makes the network attentive again. 0 disables forgetting.
            Default 1000 steps.
        forget_rate: Marom only, in (0, 1]: at each forgetting event every counter moves this
            fraction of the way back to rest, ``h <- h + forget_rate * (h0 - h)``. 1 resets all
            counters. Default 0.5: a frozen node (h ~ 0.05) comes back to ~0.52, above ``h_T``, so
            it must fire again (6 times, as a winner) before it may spawn nodes.
        seed: Kept for the attention contract (every component takes the run's seed) and saved in
            ``state_dict``. The network uses no randomness: the first two inputs become the two
            start nodes, so the network is a deterministic function of its inputs. Default 0.
        capacity: Initial number of node rows allocated; the arrays double when full. Default 64.
        listener: ``None`` or an object with ``node_added(node_id, weight, x)``,
            ``node_updated(node_id, weight, x, rate)`` and ``node_removed(node_id)``; also settable
            later as the ``listener`` attribute. ``weight`` is a copy of the node's new weight and
            ``rate`` the fraction ``eps * h`` it moved by. It is told once the step that made the
            change is complete, so it always sees the network in a whole state.

    Step conventions (where Marsland's text leaves room):

    - An *insertion step* does only the insertion: the winner is neither moved nor habituated (as
      in the public reference gwr-tb) and no edge ages (Marsland's list would still age the
      winner's edges and habituate it; gwr-tb ages every edge of the network). The net effect on
      the graph: ``r`` wired to ``s`` and ``t`` with age 0, edge ``(s, t)`` gone if it existed.
    - On an *adaptation step* the edge ``(s, t)`` is reset to 0 and then every edge of ``s`` ages
      by one (Marsland's order), so the fresh edge ends the step with age 1.
    - Moves use the counters as they were before the step's habituation.
    - Nodes are removed at the moment they lose their last edge (only the winner's neighbours can);
      in the marom variant a node frozen at that moment is spared, and stays, unwired, until it is
      wired again and later loses all its edges. In the marsland variant this is exactly
      Marsland's "remove nodes without neighbours".
    - Node indices follow creation order; a removal compacts the arrays, so later indices shift.
      ``node_ids`` are stable and never reused.
    - Winner search ranks ``0.5 * ||w||^2 - w.x`` (cached norms, one matrix-vector product); the
      winner's squared distance is ``||x||^2 + 2 * that``, exact up to rounding of order
      ``1e-16 * (||w||^2 + ||x||^2)``. Ties go to the lower index. The novelty test
      ``exp(-d) < novelty`` is evaluated as the equivalent ``d^2 > (ln novelty)^2``, in ``learn``
      and ``recognise`` alike.

    All parameters are readable attributes; ``novelty`` (validated) and ``listener`` may be
    changed later, the others are fixed.

    Raises:
        ConfigError: (a ``ValueError``) for a parameter out of range, with the reason.
    """

    dim = _Parameter()
    firing_threshold = _Parameter()
    eps_b = _Parameter()
    eps_n = _Parameter()
    tau_b = _Parameter()
    tau_n = _Parameter()
    alpha = _Parameter()
    h0 = _Parameter()
    max_age = _Parameter()
    variant = _Parameter()
    full_habituation = _Parameter()
    forget_every = _Parameter()
    forget_rate = _Parameter()
    seed = _Parameter()
    capacity = _Parameter()

    # -- construction -----------------------------------------------------------------------------
    def __init__(
        self,
        dim: int,
        novelty: float = 0.3,
        *,
        firing_threshold: float = 0.1,
        eps_b: float = 0.1,
        eps_n: float = 0.01,
        tau_b: float = 3.33,
        tau_n: float = 14.3,
        alpha: float = 1.05,
        h0: float = 1.0,
        max_age: int = 50,
        variant: str = "marom",
        full_habituation: float = 0.06,
        forget_every: int = 1000,
        forget_rate: float = 0.5,
        seed: int | None = 0,
        capacity: int = 64,
        listener: Any = None,
    ) -> None:
        self._dim = _integer("dim", dim, minimum=1)
        self._shape = (self._dim,)
        self.novelty = novelty  # validated by the property setter
        self._eps_b = _number("eps_b", eps_b)
        self._eps_n = _number("eps_n", eps_n)
        if not 0.0 < eps_b < 1.0:
            raise ConfigError(f"eps_b must lie strictly between 0 and 1; got {eps_b!r}.")
        if not 0.0 < eps_n < eps_b:
            raise ConfigError(f"eps_n must satisfy 0 < eps_n < eps_b (= {eps_b!r}); got {eps_n!r}.")
        self._alpha = _number("alpha", alpha)
        self._h0 = _number("h0", h0)
        if alpha <= 0.0 or h0 <= 0.0 or alpha * h0 <= 1.0:
            raise ConfigError(
                f"alpha and h0 must be positive with alpha * h0 > 1, so that the habituation "
                f"asymptote h0 - 1/alpha is positive; got alpha={alpha!r}, h0={h0!r}."
            )
        self._tau_b = _number("tau_b", tau_b)
        self._tau_n = _number("tau_n", tau_n)
        for name, tau in (("tau_b", tau_b), ("tau_n", tau_n)):
            if tau <= 0.0:
                raise ConfigError(f"{name} must be a positive time constant; got {tau!r}.")
            if tau < alpha:
                raise ConfigError(
                    f"{name} must be >= alpha (= {alpha!r}) so that the habituation step "
                    f"h += (alpha * (h0 - h) - 1) / tau decays without overshooting; got {tau!r}."
                )
        asymptote = self.asymptote
        self._firing_threshold = _number("firing_threshold", firing_threshold)
        if not asymptote < firing_threshold <= h0:
            raise ConfigError(
                f"firing_threshold must lie in (h0 - 1/alpha, h0] = ({asymptote:.4g}, {h0!r}], "
                f"or no node ever habituates enough to spawn; got {firing_threshold!r}."
            )
        self._max_age = _integer("max_age", max_age, minimum=1)
        if variant not in VARIANTS:
            raise ConfigError(f"variant must be one of {', '.join(VARIANTS)}; got {variant!r}.")
        self._variant = variant
        self._full_habituation = _number("full_habituation", full_habituation)
        if variant == "marom" and not asymptote < full_habituation < firing_threshold:
            raise ConfigError(
                f"full_habituation must lie in (h0 - 1/alpha, firing_threshold) = "
                f"({asymptote:.4g}, {firing_threshold!r}): at or below the asymptote no node ever "
                f"freezes; got {full_habituation!r}."
            )
        self._forget_every = _integer("forget_every", forget_every, minimum=0)
        self._forget_rate = _number("forget_rate", forget_rate)
        if not 0.0 < forget_rate <= 1.0:
            raise ConfigError(f"forget_rate must lie in (0, 1]; got {forget_rate!r}.")
        self._seed = None if seed is None else _integer("seed", seed, minimum=0)
        self._capacity = _integer("capacity", capacity, minimum=2)
        self._tell_updates = False
        self.listener = listener
        # this step's node events, told to the listener once the step is complete
        self._events: list[tuple] = []

        self._marom = variant == "marom"
        # Forgetting is part of the marom variant only.
        self._forget_period = self._forget_every if self._marom else 0
        # Frozen test threshold: -inf disables freezing (marsland).
        self._h_frozen = self._full_habituation if self._marom else -math.inf
        self._allocate(self._capacity)
        self._n = 0  # live nodes, rows 0..n-1 in creation order
        self._next_id = 0  # the id the next node gets; ids are never reused
        self._steps = 0  # learn() calls so far (drives forgetting)
        # Undirected graph by node id: id -> {neighbour id: age}; both directions hold the age.
        self._adj: dict[int, dict[int, int]] = {}
        # The compiled loop's copy of the graph (neighbour lists per row), while it is the newer
        # one: see learn_sequence and _sync_graph.
        self._ks: _KernelGraph | None = None
        self._recall_scores = np.empty(0)  # recognise's scratch (a score per node)
        self._index_of = np.full(self._capacity, -1, dtype=np.intp)  # id -> row, -1 once removed

    @property
    def listener(self) -> Any:
        """Told of every node added, moved or removed (``None``: nobody)."""
        return self._listener

    @listener.setter
    def listener(self, value: Any) -> None:
        self._listener = value
        # A listener may say it needs no node_updated events (schemas that read their node).
        self._tell_updates = value is not None and getattr(value, "wants_updates", True)

    @property
    def novelty(self) -> float:
        """The activity threshold ``a_T``; may be changed (e.g. for recall), within (0, 1)."""
        return self._novelty

    @novelty.setter
    def novelty(self, value: float) -> None:
        value = _number("novelty", value)
        if not 0.0 < value < 1.0:
            raise ConfigError(f"novelty must lie strictly between 0 and 1; got {value!r}.")
        self._novelty = value
        # the hot path compares squared distances
        self._novel_sq = novelty_radius_sq(value)
        if getattr(self, "_ks", None) is not None:
            self._kernel_fp[0] = self._novel_sq

    @property
    def asymptote(self) -> float:
        """``h0 - 1/alpha``: where the counter of a node that keeps firing settles."""
        return self._h0 - 1.0 / self._alpha

    def _allocate(self, capacity: int) -> None:
        """(Re)allocate the node arrays for ``capacity`` rows, keeping the live ones."""
        n = getattr(self, "_n", 0)
        w = np.zeros((capacity, self._dim))
        half_sq = np.zeros(capacity)
        h = np.zeros(capacity)
        ids = np.zeros(capacity, dtype=np.int64)
        if n:
            w[:n] = self._w[:n]
            half_sq[:n] = self._half_sq[:n]
            h[:n] = self._h[:n]
            ids[:n] = self._ids[:n]
        self._w, self._half_sq, self._h, self._ids = w, half_sq, h, ids
        self._views(n)
        # Per-slot constants of one adaptation step: slot 0 is the winner, the rest neighbours.
        # Habituation h + (alpha*(h0 - h) - 1)/tau is applied as h * hab_a + hab_b.
        k = capacity + 1
        self._eps = np.full(k, self._eps_n)
        self._eps[0] = self._eps_b
        inv_tau = np.full(k, 1.0 / self._tau_n)
        inv_tau[0] = 1.0 / self._tau_b
        self._hab_a = 1.0 - self._alpha * inv_tau
        self._hab_b = (self._alpha * self._h0 - 1.0) * inv_tau
        # (eps, hab_a, hab_b)[:k] for each neighbourhood size k met so far
        self._slots: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    # -- the contract -----------------------------------------------------------------------------
    def learn(self, x: np.ndarray) -> int:
        """One online step on input ``x``; returns the index of the winning (or new) node.

        Raises:
            StimulusError: (a ``ValueError``) if ``x`` is not a finite vector of length ``dim``.
        """
        x, xx = self._stimulus(x)
        if self._ks is not None:  # the compiled loop ran last: take its graph back
            self._sync_graph(drop=True)
        self._steps += 1
        if self._n < 2:  # the first two inputs become the two start nodes, unwired
            index = self._add_node(x, x)
        else:
            index = self._step(x, xx)
        if self._forget_period and self._steps % self._forget_period == 0:
            self._forget()
        if self._events:
            self._tell()
        return index

    def learn_sequence(self, stimuli: np.ndarray, ids: bool = False) -> np.ndarray:
        """``learn`` each row of ``stimuli`` in turn; returns the winning (or new) node per row:
        its index then (``ids`` False), or its stable id (``ids`` True: the node each row fell in,
        whatever was removed later).

        The same network, node for node and bit for bit in weights and counters, as calling
        :meth:`learn` on each row (the tests compare them), only faster: the loop runs compiled
        (numba) when the listener needs no ``node_updated`` events. The listener is told of every
        node added or removed at the step it happens, with the network as that step left it.

        Raises:
            StimulusError: (a ``ValueError``) if ``stimuli`` is not a finite ``(T, dim)`` array; no
                row is learnt then.
        """
        X = self._stimuli(stimuli)
        if self._tell_updates or len(X) == 0 or _load_kernel() is None:
            if ids:  # learn first: it may reallocate the id array
                return np.array([self._id_of(self.learn(x)) for x in X], dtype=np.int64)
            return np.array([self.learn(x) for x in X], dtype=np.int64).reshape(len(X))
        ks = self._kernel_graph()
        winners = np.empty(len(X), dtype=np.int64)
        state = np.array([self._n, self._next_id, self._steps, -1, 0], dtype=np.int64)
        i = 0
        while i < len(X):
            start, before = i, self._ids[: self._n].copy() if ids else None
            i, code = _kernel.learn(
                X, i, self._w, self._half_sq, self._h, self._ids, self._index_of,
                ks.nbr, ks.age, ks.deg, state, self._kernel_fp, self._kernel_ip, winners,
                ks.removed,
            )  # fmt: skip
            ks.dirty = True  # the dicts are behind now (a listener reading edges syncs them)
            self._n, self._next_id, self._steps = (int(v) for v in state[:3])
            self._views(self._n)
            if ids and i > start:
                # rows are fixed within a call but its last step, which may add a node or
                # compact the rows: its winner is a row of the network it left, the rest of before
                winners[start : i - 1] = before[winners[start : i - 1]]
                winners[i - 1] = self._ids[winners[i - 1]]
            if code == _kernel.NEED_ROWS:
                self._allocate(2 * len(self._h))
                ks.grow_rows(len(self._h))
            elif code == _kernel.NEED_IDS:
                self._index_of = np.concatenate(
                    [self._index_of, np.full(len(self._index_of), -1, dtype=np.intp)]
                )
            elif code == _kernel.NEED_DEGREE:
                ks.grow_degree()
            elif code == _kernel.ADDED and self.listener is not None:
                row = int(state[_kernel.S_EVENT_ROW])
                self.listener.node_added(int(self._ids[row]), self._w[row].copy(), X[i - 1])
            elif code == _kernel.REMOVED and self.listener is not None:
                for node_id in ks.removed[: state[_kernel.S_REMOVED]].tolist():
                    self.listener.node_removed(node_id)
        return winners

    def _id_of(self, index: int) -> int:
        return int(self._ids[index])

    def recognise(self, x: np.ndarray) -> int:
        """The index of the node that best matches ``x``, or -1 if the match is novel.

        Novel means activity below ``novelty`` (or an empty network). Changes nothing.

        Raises:
            StimulusError: (a ``ValueError``) if ``x`` is not a finite vector of length ``dim``.
        """
        x, xx = self._stimulus(x)
        if self._n == 0:
            return -1
        blas = _blas()
        if (
            blas is not None
        ):  # the compiled recall loops' own function (mirrorsim.engine.recognition)
            from mirrorsim.engine.recognition import recognise

            if len(self._recall_scores) < self._n:
                self._recall_scores = np.empty(len(self._h))
            x = np.ascontiguousarray(x)
            return recognise(
                blas, self._w_live, self._half_sq_live, self._novel_sq, x, self._recall_scores
            )
        # where numpy's BLAS is not confirmed (or numba's JIT is off): the same in numpy, which
        # recognise reproduces bit for bit
        score = self._scores(x)
        s = int(score.argmin())
        return -1 if xx + 2.0 * score.item(s) > self._novel_sq else s

    def recognition_arrays(self) -> tuple[np.ndarray, np.ndarray, float]:
        """What :meth:`recognise` computes with, for a compiled recall loop that reproduces it:
        ``(weights, half_sq, novel_sq)``, the live ``(N, dim)`` weights (C-contiguous, read-only),
        ``0.5 * ||w_i||^2`` per node and :func:`novelty_radius_sq`: the arguments of
        :func:`mirrorsim.engine.recognition.recognise`, which :meth:`recognise` calls. Valid until
        the network next changes."""
        return _readonly(self._w_live), _readonly(self._half_sq_live), self._novel_sq

    def kernel(self):
        """What a compiled recall loop recognises with (:class:`mirrorsim.kernels.
        NetworkKernel`: :meth:`recognition_arrays`); None for a subclass whose ``recognise`` is
        its own."""
        if type(self).recognise is not GrowWhenRequired.recognise:
            return None
        from mirrorsim.kernels import NetworkKernel

        return NetworkKernel(*self.recognition_arrays())

    def recognise_many(self, stimuli: np.ndarray) -> np.ndarray:
        """:meth:`recognise` of every row of a ``(T, dim)`` array, in one compiled call (in one
        matrix product where numpy's BLAS is not confirmed).

        Raises:
            StimulusError: (a ``ValueError``) if ``stimuli`` is not a finite ``(T, dim)`` array.
        """
        X = self._stimuli(stimuli)
        if self._n == 0 or len(X) == 0:
            return np.full(len(X), -1, dtype=np.int64)
        blas = _blas()
        if blas is not None:  # recognise's own function, row by row (mirrorsim.engine.recognition)
            from mirrorsim.engine.recognition import recognise_rows

            out = np.empty(len(X), dtype=np.int64)
            scores = np.empty(self._n)
            recognise_rows(blas, self._w_live, self._half_sq_live, self._novel_sq, X, scores, out)
            return out
        scores = self._half_sq_live - X @ self._w_live.T
        best = scores.argmin(axis=1)
        xx = np.einsum("ij,ij->i", X, X)
        novel = xx + 2.0 * scores[np.arange(len(X)), best] > self._novel_sq
        return np.where(novel, -1, best).astype(np.int64)

    def activity(self, x: np.ndarray) -> float:
        """``exp(-distance from x to its best-matching node)``; 0.0 for an empty network."""
        x, xx = self._stimulus(x)
        if self._n == 0:
            return 0.0
        # ||x - w||^2 = ||x||^2 + 2 * score; rounding can make a near-zero one slightly negative.
        return math.exp(-math.sqrt(max(xx + 2.0 * self._scores(x).min().item(), 0.0)))

    def __len__(self) -> int:
        return self._n

    # -- views ------------------------------------------------------------------------------------
    @property
    def weights(self) -> np.ndarray:
        """``(N, dim)`` read-only view of the node weights, in creation order."""
        return _readonly(self._w[: self._n])

    @property
    def habituation(self) -> np.ndarray:
        """``(N,)`` read-only view of the habituation counters."""
        return _readonly(self._h[: self._n])

    @property
    def node_ids(self) -> np.ndarray:
        """``(N,)`` read-only view of the stable node ids (int64, increasing with creation)."""
        return _readonly(self._ids[: self._n])

    @property
    def frozen(self) -> np.ndarray:
        """``(N,)`` bool: fully habituated (counter below ``full_habituation``; marom only)."""
        return self._h[: self._n] < self._h_frozen

    @property
    def attentive(self) -> bool:
        """Whether some node still attends to its inputs.

        Marom: some node is not frozen. Marsland: some counter is at or above ``firing_threshold``.
        An empty network is attentive (it takes any input).
        """
        if self._n == 0:
            return True
        limit = self._full_habituation if self._marom else self._firing_threshold
        return bool((self._h[: self._n] >= limit).any())

    @property
    def edges(self) -> np.ndarray:
        """``(E, 2)`` int64 node-index pairs ``i < j``, sorted."""
        return self._edge_table()[0]

    @property
    def edge_ages(self) -> np.ndarray:
        """``(E,)`` int64 ages, in the order of ``edges``."""
        return self._edge_table()[1]

    @property
    def steps(self) -> int:
        """Number of ``learn`` calls so far."""
        return self._steps

    def _kernel_graph(self) -> _KernelGraph:
        """The compiled loop's graph, built from the dicts unless it is already the current one."""
        if self._ks is None:
            self._ks = _KernelGraph.from_adjacency(self._adj, self._index_of, len(self._h))
            consts = (
                self._novel_sq, self._firing_threshold, self._eps[0], self._eps[1],
                self._hab_a[0], self._hab_b[0], self._hab_a[1], self._hab_b[1],
                self._h_frozen, self._forget_rate, self._h0,
            )  # fmt: skip
            self._kernel_fp = np.array(consts, dtype=np.float64)
            self._kernel_ip = np.array([self._max_age, self._forget_period], dtype=np.int64)
        return self._ks

    def _sync_graph(self, drop: bool = False) -> None:
        """Bring the dicts up to date with the compiled loop's graph (``drop``: and forget it, as
        the step-by-step code is about to change the dicts)."""
        ks = self._ks
        if ks is None:
            return
        if ks.dirty:
            self._adj = ks.to_adjacency(self._ids, self._n)
            ks.dirty = False
        if drop:
            self._ks = None

    def _edge_table(self) -> tuple[np.ndarray, np.ndarray]:
        self._sync_graph()
        index_of = self._index_of
        # Ids grow with creation order and compaction keeps that order, so id a < id b exactly when
        # index a < index b: listing each edge from its lower id gives pairs i < j.
        rows = sorted(
            (int(index_of[a]), int(index_of[b]), age)
            for a, nbrs in self._adj.items()
            for b, age in nbrs.items()
            if a < b
        )
        table = np.array(rows, dtype=np.int64).reshape(-1, 3)
        return table[:, :2].copy(), table[:, 2].copy()

    def _views(self, n: int) -> None:
        """Views of the live rows, for the winner search (slicing every step costs as much as a
        small multiply); refreshed whenever the node count or the storage changes."""
        self._w_live = self._w[:n]
        self._half_sq_live = self._half_sq[:n]

    # -- one step ---------------------------------------------------------------------------------
    def _step(self, x: np.ndarray, xx: float) -> int:
        """Rules 1-8 for a network of at least two nodes."""
        score = self._half_sq_live - self._w_live.dot(x)  # _scores, inlined: the hot path
        s = int(score.argmin())
        score_s = score.item(s)
        score[s] = math.inf  # (a fresh array) so the next argmin is the second best
        t = int(score.argmin())
        # Novel (activity exp(-d) below a_T, i.e. d^2 above (ln a_T)^2) and habituated: insert.
        if xx + 2.0 * score_s > self._novel_sq and self._h.item(s) < self._firing_threshold:
            return self._insert(s, t, x)
        return self._adapt(s, t, x)

    def _scores(self, x: np.ndarray) -> np.ndarray:
        """``0.5 * (||x - w_i||^2 - ||x||^2)`` for every live node: one matrix-vector product."""
        return self._half_sq_live - self._w_live.dot(x)

    def _insert(self, s: int, t: int, x: np.ndarray) -> int:
        """Rule 4: a node halfway between the winner and the input, wired to winner and second."""
        adj, ids = self._adj, self._ids
        sid, tid = ids.item(s), ids.item(t)
        # Rule 2 would create or refresh (s, t); rule 4 removes it again: net effect, it is gone.
        adj[sid].pop(tid, None)
        adj[tid].pop(sid, None)
        r = self._add_node((self._w[s] + x) / 2.0, x)
        rid = self._next_id - 1
        adj[rid][sid] = adj[sid][rid] = 0
        adj[rid][tid] = adj[tid][rid] = 0
        return r

    def _adapt(self, s: int, t: int, x: np.ndarray) -> int:
        """Rules 2 and 5-8: refresh (s, t), move, habituate, age, prune."""
        adj, ids = self._adj, self._ids
        sid, tid = ids.item(s), ids.item(t)
        adj_s = adj[sid]
        adj_s[tid] = adj[tid][sid] = 0  # rule 2: create or refresh
        # Rows to update: the winner, then its neighbours (t among them).
        self._move_and_habituate(self._index_of[np.array([sid, *adj_s])], x)
        # Rule 6, then the edge half of rule 8: only the winner's edges age.
        max_age = self._max_age
        dead = []
        for j, age in adj_s.items():  # (assigning existing keys while iterating is allowed)
            age += 1
            adj_s[j] = adj[j][sid] = age
            if age > max_age:
                dead.append(j)
        if dead:
            self._prune(sid, dead)
            return int(self._index_of[sid])  # earlier rows may have gone
        return s

    def _move_and_habituate(self, rows: np.ndarray, x: np.ndarray) -> None:
        """Rules 5 and 7 for ``rows`` = [winner, neighbours...].

        Each node moves by its own ``eps * h`` along its own difference ``x - w_i``; frozen nodes
        (marom) get rate 0, which leaves their weights bit for bit unchanged. Then each counter
        takes one Euler step towards the asymptote. Written as few numpy calls as possible: at the
        size of a GWR neighbourhood their fixed cost is the whole cost.
        """
        k = len(rows)
        slots = self._slots.get(k)
        if slots is None:  # views cached per size: slicing costs as much as a small multiply
            slots = self._slots[k] = (self._eps[:k], self._hab_a[:k], self._hab_b[:k])
        eps, hab_a, hab_b = slots
        h = self._h[rows]
        rate = h * eps
        moving = True
        if self._marom:
            counters = h.tolist()  # Python min/max over a handful of floats beat numpy reductions
            if max(counters) < self._h_frozen:
                moving = False  # all frozen (common once a network has settled): skip the move
            elif min(counters) < self._h_frozen:
                rate[h < self._h_frozen] = 0.0
        if moving:
            w = self._w.take(rows, 0)
            w += rate[:, None] * (x - w)
            self._w[rows] = w
            self._half_sq[rows] = 0.5 * _row_dot(w, w)
            if self._tell_updates:
                self._tell_moved(rows, w, x, rate)
        h *= hab_a
        h += hab_b
        self._h[rows] = h

    def _tell_moved(self, rows: np.ndarray, w: np.ndarray, x: np.ndarray, rate: np.ndarray) -> None:
        # ``w`` is this step's own copy of the moved rows (``take``), never written again: its rows
        # can be handed out without copying.
        ids, events = self._ids, self._events
        for i, (row, r) in enumerate(zip(rows.tolist(), rate.tolist(), strict=True)):
            if r:
                events.append(("node_updated", ids.item(row), w[i], x, r))

    def _prune(self, sid: int, dead: list[int]) -> None:
        """The rest of rule 8: drop the winner's over-age edges, then nodes they left unwired."""
        adj = self._adj
        adj_s = adj[sid]
        for j in dead:
            del adj_s[j]
            del adj[j][sid]
        h, index_of, h_frozen = self._h, self._index_of, self._h_frozen
        # The winner keeps its fresh edge to t (age 1 <= max_age), so only neighbours can be left
        # unwired; a frozen one (marom) is spared.
        orphans = [j for j in dead if not adj[j] and not h[index_of[j]] < h_frozen]
        if orphans:
            self._remove(orphans)

    def _forget(self) -> None:
        """Marom forgetting: every counter recovers part of the way to rest (thaws frozen nodes)."""
        h = self._h[: self._n]
        h += self._forget_rate * (self._h0 - h)

    # -- node bookkeeping -------------------------------------------------------------------------
    def _add_node(self, weight: np.ndarray, x: np.ndarray) -> int:
        """Append a node at rest (h = h0) with no edges; returns its index."""
        n = self._n
        if n == len(self._h):
            self._allocate(2 * len(self._h))
        node_id = self._next_id
        self._next_id += 1
        if node_id == len(self._index_of):
            self._index_of = np.concatenate(
                [self._index_of, np.full(len(self._index_of), -1, dtype=np.intp)]
            )
        self._w[n] = weight
        self._half_sq[n : n + 1] = 0.5 * _row_dot(self._w[n : n + 1], self._w[n : n + 1])
        self._h[n] = self._h0
        self._ids[n] = node_id
        self._index_of[node_id] = n
        self._adj[node_id] = {}
        self._n = n + 1
        self._views(n + 1)
        if self.listener is not None:
            self._events.append(("node_added", node_id, self._w[n].copy(), x))
        return n

    def _remove(self, node_ids: list[int]) -> None:
        """Delete unwired nodes and compact the arrays, keeping creation order."""
        n = self._n
        keep = np.ones(n, dtype=bool)
        keep[self._index_of[node_ids]] = False
        m = int(keep.sum())
        for array in (self._w, self._half_sq, self._h, self._ids):
            array[:m] = array[:n][keep]
        self._index_of[node_ids] = -1
        self._index_of[self._ids[:m]] = np.arange(m)
        self._n = m
        self._views(m)
        for node_id in node_ids:
            del self._adj[node_id]
        if self.listener is not None:
            self._events.extend(("node_removed", node_id) for node_id in node_ids)

    def _tell(self) -> None:
        """Tell the listener this step's node events, in the order they happened."""
        events, listener = self._events, self.listener
        self._events = []
        for name, *args in events:
            getattr(listener, name)(*args)

    def _stimuli(self, stimuli: Any) -> np.ndarray:
        """Check a sequence of inputs; returns it as a C-contiguous float64 ``(T, dim)`` array."""
        X = _as_vector(stimuli, self._dim)
        if X.ndim != 2 or X.shape[1] != self._dim:
            raise StimulusError(
                f"the stimuli must be an array of shape (steps, {self._dim}); got shape {X.shape}."
            )
        if not np.isfinite(X).all():
            row = int(np.flatnonzero(~np.isfinite(X).all(axis=1))[0])
            try:
                _check_finite(X[row])
            except StimulusError as error:
                raise StimulusError(f"stimulus {row}: {error}") from None
        return np.ascontiguousarray(X)

    def _stimulus(self, x: Any) -> tuple[np.ndarray, float]:
        """Check an input; returns it as a float64 vector, and its squared norm."""
        if type(x) is not np.ndarray or x.dtype != np.float64:
            x = _as_vector(x, self._dim)
        if x.shape != self._shape:
            raise StimulusError(
                f"the stimulus must be a vector of length {self._dim}; got shape {x.shape}."
            )
        xx = x.dot(x).item()
        # A NaN or inf anywhere makes ||x||^2 non-finite; only then look closer (a huge finite x
        # can overflow the square and is accepted).
        if not math.isfinite(xx):
            _check_finite(x)
        return x, xx

    # -- saving -----------------------------------------------------------------------------------
    def state_dict(self) -> dict[str, Any]:
        """The whole state as a plain dict of numpy arrays and scalar parameters.

        Suitable for ``np.savez`` (``network.npz``). Keys: the constructor parameters, ``weights``,
        ``habituation``, ``frozen`` (derived, for readers), ``node_ids``, ``edges`` (index pairs),
        ``edge_ages``, ``next_id``, ``steps``, ``version``. ``from_state_dict`` restores it exactly.
        """
        edges, ages = self._edge_table()
        state: dict[str, Any] = {name: getattr(self, name) for name in _PARAMS}
        state.update(
            version=_STATE_VERSION,
            weights=self.weights.copy(),
            habituation=self.habituation.copy(),
            frozen=self.frozen,
            node_ids=self.node_ids.copy(),
            edges=edges,
            edge_ages=ages,
            next_id=self._next_id,
            steps=self._steps,
        )
        return state

    @classmethod
    def from_state_dict(cls, state: dict[str, Any], listener: Any = None) -> GrowWhenRequired:
        """Rebuild a network saved by :meth:`state_dict` (also from ``np.load`` of an npz).

        Raises:
            ConfigError: (a ``ValueError``) if a parameter or array is missing or inconsistent.
        """
        missing = [k for k in (*_PARAMS, "weights", "habituation", "node_ids") if k not in state]
        missing += [k for k in ("edges", "edge_ages", "next_id", "steps") if k not in state]
        if missing:
            raise ConfigError(f"the network state lacks {', '.join(missing)}.")
        version = _scalar(state.get("version", _STATE_VERSION))
        if version != _STATE_VERSION:
            raise ConfigError(
                f"the network state has format version {version!r}; this mirrorsim reads "
                f"version {_STATE_VERSION}."
            )
        params = {name: _scalar(state[name]) for name in _PARAMS}
        net = cls(**params, listener=None)
        weights = np.array(state["weights"], dtype=np.float64)
        h = np.array(state["habituation"], dtype=np.float64)
        ids = np.array(state["node_ids"], dtype=np.int64)
        edges = np.array(state["edges"], dtype=np.int64).reshape(-1, 2)
        ages = np.array(state["edge_ages"], dtype=np.int64).reshape(-1)
        next_id, steps = int(_scalar(state["next_id"])), int(_scalar(state["steps"]))
        n = len(ids)
        if (
            weights.shape != (n, net.dim)
            or h.shape != (n,)
            or len(ages) != len(edges)
            or not np.isfinite(weights).all()
            or not np.isfinite(h).all()
        ):
            raise ConfigError(
                "the network state's weights, habituation, node_ids and edges do not match in "
                f"shape (dim={net.dim}) or hold NaN or inf."
            )
        if n and ((np.diff(ids) <= 0).any() or ids[0] < 0 or ids[-1] >= next_id):
            raise ConfigError("the network state's node_ids must increase and lie below next_id.")
        if len(edges) and (
            (edges[:, 0] >= edges[:, 1]).any() or edges.min() < 0 or edges.max() >= n
        ):
            raise ConfigError("the network state's edges must be index pairs i < j of live nodes.")
        net._allocate(max(net.capacity, 1 << max(n - 1, 1).bit_length()))
        net._index_of = np.full(max(len(net._h), next_id), -1, dtype=np.intp)
        net._w[:n] = weights
        net._half_sq[:n] = 0.5 * _row_dot(net._w[:n], net._w[:n])
        net._h[:n] = h
        net._ids[:n] = ids
        net._index_of[ids] = np.arange(n)
        net._n, net._next_id, net._steps = n, next_id, steps
        net._views(n)
        net._adj = {int(i): {} for i in ids}
        for (i, j), age in zip(edges.tolist(), ages.tolist(), strict=True):
            a, b = int(ids[i]), int(ids[j])
            net._adj[a][b] = net._adj[b][a] = int(age)
        net.listener = listener
        return net

    def __repr__(self) -> str:
        self._sync_graph()
        return (
            f"GrowWhenRequired(dim={self.dim}, novelty={self.novelty}, variant={self.variant!r}, "
            f"nodes={self._n}, edges={sum(map(len, self._adj.values())) // 2})"
        )


# -- helpers -------------------------------------------------------------------------------------
def _blas() -> Any:
    """numpy's own BLAS for the compiled recognition (:func:`mirrorsim.compiled.native.numpy_blas`),
    or None; looked up at the first recognition (numba is imported then, not with this module)."""
    global _numpy_blas
    if _numpy_blas is False:
        from mirrorsim.compiled.native import numpy_blas

        _numpy_blas = numpy_blas()
    return _numpy_blas


_numpy_blas: Any = False  # not looked up yet


def _load_kernel() -> Any:
    """The compiled loop's module (numba takes a while to import: only once it is needed)."""
    global _kernel
    if _kernel is False:
        try:
            from mirrorsim.gwr import kernel as module
        except ImportError:  # pragma: no cover - numba missing: learn_sequence loops over learn
            module = None
        _kernel = module
    return _kernel


_kernel: Any = False  # not loaded yet


class _KernelGraph:
    """The graph as the compiled loop keeps it: per row, neighbour ids and ages, in edge order."""

    def __init__(self, rows: int, degree: int) -> None:
        self.nbr = np.zeros((rows, degree), dtype=np.int64)
        self.age = np.zeros((rows, degree), dtype=np.int64)
        self.deg = np.zeros(rows, dtype=np.int64)
        self.removed = np.zeros(degree, dtype=np.int64)  # the loop's scratch: dead, then removed
        self.dirty = False

    @classmethod
    def from_adjacency(
        cls, adj: dict[int, dict[int, int]], index_of: np.ndarray, rows: int
    ) -> _KernelGraph:
        most = max((len(nbrs) for nbrs in adj.values()), default=0)
        graph = cls(rows, max(4, 1 << most.bit_length()))
        for node_id, nbrs in adj.items():
            row, d = int(index_of[node_id]), len(nbrs)
            graph.deg[row] = d
            graph.nbr[row, :d] = list(nbrs)
            graph.age[row, :d] = list(nbrs.values())
        return graph

    def to_adjacency(self, ids: np.ndarray, n: int) -> dict[int, dict[int, int]]:
        graph = {}
        for r in range(n):
            d = self.deg[r]
            graph[int(ids[r])] = dict(
                zip(self.nbr[r, :d].tolist(), self.age[r, :d].tolist(), strict=True)
            )
        return graph

    def grow_rows(self, rows: int) -> None:
        extra = rows - len(self.deg)
        self.nbr = np.concatenate([self.nbr, np.zeros((extra, self.nbr.shape[1]), np.int64)])
        self.age = np.concatenate([self.age, np.zeros((extra, self.age.shape[1]), np.int64)])
        self.deg = np.concatenate([self.deg, np.zeros(extra, np.int64)])

    def grow_degree(self) -> None:
        k = self.nbr.shape[1]
        self.nbr = np.concatenate([self.nbr, np.zeros_like(self.nbr)], axis=1)
        self.age = np.concatenate([self.age, np.zeros_like(self.age)], axis=1)
        self.removed = np.zeros(2 * k, dtype=np.int64)


try:  # numpy >= 2.0: one gufunc call, the cheapest row-wise dot product at these sizes
    from numpy import vecdot as _row_dot
except ImportError:  # pragma: no cover - numpy 1.26

    def _row_dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", a, b)


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite real number; got {value!r}.")
    return float(value)


def _integer(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, Integral) or value < minimum:
        raise ConfigError(f"{name} must be an integer >= {minimum}; got {value!r}.")
    return int(value)


def _scalar(value: Any) -> Any:
    """A parameter from a state dict: plain, or a 0-d array as ``np.load`` gives it back."""
    if isinstance(value, np.ndarray):
        if value.shape != ():
            raise ConfigError(f"a network parameter in the state must be a scalar; got {value!r}.")
        value = value.item()
    return value


def _readonly(view: np.ndarray) -> np.ndarray:
    view.flags.writeable = False
    return view


def _as_vector(x: Any, dim: int) -> np.ndarray:
    """Convert a stimulus to a float64 array, refusing what is not real numbers."""
    if isinstance(x, np.ndarray) and x.dtype.kind not in "biuf":
        raise StimulusError(
            f"the stimulus must hold real numbers (a vector of length {dim}); got dtype {x.dtype}."
        )
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise StimulusError(
            f"the stimulus must be a vector of {dim} real numbers; could not convert it ({error})."
        ) from None


def _check_finite(x: np.ndarray) -> None:
    nan = np.flatnonzero(np.isnan(x))
    inf = np.flatnonzero(np.isinf(x))
    problems = []
    if len(nan):
        problems.append(f"NaN at index {', '.join(map(str, nan[:5]))}")
    if len(inf):
        problems.append(f"inf at index {', '.join(map(str, inf[:5]))}")
    if problems:
        raise StimulusError(f"the stimulus holds {' and '.join(problems)}; it must be finite.")
