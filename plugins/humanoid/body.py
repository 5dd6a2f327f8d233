"""One humanoid's physics: its own MuJoCo model, its PID, its hand and its view.

The two humanoids never touch (the table is all they share, and neither moves it), so each is
simulated in a model of its own (:func:`.model.own_model`): the humanoid, its glass,
the table and the floor. Nothing of one body's motion then reaches the other's numbers, not even
in their last bits, so the demonstrator's performance of a recall episode is one trajectory for
every recall of a seed, simulated once (:mod:`.performance`), while each recall simulates only
the imitator.

A body's state is the records the world keeps for both (``HumanoidWorld.hand_records``,
``view_records``: this body's row of each) and its PID's (:attr:`Body.pid`); :meth:`Body.advance`
is one world step of it, the arithmetic the compiled recall loop (``fused.py``) calls in the same
order: the PID, ``mj_step2`` then ``mj_step1``, the boundary conditions.
"""

from __future__ import annotations

import mujoco
import numpy as np

from . import model, perception
from .interaction import Hand
from .pid import PID

NJ = model.NJ


class Body:
    """One humanoid (``agent``: ``demo`` or ``imit``) and its glass, in its own model.

    Args:
        agent: ``"demo"`` or ``"imit"``.
        config: the world's :class:`~.config.HumanoidConfig`.
        hand_record, view_record: where the body's hand and view keep their records (length-1
            views of the world's records of both).
        velocity_scale: the view's tanh encoding scales (:func:`.perception.velocity_scales`), or
            None for raw velocities.
    """

    def __init__(
        self,
        agent: str,
        config,
        hand_record: np.ndarray,
        view_record: np.ndarray,
        velocity_scale: np.ndarray | None,
    ) -> None:
        self.agent = agent
        # plain MuJoCo structures (no dm_control wrapper: its named indexing, never used here,
        # costs ~10x the copy of a compiled model)
        m = self.model = model.own_model(config.timestep, agent)
        d = self.data = mujoco.MjData(m)
        model.check_layout(m, (agent,))
        #: the body's joints' PID (its state: ``pid.state``)
        self.pid = PID(config.pid, config.timestep, d.qpos[:NJ], d.qvel[:NJ], d.ctrl)
        self.hand = Hand(m, d, agent, config.radius, config.drink_steps, config.grip,
                         config.conditions, record=hand_record)  # fmt: skip
        #: the body's torso origin in the world (its frame: the world's moved there)
        self.base = model.base_position(agent)
        #: the body and its glass as the 34-D stimulus, in its torso frame
        self.view = perception.View(
            d, self.hand.glass, self.base, NJ, NJ, velocity_scale, record=view_record
        )
        #: what the trace reads (views of the data)
        self.arrays = (d.xpos, d.site_xpos, d.eq_active)

    def reset(self) -> None:
        """The start state: the start posture, still, the glass on its spot, the hand open."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)  # the glass back on its spot (qpos0), weld and gravcomp off
        d.qpos[:NJ] = model.START_POSTURE
        self.hand.reset()
        mujoco.mj_forward(m, d)
        self.pid.reset(model.START_POSTURE)

    def advance(self, substeps: int, desired: bool) -> None:
        """One world step: ``substeps`` physics steps, each after a PID update, then the
        boundary conditions of the hand (``desired``: whether attachment is desired)."""
        m, d, pid = self.model, self.data, self.pid
        for _ in range(substeps):
            pid()
            mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
        self.hand.update(desired)

    def close(self) -> None:
        """Let go of the MuJoCo model and data (and every view of them) at once: a world is
        often held in a reference cycle (a run and its agents), which only the cyclic garbage
        collector frees, and that does not count MuJoCo's own memory (measured: a sweep's
        worker grew by ~8 MB a job without this)."""
        self.model = self.data = self.pid = self.hand = self.view = self.arrays = None
