"""The learned mirror system of a finished run, as a policy for the Gymnasium environments.

``mirrorsim.policy(run_dir)`` rebuilds the run's learner from its folder: the config from
``.hydra/config.yaml``, the demonstration from the recording the run used (its ``metrics.json``
names it; recorded afresh, identically, when that file is gone), then the same learning phase,
which gives the same network bit for bit; it is checked against the run's ``network.npz``. (The
saved network alone is not enough: the perception's scaling, fitted on the recording, is not in
it.) ``act(observation)`` is then one recall step of the imitator: the perception (min-max scaled,
with the recall's noise stream for the episode), the winning node's schema target and, in an
environment's command mode, the run's inverse model, seeded as the recall seeds it.

Run in the environment with the run's config and seed, it scores what the run's own recall
scored: the same world seeds, perception noise and inverse-model generator per episode::

    pi = mirrorsim.policy(run_dir)
    env = pi.make_env()
    for episode in range(pi.episodes):
        obs, info = env.reset(seed=pi.seed if episode == 0 else None)
        pi.reset(info["episode"])
        ...  # env.step(pi.act(obs)) until truncated
"""

from __future__ import annotations

import json
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from mirrorsim import controls
from mirrorsim.application import assembly
from mirrorsim.envs.config import run_config
from mirrorsim.errors import ConfigError, DatasetError, MirrorsimError
from mirrorsim.store import datasets

#: world name -> (environment id, class path)
WORLD_ENVS = {
    "b21": ("mirrorsim/B21-v0", "mirrorsim.envs.b21:B21Env"),
    "humanoid": ("mirrorsim/Humanoid-v0", "mirrorsim.envs.humanoid:HumanoidEnv"),
}


def _env_class(path: str) -> type:
    import importlib

    module, name = path.split(":")
    return getattr(importlib.import_module(module), name)


class MirrorPolicy:
    """A finished run's mirror system acting in its world's Gymnasium environment.

    Args:
        run_dir: the run's folder (``metrics.json``, ``network.npz``, ``.hydra/config.yaml``).
        action: the environment's action mode the actions are for (default: the environment's
            default: ``target`` for the B21, ``posture`` for the humanoid).

    Attributes:
        seed: the run's seed; ``episodes`` / ``steps``: its recall protocol's lengths.
        winner: the node that won at the last :meth:`act` (-1: none, no target).
        metrics: the run's ``metrics.json``.

    Raises:
        MirrorsimError: not a complete run folder, a world without an environment, or a network
            that does not come out as the run's; :class:`~mirrorsim.errors.DatasetError` (one)
            where ``network.npz`` is missing, truncated or corrupt.
    """

    def __init__(self, run_dir: str | Path, action: str | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.metrics = _metrics(self.run_dir)
        network = self.run_dir / "network.npz"
        saved = _saved_network(network)  # before learning again: a torn file is said at once
        cfg = run_config(self.run_dir)
        world = cfg.world.get("name") if cfg.get("world") is not None else None
        if world not in WORLD_ENVS:
            known = ", ".join(WORLD_ENVS)
            raise MirrorsimError(
                f"no Gymnasium environment for world {world!r} (there are: {known})"
            )
        self.env_id, env_path = WORLD_ENVS[world]
        self.env_class = _env_class(env_path)
        action = self.env_class.actions[0] if action is None else action
        if action not in self.env_class.actions:
            raise ConfigError(
                f"action must be one of {', '.join(self.env_class.actions)}; got {action!r}"
            )
        self.action = action
        reg = assembly.registry(tuple(cfg.plugins.paths), bool(cfg.plugins.strict))
        self.cfg = cfg
        self.run = run = assembly.build_run(cfg, reg)
        try:
            run.learn(_recording(run, cfg, self.metrics, self.run_dir))
            _check_network(run, network, saved)
        except BaseException:
            run.world.close()
            raise
        self.seed = int(cfg.seed)
        self.episodes = int(run.lengths.recall_episodes)
        self.steps = int(run.lengths.recall_steps)
        self.recaller = controls.MirrorRecall(run.mirror, run.perception)
        self.winner = -1
        self._episode: int | None = None

    def make_env(self, **kwargs: Any):
        """``gymnasium.make`` of this run's world with the run's config and this action mode
        (``kwargs`` go to the environment: ``render_mode``, ``overrides`` ...)."""
        import gymnasium

        kwargs.setdefault("action", self.action)
        return gymnasium.make(self.env_id, run_dir=str(self.run_dir), **kwargs)

    def reset(self, episode: int | None = None, seed: int | None = None) -> None:
        """Start recall episode ``episode`` (default: the next one; the first is 0) of ``seed``
        (default: the run's): the perception noise and the inverse model seeded for it, no
        node winning yet. Call it with the episode the environment's ``reset`` reports."""
        if seed is not None:
            self.run.seed = int(seed)
            episode = 0 if episode is None else episode
        if episode is None:
            episode = 0 if self._episode is None else self._episode + 1
        self._episode = int(episode)
        self.run.seed_recall_episode(self._episode)
        self.recaller.reset(self._episode)
        self.winner = -1

    def act(self, observation: np.ndarray) -> Any:
        """The mirror system's action for ``observation`` (an all-NaN action when no node wins
        and the action is a target)."""
        if self._episode is None:
            self.reset(0)
        perceived = self.env_class.perceived(observation)
        run = self.run
        x = run.perception(perceived.stimulus, run.imitator.rng)
        self.winner, goal = self.recaller(x)
        if self.action == self.env_class.target_action:
            if goal is None:
                return self.env_class.no_target_action(len(perceived.stimulus))
            return np.array(goal, dtype=np.float64)
        try:
            command = run.inverse_model.command(goal, perceived)
        except KeyError as exc:
            name = type(run.inverse_model).__name__
            raise MirrorsimError(
                f"the inverse model {name} reads {exc} of the world's observation, which the "
                f"{self.action!r} actions' observation does not hold; use action='target'"
            ) from None
        return self.env_class.encode_command(command)

    def close(self) -> None:
        """Release the world the policy's inverse model was built on."""
        self.run.world.close()


def _metrics(run_dir: Path) -> dict:
    path = run_dir / "metrics.json"
    try:
        metrics = json.loads(path.read_text())
    except (OSError, ValueError):
        raise MirrorsimError(f"{run_dir} holds no finished run: no readable metrics.json") from None
    if not isinstance(metrics, dict):
        raise MirrorsimError(
            f"{run_dir} holds no finished run: its metrics.json is not a JSON object"
        )
    if not metrics.get("complete"):
        raise MirrorsimError(f"the run in {run_dir} is not complete")
    return metrics


def _recording(run, cfg, metrics: dict, run_dir: Path) -> datasets.Recording:
    """The recording the run learnt from: its file if it is still there, else recorded again
    (the recording depends only on the world's config and ``world.record_seed``).

    ``metrics.json`` names the file as the run saw it, relative to the folder it ran from; seen
    from elsewhere, a sweep job's recording is still found in its sweep folder's ``datasets/``.
    """
    w = run.world.config
    expect = {
        "world": run.world.name,
        "config_hash": assembly.world_hash(cfg.world, type(run.world)),
    }
    expect["record_seed"] = int(w.record_seed)
    named = metrics.get("dataset")
    if named:
        near = [folder / "datasets" / Path(named).name for folder in run_dir.resolve().parents]
        for path in [Path(named), *near[:3]]:
            if path.is_file():
                try:
                    return datasets.load(path, expect)
                except DatasetError:
                    continue
    return run.record()


def _saved_network(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The weights and node ids the run saved in ``path`` (``network.npz``).

    Raises:
        DatasetError: the file is missing, empty, truncated, corrupt or not a network's.
    """
    if not path.is_file():
        raise DatasetError(f"{path} is missing: the run's network is not there to check against")
    try:
        with np.load(path, allow_pickle=False) as saved:
            weights, ids = saved["weights"], saved["node_ids"]
    except (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise DatasetError(
            f"{path} does not read as the run's network ({_why(exc)}): it is truncated or corrupt"
        ) from None
    return weights, ids


def _why(exc: BaseException) -> str:
    """What is wrong with a ``network.npz`` that ``numpy.load`` refused, in a few words."""
    text = str(exc).strip().strip("'\"")
    if isinstance(exc, EOFError):
        return "the file is empty"
    if isinstance(exc, zipfile.BadZipFile):
        return f"not a whole .npz archive: {text}" if text else "not a whole .npz archive"
    if isinstance(exc, ValueError) and "pickle" in text:  # neither an archive nor an array
        return "not an .npz archive"
    return text.splitlines()[0] if text else type(exc).__name__


def _check_network(run, path: Path, saved: tuple[np.ndarray, np.ndarray]) -> None:
    weights, ids = saved
    net = run.network
    if not (np.array_equal(net.weights, weights) and np.array_equal(net.node_ids, ids)):
        raise MirrorsimError(
            f"learning again from the run's config does not give the network in {path} "
            "(the code or the recording changed since the run)"
        )
