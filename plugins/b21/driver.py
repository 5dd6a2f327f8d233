"""A minimal stand-in for :mod:`mirrorsim.scheduler`, for this plug-in's tests and benchmarks.

It steps one live episode in the scheduler's order (observe; demonstrator acts; learner acts;
``before_step``, ``step``, ``after_step``; ``trace``) and returns the stacked traces, plus the
observed stimuli and social-context flags.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def run_episode(
    world,
    phase: str,
    steps: int,
    seed: int = 0,
    controller: Any = None,
    episode: int = 0,
) -> dict[str, np.ndarray]:
    """Step ``world`` for ``steps`` of ``phase``; ``controller`` drives the robot in recall (the
    innate behaviour drives it in record). Seeds: world ``seed``, demonstrator ``seed + 1``,
    learner ``seed + 2``."""
    world.initialize_episode(phase, episode, np.random.default_rng(seed))
    demo = world.demonstrator(phase)
    learner = world.innate_behaviour(phase) if phase == "record" else controller
    demo_rng = np.random.default_rng(seed + 1)
    learner_rng = np.random.default_rng(seed + 2)
    stimuli = np.empty((steps, world.stimulus_dim))
    context = np.empty(steps, dtype=bool)
    rows = []
    for t in range(steps):
        obs = world.observe()
        stimuli[t] = obs.stimulus
        context[t] = obs.in_context
        if demo is not None:
            world.act_demonstrator(demo(obs, demo_rng))
        if learner is not None:
            world.act_learner(learner(obs, learner_rng))
        world.before_step()
        world.step()
        world.after_step()
        rows.append(world.trace())
    out = {key: np.asarray([row[key] for row in rows]) for key in rows[0]}
    out["stimulus"] = stimuli
    out["in_context"] = context
    return out
