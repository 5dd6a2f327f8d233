"""Mirror activation: the network recognises the imitator's own body as it recognises the
demonstrator's (issue 12, point 1; beyond the paper, which names it in section 6).

The paper's system "is only perceptually activated": in recall a node wins for what the imitator
sees of the demonstrator. Here, each recall step, the network also recognises the imitator's *own*
state, the world's :meth:`~mirrorsim.world.World.self_stimulus` (the humanoid: its own joint
angles and velocities and its own glass, in the same 34-D frame and encoding), passed through the
same perception (the same min-max scaling, fitted on the demonstration, and the same perception
noise, drawn from a generator of its own so the demonstrator's view sees the very noise it sees
without this). Recognising it changes no action: the winner that drives the body is still the
demonstrator's.

Per recall step the trace gets ``self_winner`` (the node recognised from the imitator's own body,
-1 for none) and ``demo_node`` (the node recognised from the demonstrator: the recall's
``winner`` where a network chooses it, else the network's node for the same perception). The
measures:

* ``mirror_index``: the share of recall steps where both are the same node (neither -1);
* ``mirror_index_lag``: the same where the self node is any of the demonstrator's nodes of the
  last ``k`` steps (``mirror_lag_steps``: the imitator trails the demonstrator; ``k`` is the
  measured tracking lag, :func:`tracking_lag`);
* ``mirror_index_chance``: what ``mirror_index`` would be if the two sequences were independent
  with the same node frequencies (``sum_n p_self(n) p_demo(n)``);
* ``mirror_self_no_node_fraction``: the share of steps whose self-view wins no node.

The ``shuffled`` control gets the same measures of its own recall, ``mirror_index_shuffled`` ...,
with the learned run's ``k``. (The other controls' recalls are shared by a seed's jobs, whose
networks differ, so a self-winner kept with them would be another network's.)
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

#: The recalls that recognise the self-view: the learned mirror system's and the shuffled
#: control's (they alone are recalled by every job with its own network; the others are shared).
RECALLS = ("mirror", "shuffled")
#: The longest tracking lag searched, in recall steps (1 s of the humanoid's 2 ms steps).
MAX_LAG = 500


class SelfRecognition:
    """Recognises the imitator's own state at every recall step of one episode.

    Each step keeps the raw self-view (and what the demonstrator's node needs, :meth:`keepers`);
    :meth:`finish` perceives and recognises the whole episode at once, after it: the network is
    fixed in recall and the self-view drives nothing, so the nodes are those of step by step
    (the tests compare them), at a third of the cost (one perception call and one matrix product
    per episode instead of one of each per step).

    Args:
        network: the fixed attention network (``recognise``, and ``recognise_many`` if it has one).
        perception: the run's perception (fitted), applied to the self-view as to the
            demonstrator's.
        rng: the self-view's perception-noise generator (its own: the demonstrator's view keeps
            its draws).
        learner: the imitator; after its step it holds ``perceived``.
        from_network: whether the learner's ``winner`` is a node of ``network`` (the mirror
            system and the shuffled control), else the demonstrator's node is recognised anew.
        keep_views: keep both perceived sequences (``views``, for :func:`tracking_lag`).
    """

    def __init__(
        self,
        network: Any,
        perception: Any,
        rng: np.random.Generator,
        learner: Any,
        from_network: bool,
        keep_views: bool = False,
    ) -> None:
        self.network, self.perception, self.rng, self.learner = network, perception, rng, learner
        self.from_network, self.keep_views = from_network, keep_views
        self.own: list[np.ndarray] | np.ndarray = []
        self.seen: list[np.ndarray] | np.ndarray = []
        #: after :meth:`finish` with ``keep_views``: the perceived (self, demonstrator) sequences
        self.views: tuple[np.ndarray, np.ndarray] | None = None

    def keepers(self, self_view: Callable[[], np.ndarray]) -> tuple[Callable[[], None], Any]:
        """The two per-step calls: one right after the observation (keeps ``self_view()``, the
        raw own body at that instant), one after the learner's step (keeps what it perceived of
        the demonstrator), or None where nothing of it is needed."""
        own_append = self.own.append

        def keep_own() -> None:
            own_append(self_view())

        if not self.needs_seen:
            return keep_own, None
        seen_append, learner = self.seen.append, self.learner

        def keep_seen() -> None:
            seen_append(learner.perceived)

        return keep_own, keep_seen

    @property
    def needs_seen(self) -> bool:
        """Whether each step's perception of the demonstrator is kept (``seen``)."""
        return self.keep_views or not self.from_network

    def keep_all(self, own: np.ndarray, seen: np.ndarray | None) -> None:
        """An episode's raw self-views and perceived demonstrator, ``(T, dim)`` each, kept at
        once (a compiled recall loop's: :meth:`~mirrorsim.world.World.compiled_recall_episode`),
        in place of the per-step keepers."""
        # the arrays themselves: finish() would stack a list of their rows back into them
        self.own = own
        self.seen = [] if seen is None else seen

    def finish(self, winners: np.ndarray) -> dict[str, np.ndarray]:
        """The episode's ``self_winner`` and ``demo_node`` per step (``winners``: the recall's
        winner per step, the demonstrator's node where ``from_network``)."""
        if not len(self.own):
            empty = np.zeros(0, dtype=np.int64)
            return {"self_winner": empty, "demo_node": empty}
        x = self.perception(_rows(self.own), self.rng)
        seen = _rows(self.seen) if len(self.seen) else None
        if self.from_network:
            demo = np.asarray(winners, dtype=np.int64)
        else:
            demo = recognise_all(self.network, seen)
        if self.keep_views:
            self.views = (x, seen)
        return {"self_winner": recognise_all(self.network, x), "demo_node": demo}


def _rows(kept: list[np.ndarray] | np.ndarray) -> np.ndarray:
    """The kept per-step vectors as one ``(T, dim)`` array (kept whole by :meth:`keep_all`)."""
    return kept if isinstance(kept, np.ndarray) else np.stack(kept)


def recognise_all(network: Any, stimuli: np.ndarray) -> np.ndarray:
    """``network.recognise`` of every row of ``stimuli`` (its ``recognise_many`` where it has
    one: the GWR's is one matrix product)."""
    many = getattr(network, "recognise_many", None)
    if many is not None:
        return np.asarray(many(stimuli), dtype=np.int64)
    return np.array([network.recognise(x) for x in stimuli], dtype=np.int64)


def tracking_lag(
    self_views: Sequence[np.ndarray], demo_views: Sequence[np.ndarray], max_lag: int = MAX_LAG
) -> int:
    """The lag ``k`` (steps) at which the imitator's perceived self best matches the
    demonstrator as perceived ``k`` steps earlier: the argmin over ``0 <= k <= max_lag`` of the
    summed squared distance ``||self[t] - demo[t - k]||^2`` over every episode's steps
    ``t >= max_lag`` (one window for every ``k``, so the sums compare).

    Args:
        self_views, demo_views: per episode, the ``(T, dim)`` perceived vectors (network units).
        max_lag: the longest lag tried; cut to each episode's length less one.
    """
    pairs = [(np.asarray(s), np.asarray(d)) for s, d in zip(self_views, demo_views, strict=True)]
    longest = min(len(s) for s, _ in pairs) - 1 if pairs else 0
    max_lag = max(min(max_lag, longest), 0)
    if max_lag == 0:
        return 0
    cost = np.zeros(max_lag + 1)
    ks = np.arange(max_lag + 1)
    for s, d in pairs:
        t = len(s)
        window = s[max_lag:]  # ||a||^2 + ||b||^2 - 2 a.b, the cross terms for every k by FFT
        dd = np.r_[0.0, np.cumsum(np.einsum("ij,ij->i", d, d))]
        # sum over t in [max_lag, T) of ||d[t - k]||^2 = cumulative sums over [max_lag - k, T - k)
        cost += dd[t - ks] - dd[max_lag - ks]
        n = 1 << int(np.ceil(np.log2(2 * t)))
        fa = np.fft.rfft(window, n, axis=0)
        fb = np.fft.rfft(d, n, axis=0)
        # corr[m] = sum_i window[i] . d[i + m]; d[t - k] for t = max_lag + i is m = max_lag - k
        corr = np.fft.irfft(np.conj(fa) * fb, n, axis=0).sum(axis=1)
        cost -= 2.0 * corr[max_lag - ks]
    return int(cost.argmin())


def _matches(self_w: np.ndarray, demo_w: np.ndarray, lag: int) -> np.ndarray:
    """Per step: the self node is one of the demonstrator's nodes of steps ``t - lag .. t``."""
    hit = np.zeros(len(self_w), dtype=bool)
    for j in range(min(lag, len(self_w) - 1) + 1):
        hit[j:] |= self_w[j:] == demo_w[: len(demo_w) - j]
    return hit & (self_w >= 0)


def mirror_index(
    self_winners: Sequence[np.ndarray], demo_nodes: Sequence[np.ndarray], lag: int = 0
) -> float:
    """The share of steps, over every episode, whose self node is the demonstrator's node (of
    the same step, or with ``lag`` of the last ``lag`` steps); a -1 matches nothing."""
    hits = steps = 0
    for s, d in zip(self_winners, demo_nodes, strict=True):
        s, d = np.asarray(s), np.asarray(d)
        d = np.where(d >= 0, d, -2)  # -1 on both sides is no match
        hits += int(_matches(s, d, lag).sum())
        steps += len(s)
    return hits / steps if steps else float("nan")


def chance_index(self_winners: Sequence[np.ndarray], demo_nodes: Sequence[np.ndarray]) -> float:
    """``mirror_index`` expected of two independent sequences with these node frequencies."""
    s = np.concatenate([np.asarray(a) for a in self_winners]) if self_winners else np.zeros(0)
    d = np.concatenate([np.asarray(a) for a in demo_nodes]) if demo_nodes else np.zeros(0)
    if len(s) == 0:
        return float("nan")
    top = int(max(s.max(), d.max(), -1)) + 1
    ps = np.bincount(s[s >= 0], minlength=top) / len(s)
    pd = np.bincount(d[d >= 0], minlength=top) / len(d)
    return float(ps @ pd)


def measures(traces: Sequence[Mapping[str, np.ndarray]], lag: int) -> dict[str, float]:
    """The mirror measures of one recall (its per-episode traces), with tracking lag ``lag``."""
    s = [t["self_winner"] for t in traces]
    d = [t["demo_node"] for t in traces]
    steps = sum(len(a) for a in s)
    return {
        "mirror_index": mirror_index(s, d),
        "mirror_index_lag": mirror_index(s, d, lag),
        "mirror_index_chance": chance_index(s, d),
        "mirror_self_no_node_fraction": float(sum(int((a < 0).sum()) for a in s) / steps),
    }


def run_measures(
    traces: Sequence[Mapping[str, np.ndarray]],
    references: Mapping[str, Sequence[Mapping[str, np.ndarray]]],
    views: Sequence[tuple[np.ndarray, np.ndarray]],
) -> dict[str, float | int]:
    """Every mirror measure of a run: the learned recall's, ``mirror_lag_steps`` (measured on its
    perceived ``views``, ``(self, demonstrator)`` per episode), and each reference recall's
    that followed the self-view, as ``<measure>_<name>``."""
    lag = tracking_lag([v[0] for v in views], [v[1] for v in views])
    out: dict[str, float | int] = {**measures(traces, lag), "mirror_lag_steps": lag}
    for name, ref in references.items():
        if ref and "self_winner" in ref[0]:
            for key, value in measures(ref, lag).items():
                if key != "mirror_self_no_node_fraction":
                    out[f"{key}_{name}"] = value
    return out
