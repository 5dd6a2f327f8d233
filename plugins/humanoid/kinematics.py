"""Forward and inverse kinematics of the humanoids' right arms, on a private ``MjData``.

The inverse model uses it to read a target (where the right wrist of the target's posture is, and
so whether the posture shows the hand at the glass) and to correct a target posture so the
imitator's own wrist, or the glass it holds, goes to a point: the innate skill "move a hand to a
particular position" of the paper's discussion. The network figure's labels use it too.

Both humanoids are built alike, so the demonstrator's slots (``qpos[0:11]``) give the forward
kinematics of any posture in the demonstrator's torso frame, and the imitator's slots
(``qpos[11:22]``) the same in the imitator's torso frame. The live simulation's data is never
touched.
"""

from __future__ import annotations

import mujoco
import numpy as np

from . import model as M

ARM = slice(3, 7)  # the right arm's joints in a humanoid's 11-vector
#: The wrist site in the forearm's frame.
WRIST_IN_FOREARM = np.array([0.0, 0.0, -M.FOREARM])


class Kinematics:
    """Right-arm kinematics on a copy of the scene's state.

    Args:
        model: the compiled ``mujoco.MjModel`` of the scene (``model.build``).
    """

    def __init__(self, model) -> None:
        self.m = model
        self.d = mujoco.MjData(model)
        name2id = mujoco.mj_name2id
        self._demo_wrist = name2id(model, mujoco.mjtObj.mjOBJ_SITE, "demo/r_wrist")
        self._demo_mouth = name2id(model, mujoco.mjtObj.mjOBJ_SITE, "demo/mouth")
        self._forearm = name2id(model, mujoco.mjtObj.mjOBJ_BODY, "imit/r_forearm")
        self._demo_base = M.base_position("demo")
        self._imit_base = M.base_position("imit")
        ranges = model.jnt_range[M.NJ : 2 * M.NJ]
        self.lo, self.hi = ranges[:, 0].copy(), ranges[:, 1].copy()
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self._dofs = slice(M.NJ + ARM.start, M.NJ + ARM.stop)

    # -- forward -----------------------------------------------------------------------------------
    def _pose(self, q: np.ndarray, agent: int) -> None:
        start = agent * M.NJ
        self.d.qpos[start : start + M.NJ] = q
        mujoco.mj_kinematics(self.m, self.d)

    def wrist(self, q: np.ndarray) -> np.ndarray:
        """The right wrist of posture ``q`` (11 angles), torso frame."""
        self._pose(q, 0)
        return self.d.site_xpos[self._demo_wrist] - self._demo_base

    def mouth(self, q: np.ndarray) -> np.ndarray:
        """The mouth of posture ``q``, torso frame."""
        self._pose(q, 0)
        return self.d.site_xpos[self._demo_mouth] - self._demo_base

    def wrist_velocity(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """The right wrist's velocity for posture ``q`` moving at joint velocities ``dq``."""
        self._pose(q, 0)
        mujoco.mj_comPos(self.m, self.d)
        mujoco.mj_jacSite(self.m, self.d, self._jacp, None, self._demo_wrist)
        return self._jacp[:, : M.NJ] @ np.asarray(dq, dtype=float)

    def forearm(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The right forearm's origin and rotation matrix for posture ``q``, torso frame."""
        self._pose(q, 1)
        f = self._forearm
        return self.d.xpos[f] - self._imit_base, self.d.xmat[f].reshape(3, 3).copy()

    # -- inverse -----------------------------------------------------------------------------------
    def reach(
        self,
        q0: np.ndarray,
        point: np.ndarray,
        goal: np.ndarray,
        iterations: int = 10,
        tolerance: float = 1e-3,
        stay: float = 0.05,
    ) -> np.ndarray:
        """Posture ``q0`` with its right-arm angles changed so that ``point`` (fixed in the
        forearm's frame) lies at ``goal`` (torso frame), within the joint ranges.

        Damped least squares on the four right-arm joints, pulled lightly (``stay``) towards
        ``q0``'s own arm angles, so the answer is the nearest posture that reaches, not any one.
        Returns a new 11-vector (best effort if the goal is out of reach).
        """
        q = np.clip(np.asarray(q0, dtype=float), self.lo, self.hi)
        ref = q[ARM].copy()
        m, d, f = self.m, self.d, self._forearm
        goal_world = np.asarray(goal, dtype=float) + self._imit_base
        lo, hi = self.lo[ARM], self.hi[ARM]
        reg = stay * stay
        for _ in range(iterations):
            self._pose(q, 1)
            p = d.xpos[f] + d.xmat[f].reshape(3, 3) @ point
            err = goal_world - p
            if err @ err < tolerance * tolerance:
                break
            mujoco.mj_comPos(m, d)
            mujoco.mj_jac(m, d, self._jacp, self._jacr, p, f)
            jac = self._jacp[:, self._dofs]
            lhs = jac.T @ jac + (reg + 1e-4) * np.eye(4)
            rhs = jac.T @ err + reg * (ref - q[ARM])
            q[ARM] = np.clip(q[ARM] + np.linalg.solve(lhs, rhs), lo, hi)
        return q
