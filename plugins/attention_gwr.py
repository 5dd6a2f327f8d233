"""Built-in attention: the Grow When Required network (``mirrorsim.gwr``) as a plug-in."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from mirrorsim import hookimpl
from mirrorsim.config import ComponentConfig
from mirrorsim.gwr import GrowWhenRequired


@dataclass
class GWRConfig(ComponentConfig):
    """Options of the ``gwr`` attention network; see :class:`mirrorsim.gwr.GrowWhenRequired`.

    Ranges are checked by the network itself when it is built.
    """

    variant: str = "marom"
    novelty: float = 0.3
    firing_threshold: float = 0.1
    eps_b: float = 0.1
    eps_n: float = 0.01
    tau_b: float = 3.33
    tau_n: float = 14.3
    alpha: float = 1.05
    h0: float = 1.0
    max_age: int = 50
    full_habituation: float = 0.06
    forget_every: int = 1000
    forget_rate: float = 0.5


def build(config: GWRConfig, dim: int, seed: int) -> GrowWhenRequired:
    params = asdict(config)
    params.pop("name")
    return GrowWhenRequired(dim=dim, seed=seed, **params)


@hookimpl
def register_attention(register):
    register("gwr", build, config=GWRConfig)
