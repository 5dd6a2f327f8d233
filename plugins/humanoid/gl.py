"""Which OpenGL back end MuJoCo gets when the user chose none (``MUJOCO_GL`` unset).

MuJoCo and dm-control pick their back end once, from ``MUJOCO_GL``, when first imported; a back
end named there that fails to load makes the import itself fail. Left unset, dm-control tries a
window (GLFW), which a headless machine lacks. So, when unset, this picks EGL if the EGL library
and a headless display can be had (Mesa's software EGL is enough: a run then draws its Fig 2 and
recall video), else ``disable`` (the run completes without pictures and says how to get them).
A user's own ``MUJOCO_GL`` is never changed.
"""

from __future__ import annotations

import ctypes.util
import os
import sys


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` when unset (``egl`` where it works, else ``disable``); return it."""
    if "MUJOCO_GL" in os.environ:
        return os.environ["MUJOCO_GL"]
    if "dm_control._render" in sys.modules or not ctypes.util.find_library("EGL"):
        os.environ["MUJOCO_GL"] = "disable"  # too late to choose, or nothing to choose
        return "disable"
    os.environ["MUJOCO_GL"] = "egl"
    try:
        import dm_control._render  # noqa: F401  (loads the EGL context, or fails)
    except Exception:  # no usable EGL device: forget the half-imported back end
        for name in [m for m in sys.modules if m.startswith("dm_control._render")]:
            del sys.modules[name]
        os.environ["MUJOCO_GL"] = "disable"
    return os.environ["MUJOCO_GL"]
