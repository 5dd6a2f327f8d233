"""The inverse model learned by self-exploration (``b21_explored``): its exploration, its counts,
its choice of move, its cache and its task-blindness."""

from __future__ import annotations

import functools
import json
import math

import numpy as np
import pytest
from _mirrorsim_plugins.b21 import B21Config, B21World, ExploredConfig, ExploredInverseModel
from _mirrorsim_plugins.b21.actions import FORWARD, LEFT, RIGHT, away
from _mirrorsim_plugins.b21.explore import (
    explore_episode,
    load_exploration,
    transition_counts,
    transitions,
)
from _mirrorsim_plugins.b21.explored import (
    AHEAD,
    N_STATES,
    NONE,
    UNREACHABLE,
    TransitionModel,
    expected_steps,
    state_index,
    state_indices,
)
from _mirrorsim_plugins.b21.rules import classify
from _mirrorsim_plugins.b21.world import Observation
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mirrorsim.errors import ConfigError
from mirrorsim.store.datasets import Recording

WORLD = B21World(B21Config())
R = WORLD.config.robot_radius
NORTH = math.pi / 2
STATES = ExploredConfig().rules_config()


def snap(x, y, heading):
    return WORLD.sonar.analytic(x, y, heading, WORLD.config.arena_size)


def wall(side, d, toward_deg):
    """The wall x = 0 on ``side`` at rim distance ``d``, the heading ``toward_deg`` into it."""
    c = math.radians(toward_deg)
    return snap(R + d, 2.5, NORTH + c if side > 0 else -NORTH - c)


def index(ranges):
    return state_index(classify(WORLD.sonar, list(ranges), STATES))


# -- the counts of a scripted exploration ---------------------------------------------------------


def test_counts_of_a_scripted_state_sequence():
    """Rows of known states and moves: each own move within an episode is one count; a move the
    avoidance drove and the step across an episode boundary are not counted."""
    middle = snap(2.5, 2.5, 0.0)  # no-wall
    left = wall(1, 0.3, 0.0)  # wall-left/good/parallel
    ahead = snap(2.5, R + 0.2, -NORTH)  # facing the wall y = 0
    assert (index(middle), index(ahead)) == (NONE, AHEAD)
    s_left = index(left)
    # episode 0: middle -F-> middle -F-> ahead -L(avoidance drove it)-> left -R-> left (end)
    # episode 1: left -L-> middle (end)
    rows = [middle, middle, ahead, left, left, left, middle]
    moves = [FORWARD, FORWARD, LEFT, RIGHT, -1, LEFT, -1]
    own = [True, True, False, True, True, True, True]
    stimuli = np.column_stack([np.array(rows), np.array(moves, dtype=float)])
    recording = Recording(stimuli, np.array(own), np.array([0, 0, 0, 0, 0, 1, 1]))
    states = state_indices(WORLD.sonar, stimuli[:, :-1], STATES)
    counts = transition_counts(states, recording, N_STATES)
    expected = np.zeros_like(counts)
    expected[NONE, FORWARD, NONE] = 1
    expected[NONE, FORWARD, AHEAD] = 1
    expected[s_left, RIGHT, s_left] = 1
    expected[s_left, LEFT, NONE] = 1
    np.testing.assert_array_equal(counts, expected)


def test_counts_of_a_scripted_exploration_in_the_pymunk_world():
    """Always FORWARD from a random pose: the robot drives into a wall, the avoidance turns it
    away; only the FORWARD moves that drove the robot are counted, and every state change they
    count is one the world's snapshots show."""
    steps = 300
    recording = explore_episode(WORLD.config, steps, seed=3, episode=0, moves=lambda rng: FORWARD)
    assert recording.stimuli.shape == (steps + 1, WORLD.stimulus_dim + 1)
    assert set(recording.stimuli[:-1, -1]) == {FORWARD} and recording.stimuli[-1, -1] == -1
    own = recording.in_context[:-1]
    assert 0 < own.sum() < steps  # the avoidance drove some steps: they are not the robot's
    states = state_indices(WORLD.sonar, recording.stimuli[:, :-1], STATES)
    counts = transition_counts(states, recording, N_STATES)
    assert counts.sum() == own.sum()
    assert counts[:, [LEFT, RIGHT]].sum() == 0
    before, _, after = transitions(recording)
    pairs = np.zeros((N_STATES, N_STATES), dtype=int)
    np.add.at(pairs, (states[before], states[after]), 1)
    np.testing.assert_array_equal(counts[:, FORWARD], pairs)
    assert counts[:, FORWARD, AHEAD].sum() > 0  # driving on reaches the wall


# -- the move chosen for hand-made counts ---------------------------------------------------------


def chain_counts():
    """States 0, 1, 2, 3: FORWARD 0 -> 1 always, LEFT 1 -> 2 always, RIGHT in 0 reaches 2 with
    probability 0.4 (else stays in 0); 2 stays in 2 on FORWARD, leaves to 1 on LEFT; state 3 is
    never left; RIGHT is never tried in 1."""
    c = np.zeros((4, 3, 4), dtype=np.int64)
    c[0, FORWARD, 1] = 10
    c[0, RIGHT, 2], c[0, RIGHT, 0] = 4, 6
    c[0, LEFT, 0] = 5
    c[1, LEFT, 2] = 10
    c[1, FORWARD, 1] = 10
    c[2, FORWARD, 2] = 9
    c[2, FORWARD, 1] = 1
    c[2, LEFT, 1] = 10
    c[2, RIGHT, 1] = 5
    c[3, :, 3] = 7
    return c


def test_the_move_takes_the_fewest_expected_steps():
    model = TransitionModel(chain_counts(), goal="state", at_target="stay")
    # RIGHT in 0 reaches 2 in one step 40% of the time (2.5 steps expected); FORWARD then LEFT
    # takes 2 for sure: a one-step rule would pick RIGHT, the expected steps pick FORWARD
    assert model.move(0, 2) == FORWARD
    assert model.move(1, 2) == LEFT
    assert model.move(2, 2) == FORWARD  # in the target's state: the move that stays in it
    v, q = expected_steps(chain_counts(), 2)
    assert v[2] == 0 and v[1] == pytest.approx(1) and v[0] == pytest.approx(2)
    assert q[0, RIGHT] == pytest.approx(2.5) and q[1, RIGHT] == np.inf  # never tried in 1
    assert v[3] == UNREACHABLE and model.move(3, 2) == -1  # nothing leads out of 3
    assert model.move(0, 3) == -1  # nothing leads into 3


def test_a_move_never_tried_is_never_chosen():
    c = chain_counts()
    c[1, LEFT] = 0  # now only FORWARD was tried in 1, and it stays there
    model = TransitionModel(c, goal="state", at_target="stay")
    assert model.move(1, 2) == -1
    assert model.move(0, 2) == RIGHT  # the only way left


def test_at_the_target_it_stays_or_drives_on():
    c = chain_counts()
    c[2, FORWARD] = [0, 5, 5, 0]  # FORWARD now leaves 2 half the time, LEFT always ...
    c[2, RIGHT] = [0, 0, 10, 0]  # ... and RIGHT never
    assert TransitionModel(c, goal="state", at_target="stay").move(2, 2) == RIGHT
    assert TransitionModel(c, goal="state", at_target="forward").move(2, 2) == FORWARD
    # and outside the target's state both steer alike
    assert TransitionModel(c, goal="state", at_target="forward").move(1, 2) == LEFT


def test_a_side_distance_goal_leaves_the_orientation_free():
    """wall-left/good/away (3) -> wall-left/good/parallel (4) takes one RIGHT... unless any
    orientation of wall-left/good will do: then 3 is in the goal already."""
    c = np.zeros((N_STATES, 3, N_STATES), dtype=np.int64)
    c[3, LEFT, 4] = 10
    c[3, FORWARD, 6] = 10  # good/away drifts to far/away
    c[6, LEFT, 3] = 10
    exact = TransitionModel(c, goal="state", at_target="forward")
    loose = TransitionModel(c, goal="side_distance", at_target="forward")
    assert exact.move(3, 4) == LEFT
    assert loose.goal_states(4) == (3, 4, 5) and loose.move(3, 4) == FORWARD
    assert loose.move(6, 4) == LEFT  # far -> good, whatever the orientation
    assert loose.goal_states(NONE) == (NONE,) and loose.goal_states(AHEAD) == (AHEAD,)


# -- the exploration: seeded, cached --------------------------------------------------------------


def test_the_exploration_is_seeded_and_cached(tmp_path):
    config, steps = WORLD.config, 200
    first, path, recorded = load_exploration(config, steps, 2, 5, tmp_path)
    assert recorded == 2 and path.is_file()
    again, same_path, recorded = load_exploration(config, steps, 2, 5, tmp_path)
    assert recorded == 0 and same_path == path
    np.testing.assert_array_equal(first.stimuli, again.stimuli)
    fresh, _, _ = load_exploration(config, steps, 2, 5, None)  # in memory, the same numbers
    np.testing.assert_array_equal(first.stimuli, fresh.stimuli)
    np.testing.assert_array_equal(first.in_context, fresh.in_context)
    other, other_path, _ = load_exploration(config, steps, 2, 6, tmp_path)
    assert other_path != path and not np.array_equal(other.stimuli, first.stimuli)
    path.write_bytes(b"not a recording")  # a corrupt cache is recorded again, never used
    redone, _, recorded = load_exploration(config, steps, 2, 5, tmp_path)
    assert recorded == 2
    np.testing.assert_array_equal(redone.stimuli, first.stimuli)


def test_bad_options_fail_in_one_sentence():
    with pytest.raises(ConfigError, match="steps"):
        ExploredConfig(steps=0)
    with pytest.raises(ConfigError, match="discretisation"):
        ExploredConfig(discretisation="gwr")
    with pytest.raises(ConfigError, match="far"):
        ExploredConfig(far=2.0)


# -- task-blindness: properties of the default exploration's model --------------------------------

NO_WALL_TARGET = WORLD.constant_target("nowall")
WALL_LEFT_TARGET = WORLD.constant_target("wallleft")


@functools.cache
def model() -> ExploredInverseModel:
    """The default exploration's model, explored once when a test first asks (~2 s: not while the
    suite is collected)."""
    explored = ExploredInverseModel(ExploredConfig(), WORLD)
    explored.prepare(None)
    return explored


def command(current, target):
    return model().command(target, Observation(current, True, {"ranges": current}))


@settings(max_examples=60, deadline=None)
@given(side=st.sampled_from((1, -1)), d=st.floats(0.08, 1.05), a=st.floats(-60.0, 60.0))
def test_a_no_wall_target_never_turns_toward_a_wall(side, d, a):
    x = wall(side, d, a)
    assume(classify(WORLD.sonar, x.tolist(), STATES).side == ("left" if side > 0 else "right"))
    assert command(x, NO_WALL_TARGET) in (FORWARD, away(side))


@settings(max_examples=30, deadline=None)
@given(degrees=st.integers(-180, 180))
def test_in_the_open_both_targets_drive_on(degrees):
    """In the arena's middle a no-wall target is reached (it drives on), and a wall-left target
    sets off to find a wall: the same move, for two reasons."""
    x = snap(2.5, 2.5, math.radians(degrees))
    assert command(x, NO_WALL_TARGET) == FORWARD
    assert command(x, WALL_LEFT_TARGET) == FORWARD


def test_driven_by_constant_targets_it_follows_walls_only_when_told():
    """Closed loop in the world: a constant no-wall target earns (almost) no energy, a constant
    wall-on-the-left target earns it most steps: what it does is what the target says."""
    earned = {}
    for name, target in (("nowall", NO_WALL_TARGET), ("wallleft", WALL_LEFT_TARGET)):
        energy = 0.0
        for episode in range(2):
            rng = np.random.default_rng(episode)
            WORLD.initialize_episode("recall", episode, rng)
            model().reset(rng)
            for _ in range(900):
                WORLD.act_learner(command(WORLD.observe().stimulus, target))
                WORLD.step()
                energy += WORLD.trace()["energy"]
        earned[name] = energy / 1800
    assert earned["nowall"] < 0.05
    assert earned["wallleft"] > 0.4


# -- through the command line -------------------------------------------------------------------


def test_an_explored_run_caches_its_exploration_and_repeats_its_numbers(in_tmp):
    from tests.conftest import run_command

    args = (
        "+world=b21",
        "inverse_model=b21_explored",
        "inverse_model.steps=400",
        "inverse_model.episodes=2",
        "attention.novelty=0.3",
        "world.learn.steps=1500",
        "world.recall.steps=600",
        "render=false",
        "figures=false",
    )
    first = run_command(*args, cwd=in_tmp)
    assert first.returncode == 0, first.stderr
    (explored,) = (in_tmp / "runs" / "datasets").glob("b21-explore-*-seed0.npz")
    stamp = explored.stat().st_mtime_ns
    import mirrorsim

    mirrorsim.run(list(args))  # the same run again (from Python: one process start less)
    assert explored.stat().st_mtime_ns == stamp  # read from the cache, not explored again
    runs = sorted((in_tmp / "runs" / "b21").iterdir())
    m1, m2 = (json.loads((r / "metrics.json").read_text()) for r in runs)
    assert m1["inverse_model"] == "b21_explored"
    for key in ("energy", "energy_shuffled", "energy_nowall", "energy_wallleft", "nodes"):
        assert m1[key] == m2[key], key
    log = (runs[0] / "mirrorsim.log").read_text()
    assert "exploration:" in log and "recorded into" in log


def test_a_bad_exploration_option_is_one_line_and_exit_2(in_tmp):
    from tests.conftest import run_command

    proc = run_command(
        "+world=b21", "inverse_model=b21_explored", "inverse_model.steps=0", cwd=in_tmp
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "inverse_model.steps" in lines[0], proc.stderr


def test_its_state_thresholds_need_not_hold_the_rules_distance():
    # the explored model uses the rules' states only: a far band below the rules' holding
    # distance (0.325 m) is its own choice
    assert ExploredConfig(near=0.1, far=0.3).rules_config().far == 0.3
