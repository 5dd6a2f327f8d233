"""Joint-space PID posture control, vectorised over all 22 joints of both humanoids, in code.

Per control step, for every joint ``j`` (``q`` angle, ``v`` velocity, ``q*`` the postural target)::

    e_j   = q*_j - q_j
    T_j   = clip(T_j + ki_j * e_j * dt, -i_limit_j, +i_limit_j)   # integral torque, anti-windup
    tau_j = kp_j * e_j + T_j - kd_j * v_j                         # derivative on the measurement

and ``tau`` is written into ``data.ctrl`` of ``motor`` actuators (gear 1), which MuJoCo clamps to
the joint's torque limit (``model.TORQUE_LIMIT``). The derivative acts on the measured velocity, not
on the error, so a jump in the target gives no derivative kick. The integral term removes the
steady-state error that gravity would otherwise leave; it is kept as a torque and bounded by about
the largest gravity torque the joint has to hold (``i_limit_*``), so it cannot wind up during a
large move and overshoot.

The controller reads and writes fixed slices of ``data.qpos``, ``data.qvel`` and ``data.ctrl``
(views made once), in place, with no allocation per step. Its state is one public record,
:attr:`PID.state` (:func:`state_dtype`: the targets and the integral torques), its gains another
(:attr:`PID.gains`, :func:`gains_dtype`); the update is one function, :func:`pid_step`, which
:class:`PID` and the compiled recall loop (``fused.py``) both call compiled: each joint's
operations in the order above, no fused multiply-adds, so the torques are those of the numpy
form bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mirrorsim.config import require

from .jit import compile_in_place
from .model import JOINTS, NJ


def _per_joint(neck: float, shoulder: float, elbow: float) -> tuple[float, ...]:
    values = {"neck": neck, "shoulder": shoulder, "elbow": elbow}
    return tuple(values[next(k for k in values if k in name)] for name in JOINTS)


@dataclass
class PIDGains:
    """PID gains per joint group (neck, shoulders, elbows); the same for both humanoids.

    Attributes:
        kp_neck, kp_shoulder, kp_elbow: proportional gains, N m / rad.
        ki_neck, ki_shoulder, ki_elbow: integral gains, N m / (rad s).
        kd_neck, kd_shoulder, kd_elbow: derivative gains, N m s / rad.
        i_limit_neck, i_limit_shoulder, i_limit_elbow: bound on the integral torque, N m.
    """

    kp_neck: float = 50.0
    kp_shoulder: float = 300.0
    kp_elbow: float = 150.0
    ki_neck: float = 1000.0
    ki_shoulder: float = 6000.0
    ki_elbow: float = 3000.0
    kd_neck: float = 4.0
    kd_shoulder: float = 20.0
    kd_elbow: float = 8.0
    i_limit_neck: float = 2.0
    i_limit_shoulder: float = 8.0
    i_limit_elbow: float = 3.0

    def __post_init__(self) -> None:
        for name in ("kp", "ki", "kd", "i_limit"):
            for group in ("neck", "shoulder", "elbow"):
                value = getattr(self, f"{name}_{group}")
                option = f"world.pid.{name}_{group}"
                require(value >= 0, option, f"must be non-negative, got {value}")

    def arrays(self) -> tuple[np.ndarray, ...]:
        """(kp, ki, kd, i_limit), each of length 11 in ``JOINTS`` order."""
        groups = ("neck", "shoulder", "elbow")
        return tuple(
            np.array(_per_joint(*(getattr(self, f"{k}_{g}") for g in groups)))
            for k in ("kp", "ki", "kd", "i_limit")
        )


def state_dtype(n: int) -> np.dtype:
    """The PID's state over ``n`` joints: the postural targets (rad) and the integral torques
    (N m)."""
    return np.dtype([("target", np.float64, (n,)), ("integral", np.float64, (n,))])


def gains_dtype(n: int) -> np.dtype:
    """The PID's gains over ``n`` joints: kp, ki * dt, kd, and the integral's bounds +-limit."""
    names = ("kp", "ki_dt", "kd", "limit", "neg_limit")
    return np.dtype([(name, np.float64, (n,)) for name in names])


def pid_step(state, gains, q, v, u):  # pragma: no cover - compiled
    """One update of the joints' torques ``u`` from their angles ``q`` and velocities ``v``:
    ``state`` a record of :func:`state_dtype` (its integral updated), ``gains`` one of
    :func:`gains_dtype` (the module docstring's arithmetic)."""
    target, integral = state[0]["target"], state[0]["integral"]
    g = gains[0]
    kp, ki_dt, kd, limit, neg_limit = g["kp"], g["ki_dt"], g["kd"], g["limit"], g["neg_limit"]
    for j in range(q.shape[0]):
        e = target[j] - q[j]
        i = integral[j] + ki_dt[j] * e
        # np.minimum / np.maximum's choice (the limit on a tie, as numpy takes the second)
        i = i if i < limit[j] else limit[j]
        i = i if i > neg_limit[j] else neg_limit[j]
        integral[j] = i
        u[j] = kp[j] * e + i - kd[j] * v[j]


#: this module's compiled functions (:func:`.jit.compile_in_place`)
COMPILED = ("pid_step",)


def compiled() -> None:
    """Compile :data:`COMPILED` in place (once; at the first PID made: loading the plug-in
    stays free of numba)."""
    compile_in_place(globals(), COMPILED)


class PID:
    """A PID controller over ``n`` joints whose state and command live in given array views.

    Args:
        gains: the per-joint-group gains (tiled over ``n // 11`` humanoids).
        dt: the control period, s.
        qpos, qvel, ctrl: views (length ``n``) of the joints' angles, velocities and torques.
    """

    def __init__(
        self, gains: PIDGains, dt: float, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray
    ) -> None:
        n = len(qpos)
        reps = n // NJ
        kp, ki, kd, ilim = (np.tile(g, reps) for g in gains.arrays())
        #: the gains (a record of :func:`gains_dtype`)
        self.gains = np.zeros(1, dtype=gains_dtype(n))
        for name, value in zip(self.gains.dtype.names, (kp, ki * dt, kd, ilim, -ilim), strict=True):
            self.gains[name][0] = value
        #: the joints' angles, velocities and torques (views of the MuJoCo data)
        self.angles, self.velocities, self.torques = qpos, qvel, ctrl
        compiled()
        #: the state (a record of :func:`state_dtype`), changed in place by :func:`pid_step`
        self.state = np.zeros(1, dtype=state_dtype(n))
        #: the postural targets, rad (a view: write into it)
        self.target = self.state["target"][0]
        self.target[:] = qpos
        #: the integral torque T, N m (a view)
        self.integral = self.state["integral"][0]

    def reset(self, target: np.ndarray | None = None) -> None:
        """Zero the integral torque; set the target (default: the current posture)."""
        self.target[:] = self.angles if target is None else target
        self.integral[:] = 0.0

    def __call__(self) -> None:
        """Compute the torques for the current state and write them into ``ctrl``."""
        pid_step(self.state, self.gains, self.angles, self.velocities, self.torques)


@dataclass
class PostureCommand:
    """A motor command for one humanoid: what the world's ``act_*`` methods take.

    Attributes:
        posture: the 11 joint-angle targets of its PID, rad (``model.JOINTS`` order).
        grasp: whether attachment of its glass is desired (the boundary conditions decide whether
            it actually attaches or releases).
    """

    posture: np.ndarray
    grasp: bool = False
