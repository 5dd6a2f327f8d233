"""Self-exploration: the B21 wanders the arena alone and counts its own state transitions.

The paper's section 6: an inverse model "acquired ... through self-exploration", as its authors did
in simulation with "a discretised database of states and transition matrices obtained by letting
the agent explore its environment". :func:`explore_episode` is that exploration: the robot, alone
in the arena (no human, no interrupts), draws random moves with the world's own wandering
(:class:`~.wander.Wanderer`, the ``random`` baseline's) for a stated number of steps and keeps
every sonar snapshot and the move it then made. Obstacle avoidance still guards it; a step that
the avoidance drove is marked as not the robot's own (``in_context`` False) and its transition is
not counted: its move was not the one commanded.

The exploration is a :class:`~mirrorsim.store.datasets.Recording` (stimuli: the ``sonar_count``
ranges, then the move, ``-1`` on an episode's last row), cached and verified like a demonstration
(:func:`load_exploration`). :func:`transition_counts` discretises it with the rule model's state
classes (:func:`.explored.state_index`) and counts, per (state, move), the next states.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mirrorsim.engine.scheduler import derive_rng
from mirrorsim.store import datasets

from .actions import ACTIONS
from .config import B21Config, B21RecallConfig
from .wander import Wanderer

log = logging.getLogger(__name__)

#: the ``world`` name in an exploration's header and cache file name
KIND = "b21-explore"
#: bump when what an exploration records changes: old cache files are then recorded anew
VERSION = 1


def explore_config(world_config: B21Config, steps: int) -> B21Config:
    """The world config of an exploration episode: the world's, with no interrupt within it."""
    recall = B21RecallConfig(episodes=1, steps=steps, interrupt_every=steps + 1)
    return dataclasses.replace(world_config, recall=recall)


def explore_episode(
    world_config: B21Config,
    steps: int,
    seed: int,
    episode: int,
    moves: Callable[[np.random.Generator], int] | None = None,
) -> datasets.Recording:
    """Episode ``episode`` of the exploration seeded ``seed``: ``steps`` random moves.

    The robot starts at a random pose (as in recall) and wanders; row ``t`` holds the sonar
    ranges before move ``t`` and the move, the last row (after the last move) the move ``-1``.
    ``in_context[t]``: move ``t`` drove the robot (obstacle avoidance did not take over).
    ``moves``: what draws each move instead of the wandering (a scripted exploration, in tests).
    """
    from .world import B21World  # the world imports the inverse models' modules

    world = B21World(explore_config(world_config, steps))
    rng = derive_rng(seed, f"explore/{episode}")
    wander = moves or Wanderer.from_config(world.config)
    rows = np.empty((steps + 1, world.stimulus_dim + 1))
    own = np.zeros(steps + 1, dtype=bool)
    try:
        world.initialize_episode("recall", episode, rng)
        for t in range(steps):
            rows[t, :-1] = world.observe().stimulus
            move = wander(rng)
            rows[t, -1] = move
            world.act_learner(move)
            world.step()
            own[t] = world.trace()["avoidance"] == 0.0
        rows[steps, :-1] = world.observe().stimulus
        rows[steps, -1] = -1
    finally:
        world.close()
    return datasets.Recording(rows, own, np.full(steps + 1, episode, dtype=np.int32))


def exploration_key(world_config: B21Config, steps: int, episodes: int, seed: int) -> str:
    """The cache key of an exploration: the world config that shapes it (not the recall's
    lengths), its steps, episodes and seed."""
    plain = dataclasses.asdict(world_config)
    plain.pop("recall", None)
    plain.pop("learn", None)
    plain.pop("name", None)
    plain.pop("record_seed", None)
    return datasets.config_hash(
        {"world": plain, "steps": steps, "episodes": episodes, "seed": seed, "version": VERSION}
    )


def load_exploration(
    world_config: B21Config, steps: int, episodes: int, seed: int, folder: Path | None
) -> tuple[datasets.Recording, Path | None, int]:
    """The exploration, from ``folder``'s cache (recorded there, once, when missing), or recorded
    in memory when ``folder`` is None. Returns it, its file and how many episodes were recorded
    by this call."""
    if folder is None:
        parts = [explore_episode(world_config, steps, seed, ep) for ep in range(episodes)]
        return _joined(parts), None, episodes
    h = exploration_key(world_config, steps, episodes, seed)
    path = datasets.cache_path(folder, KIND, h, seed)
    expect = {"world": KIND, "config_hash": h, "record_seed": seed}
    recording, recorded = datasets.load_or_record_episodes(
        path, expect, lambda ep: explore_episode(world_config, steps, seed, ep), episodes
    )
    return recording, path, recorded


def _joined(parts: list[datasets.Recording]) -> datasets.Recording:
    return datasets.Recording(
        np.concatenate([p.stimuli for p in parts]),
        np.concatenate([p.in_context for p in parts]),
        np.concatenate([p.episode for p in parts]),
    )


def transitions(recording: datasets.Recording) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The counted transitions of an exploration: row indices ``t`` (state before), the moves,
    and ``t + 1`` (state after), for every own move within an episode."""
    moves = recording.stimuli[:-1, -1].astype(int)
    same = recording.episode[:-1] == recording.episode[1:]
    keep = same & recording.in_context[:-1] & (moves >= 0)
    t = np.flatnonzero(keep)
    return t, moves[t], t + 1


def transition_counts(
    states: np.ndarray, recording: datasets.Recording, n_states: int
) -> np.ndarray:
    """``counts[s, a, s2]``: how often move ``a`` in state ``s`` led to state ``s2``.

    ``states``: the state index of every row of ``recording`` (:func:`.explored.state_indices`)."""
    before, moves, after = transitions(recording)
    counts = np.zeros((n_states, len(ACTIONS), n_states), dtype=np.int64)
    np.add.at(counts, (states[before], moves, states[after]), 1)
    return counts
