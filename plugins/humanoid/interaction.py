"""Attaching a glass to a right wrist and releasing it: the paper's crude 'grasp'.

Each humanoid's right forearm has a weld equality constraint to its own glass, inactive in the
model. At grasp time the glass's current pose relative to the forearm is written into the weld
(``model.eq_data[i, 3:10]``: the glass position in the forearm frame, then the quaternion
``q_forearm^-1 * q_glass``; the anchor ``eq_data[i, 0:3]`` stays 0) and the weld is switched on with
``data.eq_active[i] = 1``; ``model.body_gravcomp[glass] = 1`` makes the glass weightless while it is
held. Releasing switches both off, and the glass falls on to the table.

The boundary conditions (spheres of ``radius``, ~4 cm, round the glass, the mouth and the table
spot where the glass first rests):

* **attach** when attachment is desired, the glass is not held and the wrist is within ``radius``
  of the glass centre;
* **release** when attachment is no longer desired, the glass is held and its centre is within
  ``radius`` of the table spot (a glass held elsewhere stays in the hand);
* **drink** is counted on every step the glass is held with its centre within ``radius`` of the
  mouth.

:class:`Hand` also keeps the goals of the paper's score, cumulative over the episode: A picked up
(attached and carried out of the table spot's sphere: a glass grasped and let go where it stood
was not picked up), B drunk (held at the mouth for at least ``drink_steps`` steps in all), C put
down (released at the table spot after a pick-up).
"""

from __future__ import annotations

import mujoco
import numpy as np


class Hand:
    """One humanoid's right hand, its glass and its goals.

    Args:
        model, data: the compiled MuJoCo model and its data.
        agent: ``"demo"`` or ``"imit"``.
        radius: the boundary-condition radius, m.
        drink_steps: steps at the mouth that count as a drink.
    """

    def __init__(self, model, data, agent: str, radius: float, drink_steps: int) -> None:
        name2id = mujoco.mj_name2id
        self._m, self._d = model, data
        self.eq = name2id(model, mujoco.mjtObj.mjOBJ_EQUALITY, f"{agent}_grasp")
        self.glass = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}_glass")
        self.forearm = name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{agent}/r_forearm")
        self._wrist = data.site_xpos[name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/r_wrist")]
        self._mouth = data.site_xpos[name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}/mouth")]
        self.spot = model.site_pos[name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{agent}_spot")].copy()
        self._glass_pos = data.xpos[self.glass]
        self._r2 = radius * radius
        self._drink_steps = drink_steps
        self.reset()

    def reset(self) -> None:
        """Release the glass and forget the goals (the glass pose is reset by the caller)."""
        self.release()
        self.picked = False
        self.drink_count = 0
        self.put_down = False

    @property
    def attached(self) -> bool:
        return bool(self._d.eq_active[self.eq])

    @property
    def drunk(self) -> bool:
        return self.drink_count >= self._drink_steps

    def attach(self) -> None:
        """Weld the glass to the forearm in their current relative pose; make it weightless."""
        m, d = self._m, self._d
        pf, qf = d.xpos[self.forearm], d.xquat[self.forearm]
        pg, qg = d.xpos[self.glass], d.xquat[self.glass]
        rel_pos = d.xmat[self.forearm].reshape(3, 3).T @ (pg - pf)
        qf_inv = np.empty(4)
        mujoco.mju_negQuat(qf_inv, qf)
        rel_quat = np.empty(4)
        mujoco.mju_mulQuat(rel_quat, qf_inv, qg)
        m.eq_data[self.eq, 0:3] = 0.0
        m.eq_data[self.eq, 3:6] = rel_pos
        m.eq_data[self.eq, 6:10] = rel_quat
        d.eq_active[self.eq] = 1
        m.body_gravcomp[self.glass] = 1.0

    def release(self) -> None:
        """Switch the weld off and give the glass its weight back."""
        self._d.eq_active[self.eq] = 0
        self._m.body_gravcomp[self.glass] = 0.0

    def update(self, desired: bool) -> None:
        """Apply the boundary conditions for one step (positions must be current)."""
        if self._d.eq_active[self.eq]:
            g = self._glass_pos
            dx = g - self._mouth
            if dx @ dx <= self._r2:
                self.drink_count += 1
            dx = g - self.spot
            at_spot = dx @ dx <= self._r2
            if not at_spot:
                self.picked = True  # carried off the table: goal A
            if not desired and at_spot:
                self.release()
                if self.picked:
                    self.put_down = True  # goal C needs a glass that was picked up first
        elif desired:
            dx = self._wrist - self._glass_pos
            if dx @ dx <= self._r2:
                self.attach()

    def goals(self) -> np.ndarray:
        """The goals reached so far: [A picked up, B drunk, C put down] as booleans."""
        return np.array([self.picked, self.drunk, self.put_down])
