"""``b21_explored``: an inverse model learned by self-exploration (beyond the paper, section 6).

Before learning, the robot explores the arena alone (:mod:`.explore`: ``episodes`` x ``steps``
random moves, no human, cached like a demonstration). Its sonar snapshots are discretised with
the rule model's state classes (:func:`~.rules.classify`: 2 sides x 3 distances x 3 orientations,
wall-ahead, no-wall: 20 states; the thresholds are this model's options) and it counts, per state
and move, the next state. The counts make a transition matrix ``P(s2 | s, a)``.

In recall the current snapshot and the target (the winning node's vector) are each mapped to a
state, and the robot makes the move that reaches the target's state in the fewest expected steps
through the transition graph: for a goal ``G`` (solved once per target state, when first asked
for) value iteration gives ``V(s)``, the expected number of steps from ``s`` into ``G`` under the
best moves, ``V = 0`` in ``G``; the move is ``argmin_a 1 + sum_s2 P(s2 | s, a) V(s2)``. A move
never tried in a state is never chosen.

``goal`` (default ``side_distance``): ``G`` is every state with the target's side and distance,
its orientation left free, as the rule model leaves the target's convergence free on the same
side (``state``: the target's state alone). ``at_target`` (default ``forward``): in ``G`` the goal
is reached and the robot drives on (``stay``: the move after which it is back in ``G`` soonest).
Both defaults were chosen on 8 runs of the fig9 sweep (plugins/b21/README.md, "b21_explored"):
with ``stay`` a no-wall target holds the robot turning on the spot in the open, the no-wall node
then wins every step and it never reaches a wall; with ``state`` a small network's far walls
heading away send it off every wall it finds.

It knows nothing of the task: only (current state, target state) -> move, learned from its own
random moves. No target (no node won), a state the exploration never saw, or a target state it
never reached from here: the robot wanders, as the rule model does with no target.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mirrorsim.config import ComponentConfig, require, require_choice

from .actions import ACTIONS, FORWARD
from .config import RulesConfig
from .explore import exploration_key, load_exploration, transition_counts
from .rules import State, classify
from .sonar import SonarArray
from .wander import Wanderer

log = logging.getLogger(__name__)

#: how the exploration's snapshots become states: the rule model's state classes
DISCRETISATIONS = ("classes",)
#: what reaching the target's state means (:class:`TransitionModel`)
GOALS = ("state", "side_distance")
AT_TARGET = ("forward", "stay")
SIDES = ("left", "right")
N_STATES = 2 * 9 + 2
AHEAD, NONE = 18, 19
#: the expected steps of a state that cannot reach the target (an upper bound of every real one)
UNREACHABLE = 1e6


def state_index(state: State) -> int:
    """0-8: wall-left (3 x distance + orientation), 9-17: wall-right, 18: wall-ahead,
    19: no-wall."""
    if state.side == "ahead":
        return AHEAD
    if state.side == "none":
        return NONE
    return 9 * SIDES.index(state.side) + 3 * state.dist + state.orient


def state_indices(sonar: SonarArray, rows: np.ndarray, config: RulesConfig) -> np.ndarray:
    """The state index of every snapshot (row) of ``rows`` (metres)."""
    rows = np.ascontiguousarray(rows, dtype=float)
    return np.array([state_index(classify(sonar, r, config)) for r in rows], dtype=int)


def expected_steps(counts: np.ndarray, goal, tol: float = 1e-6, limit: int = 5000):
    """Value iteration: ``(V, Q)`` for reaching state ``goal`` (an index, or a sequence of them:
    any of those states) under the counted transitions.

    ``V[s]``: the expected steps from ``s`` to ``goal`` (``V[goal] = 0``; ``UNREACHABLE`` where
    no move sequence of the exploration leads there); ``Q[s, a]``: the same after move ``a`` first
    (``inf`` for a move never tried in ``s``). In ``goal`` itself ``Q[goal, a]`` is the expected
    steps until the robot is in ``goal`` again.
    """
    goal = np.atleast_1d(np.asarray(goal, dtype=int))
    n = counts.sum(axis=2)
    tried = n > 0
    p = np.divide(counts, n[..., None], out=np.zeros(counts.shape), where=tried[..., None])
    # A move's self-loop only delays leaving a state: iterating on the expected steps until it
    # is left, (1 + sum over s2 != s of P V) / (1 - P(s | s, a)), is the same fixed point, reached
    # in far fewer sweeps than with the loops in (one step in a state often stays in it).
    states = np.arange(len(counts))
    stay = p[states, :, states]
    off = p.copy()
    off[states, :, states] = 0.0
    leaves = tried & (stay < 1.0)
    v = np.full(len(counts), UNREACHABLE)
    v[goal] = 0.0
    for _ in range(limit):
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(leaves, (1.0 + off @ v) / (1.0 - stay), np.inf)
        new = np.minimum(q.min(axis=1), UNREACHABLE)
        new[goal] = 0.0
        done = np.max(np.abs(new - v)) < tol
        v = new
        if done:
            break
    q = np.where(tried, 1.0 + p @ v, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        leave = np.where(leaves, (1.0 + off @ v) / (1.0 - stay), np.inf)
    outside = ~np.isin(states, goal)
    q[outside] = leave[outside]
    return v, q


class TransitionModel:
    """Counted transitions and the move they give for each (current, target) state pair.

    Args:
        counts: ``counts[s, a, s2]`` (:func:`~.explore.transition_counts`).
        goal: ``state``: the target's state is the goal; ``side_distance``: any state with the
            target's side and distance (its orientation left free, as the rule model leaves the
            target's convergence free on the same side).
        at_target: what to do in the goal itself: ``forward``: drive on (the goal is reached,
            nothing to steer for); ``stay``: the move after which the robot is back in the goal
            soonest.
    """

    def __init__(
        self, counts: np.ndarray, goal: str = "side_distance", at_target: str = "forward"
    ) -> None:
        self.counts = counts
        self.goal = goal
        self.at_target = at_target
        self._moves: dict[int, np.ndarray] = {}

    def goal_states(self, goal: int) -> tuple[int, ...]:
        """The states that count as reaching the target's state ``goal``."""
        if self.goal == "state" or goal in (AHEAD, NONE):
            return (goal,)
        first = goal - goal % 3  # the same side and distance, every orientation
        return (first, first + 1, first + 2)

    def moves_to(self, goal: int) -> np.ndarray:
        """The move for each current state towards ``goal`` (-1: none known)."""
        moves = self._moves.get(goal)
        if moves is None:
            goals = list(self.goal_states(goal))
            v, q = expected_steps(self.counts, goals)
            moves = np.argmin(q, axis=1)
            unknown = ~np.isfinite(q).any(axis=1) | (q.min(axis=1) >= UNREACHABLE)
            moves[unknown] = -1
            if self.at_target == "forward":
                moves[goals] = FORWARD
            self._moves[goal] = moves
        return moves

    def move(self, current: int, goal: int) -> int:
        return int(self.moves_to(goal)[current])


@dataclass
class ExploredConfig(ComponentConfig):
    """The self-exploration and its discretisation (``inverse_model=b21_explored``).

    Attributes:
        steps: random moves per exploration episode (0.24 s each) ...
        episodes: ... and episodes, each from a random pose (seeded by ``seed``).
        seed: the exploration's seed (independent of the run's: every run of a sweep uses the
            same exploration, as it uses the same demonstration).
        discretisation: ``classes``: the rule model's 20 state classes, with the thresholds
            below (metres, degrees; see :class:`~.config.RulesConfig`).
        wall_range, ahead, near, far, parallel_deg: the state classes' thresholds.
        goal: ``state`` (the target's state) or ``side_distance`` (any state with the target's
            side and distance): what the moves steer for (:class:`TransitionModel`).
        at_target: in the goal: ``forward`` (drive on) or ``stay`` (the move that returns to
            it soonest).
    """

    steps: int = 5000
    episodes: int = 4
    seed: int = 0
    discretisation: str = "classes"
    wall_range: float = 1.2
    ahead: float = 0.5
    near: float = 0.15
    far: float = 0.5
    parallel_deg: float = 10.0
    goal: str = "side_distance"
    at_target: str = "forward"

    def __post_init__(self) -> None:
        require(self.steps >= 1, "steps", f"must be at least 1, got {self.steps}")
        require(self.episodes >= 1, "episodes", f"must be at least 1, got {self.episodes}")
        require(self.seed >= 0, "seed", f"must be non-negative, got {self.seed}")
        require_choice(self, "discretisation", DISCRETISATIONS)
        require_choice(self, "goal", GOALS)
        require_choice(self, "at_target", AT_TARGET)
        self.rules_config()  # the thresholds' own checks

    def rules_config(self) -> RulesConfig:
        return RulesConfig(
            wall_range=self.wall_range,
            ahead=self.ahead,
            near=self.near,
            far=self.far,
            parallel_deg=self.parallel_deg,
            # only the states' thresholds matter here; a holding distance within them
            hold_distance=(self.near + self.far) / 2,
        )


# the transition models built in this process, by exploration and discretisation: a sweep's
# worker runs many jobs on one exploration
_models: dict[tuple, TransitionModel] = {}


class ExploredInverseModel:
    """``b21_explored``: target + current sonar snapshot -> the move its exploration says gets
    there soonest.

    Args:
        config: the :class:`ExploredConfig` (None: the defaults).
        world: the :class:`~.world.B21World` it drives (its config is the exploration's world).
    """

    def __init__(self, config: ExploredConfig | None, world) -> None:
        if config is None:
            config = ExploredConfig()
        elif not isinstance(config, ExploredConfig):  # a plain mapping of options
            config = ExploredConfig(**dict(config))
        self.config = config
        self.states = config.rules_config()
        self.world_config = world.config
        self.sonar: SonarArray = world.sonar
        self.wander = Wanderer.from_config(world.config)
        self.rng = np.random.default_rng(0)
        self.model: TransitionModel | None = None
        # a target's state class by the target's bytes: a node's target is the same vector every
        # step it wins (as b21_rules remembers what a target shows)
        self._goals: dict[tuple[str, bytes], int] = {}

    def _key(self) -> tuple:
        c = self.config
        explored = exploration_key(self.world_config, c.steps, c.episodes, c.seed)
        states = (c.discretisation, c.wall_range, c.ahead, c.near, c.far, c.parallel_deg)
        return (explored, *states, c.goal, c.at_target)

    def prepare(self, folder: Path | None = None) -> TransitionModel:
        """Explore (or read the cached exploration in ``folder``; None: explore in memory) and
        count its transitions. Called by the run before recall; else on the first command."""
        # the folder too: a model built elsewhere would leave this folder without its cache file
        key = (*self._key(), None if folder is None else str(Path(folder).resolve()))
        model = _models.get(key)
        if model is None:
            c = self.config
            t0 = time.perf_counter()
            recording, path, recorded = load_exploration(
                self.world_config, c.steps, c.episodes, c.seed, folder
            )
            states = state_indices(self.sonar, recording.stimuli[:, :-1], self.states)
            counts = transition_counts(states, recording, N_STATES)
            model = TransitionModel(counts, c.goal, c.at_target)
            _models.clear()  # one exploration per process at a time is what a sweep needs
            _models[key] = model
            visited = int((model.counts.sum(axis=(1, 2)) > 0).sum())
            log.info(
                "exploration: %d own transitions, %d of %d states visited, %s in %.2f s",
                int(model.counts.sum()),
                visited,
                N_STATES,
                "explored in memory"
                if path is None
                else (f"recorded into {path}" if recorded else f"read from {path}"),
                time.perf_counter() - t0,
            )
        self.model = model
        return model

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.wander.reset()

    def command(self, target, observation) -> int:
        if target is None:
            return self.wander(self.rng)
        model = self.model or self.prepare()
        ranges = observation.state.get("ranges", observation.stimulus)
        current = state_index(classify(self.sonar, ranges, self.states))
        key = (target.dtype.str, target.tobytes()) if isinstance(target, np.ndarray) else None
        goal = self._goals.get(key) if key is not None else None
        if goal is None:
            goal = state_index(classify(self.sonar, target, self.states))
            if key is not None:
                self._goals[key] = goal
        move = model.move(current, goal)
        if move < 0:
            return self.wander(self.rng)
        return ACTIONS[move]
