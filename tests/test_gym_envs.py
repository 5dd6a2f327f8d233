"""The Gymnasium environments (mirrorsim/B21-v0, mirrorsim/Humanoid-v0) and the mirror policy.

The policy tests are the point: a finished run's mirror system, run in the Gymnasium loop with the
run's config and seed, scores exactly what the run's own recall scored (and moves the learner's
body along the same path, step for step).
"""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mirrorsim
from mirrorsim.errors import ConfigError, MirrorsimError

B21_RUN = [
    "+world=b21",
    "attention.novelty=0.3",
    "world.learn.steps=4000",
    "world.recall.steps=300",
    "world.recall.episodes=2",
    "controls=[]",
    "figures=false",
]
HUMANOID_RUN = [
    "+world=humanoid",
    "attention.novelty=0.8",
    "world.learn.episodes=3",
    "world.learn.steps=1500",
    "world.recall.steps=1500",
    "world.recall.episodes=2",
    "controls=[]",
    "figures=false",
]


def _run(tmp_path_factory, name, overrides, seed):
    base = tmp_path_factory.mktemp(name)
    result = mirrorsim.run(
        [*overrides, f"seed={seed}", f"datasets_dir={base / 'datasets'}"], run_dir=base / "run"
    )
    return result.run_dir


@pytest.fixture(scope="module")
def b21_run(tmp_path_factory):
    return _run(tmp_path_factory, "b21", B21_RUN, seed=2)


@pytest.fixture(scope="module")
def humanoid_run(tmp_path_factory):
    return _run(tmp_path_factory, "humanoid", HUMANOID_RUN, seed=1)


def play(policy, env):
    """The policy through every episode of its run's recall protocol, in the Gymnasium loop.

    Returns the per-episode returns and the per-episode traces (the world's trace rows stacked,
    with the winning node per step), as ``World.measure`` takes them.
    """
    returns, traces = [], []
    for episode in range(policy.episodes):
        obs, info = env.reset(seed=policy.seed if episode == 0 else None)
        assert info["episode"] == episode
        policy.reset(info["episode"])
        rows, total, done = [], 0.0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            assert not terminated
            rows.append({**info["trace"], "winner": policy.winner})
            total += reward
            done = truncated
        assert len(rows) == policy.steps
        returns.append(total)
        traces.append({k: np.asarray([r[k] for r in rows]) for k in rows[0]})
    return returns, traces


def metrics_of(run_dir):
    return json.loads((run_dir / "metrics.json").read_text())


# -- the policy scores in the Gymnasium loop what the run's recall scored ---------------------
@pytest.mark.parametrize("action", ["target", "motor"])
def test_b21_policy_scores_the_runs_energy(b21_run, action):
    policy = mirrorsim.policy(b21_run, action=action)
    env = policy.make_env()
    returns, traces = play(policy, env)
    metrics = metrics_of(b21_run)
    # an episode's return is its energy; the run's energy is their mean
    assert float(np.mean(returns)) == metrics["energy"]
    measured = env.unwrapped.world.measure(traces)
    for key in ("energy", "energy_raw", "avoidance_triggers", "interrupts"):
        assert measured[key] == metrics[key], key
    # not just the same totals: the robot drives the same path, step for step
    with np.load(b21_run / "recall_trace.npz") as saved:
        for key in ("x", "y", "heading", "command", "winner"):
            got = np.stack([t[key] for t in traces])
            assert np.array_equal(got, saved[key]), key
    assert (np.stack([t["winner"] for t in traces]) >= 0).mean() > 0.5  # the network does act
    env.close()
    policy.close()


@pytest.mark.parametrize("action", ["posture", "target"])
def test_humanoid_policy_scores_the_runs_wrist_distance_and_score(humanoid_run, action):
    policy = mirrorsim.policy(humanoid_run, action=action)
    env = policy.make_env()
    returns, traces = play(policy, env)
    metrics = metrics_of(humanoid_run)
    assert metrics["score"] > 0  # something to reproduce beyond the movement's form
    measured = env.unwrapped.world.measure(traces)
    for key in (
        "wrist_distance",
        "wrist_distance_window",
        "score",
        "scaled_score",
        "no_winner_fraction",
    ):
        assert measured[key] == metrics[key], key
    # an episode's return is its score minus its mean wrist distance
    assert np.mean(returns) == pytest.approx(
        metrics["score"] - metrics["wrist_distance"], abs=1e-12
    )
    with np.load(humanoid_run / "recall_trace.npz") as saved:
        for key in ("imit_wrist", "imit_glass", "demo_wrist", "imit_goals"):
            assert np.array_equal(np.stack([t[key] for t in traces]), saved[key]), key
    env.close()
    policy.close()


def test_policy_records_the_demonstration_again_when_its_file_is_gone(b21_run, tmp_path):
    import shutil

    moved = tmp_path / "run"
    shutil.copytree(b21_run, moved)
    metrics = metrics_of(moved)
    metrics["dataset"] = str(tmp_path / "gone.npz")
    (moved / "metrics.json").write_text(json.dumps(metrics))
    policy = mirrorsim.policy(moved)
    returns, _ = play(policy, policy.make_env())
    assert float(np.mean(returns)) == metrics["energy"]


def test_policy_refuses_a_network_that_is_not_the_runs(b21_run, tmp_path):
    import shutil

    moved = tmp_path / "run"
    shutil.copytree(b21_run, moved)
    with np.load(moved / "network.npz") as z:
        arrays = {k: z[k] for k in z.files}
    arrays["weights"] = arrays["weights"] + 1e-9
    np.savez(moved / "network.npz", **arrays)
    with pytest.raises(MirrorsimError, match="does not give the network"):
        mirrorsim.policy(moved)


def test_policy_refuses_a_folder_without_a_finished_run(tmp_path, b21_run):
    with pytest.raises(MirrorsimError, match="no finished run"):
        mirrorsim.policy(tmp_path)
    with pytest.raises(ConfigError, match="action must be one of target, motor"):
        mirrorsim.policy(b21_run, action="posture")


# -- the environments keep Gymnasium's contract ----------------------------------------------
@pytest.mark.parametrize(
    "env_id, action",
    [
        ("mirrorsim/B21-v0", "target"),
        ("mirrorsim/B21-v0", "motor"),
        ("mirrorsim/Humanoid-v0", "posture"),
        ("mirrorsim/Humanoid-v0", "target"),
    ],
)
def test_check_env(env_id, action):
    env = gymnasium.make(env_id, overrides=["world.recall.steps=20"], action=action)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the metre / radian boxes are not [-1, 1]: advice only
        # the humanoid renders through OpenGL, absent here (MUJOCO_GL=disable): checked below
        check_env(env.unwrapped, skip_render_check="Humanoid" in env_id)
    env.close()


def test_humanoid_check_env_with_rendering_where_opengl_is():
    code = (
        "import warnings, gymnasium, mirrorsim\n"
        "from gymnasium.utils.env_checker import check_env\n"
        "warnings.simplefilter('ignore')\n"
        "import mujoco\n"
        "try:\n"
        "    mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 8, 8).close()\n"
        "except Exception:\n"
        "    print('no OpenGL'); raise SystemExit\n"
        "env = gymnasium.make('mirrorsim/Humanoid-v0', overrides=['world.recall.steps=20'],\n"
        "                     render_mode='rgb_array')\n"
        "check_env(env.unwrapped)\n"
        "env.reset(seed=0)\n"
        "frame = env.render()\n"
        "print(frame.shape, frame.dtype, len(set(map(tuple, frame.reshape(-1, 3)))) > 100)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        env={**__import__("os").environ, "MUJOCO_GL": "egl"},
    )
    assert out.returncode == 0, out.stderr[-2000:]
    if out.stdout.strip() == "no OpenGL":
        pytest.skip("no OpenGL (EGL) on this machine")
    assert out.stdout.strip() == "(480, 640, 3) uint8 True"


def test_humanoid_render_without_opengl_fails_with_one_clear_line():
    env = gymnasium.make(
        "mirrorsim/Humanoid-v0", overrides=["world.recall.steps=5"], render_mode="rgb_array"
    )
    env.reset(seed=0)
    env.step(env.action_space.sample())  # everything but render works
    with pytest.raises(MirrorsimError, match="MUJOCO_GL=egl"):
        env.render()
    env.close()


def test_b21_render_draws_the_robot_where_it_is():
    env = gymnasium.make(
        "mirrorsim/B21-v0",
        overrides=["world.recall.steps=30"],
        action="motor",
        render_mode="rgb_array",
    )
    env.reset(seed=3)
    for _ in range(30):
        _, _, _, _, info = env.step(0)
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    x, y = info["trace"]["x"], info["trace"]["y"]
    px = 400 / env.unwrapped.world.config.arena_size
    row, col = int((env.unwrapped.world.config.arena_size - y) * px), int(x * px)
    centre = tuple(frame[row + 5, col])  # beside the heading line, inside the disc
    assert centre in ((40, 90, 200), (40, 170, 60))
    pixels = frame.reshape(-1, 3)
    robot = (pixels[:, 0] == 40) & np.isin(pixels[:, 2], (200, 60))
    assert 0 < robot.sum() < 0.05 * len(pixels)  # one small disc


def _fresh_python(code: str) -> str:
    """What ``code`` prints in a new interpreter (it must succeed)."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


def test_registered_on_import_in_a_fresh_interpreter():
    code = (
        "import sys, gymnasium\n"
        "env = gymnasium.make('mirrorsim:mirrorsim/B21-v0', overrides=['world.recall.steps=5'])\n"
        "print(type(env.unwrapped).__name__, env.observation_space.shape)\n"
    )
    assert _fresh_python(code) == "B21Env (20,)"
    # importing mirrorsim imports neither Gymnasium nor a simulator; importing Gymnasium after
    # it registers both ids
    code = (
        "import sys, mirrorsim\n"
        "heavy = [m for m in ('gymnasium', 'mujoco', 'pymunk', 'numpy') if m in sys.modules]\n"
        "import gymnasium\n"
        "ids = [i for i in gymnasium.registry if i.startswith('mirrorsim/')]\n"
        "print(heavy, sorted(ids), 'mujoco' in sys.modules)\n"
    )
    assert _fresh_python(code) == "[] ['mirrorsim/B21-v0', 'mirrorsim/Humanoid-v0'] False"


# -- seeds, episodes and rewards ---------------------------------------------------------------
def _observations(env, seed, actions, options=None):
    obs, info = env.reset(seed=seed, options=options)
    seen = [obs]
    for a in actions:
        seen.append(env.step(a)[0])
    return np.stack(seen), info


def test_reset_seed_gives_the_same_observations_and_reset_walks_the_episodes():
    env = gymnasium.make("mirrorsim/B21-v0", overrides=["world.recall.steps=40"], action="motor")
    actions = [0, 1, 0, 2, 0] * 4
    a, info_a = _observations(env, 5, actions)
    b, _ = _observations(env, 5, actions)
    assert info_a == {"seed": 5, "episode": 0, "steps": 40}
    assert np.array_equal(a, b)
    c, _ = _observations(env, 6, actions)
    assert not np.array_equal(a[0], c[0])  # another seed: another start pose
    # reset() goes on to the next episode of the same seed, as the recall protocol does
    env.reset(seed=5)
    obs, info = env.reset()
    assert info["episode"] == 1
    d, _ = _observations(env, 5, [], options={"episode": 1})
    assert np.array_equal(obs, d[0]) and not np.array_equal(obs, a[0])


def test_b21_rewards_sum_to_the_worlds_energy_under_any_actions():
    env = gymnasium.make("mirrorsim/B21-v0", overrides=["world.recall.steps=400"], action="motor")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    rows, total, truncated = [], 0.0, False
    while not truncated:
        _, reward, _, truncated, info = env.step(int(rng.integers(3)))
        rows.append(info["trace"])
        total += reward
    trace = {k: np.asarray([r[k] for r in rows]) for k in rows[0]}
    measured = env.unwrapped.world.measure([trace])
    assert measured["avoidance_triggers"] > 0  # the penalty is in play
    assert total == measured["energy"]
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)


def test_humanoid_no_command_holds_the_posture():
    env = gymnasium.make("mirrorsim/Humanoid-v0", overrides=["world.recall.steps=200"])
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        obs, reward, _, truncated, info = env.step(np.full(12, np.nan))
    start = env.unwrapped.perceived(obs).state["qpos"]
    from _mirrorsim_plugins.humanoid.model import START_POSTURE

    assert np.abs(start - START_POSTURE).max() < 0.05  # held where it began
    assert truncated and info["goal_points"] == 0.0


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"action": "fly"}, ConfigError, "action must be one of target, motor"),
        (
            {"overrides": ["+world=humanoid"]},
            ConfigError,
            "b21 world's; the config is for humanoid",
        ),
        ({"overrides": ["world.sonar_count=0"]}, ConfigError, "sonar_count"),
        ({"seed": -1}, ConfigError, "seed must be a non-negative integer"),
        ({"overrides": "world.recall.steps=5"}, ConfigError, "a list of strings"),
        ({"render_mode": "ansi"}, ConfigError, "render_mode"),
    ],
)
@pytest.mark.filterwarnings("ignore:.*render_mode")  # Gymnasium warns, then we refuse
def test_bad_env_arguments_fail_with_one_sentence(kwargs, error, message):
    with pytest.raises(error, match=message):
        gymnasium.make("mirrorsim/B21-v0", **kwargs)


def test_bad_actions_fail_with_one_sentence():
    env = gymnasium.make("mirrorsim/B21-v0", overrides=["world.recall.steps=5"]).unwrapped
    env.reset(seed=0)
    partly = np.full(20, 1.0)
    partly[3] = np.nan
    with pytest.raises(ValueError, match="all NaN means 'no target'"):
        env.step(partly)
    with pytest.raises(ValueError, match="20 ranges"):
        env.step(np.ones(3))
    with pytest.raises(ValueError, match="holding inf"):
        env.step(np.full(20, np.inf))
    with pytest.raises(ConfigError, match="non-negative"):
        env.reset(seed=-2)
    motor = gymnasium.make("mirrorsim/B21-v0", action="motor").unwrapped
    motor.reset()
    with pytest.raises(ValueError, match="0, 1 or 2"):
        motor.step(3)


def test_env_from_a_run_folder_takes_its_config_and_overrides_on_it(b21_run):
    env = gymnasium.make("mirrorsim/B21-v0", run_dir=b21_run, overrides=["world.recall.steps=7"])
    run_cfg = metrics_of(b21_run)
    assert env.unwrapped.steps == 7 and env.unwrapped.run_seed == run_cfg["seed"] == 2
    assert env.unwrapped.cfg.world.learn.steps == 4000  # the run's, not the default 10000
    with pytest.raises(ConfigError, match="humanoid world's; the config is for b21"):
        gymnasium.make("mirrorsim/Humanoid-v0", run_dir=b21_run)


def test_policy_finds_a_sweep_jobs_recording_in_its_sweep_folder(b21_run, tmp_path, monkeypatch):
    import shutil

    from mirrorsim.engine.scheduler import Run

    job = tmp_path / "sweep" / "job"
    shutil.copytree(b21_run, job)
    metrics = metrics_of(job)
    recording = Path(metrics["dataset"])
    (tmp_path / "sweep" / "datasets").mkdir()
    shutil.copy(recording, tmp_path / "sweep" / "datasets" / recording.name)
    # as a sweep's metrics.json names it: relative to the folder the sweep ran from
    metrics["dataset"] = f"runs/sweeps/elsewhere/datasets/{recording.name}"
    (job / "metrics.json").write_text(json.dumps(metrics))
    monkeypatch.setattr(Run, "record", lambda self: pytest.fail("recorded again"))
    policy = mirrorsim.policy(job)
    returns, _ = play(policy, policy.make_env())
    assert float(np.mean(returns)) == metrics["energy"]


def test_a_solo_sequence_runs_policy_scores_what_its_recall_scored(tmp_path_factory):
    """Solo recall with sequence schemas through the Gymnasium loop: the observation is the
    imitator's own state, the schema reads it, and the run's recall comes back step for step."""
    solo = [*HUMANOID_RUN, "world.recall.mode=solo", "schema=sequence", "world.recall.steps=800"]
    run_dir = _run(tmp_path_factory, "solo", [*solo, "world.velocity_encoding=tanh"], seed=0)
    policy = mirrorsim.policy(run_dir, action="posture")
    env = policy.make_env()
    _, traces = play(policy, env)
    metrics = metrics_of(run_dir)
    assert metrics["recall_mode"] == "solo" and metrics["schema"] == "sequence"
    measured = env.unwrapped.world.measure(traces)
    for key in ("wrist_distance", "score", "no_winner_fraction"):
        assert measured[key] == metrics[key], key
    with np.load(run_dir / "recall_trace.npz") as saved:
        assert np.array_equal(np.stack([t["winner"] for t in traces]), saved["winner"])
        assert len(np.unique(saved["winner"])) > 3  # it moves on through nodes
    env.close()
    policy.close()


def test_a_closed_env_says_so_in_one_sentence():
    env = gymnasium.make("mirrorsim/B21-v0", overrides=["world.recall.steps=5"])
    env.reset(seed=0)
    env.close()
    for call in (lambda: env.step(np.full(20, np.nan)), lambda: env.reset(seed=0)):
        with pytest.raises(RuntimeError, match="the environment is closed"):
            call()


@pytest.mark.parametrize("env_id", ["mirrorsim/B21-v0"])
def test_the_spec_says_the_episode_length_an_override_gives(env_id):
    """``spec.max_episode_steps`` is the episode's length (``world.recall.steps``), overrides
    included, and no TimeLimit is stacked on the environment's own truncation."""
    env = gymnasium.make(env_id, overrides=["world.recall.steps=7"])
    try:
        assert env.spec.max_episode_steps == 7
        assert "TimeLimit" not in {w.name for w in env.spec.additional_wrappers}
        env.reset(seed=0)
        ends = [env.step(env.action_space.sample())[3] for _ in range(7)]
        assert ends == [False] * 6 + [True]
    finally:
        env.close()
