"""Controls: recall driven by something other than the learned structures (DESIGN.md section 6).

The inverse models are innate and task-blind, so whatever the imitator does that resembles the
demonstration must come from what it learned. A control replaces the learned node -> schema
mapping and runs under the very same recall protocol (world seeds, perception noise, inverse model
generator); its measures land in ``metrics.json`` as ``<measure>_<control>``:

==============  ===========================================================  ==================
 control        each recall step's target                                    depends on
==============  ===========================================================  ==================
 ``shuffled``   the same network, its node -> schema coupling permuted        the network
                (a seeded derangement): does the mirror coupling matter?
 ``nearest``    no GWR: the recorded in-context stimulus nearest to the       novelty, seed
                perception (as the network learnt it: scaled, with the
                run's noise), recognised with the same novelty threshold
                (every stimulus a node)
 ``snapshot``   no network: a random recorded in-context stimulus             seed
 a world name   one constant target all along (:attr:`World.constant_        seed
                controls`: b21 ``nowall``, ``wallleft``; humanoid ``rest``)
==============  ===========================================================  ==================

Controls that depend only on the world, the seed and the inverse model (``snapshot``, the
constants, and the world's baselines) are computed once per seed and shared by a sweep's jobs
(:class:`SharedResults`, keyed by the source of every module the results come from:
:func:`controls_hash`). A cached file that does not read (truncated, empty, not an ``.npz``,
keys missing) is said in a warning, removed and computed again, as a corrupt recording is. The
``nearest`` control lives in :mod:`mirrorsim.controls.nearest` (its recaller, search index, memo and
sharing); :class:`NearestRecall` is re-exported here.

A *recaller* is what the imitator asks each recall step: ``recaller(x) -> (winner, goal)`` with
``x`` the perceived stimulus (network units) and ``goal`` the target in world units, or None for
no command. ``reset(episode)`` starts each recall episode.
"""

from __future__ import annotations

import functools
import hashlib
import json
import struct
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

# the nearest control lives in mirrorsim.controls.nearest; its recaller is re-exported here
from mirrorsim.controls.nearest.recaller import NearestRecall as NearestRecall
from mirrorsim.errors import ConfigError, DatasetError
from mirrorsim.store import atomic
from mirrorsim.store.damaged_files import UNREADABLE as UNREADABLE
from mirrorsim.store.damaged_files import discard as _discard
from mirrorsim.store.damaged_files import identity as _identity
from mirrorsim.store.damaged_files import why as _why

#: Controls built into the engine, in the order they run.
BUILTIN = ("shuffled", "nearest", "snapshot")
#: Controls that need this run's network or novelty threshold: run by every job.
PER_RUN = ("shuffled", "nearest")
#: In ``controls=[...]``: every constant target the world names.
WORLD_CONSTANTS = "world"
#: Bump when a control's or a baseline's behaviour changes, so cached results are not reused.
VERSION = 1


class Recaller(Protocol):
    """What chooses the imitator's target each recall step.

    Optional, for a world's compiled recall loop (:mod:`mirrorsim.kernels`): ``kernel(steps)
    -> RecallKernel | None``, this episode's recall (asked once the episode has begun, after
    ``reset``), and ``resume(kernel, steps)``, told when the loop has run ``steps`` steps with
    it: the kernel's state, as the loop left it, becomes the recaller's own, as its own steps
    would have left it. A recaller without both runs in the Python step loop. The built-in
    recallers below (and :class:`NearestRecall`) declare theirs.
    """

    def reset(self, episode: int) -> None: ...

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]: ...


def resolve(names: Iterable[str], constants: Sequence[str]) -> list[str]:
    """The controls ``names`` asks for, in run order, ``world`` expanded to the world's constants.

    Raises:
        ConfigError: for a name that is neither built in nor one of the world's constants.
    """
    names = list(names)
    known = [*BUILTIN, *constants]
    wanted = set()
    for name in names:
        if name == WORLD_CONSTANTS:
            wanted.update(constants)
        elif name in known:
            wanted.add(name)
        else:
            choices = ", ".join([*known, WORLD_CONSTANTS])
            raise ConfigError(f"controls: unknown control {name!r}; available: {choices}")
    return [n for n in known if n in wanted]


def derangement(n: int, rng: np.random.Generator) -> np.ndarray:
    """A random permutation of ``range(n)`` that moves every element (identity for n < 2)."""
    if n < 2:
        return np.arange(n)
    while True:  # a random permutation is a derangement with probability ~1/e
        perm = rng.permutation(n)
        if not np.any(perm == np.arange(n)):
            return perm


class MirrorRecall:
    """The learned mirror system (``coupling`` None), or its nodes wired to other schemas.

    Args:
        mirror: the :class:`~mirrorsim.engine.mirror.MirrorSystem`.
        perception: maps the schema's target back into world units.
        coupling: ``coupling[i]`` is the node whose schema node ``i`` activates.
    """

    def __init__(self, mirror, perception, coupling: np.ndarray | None = None) -> None:
        self.mirror, self.coupling = mirror, coupling
        self.to_world = perception.to_world

    def reset(self, episode: int) -> None:
        self.mirror.reset_recall()

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        winner, target = self.mirror.recall(x, self.coupling)
        return winner, None if target is None else self.to_world(target)

    def kernel(self, steps: int):
        """The mirror system's recall kernel (:meth:`~mirrorsim.engine.mirror.MirrorSystem.
        recall_kernel`), or None."""
        return self.mirror.recall_kernel(self.coupling, self.to_world)

    def undeclared(self) -> str | None:
        """The mirror system's component that declares no kernel, in words, or None."""
        return self.mirror.undeclared()

    def resume(self, kernel, steps: int) -> None:
        state = kernel.state[0]
        self.mirror.resume_recall(state["last_winner"], state["run_length"])


class SnapshotRecall:
    """No network: each step a random recorded in-context stimulus (world units) is the target.

    Args:
        stimuli: the recorded in-context stimuli, world units.
        rng: ``rng(episode)`` gives each episode's generator.
    """

    def __init__(self, stimuli: np.ndarray, rng: Callable[[int], np.random.Generator]) -> None:
        self.stimuli, self._rng = stimuli, rng
        self.rng = rng(0)

    def reset(self, episode: int) -> None:
        self.rng = self._rng(episode)

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        return -1, self.stimuli[self.rng.integers(len(self.stimuli))]

    def kernel(self, steps: int):
        """A table of the episode's ``steps`` targets, drawn now, one draw a step as the calls
        draw them (the same stream)."""
        from mirrorsim.kernels import TABLE, RecallKernel

        draw, n = self.rng.integers, len(self.stimuli)
        picks = np.array([draw(n) for _ in range(steps)], dtype=np.int64)
        unique, rows = np.unique(picks, return_inverse=True)
        targets = np.ascontiguousarray(self.stimuli[unique], dtype=float)
        return RecallKernel(TABLE, targets, rows=rows.astype(np.int64).reshape(-1))

    def resume(self, kernel, steps: int) -> None:
        pass  # (its draws were made by kernel())


class ConstantRecall:
    """One fixed target (world units) every step."""

    def __init__(self, target: np.ndarray) -> None:
        self.target = np.asarray(target, dtype=float)

    def reset(self, episode: int) -> None:
        pass

    def __call__(self, x: np.ndarray) -> tuple[int, np.ndarray | None]:
        return -1, self.target

    def kernel(self, steps: int):
        """A table of one target, every step's."""
        from mirrorsim.kernels import TABLE, RecallKernel

        rows = np.zeros(max(steps, 1), dtype=np.int64)
        return RecallKernel(TABLE, self.target.reshape(1, -1), rows=rows)

    def resume(self, kernel, steps: int) -> None:
        pass


Traces = list[dict[str, np.ndarray]]


class SharedResults:
    """Per-seed results (controls that ignore the network, baselines) cached in one folder.

    A file per result, ``<name>-<key>.npz``: the measures (a JSON header) and the stacked traces.
    Every job of a sweep with the same world, perception, inverse model and seed asks for the same
    key, so the first computes it and the rest read it. Without a lock two jobs may compute the
    same result at once; both write the same numbers (atomically), so nothing is lost but time:
    a sweep's jobs run seed after seed, so that is rare. A file that does not read, or does not
    hold what its kind holds, is said in a warning, removed and computed again (and rewritten,
    atomically); one whose traces turn out corrupt when first read (they are read lazily) is
    removed and raises :class:`~mirrorsim.errors.DatasetError`, so the next run computes it.

    Args:
        folder: where the files go (None: compute every time, keep nothing).
        key: a hash of everything but the control's name that the results depend on.
    """

    def __init__(self, folder: Path | None, key: str) -> None:
        self.folder, self.key = (None if folder is None else Path(folder)), key

    def path(self, name: str) -> Path | None:
        return None if self.folder is None else self.folder / f"{name}-{self.key}.npz"

    def get(
        self,
        name: str,
        compute: Callable[[], tuple[dict, Traces]],
        keep: Callable[[], bool] | None = None,
        once: bool = False,
    ) -> tuple[dict, Traces]:
        """The cached ``(measures, traces)`` of ``name``, computed and saved if missing (saved
        only if ``keep()`` says so after the computation, where given). ``once``: computed by
        one process at a time (a lock of its file): a second job asking meanwhile waits, then
        reads it (for a result that costs seconds: the behaviour-cloning baselines' fits)."""
        path = self.path(name)
        if once and path is not None:
            from mirrorsim.store.datasets import locked

            with locked(path):
                return self.get(name, compute, keep)
        if path is not None and path.is_file():
            cached = _load(path)
            if cached is not None:
                return cached
        measures, traces = compute()
        if path is not None and (keep is None or keep()):
            arrays = {f"{k}/{i}": v for i, t in enumerate(traces) for k, v in t.items()}
            header = json.dumps({"measures": measures, "episodes": len(traces)})
            atomic.savez(path, header=np.array(header), **arrays)
        return measures, traces

    def name_covering(self, name: str, value: float) -> str | None:
        """The name of a result kept under :func:`covering_name` ``(name, lo, hi)`` with
        ``lo <= value < hi``, or None."""
        if self.folder is None:
            return None
        suffix = f"-{self.key}.npz"
        pattern = f"{name}-{'?' * 16}-{'?' * 16}{suffix}"
        for path in sorted(self.folder.glob(pattern)):
            found = path.name[: -len(suffix)]
            try:
                lo, hi = (_unbits(h) for h in found[len(name) + 1 :].split("-"))
            except ValueError:
                continue
            if lo <= value < hi:
                return found
        return None

    within = name_covering  # its former name (deprecated)

    def arrays(self, name: str) -> Mapping[str, np.ndarray] | None:
        """The arrays saved as ``name`` (:meth:`save_arrays`), each read when first asked for
        (a job may need few of them), or None."""
        path = self.path(name)
        if path is None or not path.is_file():
            return None
        identity = _identity(path)
        try:
            return _SavedArrays(path)
        except UNREADABLE as exc:
            _discard(path, identity, exc)
            return None

    def save_arrays(self, name: str, arrays: dict[str, np.ndarray]) -> None:
        path = self.path(name)
        if path is not None:
            atomic.savez(path, **arrays)


def covering_name(name: str, lo: float, hi: float) -> str:
    """The shared name of a result that holds for every value in ``[lo, hi)``
    (:meth:`SharedResults.name_covering` finds it): the two floats' bits, exactly."""
    return f"{name}-{_bits(lo)}-{_bits(hi)}"


within_name = covering_name  # its former name (deprecated)


def _bits(value: float) -> str:
    return struct.pack(">d", float(value)).hex()


def _unbits(text: str) -> float:
    return struct.unpack(">d", bytes.fromhex(text))[0]


def _load(path: Path) -> tuple[dict, Traces] | None:
    """A cached result, or None when the file does not read (said, removed and then computed
    again): truncated, empty, not an ``.npz``, its header or an episode's trace missing.

    The traces are read when first looked into (:class:`_SavedEpisode`): a sweep's job needs only
    the measures (its controls' traces are not kept), and decompressing them is not free.
    """
    identity = _identity(path)
    try:
        with np.load(path) as z:
            header = json.loads(str(z["header"]))
            episodes, measures = int(header["episodes"]), header["measures"]
            if not isinstance(measures, dict) or episodes < 0:
                raise ValueError("its header is not a result's (measures, episodes)")
            keys: list[list[str]] = [[] for _ in range(episodes)]
            for name in z.files:
                if name != "header":
                    key, _, i = name.rpartition("/")
                    if not key or int(i) < 0:
                        raise ValueError(f"{name!r} is no episode's trace")
                    keys[int(i)].append(key)
            # every episode's trace holds the same quantities (a recall's trace() keys)
            if any(not k or sorted(k) != sorted(keys[0]) for k in keys):
                raise KeyError("an episode's trace is missing or incomplete")
            files = z.files
        saved = _SavedArrays(path, files)
        traces: Traces = [_SavedEpisode(saved, i, k) for i, k in enumerate(keys)]
        return measures, traces
    except UNREADABLE as exc:
        _discard(path, identity, exc)
        return None


class _SavedArrays(Mapping):
    """The arrays of an ``.npz`` file, each read (and kept) when first asked for."""

    def __init__(self, path: Path, names: Iterable[str] | None = None) -> None:
        self.path = path
        if names is None:
            with np.load(path) as z:
                names = z.files
        self._names = list(names)
        self._arrays: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        array = self._arrays.get(name)
        if array is None:
            if name not in self._names:
                raise KeyError(name)
            identity = _identity(self.path)
            try:
                with np.load(self.path) as z:
                    array = self._arrays[name] = z[name]
            except UNREADABLE as exc:
                # read lazily, after the run went on with this file's measures: it cannot be
                # computed again here; removed, it is at the next run
                _discard(self.path, identity, exc, warn=False)
                raise DatasetError(
                    f"shared result {self.path} is corrupt ({_why(exc)}); it was removed, "
                    "so running again computes it anew"
                ) from None
        return array

    def __iter__(self):
        return iter(self._names)

    def __len__(self) -> int:
        return len(self._names)


class _SavedEpisode(Mapping):
    """One episode's trace of a saved result: its keys known, its arrays read when first asked."""

    def __init__(self, saved: _SavedArrays, episode: int, keys: list[str]) -> None:
        self._saved, self._episode, self._keys = saved, episode, keys

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._keys:
            raise KeyError(key)
        return self._saved[f"{key}/{self._episode}"]

    def __iter__(self):
        return iter(self._keys)

    def __len__(self) -> int:
        return len(self._keys)


def controls_hash(parts: dict[str, Any], code: Iterable[type] = ()) -> str:
    """The shared-results key of ``parts`` (plain values), :data:`VERSION` and the source code
    of ``code`` (the world's and the inverse model's classes) and of the engine's recall: a
    cached result made by other code is never taken for this code's."""
    from mirrorsim.store.datasets import config_hash

    return config_hash({**parts, "controls_version": VERSION, "code": code_fingerprint(code)})


#: The engine's modules that a recording or a recall's numbers come from (kernels included), by
#: path in the package; a folder stands for each of its modules (``nearest``: the control's,
#: ``cloning``: the behaviour-cloning baselines').
ENGINE_FILES = (
    "engine", "controls", "controls/nearest", "gwr", "compiled", "cloning", "world.py",
    "kernels.py",
)  # fmt: skip


def _source_files(classes: Iterable[type]) -> set[Path]:
    """The source files behind ``classes``: a plug-in package's every module (a world's rules
    and kernels may live beside its class), else the class's own file; for a package within a
    package (a built-in plug-in, ``_mirrorsim_plugins.b21``), the outer one's own modules too:
    its loops may call theirs (the ``minmax`` perception's step)."""
    files: set[Path] = set()
    for cls in classes:
        module = sys.modules.get(getattr(cls, "__module__", ""))
        path = Path(getattr(module, "__file__", None) or "")
        if not path.is_file():
            continue
        package = path.parent
        if not (package / "__init__.py").is_file():
            files.add(path)
            continue
        files.update(package.glob("*.py"))
        if (package.parent / "__init__.py").is_file():
            files.update(package.parent.glob("*.py"))
    engine = Path(__file__).parents[1]
    for name in ENGINE_FILES:
        path = engine / name
        files.update(path.glob("*.py") if path.is_dir() else [path])
    return files


def package_fingerprint(classes: Iterable[type]) -> str:
    """A hash of the source files behind ``classes`` and of the engine's (:data:`ENGINE_FILES`);
    computed once per process for the same files."""
    return _fingerprint(tuple(sorted(_source_files(classes))))


def code_fingerprint(classes: Iterable[type]) -> str:
    """:func:`package_fingerprint` of ``classes`` and of the engine's recall loop."""
    return package_fingerprint([*classes, MirrorRecall])


@functools.cache
def _fingerprint(files: tuple[Path, ...]) -> str:
    h = hashlib.sha256()
    for f in files:
        # the name within its folder: two modules of one name (nearest/index.py, ...) differ
        h.update(f"{f.parent.name}/{f.name}".encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]
