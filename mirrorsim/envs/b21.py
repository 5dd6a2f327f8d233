"""``mirrorsim/B21-v0``: the B21 wall-following world (paper section 5) as a Gymnasium environment.

* **observation**: the robot's 20 sonar ranges, m (``Box(0, sonar_max_range, (20,))``), with the
  world's sonar noise: what the imitator perceives in recall.
* **action** (``action="target"``, the default): the target sonar state the rule inverse model
  (``b21_rules``, or the config's ``inverse_model``) takes the robot towards, in metres
  (``Box(0, sonar_max_range, (20,))``; values outside it are passed on unchanged). An all-NaN
  action (or None) is "no target": the inverse model's own fallback, random wandering, as when no
  node wins. ``action="motor"``: the command itself, ``Discrete(3)``: 0 forward, 1 left, 2 right.
  Either way the world's interrupts and obstacle avoidance may override it, as in recall.
* **reward**: the energy the step earns (1 unit within the wall band and parallel to a wall) minus
  ``avoidance_penalty`` if the obstacle avoidance took over at this step, so an episode's return is
  its ``energy`` as ``metrics.json`` counts it.
* ``render_mode="rgb_array"``: a top-down drawing (the arena, the energy band, the path, the robot
  green while it earns energy).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from mirrorsim.envs.base import MirrorsimEnv
from mirrorsim.world import Observation


def no_target(action: Any) -> bool:
    """Whether ``action`` says "no target" (None or all NaN); a partly NaN one, or one holding
    inf, is refused. (A finite target outside the action space's box is the inverse model's to
    read, as a node's vector slightly past the recorded range is; a posture is clipped to the
    joints' range.)"""
    if action is None:
        return True
    nan = np.isnan(action)
    if nan.all():
        return True
    if nan.any():
        raise ValueError("a target with some NaN entries; all NaN means 'no target'")
    if np.isinf(action).any():
        raise ValueError("an action holding inf; give finite values (all NaN means 'no target')")
    return False


class B21Env(MirrorsimEnv):
    """The B21 alone in the arena, as in recall: learn or plan wall following on its sonar."""

    world_name = "b21"
    actions = ("target", "motor")
    trace_omit = ("human_x", "human_y")  # NaN: the human is not in the arena in recall
    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # a world step is 0.24 s

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        c = self.world.config
        n, top = int(c.sonar_count), float(c.sonar_max_range)
        self.observation_space = spaces.Box(0.0, top, (n,), dtype=np.float64)
        if self.action == "target":
            self.action_space = spaces.Box(0.0, top, (n,), dtype=np.float64)
        else:
            self.action_space = spaces.Discrete(3)
        self.penalty = float(c.avoidance_penalty)
        self._path: list[tuple[float, float, bool]] = []

    def observation(self, observation: Observation) -> np.ndarray:
        return np.array(observation.stimulus, dtype=np.float64)

    def command(self, action: Any, observation: Observation) -> Any:
        if self.action == "motor":
            if isinstance(action, np.ndarray) and action.size == 1:
                action = action.item()
            if isinstance(action, bool) or not isinstance(action, (int, np.integer)):
                raise ValueError(f"a B21 motor action is 0, 1 or 2; got {action!r}")
            if int(action) not in (0, 1, 2):
                raise ValueError(f"a B21 motor action is 0, 1 or 2; got {action!r}")
            return int(action)
        target = None if action is None else np.asarray(action, dtype=np.float64)
        if target is not None and target.shape != self.observation_space.shape:
            raise ValueError(
                f"a B21 target is {self.observation_space.shape[0]} ranges; got shape "
                f"{target.shape}"
            )
        return self.inverse_model.command(None if no_target(target) else target, observation)

    def reward(self, trace: dict[str, Any]) -> float:
        return trace["energy"] - self.penalty * trace["avoidance_onset"]

    def begin(self) -> None:
        self._path = []

    def step(self, action: Any):
        out = super().step(action)
        trace = out[4]["trace"]
        self._path.append((trace["x"], trace["y"], trace["energy"] > 0))
        return out

    @staticmethod
    def perceived(observation: np.ndarray) -> Observation:
        ranges = np.asarray(observation, dtype=np.float64)
        return Observation(stimulus=ranges, state={"ranges": ranges})

    @staticmethod
    def encode_command(command: Any) -> int:
        return int(command)

    def render_frame(self, size: int = 400) -> np.ndarray:
        c = self.world.config
        now = self.world.trace()  # the pose after the last step (or the reset)
        return draw(
            float(c.arena_size),
            float(c.robot_radius),
            (float(c.energy_band_min), float(c.energy_band_max)),
            self._path,
            (now["x"], now["y"], now["heading"]),
            earning=bool(self._path and self._path[-1][2]),
            size=size,
        )


def draw(
    arena: float,
    radius: float,
    band: tuple[float, float],
    path: list[tuple[float, float, bool]],
    pose: tuple[float, float, float],
    earning: bool = False,
    size: int = 400,
) -> np.ndarray:
    """A top-down ``(size, size, 3)`` uint8 picture of the arena (numpy only, no plotting).

    The energy band (rim distance within ``band`` of a wall) is pale green, the path grey, the
    robot a disc (green while earning energy, else blue) with a line along its heading.
    """
    px = size / arena
    centres = (np.arange(size) + 0.5) / px
    wx, wy = np.meshgrid(centres, arena - centres)  # row 0 is the top (y = arena)
    image = np.full((size, size, 3), 250, dtype=np.uint8)
    rim = np.minimum(np.minimum(wx, arena - wx), np.minimum(wy, arena - wy)) - radius
    image[(rim >= band[0]) & (rim <= band[1])] = (214, 240, 214)
    for x, y, _ in path:
        r, col = int((arena - y) * px), int(x * px)
        image[max(r - 1, 0) : r + 2, max(col - 1, 0) : col + 2] = (150, 150, 150)
    x, y, heading = pose
    body = (wx - x) ** 2 + (wy - y) ** 2 <= radius**2
    image[body] = (40, 170, 60) if earning else (40, 90, 200)
    for t in np.linspace(0.0, radius, max(int(radius * px), 2)):
        r = int((arena - (y + t * np.sin(heading))) * px)
        col = int((x + t * np.cos(heading)) * px)
        if 0 <= r < size and 0 <= col < size:
            image[max(r - 1, 0) : r + 2, max(col - 1, 0) : col + 2] = (250, 250, 250)
    wall = max(size // 100, 2)
    image[:wall], image[-wall:], image[:, :wall], image[:, -wall:] = 60, 60, 60, 60
    return image
