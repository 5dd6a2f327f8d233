"""Built-in perception: ``minmax`` scaling of the raw stimulus, plus fresh noise per repetition.

Scaling (the same rule for every world, so one novelty threshold means roughly the same thing in
both): each dimension is mapped linearly so that the recorded, in-context demonstration spans
[0, 1] on it, ``x = (s - lo) / max(hi - lo, min_span)``. With ``a = exp(-||x - w||)`` a novelty
threshold ``a_T`` then asks for a node wherever the stimulus is more than ``-ln(a_T)`` away from
every node, in units of "one full demonstrated range per dimension". Noise ``noise * N(0, 1)`` is
added in those units at every call, drawn from the run's generator (so each repetition of a sweep
sees its own noise on the shared recording).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mirrorsim import hookimpl
from mirrorsim.config import ComponentConfig, require
from mirrorsim.errors import StimulusError


@dataclass
class MinMaxConfig(ComponentConfig):
    """Options of ``minmax`` perception.

    Attributes:
        noise: standard deviation of the Gaussian noise added to each scaled dimension.
        min_span: smallest range a dimension is scaled by (raw units), so a dimension that barely
            moved in the demonstration does not turn its noise into huge distances.
    """

    noise: float = 0.01
    min_span: float = 1e-3

    def __post_init__(self) -> None:
        require(self.noise >= 0, "noise", f"must be non-negative, got {self.noise}")
        require(self.min_span > 0, "min_span", f"must be positive, got {self.min_span}")


class MinMaxPerception:
    """Scales each dimension by the recorded demonstration's range; adds noise."""

    def __init__(self, config: MinMaxConfig, dim: int) -> None:
        self.config = config
        self.dim = dim
        self.lo = np.zeros(dim)
        self.span = np.ones(dim)

    def fit(self, stimuli: np.ndarray) -> None:
        stimuli = np.asarray(stimuli, dtype=float)
        if stimuli.ndim != 2 or stimuli.shape[1] != self.dim or len(stimuli) == 0:
            raise StimulusError(
                f"perception needs a non-empty (T, {self.dim}) recording to fit, "
                f"got shape {stimuli.shape}"
            )
        self.lo = stimuli.min(axis=0)
        self.span = np.maximum(stimuli.max(axis=0) - self.lo, self.config.min_span)

    def __call__(self, stimulus: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        s = np.asarray(stimulus, dtype=float)
        if s.shape[-1] != self.dim:
            raise StimulusError(f"stimulus has {s.shape[-1]} dimensions, expected {self.dim}")
        flat = s.reshape(-1)
        # a NaN or inf makes the sum of squares non-finite (one BLAS call); only then look closer
        if not math.isfinite(flat.dot(flat)) and not np.isfinite(flat).all():
            raise StimulusError("stimulus holds NaN or inf")
        # in place: the learning phase scales a whole recording (2M values) in one call
        x = np.subtract(s, self.lo)
        np.divide(x, self.span, out=x)
        if self.config.noise > 0:
            noise = rng.standard_normal(x.shape)
            noise *= self.config.noise
            x += noise
        return x

    def to_world(self, vector: np.ndarray) -> np.ndarray:
        return np.asarray(vector, dtype=float) * self.span + self.lo


@hookimpl
def register_perceptions(register):
    register("minmax", MinMaxPerception, config=MinMaxConfig)
