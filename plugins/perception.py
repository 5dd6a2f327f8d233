"""Built-in perception: ``minmax`` scaling of the raw stimulus, plus fresh noise per repetition.

Scaling (the same rule for every world, so one novelty threshold means roughly the same thing in
both; the paper is silent on it). Each dimension ``i`` is shifted by its minimum over the recorded,
in-context demonstration and divided by a span, ``x = (s - lo) / span``:

* ``scale="quantity"`` (the default): one span per quantity, the largest range of the quantity's
  dimensions (the world's ``stimulus_layout``: the humanoid's joint angles, joint velocities,
  glass position, orientation, velocity and angular velocity; the B21's 20 sonar ranges are one
  quantity). A dimension that moved only by noise (the humanoid's neck, its left arm) then stays
  as small as it is, instead of weighing as much as the arm that does the task.
* ``scale="dimension"``: each dimension spans [0, 1] over the recording
  (``span = max(hi - lo, min_span)``), the former default.
* ``span_floor`` (with ``dimension``): each span at least that fraction of its quantity's largest.

Measured in docs/results.md ("What the paper leaves open"): with per-dimension spans the humanoid's
noise-only dimensions made most of the distance between episodes at the drink hold. With
``a = exp(-||x - w||)`` a novelty threshold ``a_T`` asks for a node wherever the stimulus is more
than ``-ln(a_T)`` away from every node, in these units. Noise ``noise * N(0, 1)`` is added in these
units at every call, drawn from the run's generator (so each repetition of a sweep sees its own
noise on the shared recording).

The arithmetic of a step's perception is one compilable function, :func:`minmax_step`, which
:class:`MinMaxPerception` runs compiled and a world's compiled recall loop can call.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from mirrorsim import hookimpl
from mirrorsim.config import ComponentConfig, require
from mirrorsim.errors import StimulusError

#: ``quantity``: one span per quantity (the default); ``dimension``: each dimension its own range.
SCALES = ("dimension", "quantity")


@dataclass
class MinMaxConfig(ComponentConfig):
    """Options of ``minmax`` perception.

    Attributes:
        noise: standard deviation of the Gaussian noise added to each scaled dimension.
        min_span: smallest range a dimension is scaled by (raw units), so a dimension that barely
            moved in the demonstration does not turn its noise into huge distances.
        scale: ``quantity`` (each dimension is divided by the largest span of its quantity, the
            world's ``stimulus_layout``; a world without one is one quantity) or ``dimension``
            (each dimension spans [0, 1] over the recording).
        span_floor: each dimension's span is at least this fraction of the largest span of its
            quantity (0: no floor), so a dimension that moved only by noise is not stretched to
            [0, 1].
    """

    noise: float = 0.01
    min_span: float = 1e-3
    scale: str = "quantity"
    span_floor: float = 0.0

    def __post_init__(self) -> None:
        require(self.noise >= 0, "noise", f"must be non-negative, got {self.noise}")
        require(self.min_span > 0, "min_span", f"must be positive, got {self.min_span}")
        require(
            self.scale in SCALES, "scale", f"must be one of {', '.join(SCALES)}, got {self.scale!r}"
        )
        require(
            0.0 <= self.span_floor <= 1.0,
            "span_floor",
            f"must be between 0 and 1, got {self.span_floor}",
        )


class MinMaxPerception:
    """Scales the stimulus by the recorded demonstration's ranges (per quantity or per
    dimension); adds noise."""

    def __init__(self, config: MinMaxConfig, dim: int) -> None:
        self.config = config
        self.dim = dim
        self.lo = np.zeros(dim)
        self.span = np.ones(dim)
        #: each dimension's quantity (an index per dimension); :meth:`use_layout` sets it
        self.quantity = np.zeros(dim, dtype=np.int64)

    def use_layout(self, layout) -> None:
        """Take the world's ``stimulus_layout`` (quantity name -> slice or indices of the
        stimulus): ``scale="quantity"`` and ``span_floor`` act per quantity. Dimensions it does
        not name form one quantity of their own."""
        quantity = np.full(self.dim, -1, dtype=np.int64)
        for k, where in enumerate((layout or {}).values()):
            quantity[where] = k
        quantity[quantity < 0] = len(layout or {})
        self.quantity = quantity

    def fit(self, stimuli: np.ndarray) -> None:
        stimuli = np.asarray(stimuli, dtype=float)
        if stimuli.ndim != 2 or stimuli.shape[1] != self.dim or len(stimuli) == 0:
            raise StimulusError(
                f"perception needs a non-empty (T, {self.dim}) recording to fit, "
                f"got shape {stimuli.shape}"
            )
        self.lo = stimuli.min(axis=0)
        span = np.maximum(stimuli.max(axis=0) - self.lo, self.config.min_span)
        c = self.config
        if c.scale == "quantity" or c.span_floor > 0:
            # the largest span of each dimension's quantity
            largest = np.zeros(self.quantity.max() + 1)
            np.maximum.at(largest, self.quantity, span)
            largest = largest[self.quantity]
            span = largest if c.scale == "quantity" else np.maximum(span, c.span_floor * largest)
        self.span = span

    def __call__(self, stimulus: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        s = np.asarray(stimulus, dtype=float)
        if s.shape[-1] != self.dim:
            raise StimulusError(f"stimulus has {s.shape[-1]} dimensions, expected {self.dim}")
        sd = float(self.config.noise)
        rows = np.ascontiguousarray(s.reshape(-1, self.dim))
        # the noise drawn as one array (the learning phase perceives a whole recording at once)
        noise = rng.standard_normal(rows.shape) if sd > 0 else np.zeros((1, self.dim))
        x = np.empty_like(rows)
        if _compiled()(rows, self.lo, self.span, noise, sd, sd > 0, x) >= 0:
            raise StimulusError("stimulus holds NaN or inf")
        return x.reshape(s.shape)

    def to_world(self, vector: np.ndarray) -> np.ndarray:
        return np.asarray(vector, dtype=float) * self.span + self.lo

    def kernel(self):
        """What a compiled recall loop computes for this perception
        (:class:`mirrorsim.kernels.PerceptionKernel`: :func:`minmax_step`'s numbers); None for a
        subclass whose ``__call__`` is its own."""
        if type(self).__call__ is not MinMaxPerception.__call__:
            return None
        from mirrorsim.kernels import PerceptionKernel

        return PerceptionKernel(self.lo, self.span, float(self.config.noise))


def minmax_step(s, lo, span, noise, sd, noisy, x):  # pragma: no cover - compiled
    """One stimulus ``s`` perceived into ``x``: ``(s - lo) / span``, plus ``noise * sd`` where
    ``noisy`` (``noise``: this step's standard normal draws); False, with ``x`` untouched, where
    ``s`` holds a NaN or inf. The arithmetic of :class:`MinMaxPerception`, written once: its
    ``__call__`` runs it compiled (:func:`_compiled`), and a compiled recall loop calls it."""
    bad = 0.0
    for j in range(s.shape[0]):
        bad += s[j] - s[j]  # 0 for a finite entry, NaN for a NaN or inf (one branch, below)
    if bad != 0.0:
        return False
    for j in range(s.shape[0]):
        v = (s[j] - lo[j]) / span[j]
        if noisy:
            v = v + noise[j] * sd
        x[j] = v
    return True


def _minmax_rows(stimuli, lo, span, noise, sd, noisy, out):  # pragma: no cover - compiled
    """:func:`minmax_step` of each row of ``stimuli`` (``noise``'s row alike) into ``out``; the
    first row that holds a NaN or inf (nothing of it or after it written), or -1."""
    for r in range(stimuli.shape[0]):
        if not _step(stimuli[r], lo, span, noise[r if noisy else 0], sd, noisy, out[r]):
            return r
    return -1


_step: Any = minmax_step  # compiled with _minmax_rows (_compiled), so numba inlines it
_rows: Any = None


def compiled_step() -> Any:
    """:func:`minmax_step` compiled (numba's dispatcher), for a compiled recall loop to call."""
    _compiled()
    return _step


def _compiled() -> Any:
    """:func:`_minmax_rows` (and the :func:`minmax_step` it calls) compiled by numba at the first
    perception: loading the plug-in (every command does) stays free of numba."""
    global _rows, _step
    if _rows is None:
        from mirrorsim.compiled import njit

        _step = njit(nogil=True)(minmax_step)
        _rows = njit(nogil=True)(_minmax_rows)
    return _rows


@hookimpl
def register_perceptions(register):
    register("minmax", MinMaxPerception, config=MinMaxConfig)
