"""Recorded demonstrations: written once, verified on every read, replayed into learning.

A recording holds the learner's raw stimuli during the demonstration, the social-context flag of
each step and its episode. The file is a ``.npz`` with a JSON header that names the world, the hash
of the world config it was recorded under, the record seed and a SHA-256 of the arrays; a file that
does not match or does not verify raises :class:`~mirrorsim.errors.DatasetError` in one sentence.

Recordings are cached by (world name, config hash, record seed) so every job of a sweep replays the
same demonstration; a lock file makes parallel jobs record it once.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import sys
import zipfile
from collections.abc import Callable, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from mirrorsim import atomic
from mirrorsim.errors import DatasetError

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
    """

    stimuli: np.ndarray
    in_context: np.ndarray
    episode: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.stimuli = np.asarray(self.stimuli, dtype=np.float64)
        self.in_context = np.asarray(self.in_context, dtype=bool)
        self.episode = np.asarray(self.episode, dtype=np.int32)
        n = len(self.stimuli)
        if self.stimuli.ndim != 2 or len(self.in_context) != n or len(self.episode) != n:
            raise DatasetError(
                f"recording arrays disagree: stimuli {self.stimuli.shape}, in_context "
                f"{self.in_context.shape}, episode {self.episode.shape}"
            )

    @property
    def learnable(self) -> np.ndarray:
        """The in-context stimuli, in order: what the learner attends to."""
        return self.stimuli[self.in_context]

    def checksum(self) -> str:
        h = hashlib.sha256()
        for a in (self.stimuli, self.in_context, self.episode):
            h.update(np.ascontiguousarray(a).tobytes())
        return h.hexdigest()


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
def _locked(path: Path):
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
    """The cached recording at ``path``, recording (once, under a lock) if it is missing or bad.

    A cache file that is corrupt or mismatched is not used: it is recorded anew and replaced.
    Returns the recording and whether it was freshly recorded.
    """
    with _locked(path):
        if path.exists():
            try:
                return load(path, expect), False
            except DatasetError as exc:
                print(f"mirrorsim: {exc}; recording it again", file=sys.stderr)
        recording = record()
        recording.meta.update(expect)
        save(path, recording)
        return recording, True
