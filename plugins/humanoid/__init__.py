"""The humanoid object-interactions world (paper section 4) as a mirrorsim plug-in.

Registers the world ``humanoid`` (:class:`~.world.HumanoidWorld`, options
:class:`~.config.HumanoidConfig`) and the inverse model ``humanoid_pid``
(:class:`~.inverse_model.PIDInverseModel`, options :class:`~.config.PIDConfig`). See ``README.md``
beside this file for the model, the joint names, the 34-D stimulus and the measures.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "disable")

from mirrorsim import hookimpl  # noqa: E402

from .config import HumanoidConfig, PIDConfig  # noqa: E402
from .inverse_model import PIDInverseModel  # noqa: E402
from .world import HumanoidWorld  # noqa: E402

__all__ = ["HumanoidConfig", "HumanoidWorld", "PIDConfig", "PIDInverseModel"]


@hookimpl
def register_worlds(register):
    register("humanoid", HumanoidWorld, config=HumanoidConfig)


@hookimpl
def register_inverse_models(register):
    register("humanoid_pid", PIDInverseModel, config=PIDConfig)
