"""The humanoid object-interactions world (paper section 4) as a mirrorsim plug-in.

Registers the world ``humanoid`` (:class:`~.world.HumanoidWorld`, options
:class:`~.config.HumanoidConfig`), the paper's inverse model ``humanoid_pid`` (the world's default;
:class:`~.inverse_model.PIDInverseModel`, options :class:`~.config.PIDConfig`) and, beyond the
paper, ``humanoid_reach`` (:class:`~.inverse_model.ReachInverseModel`, options
:class:`~.config.ReachConfig`). See ``README.md``
beside this file for the model, the joint names, the 34-D stimulus and the measures.
"""

from __future__ import annotations

from .gl import choose_backend

choose_backend()  # before anything imports MuJoCo: see gl.py

from mirrorsim import hookimpl  # noqa: E402

from .config import HumanoidConfig, PIDConfig, ReachConfig  # noqa: E402
from .inverse_model import PIDInverseModel, ReachInverseModel  # noqa: E402
from .world import HumanoidWorld  # noqa: E402

__all__ = [
    "HumanoidConfig",
    "HumanoidWorld",
    "PIDConfig",
    "PIDInverseModel",
    "ReachConfig",
    "ReachInverseModel",
]


@hookimpl
def register_worlds(register):
    register("humanoid", HumanoidWorld, config=HumanoidConfig)


@hookimpl
def register_inverse_models(register):
    register("humanoid_pid", PIDInverseModel, config=PIDConfig)
    register("humanoid_reach", ReachInverseModel, config=ReachConfig)
