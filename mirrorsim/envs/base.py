"""A mirrorsim world as a Gymnasium environment: the recall phase, stepped by an outside learner.

The environment is built from the same World plug-in, inverse model and recall protocol as
mirrorsim's own recall (:meth:`mirrorsim.engine.scheduler.Run.recall`): an episode is the world's
recall episode, seeded from the run seed and the episode's index exactly as the recall seeds it; the
world's demonstrator (the humanoid's) performs under the same schedule; each ``step(action)`` is
one step of the scheduler's loop with the action in place of the imitator's command::

    observation = world.observe()           # returned by reset() / the previous step()
    demonstrator acts; the learner's command (from the action) is applied
    world.before_step(); world.step(); world.after_step()
    reward from world.trace()

**Seeds and episodes.** ``reset(seed=s)`` starts episode 0 of run seed ``s``; ``reset()`` the next
episode of the same seed (the first ``reset()`` of all: episode 0 of the config's ``seed``);
``reset(options={"episode": k})`` episode ``k``. So ``reset(seed=s)`` followed by ``reset()``
``world.recall.episodes - 1`` times walks the recall protocol of ``mirrorsim ... seed=s``.
Every episode is ``world.recall.steps`` steps long and ends truncated (a time limit: nothing in
either task ends it earlier; ``terminated`` is always False). The plug-in observer hooks
(``on_step_end`` ...) are not called from the Gymnasium loop: ``info["trace"]`` is its record.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
from gymnasium.envs.registration import EnvSpec

from mirrorsim.application import assembly
from mirrorsim.engine.agent import Agent
from mirrorsim.envs.config import compose
from mirrorsim.errors import ConfigError
from mirrorsim.world import Observation


class _ExternalLearner(Agent):
    """The learner's body, driven by the command the environment was given for this step."""

    winner = -1

    def __init__(self, model: Any) -> None:
        super().__init__("learner", model, np.random.default_rng(0))
        self.command: Any = None

    def step(self) -> None:
        self.model.world.act_learner(self.command)


class MirrorsimEnv(gymnasium.Env):
    """Base class of the worlds' environments (see the module docstring).

    Subclasses set :attr:`world_name`, :attr:`actions` (the action modes, the first the default)
    and implement the spaces, :meth:`observation`, :meth:`command`, :meth:`reward` and
    :meth:`render_frame`.

    Args:
        overrides: command-line overrides of the config (``world.recall.steps=500``).
        seed: the run seed (default: the config's ``seed``).
        run_dir: take the config of this finished run (its ``.hydra/config.yaml``).
        action: the action mode (one of :attr:`actions`).
        render_mode: ``"rgb_array"`` or None.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}
    world_name = ""
    actions: tuple[str, ...] = ()
    #: trace entries left out of ``info["trace"]`` (those that mean nothing in recall)
    trace_omit: tuple[str, ...] = ()

    @property
    def spec(self) -> EnvSpec | None:
        """The registered spec, its ``max_episode_steps`` the episode's length
        (``world.recall.steps``, which an override may change: so it is not registered, and no
        ``TimeLimit`` wraps the environment; it truncates its episodes itself)."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        steps = getattr(self, "steps", None)
        if value is not None and value.max_episode_steps is None and steps is not None:
            value = dataclasses.replace(value, max_episode_steps=int(steps))
        self._spec = value

    _spec: EnvSpec | None = None

    def __init__(
        self,
        overrides: Sequence[str] = (),
        seed: int | None = None,
        run_dir: str | Path | None = None,
        action: str | None = None,
        render_mode: str | None = None,
    ) -> None:
        action = self.actions[0] if action is None else action
        if action not in self.actions:
            raise ConfigError(f"action must be one of {', '.join(self.actions)}; got {action!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError(f"render_mode must be 'rgb_array' or None; got {render_mode!r}")
        self.action = action
        self.render_mode = render_mode
        self.cfg, reg = compose(self.world_name, overrides, run_dir, seed)
        self.run = assembly.build_run(self.cfg, reg)
        self.world = self.run.world
        self.inverse_model = self.run.inverse_model
        self.steps = int(self.run.lengths.recall_steps)
        #: episodes of the recall protocol (``world.recall.episodes``)
        self.episodes = int(self.run.lengths.recall_episodes)
        self.run_seed = int(self.cfg.seed)
        self._learner = _ExternalLearner(self.run)
        self._episode: int | None = None
        self._t = self.steps  # no episode yet: step() needs a reset() first
        self._observation: Observation | None = None

    # -- what a subclass provides --------------------------------------------------------------
    def observation(self, observation: Observation) -> np.ndarray:
        """The Gymnasium observation (a new array) of what the imitator perceives."""
        raise NotImplementedError

    def command(self, action: Any, observation: Observation) -> Any:
        """The world's learner command for ``action`` in the current ``observation``."""
        raise NotImplementedError

    def reward(self, trace: dict[str, Any]) -> float:
        """This step's reward from the world's trace row (after the step)."""
        raise NotImplementedError

    def begin(self) -> None:
        """Per-episode bookkeeping of a subclass (after the world's episode has started)."""

    def render_frame(self) -> np.ndarray:
        """The current scene as an ``(H, W, 3)`` uint8 image."""
        raise NotImplementedError

    # -- what a policy needs (mirrorsim.envs.policy) -------------------------------------------
    #: the action mode whose action is a target for the inverse model (the others: its command)
    target_action = "target"

    @staticmethod
    def perceived(observation: np.ndarray) -> Observation:
        """The world's :class:`Observation` as far as a Gymnasium observation holds it."""
        raise NotImplementedError

    @staticmethod
    def no_target_action(size: int) -> np.ndarray:
        """The action that says "no target" (or "no command"): all NaN."""
        return np.full(size, np.nan)

    @staticmethod
    def encode_command(command: Any) -> Any:
        """The action (in a command mode) for the inverse model's ``command``."""
        raise NotImplementedError

    # -- Gymnasium -----------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        if getattr(self, "world", None) is None:
            raise RuntimeError("the environment is closed: make a new one with gymnasium.make")
        if seed is not None and (
            isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0
        ):
            raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
        super().reset(seed=seed)
        episode = None if options is None else options.get("episode")
        if seed is not None:
            self.run_seed = int(seed)
            episode = 0 if episode is None else episode
        if episode is None:
            episode = 0 if self._episode is None else self._episode + 1
        if isinstance(episode, bool) or not isinstance(episode, (int, np.integer)) or episode < 0:
            raise ConfigError(f"options['episode'] must be a non-negative integer, got {episode!r}")
        self._episode = int(episode)
        run = self.run
        run.seed = self.run_seed
        run.seed_recall_episode(self._episode)
        run.begin_episode("recall", self._episode, self._learner, self.run_seed)
        self._t = 0
        self.begin()
        self._observation = run.observation = self.world.observe()
        info = {"seed": self.run_seed, "episode": self._episode, "steps": self.steps}
        return self.observation(self._observation), info

    def step(self, action: Any):
        if getattr(self, "world", None) is None:
            raise RuntimeError("the environment is closed: make a new one with gymnasium.make")
        if self._t >= self.steps:
            raise RuntimeError("the episode has ended (or not begun): call reset() first")
        world, run = self.world, self.run
        self._learner.command = self.command(action, self._observation)
        run.schedule.step()  # the demonstrator (if any), then the learner's command
        world.before_step()
        world.step()
        world.after_step()
        omit = self.trace_omit
        trace = {k: _copy(v) for k, v in world.trace().items() if k not in omit}
        self._t += 1
        reward = float(self.reward(trace))
        self._observation = run.observation = world.observe()
        info = {"step": self._t, "trace": trace}  # the world's trace row of this step
        return self.observation(self._observation), reward, False, self._t >= self.steps, info

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        return self.render_frame()

    def close(self) -> None:
        world = getattr(self, "world", None)
        if world is not None:
            world.close()
            self.world = None
        super().close()


def _copy(value: Any) -> Any:
    """A trace value the caller may keep: arrays copied (the world may reuse its buffers)."""
    return np.array(value) if isinstance(value, np.ndarray) else value
