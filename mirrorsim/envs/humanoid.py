"""``mirrorsim/Humanoid-v0``: the object-interactions world (paper section 4) as a Gymnasium
environment. The demonstrator performs its script beside the imitator, as in recall.

* **observation** (56 values): what the imitator perceives: its 34-D view of the demonstrator and
  the demonstrator's glass (entries 0:34, raw units, layout of ``plugins/humanoid/perception.py``:
  joint angles, joint velocities, glass position, orientation, velocities), then its own
  proprioception, with the world's noise: its 11 joint angles (34:45, rad) and 11 joint
  velocities (45:56, rad/s).
* **action** (``action="posture"``, the default, 12 values): what the imitator's PID posture
  control and boundary conditions take: the 11 joint-angle targets (rad, clipped to the joint
  ranges) and the grasp wish (entry 11: attachment desired when >= 0.5). All NaN (or None) is
  "no command": the imitator holds its posture and grip, as when no node wins.
  ``action="target"`` (34 values): a target in the stimulus' world units for the config's inverse
  model (``humanoid_pid``, or ``humanoid_reach``) to turn into that command; all NaN: no target.
* **reward**: per step, the points of the goals the imitator reaches at this step (1 each for
  picking the glass up, drinking, putting it down; ``bonus`` more with the third of them) minus
  the distance between the two right wrists (m) divided by the episode's steps, so an episode's
  return is its ``score`` minus its mean ``wrist_distance``; ``info`` carries both apart
  (``goal_points``, ``wrist_distance``).
* ``render_mode="rgb_array"``: MuJoCo's renderer (needs OpenGL: run with ``MUJOCO_GL=egl`` or
  ``osmesa``; without it only ``render()`` fails, with one line saying so).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from mirrorsim.envs.b21 import no_target
from mirrorsim.envs.base import MirrorsimEnv
from mirrorsim.errors import MirrorsimError, PluginError
from mirrorsim.world import Observation

#: The imitator's joints: the observation's 11 angles and 11 velocities, the posture's 11
#: targets (Humanoid-v0's layout, above; the world's ``joint_range`` is checked against it).
NJ = 11

#: What the environment takes from the humanoid world, by the world's public members (engine
#: code imports no plug-in): the imitator's joint ranges, its command for a posture and a grasp
#: wish, the points of an episode's goal flags, and the table top's height (the camera's aim).
WORLD_MEMBERS = ("joint_range", "posture_command", "goal_points", "table_height")


class HumanoidEnv(MirrorsimEnv):
    """The imitator beside the performing demonstrator: imitate it, pick up the glass, drink."""

    world_name = "humanoid"
    actions = ("posture", "target")
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}  # a world step is 2 ms

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        world = self.world
        self._world_members = _world_members(world)
        dim = world.stimulus_dim
        self.observation_space = spaces.Box(-np.inf, np.inf, (dim + 2 * NJ,), dtype=np.float64)
        lo, hi = self._world_members["joint_range"]
        self.joint_lo = np.array(lo, dtype=np.float64)
        self.joint_hi = np.array(hi, dtype=np.float64)
        if self.joint_lo.shape != (NJ,) or self.joint_hi.shape != (NJ,):
            raise PluginError(
                f"the humanoid world's joint_range holds {self.joint_lo.shape} ranges; "
                f"Humanoid-v0 is for {NJ} joints"
            )
        if self.action == "posture":
            low = np.append(self.joint_lo, 0.0)
            high = np.append(self.joint_hi, 1.0)
            self.action_space = spaces.Box(low, high, dtype=np.float64)
        else:
            self.action_space = spaces.Box(-np.inf, np.inf, (dim,), dtype=np.float64)
        self.bonus = float(self.world.config.bonus)
        self._points = 0.0
        self._renderer = None

    def observation(self, observation: Observation) -> np.ndarray:
        state = observation.state
        return np.concatenate([observation.stimulus, state["qpos"], state["qvel"]])

    def command(self, action: Any, observation: Observation) -> Any:
        size = self.action_space.shape[0]
        vector = None if action is None else np.asarray(action, dtype=np.float64)
        if vector is not None and vector.shape != (size,):
            raise ValueError(
                f"a humanoid {self.action} action is {size} values; got {vector.shape}"
            )
        if self.action == "target":
            return self.inverse_model.command(None if no_target(vector) else vector, observation)
        if no_target(vector):
            return None
        posture = np.minimum(np.maximum(vector[:NJ], self.joint_lo), self.joint_hi)
        return self._world_members["posture_command"](posture, bool(vector[NJ] >= 0.5))

    def begin(self) -> None:
        self._points = 0.0

    def reward(self, trace: dict[str, Any]) -> float:
        points = float(self._world_members["goal_points"](trace["imit_goals"]))
        gained, self._points = points - self._points, points
        gap = np.asarray(trace["imit_wrist"]) - np.asarray(trace["demo_wrist"])
        distance = float(np.sqrt(gap @ gap))
        trace["goal_points"], trace["wrist_distance"] = gained, distance
        return gained - distance / self.steps

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = super().step(action)
        trace = info["trace"]
        info["goal_points"] = trace.pop("goal_points")
        info["wrist_distance"] = trace.pop("wrist_distance")
        return obs, reward, terminated, truncated, info

    @staticmethod
    def perceived(observation: np.ndarray) -> Observation:
        obs = np.asarray(observation, dtype=np.float64)
        dim = len(obs) - 2 * NJ
        state = {"qpos": obs[dim : dim + NJ], "qvel": obs[dim + NJ :]}
        return Observation(stimulus=obs[:dim], state=state)

    @staticmethod
    def encode_command(command: Any) -> np.ndarray:
        """The posture action of the world's command (its ``posture`` and ``grasp``)."""
        if command is None:
            return np.full(NJ + 1, np.nan)
        return np.append(np.asarray(command.posture, dtype=np.float64), float(command.grasp))

    def render_frame(self, height: int = 480, width: int = 640) -> np.ndarray:
        import mujoco

        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self.world.scene_model, height, width)
            except Exception as exc:  # no OpenGL context (MUJOCO_GL=disable, no EGL/OSMesa)
                import os

                gl = os.environ.get("MUJOCO_GL", "unset")
                raise MirrorsimError(
                    f"rendering the humanoid needs OpenGL, which is not available (MUJOCO_GL="
                    f"{gl}: {type(exc).__name__}); set MUJOCO_GL=egl or osmesa before starting "
                    "Python"
                ) from None
            camera = mujoco.MjvCamera()
            camera.lookat[:] = (0.2, 0.0, float(self._world_members["table_height"]) + 0.1)
            camera.distance, camera.azimuth, camera.elevation = 2.4, 200.0, -20.0
            self._camera = camera
        _, data = self.world.scene()  # both bodies, each simulated in its own model, in one scene
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render().copy()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()


def _world_members(world: Any) -> dict[str, Any]:
    """:data:`WORLD_MEMBERS` of ``world``, which must declare each of them."""
    missing = [name for name in WORLD_MEMBERS if getattr(world, name, None) is None]
    if missing:
        raise PluginError(
            f"the world {type(world).__name__} lacks {', '.join(missing)}, which Humanoid-v0 "
            "takes of the humanoid world"
        )
    return {name: getattr(world, name) for name in WORLD_MEMBERS}
