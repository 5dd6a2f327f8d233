"""The imitator's inverse models: turn a 34-D target into a :class:`~.pid.PostureCommand`.

``command(target, observation)`` gets a target in world units (a node vector mapped back by the
perception) and returns the PID posture targets and the attachment wish that
``HumanoidWorld.act_learner`` takes. A ``None`` target (no node won) gives ``None``: the world's
'no command', under which the imitator holds its posture and its grip.

**The paper's model** (:class:`PIDInverseModel`, ``humanoid_pid``, the world's default). Paper
section 4: "the inverse model consists of 2 parts: (1) the PID controller is used for posture
control ... (2) a set of boundary conditions for object-interactions". It is innate and task-blind:

* **posture**: the target's joint angles (entries 0:11, the demonstrator's posture the node stands
  for), clipped to the joint ranges, are the imitator's PID targets; the world's PID turns them
  into torques with the imitator's own joint feedback (proprioception).
* **attachment desired** exactly while the target *shows the demonstrator's hand at its glass*:
  the right wrist of the target's posture (forward kinematics: the imitator perceives the
  demonstrator as it perceives itself, and their bodies are alike) is within ``hold_radius``
  (4 cm) of the target's glass centre (entries 22:25). That holds for the grasp, for all of the
  carrying (the glass hangs at the wrist) and for the put-down; not for the approach, the retreat
  and the rest.
* the world's **boundary conditions** (``interaction.py``, spheres of ~4 cm) then attach the glass
  when it is desired and the wrist is close enough, release it when it is no longer desired and the
  glass is at the table, and count the drink at the mouth ("the object is merely attached to (or
  detached from) the wrist, as long as this is desired and the wrist is close enough").

Nothing in it reads the imitator's own glass or wrist: the command is a function of the target
alone (the PID's feedback is the imitator's joint state).

**Beyond the paper** (:class:`ReachInverseModel`, ``humanoid_reach``, chosen with
``inverse_model=humanoid_reach``): the same plus an innate *reach* that knows where the imitator's
own glass is, and grasp rules that read it.

* *reach*: while the target shows the hand at the glass and the hand is free, the target's
  right-arm angles are corrected by inverse kinematics (4 joints, pulled towards the target's own
  angles; the rest of the posture as the target says) so that the imitator's wrist goes to its own
  glass, and the hand closes only once the wrist is within ``grasp_distance`` (2 cm) of it (so the
  glass sits in the hand as it sat in the demonstrator's). A node stands for a stretch of the
  demonstration and its posture is a blend of it, so the posture alone may bring the wrist only to
  the edge of the boundary condition.
* *hold until carried*: attachment stays desired until the glass has been carried out of the table
  spot's sphere (letting go of a glass that never left the table is no put-down).
* *re-arm*: after a release it grasps again only once its wrist has been ``rearm_distance`` (8 cm)
  away from the glass.
* ``carry`` (off by default): while holding, the arm is corrected so the held glass goes where the
  target's glass is.

What the target shows, and the corrections, are cached per target (the same node gives the same
target vector), so the kinematics runs once per change of winner.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from mirrorsim.world import Observation

from . import perception
from .config import PIDConfig, ReachConfig, as_config
from .kinematics import WRIST_IN_FOREARM, Kinematics
from .model import NJ
from .pid import PostureCommand

#: a command the compiled recall loop looks up (:meth:`PIDKernel.table`), one a target: the 11
#: PID targets, the grasp wish, and whether it is made yet (the ``nearest`` control's: made when
#: the search first finds its stimulus)
COMMAND = np.dtype(
    [("posture", np.float64, (NJ,)), ("grasp", np.bool_), ("known", np.bool_)], align=True
)


@dataclass(eq=False)
class PIDKernel:
    """What the humanoid's compiled recall loop (``fused.py``) takes of an inverse model that
    declares it (``kernel()``, :mod:`mirrorsim.kernels`): its ``command(target, observation)``,
    which the declaration promises is a function of the target alone (the observation unread,
    no state kept between steps: the paper's model's). The loop makes each target's command
    once, by that very function, and looks it up every step that asks for the target; there is
    no state to give back.

    Attributes:
        command: ``command(target, None) -> PostureCommand`` (a target in world units).
    """

    command: Callable[[np.ndarray, Observation | None], PostureCommand]

    def table(self, targets: np.ndarray, made: bool = True) -> np.ndarray:
        """The commands (:data:`COMMAND`) of each row of ``targets``, at least one record;
        ``made=False``: none made yet (:meth:`make` makes one when it is first asked for)."""
        out = np.zeros(max(len(targets), 1), dtype=COMMAND)
        if made:
            for k in range(len(targets)):
                self.make(out, k, targets[k])
        return out

    def make(self, table: np.ndarray, k: int, target: np.ndarray) -> None:
        """Record ``k`` of ``table``: the command of ``target``, made."""
        c = self.command(target, None)
        table[k] = (c.posture, c.grasp, True)


class PIDInverseModel:
    """The paper's inverse model: PID posture targets and the grasp wish from the target alone.

    Args:
        config: its options (:class:`~.config.PIDConfig`).
        world: the :class:`~.world.HumanoidWorld` it serves (its scene model gives the joint
            ranges and the kinematics, its config the boundary-condition radius); None builds a
            scene of its own with the default radius.
    """

    config_class = PIDConfig

    def __init__(self, config: PIDConfig | None = None, world=None) -> None:
        self.config = as_config(config, self.config_class)
        if world is not None:
            mj_model, self._radius = world.scene_model, float(world.config.radius)
        else:
            from dm_control import mjcf

            from . import model

            self._physics = mjcf.Physics.from_mjcf_model(model.build())  # keeps the model alive
            mj_model, self._radius = self._physics.model.ptr, 0.04
        self.kinematics = Kinematics(mj_model)
        self._lo, self._hi = self.kinematics.lo, self.kinematics.hi
        self._at_glass: dict[bytes, bool] = {}
        self.reset(None)

    def reset(self, rng: np.random.Generator | None) -> None:
        """Start an episode (the paper's model keeps no state between steps)."""

    def posture(self, target: np.ndarray) -> np.ndarray:
        """The target's joint angles, clipped to the joint ranges (a new array)."""
        # np.maximum/minimum: np.clip's own overhead is ~3 us a call, every recall step
        q = np.maximum(np.asarray(target[perception.JOINT_ANGLES], dtype=float), self._lo)
        return np.minimum(q, self._hi, out=q)

    def hand_at_glass(self, target: np.ndarray) -> bool:
        """Whether ``target`` shows the demonstrator's right wrist at its glass."""
        key = np.asarray(target, dtype=float).tobytes()
        at = self._at_glass.get(key)
        if at is None:
            wrist = self.kinematics.wrist(self.posture(target))
            gap = wrist - np.asarray(target[perception.GLASS_POSITION], dtype=float)
            at = self._at_glass[key] = bool(gap @ gap <= self.config.hold_radius**2)
        return at

    def command(self, target: np.ndarray | None, observation: Observation) -> PostureCommand | None:
        """The target's posture, and attachment desired iff the target shows the hand at the
        glass; ``observation`` is not read (the world's PID has the joint feedback)."""
        if target is None:
            return None
        target = np.asarray(target, dtype=float)
        return PostureCommand(self.posture(target), self.hand_at_glass(target))

    def kernel(self) -> PIDKernel | None:
        """What the compiled recall loop computes with (:class:`PIDKernel`: this model's
        ``command``, a function of the target alone); None for a subclass whose ``command`` is
        its own (``humanoid_reach``'s reads the imitator's glass and keeps state)."""
        if type(self).command is not PIDInverseModel.command:
            return None
        return PIDKernel(self.command)


class ReachInverseModel(PIDInverseModel):
    """``humanoid_reach``: the paper's model plus a reach onto the imitator's own glass and grasp
    rules that read it (beyond the paper; see the module docstring).

    Args:
        config: its options (:class:`~.config.ReachConfig`).
        world: as for :class:`PIDInverseModel`.
    """

    config_class = ReachConfig

    def reset(self, rng: np.random.Generator | None) -> None:
        """Start an episode: a free hand, ready to grasp; forget the cached corrections."""
        self._reached: dict[bytes, np.ndarray] = {}
        self._carried: dict[bytes, np.ndarray] = {}
        self._grip: np.ndarray | None = None  # the held glass's centre in the forearm frame
        self._carried_off = False  # the held glass has left the table spot's sphere
        self._armed = True  # may grasp

    def command(self, target: np.ndarray | None, observation: Observation) -> PostureCommand | None:
        if target is None:
            return None
        target = np.asarray(target, dtype=float)
        state = observation.state
        at_glass = self.hand_at_glass(target)
        posture = None
        key = target.tobytes()
        if state["attached"]:
            if self._grip is None:  # it has just taken hold: where the glass sits in the hand
                pos, rot = self.kinematics.forearm(state["qpos"])
                self._grip = rot.T @ (np.asarray(state["glass"]) - pos)
                self._carried.clear()
                self._carried_off, self._armed = False, False
            off = np.asarray(state["glass"]) - np.asarray(state["spot"])
            if off @ off > self._radius**2:
                self._carried_off = True
            desired = at_glass or not self._carried_off
            if at_glass and self.config.carry:
                posture = self._carried.get(key)
                if posture is None:
                    goal = target[perception.GLASS_POSITION]
                    posture = self.kinematics.reach(self.posture(target), self._grip, goal)
                    self._carried[key] = posture
        else:
            self._grip = None
            glass = np.asarray(state["glass"], dtype=float)
            gap = np.asarray(state["wrist"]) - glass
            distance = float(np.sqrt(gap @ gap))
            if distance > self.config.rearm_distance:
                self._armed = True
            reaching = at_glass and self._armed
            if reaching:
                rkey = key + np.round(glass, 3).tobytes()
                posture = self._reached.get(rkey)
                if posture is None:
                    posture = self.kinematics.reach(self.posture(target), WRIST_IN_FOREARM, glass)
                    self._reached[rkey] = posture
            # the hand goes on to the glass: close it there, not at the first touch
            desired = reaching and distance <= self.config.grasp_distance
        if posture is None:
            posture = self.posture(target)
        return PostureCommand(posture.copy(), bool(desired))
