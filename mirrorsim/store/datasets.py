"""Recorded demonstrations: written once, verified on every read, replayed into learning.

A recording holds the learner's raw stimuli during the demonstration, the social-context flag of
each step and its episode, and, where the learner moved by its own innate behaviour while it
watched (the B21 follows the human), its command each step. The file is a ``.npz`` with a JSON
header that names the world, the hash of the world config it was recorded under, the record seed
and a SHA-256 of the arrays; a file that does not match or does not verify raises
:class:`~mirrorsim.errors.DatasetError` in one sentence.

Recordings are cached by (world name, config hash, record seed) so every job of a sweep replays the
same demonstration; lock files make parallel jobs record it once, and share the work: each records
the episodes nobody else is recording yet (:func:`load_or_record_episodes`).
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import logging
import zipfile
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mirrorsim.errors import DatasetError
from mirrorsim.store import atomic

log = logging.getLogger(__name__)

FORMAT = "mirrorsim-recording"
VERSION = 1


@dataclass
class Recording:
    """A recorded demonstration.

    Attributes:
        stimuli: (T, D) float64 raw stimuli, one row per step.
        in_context: (T,) bool, the social context of each step (learn only where True).
        episode: (T,) int32 episode index of each step.
        meta: world name, config hash, record seed and anything else worth keeping.
        actions: (T, A) float64, the learner's own command each step where it had an innate
            behaviour (its numbers; NaN for the world's 'no command', None), else None.
    """

    stimuli: np.ndarray
    in_context: np.ndarray
    episode: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    actions: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.stimuli = np.asarray(self.stimuli, dtype=np.float64)
        self.in_context = np.asarray(self.in_context, dtype=bool)
        self.episode = np.asarray(self.episode, dtype=np.int32)
        n = len(self.stimuli)
        if self.actions is not None:
            self.actions = np.asarray(self.actions, dtype=np.float64)
        if (
            self.stimuli.ndim != 2
            or len(self.in_context) != n
            or len(self.episode) != n
            or (self.actions is not None and (self.actions.ndim != 2 or len(self.actions) != n))
        ):
            actions = None if self.actions is None else self.actions.shape
            raise DatasetError(
                f"recording arrays disagree: stimuli {self.stimuli.shape}, in_context "
                f"{self.in_context.shape}, episode {self.episode.shape}, actions {actions}"
            )

    @property
    def learnable(self) -> np.ndarray:
        """The in-context stimuli, in order: what the learner attends to."""
        return self.stimuli[self.in_context]

    def checksum(self) -> str:
        h = hashlib.sha256()
        for a in (self.stimuli, self.in_context, self.episode):
            h.update(np.ascontiguousarray(a).tobytes())
        if self.actions is not None:  # (a recording without them keeps its checksum)
            h.update(np.ascontiguousarray(self.actions).tobytes())
        return h.hexdigest()


def concatenated_actions(parts: list[Recording]) -> np.ndarray | None:
    """The actions of consecutive recordings ``parts`` as one array (a part without any: NaN),
    or None where none has any."""
    width = next((p.actions.shape[1] for p in parts if p.actions is not None), None)
    if width is None:
        return None
    return np.concatenate(
        [
            np.full((len(p.stimuli), width), np.nan) if p.actions is None else p.actions
            for p in parts
        ]
    )


def actions_of(commands: list[Any]) -> np.ndarray | None:
    """The ``(T, A)`` numbers of a learner's commands, one a step (None: NaN), or None where
    every command is None (the learner never moved by itself)."""
    shaped = [None if c is None else np.asarray(c, dtype=np.float64).reshape(-1) for c in commands]
    width = next((len(c) for c in shaped if c is not None), None)
    if width is None:
        return None
    nothing = np.full(width, np.nan)
    return np.array([nothing if c is None else c for c in shaped], dtype=np.float64)


def config_hash(config: Mapping[str, Any]) -> str:
    """A short, stable hash of a (plain) config mapping."""
    text = json.dumps(config, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def save(path: Path, recording: Recording) -> Path:
    """Write ``recording`` to ``path`` atomically."""
    header = dict(recording.meta, format=FORMAT, version=VERSION, sha256=recording.checksum())
    return atomic.savez(
        path,
        compress=False,  # every job of a sweep reads it: a plain copy loads faster than inflating
        stimuli=recording.stimuli,
        in_context=recording.in_context,
        episode=recording.episode,
        **({} if recording.actions is None else {"actions": recording.actions}),
        header=np.frombuffer(json.dumps(header, sort_keys=True).encode(), dtype=np.uint8),
    )


def load(path: Path, expect: Mapping[str, Any] | None = None) -> Recording:
    """Read and verify a recording; ``expect`` lists header values that must match."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"dataset file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(bytes(data["header"]).decode())
            arrays = {k: data[k] for k in ("stimuli", "in_context", "episode")}
            if "actions" in data.files:
                arrays["actions"] = data["actions"]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise DatasetError(f"dataset file {path} is corrupt or not a recording ({exc})") from None
    if header.get("format") != FORMAT or header.get("version") != VERSION:
        raise DatasetError(f"dataset file {path} is not a version-{VERSION} mirrorsim recording")
    sha = header.pop("sha256", None)
    for key in ("format", "version"):
        header.pop(key)
    recording = Recording(meta=header, **arrays)
    if recording.checksum() != sha:
        raise DatasetError(f"dataset file {path} fails its checksum: it is corrupt")
    for key, value in (expect or {}).items():
        if header.get(key) != value:
            raise DatasetError(
                f"dataset file {path} was recorded with {key}={header.get(key)!r}, "
                f"this run needs {value!r}"
            )
    return recording


def cache_path(folder: Path, world: str, hash_: str, record_seed: int) -> Path:
    """Where the recording for (world, config hash, record seed) lives."""
    return Path(folder) / f"{world}-{hash_}-seed{record_seed}.npz"


@contextmanager
def locked(path: Path):
    """Hold the exclusive lock of ``path`` (an ``flock`` of ``<path>.lock``, the file left for
    the next) while the block runs, waiting while another process holds it: one process at a
    time makes the file at ``path``."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(path.suffix + ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def load_or_record(
    path: Path, expect: Mapping[str, Any], record: Callable[[], Recording]
) -> tuple[Recording, bool]:
    """The cached recording at ``path``, recording it (once, under a lock) if it is missing or
    bad: :func:`load_or_record_episodes` with the whole recording as one episode.

    Returns the recording and whether it was freshly recorded.
    """
    recording, recorded = load_or_record_episodes(path, expect, lambda _: record(), 1)
    return recording, recorded > 0


@contextmanager
def _episode_locked(path: Path, episode: int, wait: bool = True):
    """Hold the lock of one episode of the recording at ``path``: byte ``episode`` of one shared
    lock file (POSIX record locks), so no lock file is made per episode or left behind."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path.with_suffix(path.suffix + ".episodes.lock"), "a") as lock:
        try:
            fcntl.lockf(lock, fcntl.LOCK_EX if wait else fcntl.LOCK_EX | fcntl.LOCK_NB, 1, episode)
        except OSError as exc:  # held elsewhere: BlockingIOError, or EACCES on some systems
            if wait or not isinstance(exc, BlockingIOError | PermissionError):
                raise
            yield False
            return
        try:
            yield True
        finally:
            fcntl.lockf(lock, fcntl.LOCK_UN, 1, episode)


def episode_path(path: Path, episode: int) -> Path:
    """Where episode ``episode`` of the recording at ``path`` waits until the whole is assembled."""
    path = Path(path)
    return path.with_name(f"{path.stem}.episode{episode}{path.suffix}")


def load_or_record_episodes(
    path: Path,
    expect: Mapping[str, Any],
    record_episode: Callable[[int], Recording],
    episodes: int,
) -> tuple[Recording, int]:
    """The cached recording at ``path``, or record it, sharing the work with other processes.

    Every process of a sweep that finds the recording missing records the episodes nobody else
    is recording yet (each episode has its own lock and file), waits for the rest, and the first
    to have them all assembles ``path`` and deletes the episode files. A process that dies while
    recording an episode frees its lock, and the episode is recorded again by whoever waits for
    it. A corrupt or mismatched ``path`` is reported on stderr and recorded anew, never used.

    Returns the recording and how many of its episodes this call recorded (0: from the cache).
    """
    path = Path(path)
    cached = _cached(path, expect)
    if cached is not None:
        return cached, 0
    with locked(path):
        if path.exists():
            try:
                return _remember(path, load(path, expect)), 0
            except DatasetError as exc:
                log.warning("%s; recording it again", exc)
                path.unlink()
    recorded = 0
    waiting = []
    for ep in range(episodes):  # first pass: take what is free
        with _episode_locked(path, ep, wait=False) as mine:
            if not mine:
                waiting.append(ep)
            elif not path.exists():
                recorded += _ensure_episode(path, expect, ep, record_episode)
    for ep in waiting:  # then wait for the others' episodes (or record them, if they died)
        with _episode_locked(path, ep):
            if not path.exists():
                recorded += _ensure_episode(path, expect, ep, record_episode)
    with locked(path):
        if path.exists():
            return _remember(path, load(path, expect)), recorded
        parts = [load(episode_path(path, ep), {**expect, "episode": ep}) for ep in range(episodes)]
        # (the assembled recording is not remembered: the file's identity is known only once
        # it is written; the next call reads and remembers it)
        recording = Recording(
            np.concatenate([p.stimuli for p in parts]),
            np.concatenate([p.in_context for p in parts]),
            np.concatenate([p.episode for p in parts]),
            meta=dict(expect),
            actions=concatenated_actions(parts),
        )
        save(path, recording)
        for ep in range(episodes):
            episode_path(path, ep).unlink(missing_ok=True)
        return recording, recorded


def _ensure_episode(path: Path, expect: Mapping[str, Any], ep: int, record_episode) -> int:
    """Record episode ``ep`` unless a valid file of it exists (call holding its lock); 1 if
    it was recorded."""
    part = episode_path(path, ep)
    meta = {**expect, "episode": ep}
    if part.exists():
        try:
            load(part, meta)
            return 0
        except DatasetError:
            pass  # a torn or foreign file: record it again
    recording = record_episode(ep)
    recording.meta.update(meta)
    save(part, recording)
    return 1


# The recording last read in this process, by file identity: a sweep's worker runs many jobs on
# one recording, and reading and verifying it again for every job costs time. Files are only ever
# replaced whole (written aside, then renamed), so an unchanged identity means unchanged contents.
_last: tuple[tuple, Recording] | None = None


def _identity(path: Path) -> tuple | None:
    try:
        st = path.stat()
    except OSError:
        return None
    return (str(path.resolve()), st.st_ino, st.st_size, st.st_mtime_ns)


def _cached(path: Path, expect: Mapping[str, Any]) -> Recording | None:
    if _last is None or _last[0] != _identity(path):
        return None
    recording = _last[1]
    if any(recording.meta.get(k) != v for k, v in expect.items()):
        return None
    return recording


def _remember(path: Path, recording: Recording) -> Recording:
    global _last
    for array in (recording.stimuli, recording.in_context, recording.episode):
        array.flags.writeable = False  # shared by the jobs of this process: nobody may change it
    identity = _identity(path)
    if identity is not None:
        _last = (identity, recording)
    return recording
