"""A world's recorded demonstration as a Minari dataset (``mirrorsim export minari``).

``mirrorsim export minari +world=b21`` (or :func:`to_minari`) writes the demonstration a run of
the same overrides learns from as the Minari dataset ``mirrorsim/<world>-demonstration-v0``:

* **observations**: what the learner perceived, raw (before the perception's min-max scaling):
  rows ``0 .. T-1`` of an episode are the recording's rows bit for bit, row ``T`` the stimulus
  after its last step (Minari keeps the final observation too);
* **infos["in_context"]**: the social-context flag of each observation (learn only where True);
* **actions**: where the learner had its own, its command (the B21's forward / left / right, or
  none, while it follows the human); where it had none (the humanoid only watches), the
  demonstrator's next postural target, marked *privileged*: the paper's learner never sees it;
* **rewards** 0 (the demonstration earns none), each episode truncated at its length.

The recording is the run's own (:func:`mirrorsim.store.datasets.load_or_record_episodes`, the same
file a run reads or makes); the actions, which a recording does not keep, come from stepping each
episode again from the record seed, whose stimuli are checked against the recording's, bit for
bit, before anything is written. The dataset's environment (``recover_environment()``) is the
world's registered Gymnasium environment (:mod:`mirrorsim.envs`), made with the same overrides.
Minari is an optional extra: ``pip install 'mirrorsim[minari]'``.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import shutil
import sys
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from mirrorsim.application import assembly, interrupt
from mirrorsim.application import overrides as checks
from mirrorsim.errors import ConfigError, DatasetError, MirrorsimError
from mirrorsim.outputs import logs
from mirrorsim.store import locations
from mirrorsim.store.datasets import Recording, load_or_record_episodes

MISSING = "mirrorsim export minari needs Minari: pip install 'mirrorsim[minari]'"
USAGE = "mirrorsim export minari +world=<b21|humanoid> [override ...] [--out DIR] [--overwrite]"


@dataclass(frozen=True)
class Demonstration:
    """What a world's demonstration becomes in Minari.

    Attributes:
        env_id: the world's registered Gymnasium environment.
        env_action: the environment's action mode whose actions the dataset's are.
        act: the world's method that takes the command the dataset keeps as the action
            (``act_learner``: the learner's own; ``act_demonstrator``: privileged).
        encode: the dataset's action of one such command.
        spaces: the dataset's (observation, action) spaces, from the environment made.
        description: what each field is, for the dataset's metadata.
    """

    env_id: str
    env_action: str
    act: str
    encode: Callable[[Any], Any]
    spaces: Callable[[Any], tuple[Any, Any]]
    description: str

    @property
    def privileged(self) -> bool:
        return self.act == "act_demonstrator"


#: the B21's "no command" (the follower waits: the robot stands still), as its trace numbers it
B21_NO_COMMAND = -1


def _b21_spaces(env: Any) -> tuple[Any, Any]:
    from gymnasium import spaces

    # B21-v0's motor actions 0-2, and the follower's "no command" below them
    return env.observation_space, spaces.Discrete(4, start=B21_NO_COMMAND)


def _humanoid_spaces(env: Any) -> tuple[Any, Any]:
    from gymnasium import spaces

    # the 34-D view alone: Humanoid-v0 adds the imitator's own joints, which the recording lacks
    dim = env.unwrapped.world.stimulus_dim
    return spaces.Box(-np.inf, np.inf, (dim,), dtype=np.float64), env.action_space


def _humanoid_action(command: Any) -> np.ndarray:
    from mirrorsim.envs.humanoid import HumanoidEnv

    return HumanoidEnv.encode_command(command)


_COMMON = (
    " infos['in_context']: the social-context flag of each observation; the learner learns only "
    "from the steps where it is True. rewards: 0 (the demonstration earns none). Each episode is "
    "world.learn.steps long and ends truncated. mirrorsim's metadata key 'mirrorsim' names the "
    "recording file, its world config hash, record seed and the overrides."
)

#: the worlds whose demonstration can be exported, by world name
WORLDS = {
    "b21": Demonstration(
        env_id="mirrorsim/B21-v0",
        env_action="motor",
        act="act_learner",
        encode=lambda command: B21_NO_COMMAND if command is None else int(command),
        spaces=_b21_spaces,
        description=(
            "mirrorsim's B21 wall-following demonstration (Marom, Maistros & Hayes 2002, section "
            "5): a human walks along the arena's walls and the robot follows it with its camera, "
            "perceiving with its sonar. observations: the robot's sonar ranges (m, with the sonar "
            "noise), raw, before the perception's min-max scaling; rows 0..T-1 of an episode are "
            "the recording's, row T the ranges after its last step. actions: the robot's own "
            "command at each step, from its innate following behaviour: 0 forward, 1 left, "
            "2 right, -1 none (it waits, standing still); the world's obstacle avoidance may "
            "override it, as it does in the environment. The environment (recover_environment) "
            "is mirrorsim/B21-v0 with action='motor' (0-2): the robot alone in the arena, as in "
            "recall, with no human to follow." + _COMMON
        ),
    ),
    "humanoid": Demonstration(
        env_id="mirrorsim/Humanoid-v0",
        env_action="posture",
        act="act_demonstrator",
        encode=_humanoid_action,
        spaces=_humanoid_spaces,
        description=(
            "mirrorsim's humanoid object-interaction demonstration (Marom, Maistros & Hayes "
            "2002, section 4): the demonstrator picks up its glass, drinks and puts it down; the "
            "imitator watches, holding its start posture. observations: the imitator's 34-D view "
            "of the demonstrator and its glass (joint angles, joint velocities, glass position, "
            "orientation and velocities, raw units, before the perception's min-max scaling), "
            "entries 0:34 of mirrorsim/Humanoid-v0's observation (which adds the imitator's own "
            "joints); rows 0..T-1 of an episode are the recording's, row T the view after its "
            "last step. actions: PRIVILEGED, the demonstrator's next postural target: the 11 "
            "joint-angle targets of its PID (rad) and its grasp wish (entry 11: 1 attachment "
            "desired), in the layout of Humanoid-v0's action='posture'. The paper's learner "
            "never sees them (it perceives only the demonstrator's state), and has no actions "
            "of its own in the demonstration. The environment (recover_environment) is "
            "mirrorsim/Humanoid-v0 with action='posture': the imitator beside the performing "
            "demonstrator, as in recall." + _COMMON
        ),
    ),
}


def dataset_id(world: str) -> str:
    """The Minari dataset id of ``world``'s demonstration."""
    return f"mirrorsim/{world}-demonstration-v0"


def default_folder() -> Path:
    """Minari's local datasets folder: ``$MINARI_DATASETS_PATH``, else ``~/.minari/datasets``
    (Minari's own rule, read here without importing Minari)."""
    return Path(os.environ.get("MINARI_DATASETS_PATH") or Path.home() / ".minari" / "datasets")


@dataclass(frozen=True)
class Exported:
    """A written dataset: its id, the Minari datasets folder it is in (load it with
    ``MINARI_DATASETS_PATH`` set to it), the recording it holds, and its size."""

    dataset_id: str
    folder: Path
    recording: Path
    episodes: int
    steps: int


@dataclass
class _Episode:
    """One episode stepped again: its part of the recording, the kept commands as the dataset's
    actions, and the observation after its last step."""

    part: Recording
    actions: list[Any]
    final_stimulus: np.ndarray
    final_in_context: bool


def to_minari(
    overrides: Sequence[str], folder: str | Path | None = None, overwrite: bool = False
) -> Exported:
    """Write the demonstration of the run ``overrides`` describe as a Minari dataset.

    Args:
        overrides: a run's overrides (``["+world=b21", "seed=4"]``): the same config, hence the
            same recording, as ``mirrorsim <overrides>``.
        folder: the Minari datasets folder to write into (default :func:`default_folder`).
        overwrite: replace a dataset of the same id there.

    Raises:
        MirrorsimError: one sentence, before any work, for bad input: Minari missing, a bad
            override, a world without an export, an unusable folder, the dataset already there.
    """
    minari = _import_minari()
    overrides = [str(o) for o in overrides]
    for item in overrides:
        if item.startswith("-"):
            raise ConfigError(f"{item!r} is no override: give key=value items ({USAGE})")
        if checks.parse_one(item).is_sweep_override():
            raise ConfigError(f"{item!r} gives several values: the export writes one demonstration")
    reg = assembly.registry(*assembly.plugin_options(overrides))
    overrides = checks.name_inverse_model(overrides, reg)
    cfg = checks.check_overrides(overrides, reg)
    world_name = cfg.world.name
    spec = WORLDS.get(world_name)
    if spec is None:
        known = ", ".join(f"+world={w}" for w in WORLDS)
        raise ConfigError(f"the {world_name} world has no Minari export; choose {known}")
    ident = dataset_id(world_name)
    folder = Path(folder) if folder is not None else default_folder()
    locations.check_folder(folder, "the Minari datasets folder")
    target = folder / ident
    if target.exists() and not overwrite:
        raise ConfigError(
            f"the Minari dataset {ident} exists in {folder}: add --overwrite (overwrite=True) "
            "to replace it, or write into another folder (--out DIR)"
        )

    run = assembly.build_run(cfg, reg)
    try:
        path, expect, episodes = _stepped(cfg, run, spec)
    finally:
        run.world.close()
    env = gymnasium.make(spec.env_id, overrides=overrides, action=spec.env_action)
    try:
        observation_space, action_space = spec.spaces(env)
        buffers = [_buffer(minari, k, e) for k, e in enumerate(episodes)]
        with _datasets_folder(folder):
            if target.exists():  # overwrite: only now that the new one is ready
                with contextlib.redirect_stdout(io.StringIO()):  # its "deleted!" line
                    minari.delete_dataset(ident)
            try:
                with warnings.catch_warnings():
                    # the author's e-mail and the code's permalink: none to give
                    warnings.filterwarnings("ignore", "`(author_email|code_permalink)` is set")
                    dataset = minari.create_dataset_from_buffers(
                        dataset_id=ident,
                        buffer=buffers,
                        env=env,
                        eval_env=env,
                        algorithm_name=f"mirrorsim {world_name} record phase (scripted)",
                        author="mirrorsim",
                        action_space=action_space,
                        observation_space=observation_space,
                        description=spec.description,
                        requirements=[f"mirrorsim>={_version()}"],
                    )
                made_of = {
                    "recording": str(path.absolute()),
                    **expect,
                    "overrides": overrides,
                    "actions_privileged": spec.privileged,
                }
                dataset.storage.update_metadata({"mirrorsim": made_of})
            except BaseException:  # no half-written dataset left behind
                shutil.rmtree(target, ignore_errors=True)
                raise
    finally:
        env.close()
    steps = sum(len(e.actions) for e in episodes)
    return Exported(ident, folder, path, len(episodes), steps)


def _import_minari() -> Any:
    """Minari with its HDF5 storage (the default format), or one sentence saying how to get it."""
    if importlib.util.find_spec("minari") is None or importlib.util.find_spec("h5py") is None:
        raise MirrorsimError(MISSING)
    import minari

    return minari


def _stepped(cfg: Any, run: Any, spec: Demonstration) -> tuple[Path, dict, list[_Episode]]:
    """The run's recording (read, or recorded as a run records it: its path and header values)
    and every episode of it stepped with its commands kept, each checked against the file's."""
    folder = Path(cfg.datasets_dir or assembly.DEFAULT_DATASETS)
    path, expect = assembly.recording_slot(cfg, run.world, folder)
    stepped: dict[int, _Episode] = {}

    def record(ep: int) -> Recording:  # recording it here keeps the commands on the way
        stepped[ep] = _step_episode(run, spec, ep)
        return stepped[ep].part

    count = int(run.lengths.learn_episodes)
    recording, _ = load_or_record_episodes(path, expect, record, count)
    out = []
    for ep in range(count):
        if ep not in stepped:  # recorded before: step it again for its commands
            stepped[ep] = _step_episode(run, spec, ep)
        episode = stepped[ep]
        rows = recording.episode == ep
        same = np.array_equal(episode.part.stimuli, recording.stimuli[rows]) and np.array_equal(
            episode.part.in_context, recording.in_context[rows]
        )
        if not same:
            raise DatasetError(
                f"episode {ep} stepped again from the record seed differs from the recording "
                f"{path}: the world is not deterministic, or the file is another code's; delete "
                "it to record it afresh"
            )
        out.append(episode)
    return path, expect, out


@contextlib.contextmanager
def _commands(world: Any, method: str) -> Iterator[list[Any]]:
    """Every command given to ``world.<method>`` while inside, in order (the world still takes
    each): the world's own method, shadowed on the instance, then its class's again."""
    given: list[Any] = []
    act = getattr(world, method)

    def keep(command: Any) -> None:
        given.append(command)
        act(command)

    setattr(world, method, keep)
    try:
        yield given
    finally:
        delattr(world, method)


def _step_episode(run: Any, spec: Demonstration, ep: int) -> _Episode:
    """Record episode ``ep`` as a run does, keeping the commands the dataset's actions are."""
    world = run.world
    with _commands(world, spec.act) as given:
        part = run.record_episode(ep)
    if len(given) != len(part.stimuli):
        raise DatasetError(
            f"the {world.name} world took {len(given)} commands through {spec.act} in a "
            f"{len(part.stimuli)}-step episode: one a step is what an action needs"
        )
    final = world.observe()  # the observation after the last step
    actions = [spec.encode(c) for c in given]
    return _Episode(part, actions, np.array(final.stimulus, dtype=float), bool(final.in_context))


def _buffer(minari: Any, ep: int, episode: _Episode) -> Any:
    """Episode ``ep`` as Minari's :class:`EpisodeBuffer`."""
    steps = len(episode.actions)
    truncated = np.zeros(steps, dtype=bool)
    truncated[-1] = True  # an episode ends by its length, as the environment's do
    return minari.data_collector.EpisodeBuffer(
        id=ep,
        observations=np.vstack([episode.part.stimuli, episode.final_stimulus]),
        actions=np.asarray(episode.actions),
        rewards=np.zeros(steps),
        terminations=np.zeros(steps, dtype=bool),
        truncations=truncated,
        infos={"in_context": np.append(episode.part.in_context, episode.final_in_context)},
    )


@contextlib.contextmanager
def _datasets_folder(folder: Path) -> Iterator[None]:
    """Minari's datasets folder set to ``folder`` while inside (Minari reads it from
    ``MINARI_DATASETS_PATH`` at each call)."""
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(folder.absolute())
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = before


def _version() -> str:
    from mirrorsim import __version__

    return __version__


def _fail(message: str) -> int:
    print(f"mirrorsim: error: {message}", file=sys.stderr)
    return 2


def main(argv: list[str]) -> int:
    """``mirrorsim export <format> <overrides> [--out DIR] [--overwrite]``: exit 0 when written,
    2 with one line for bad input."""
    if argv[:1] in (["-h"], ["--help"]):
        print(f"usage: {USAGE}")
        return 0
    if not argv or argv[0] != "minari":
        got = f"{argv[0]!r}" if argv else "nothing"
        return _fail(f"mirrorsim export writes minari, got {got}: {USAGE}")
    overrides: list[str] = []
    folder: str | None = None
    overwrite = False
    items = iter(argv[1:])
    for item in items:
        if item == "--overwrite":
            overwrite = True
        elif item == "--out" or item.startswith("--out="):
            folder = item.split("=", 1)[1] if "=" in item else next(items, None)
            if not folder:
                return _fail(f"--out needs a folder: {USAGE}")
        elif item.startswith("-"):
            return _fail(f"mirrorsim export minari takes no {item}: {USAGE}")
        else:
            overrides.append(item)
    try:
        with logs.console():  # the plug-ins that failed to load, once
            done = to_minari(overrides, folder, overwrite)
    except MirrorsimError as exc:
        return _fail(str(exc))
    except OSError as exc:  # a full disk, a folder gone: the partial dataset is removed
        return _fail(f"writing the dataset failed: {exc}")
    except KeyboardInterrupt:
        interrupt.print_line("interrupted: no dataset was written")
        return interrupt.exit_status()
    episodes = f"{done.episodes} episode{'' if done.episodes == 1 else 's'}"
    print(
        f"mirrorsim: wrote the Minari dataset {done.dataset_id} ({episodes}, {done.steps} steps) "
        f"into {done.folder}, from the recording {done.recording}"
    )
    return 0
