"""Structured-config schemas shared by all runs and worlds.

Hydra builds the run's config from ``conf/config.yaml`` plus the dataclasses that plug-ins register
(see :mod:`mirrorsim.hookspecs`). OmegaConf checks the types on every override; ranges are checked
by ``__post_init__`` when a component turns its node into a dataclass (``OmegaConf.to_object``),
so a bad value fails with one sentence naming the option.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from mirrorsim.errors import ConfigError


def require(condition: bool, option: str, message: str) -> None:
    """Raise :class:`ConfigError` ``"<option> <message>"`` unless ``condition`` holds.

    ``option`` is the field's own name: the engine adds the path to it (``world.learn.steps``).
    """
    if not condition:
        raise ConfigError(f"{option} {message}")


def require_positive(config: Any, *names: str) -> None:
    """Each named field of ``config`` must be > 0."""
    for name in names:
        value = getattr(config, name)
        require(value > 0, name, f"must be positive, got {value}")


def require_at_least(config: Any, low: float, *names: str) -> None:
    """Each named field of ``config`` must be >= ``low``."""
    for name in names:
        value = getattr(config, name)
        require(value >= low, name, f"must be at least {low}, got {value}")


def require_choice(config: Any, name: str, choices: tuple[str, ...]) -> None:
    """The named field of ``config`` must be one of ``choices``."""
    value = getattr(config, name)
    require(value in choices, name, f"must be one of {', '.join(choices)}, got {value!r}")


@dataclass
class PhaseLengths:
    """How long a phase is: ``episodes`` episodes of ``steps`` steps."""

    episodes: int = 1
    steps: int = 1000

    def __post_init__(self) -> None:
        require(self.episodes >= 1, "episodes", f"must be at least 1, got {self.episodes}")
        require(self.steps >= 1, "steps", f"must be at least 1, got {self.steps}")


#: How the learner perceives in recall (``world.recall.mode``).
RECALL_MODES = ("watch", "solo")


@dataclass
class RecallLengths(PhaseLengths):
    """The recall phase: its length, and whom the learner perceives.

    Attributes:
        mode: ``watch`` (the paper's protocol: the learner perceives the demonstrator performing
            again, where the world has one in recall) or ``solo`` (beyond the paper: nobody to
            watch; the learner's network recognises its *own* state, and its schemas must say where
            to go next: ``schema=sequence``). A world without a demonstrator in recall (the B21)
            recalls alone in both modes.
    """

    mode: str = "watch"

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.mode in RECALL_MODES,
            "recall.mode",
            f"must be one of {', '.join(RECALL_MODES)}, got {self.mode!r}",
        )


@dataclass
class WorldConfig:
    """Options every world has. A world plug-in subclasses this for its own options.

    Attributes:
        name: the world's registered name (set by the registry; do not override).
        record_seed: seed of the recorded demonstration. Every run of a sweep with the same world
            config and record seed replays the same recording (as the paper's B21 runs did); the
            run's own ``seed`` draws perception noise and everything in recall.
        learn: length of the learning phase (the demonstration that is recorded and replayed).
        recall: length of the recall phase.
    """

    name: str = "???"
    record_seed: int = 0
    learn: PhaseLengths = field(default_factory=PhaseLengths)
    recall: RecallLengths = field(default_factory=RecallLengths)


@dataclass
class ComponentConfig:
    """Base of every non-world component's config: just its registered name."""

    name: str = "???"


@dataclass
class PluginsConfig:
    """Where plug-ins come from besides the ``mirrorsim`` entry-point group.

    Attributes:
        paths: folders whose ``*.py`` modules and packages are loaded as plug-ins.
        strict: make a plug-in that fails to load fatal instead of a one-line warning.
    """

    paths: list[str] = field(default_factory=list)
    strict: bool = False


@dataclass
class CloningConfig:
    """Options of the behaviour-cloning baselines ``bc_knn`` and ``bc_mlp``
    (:mod:`mirrorsim.cloning`; beyond the paper).

    Attributes:
        k: the neighbours ``bc_knn`` asks (a majority of their commands, or their targets' mean).
        hidden: the rectified units of ``bc_mlp``'s one hidden layer.
        epochs: the most passes of ``bc_mlp``'s Adam over the training steps.
        lead: from observation only (a world whose learner has no command of its own while it
            watches: the humanoid), a step's target is the demonstrated state this many steps
            later in the same episode.
    """

    k: int = 5
    hidden: int = 32
    epochs: int = 30
    lead: int = 25

    def __post_init__(self) -> None:
        for name in ("k", "hidden", "epochs", "lead"):
            value = getattr(self, name)
            require(value >= 1, f"cloning.{name}", f"must be at least 1, got {value}")


@dataclass
class RunConfig:
    """The top of the config tree (``conf/config.yaml`` fills it in).

    ``world`` is deliberately absent from the defaults list: a run names it with ``+world=...``.

    Attributes:
        controls: the controls run beside the learned network (:mod:`mirrorsim.controls`):
            ``shuffled``, ``nearest``, ``snapshot`` and the world's constant targets by name,
            ``world`` for all of those; ``[]`` for none.
        baselines: the baselines run beside the learned network under the same protocol: the
            world's by name (the B21's ``handcrafted``, ``random``), ``world`` for all of them,
            and the behaviour-cloning ``bc_knn``, ``bc_mlp`` (:mod:`mirrorsim.cloning`); ``[]``
            for none.
        cloning: the behaviour-cloning baselines' options.
        control_traces: keep the controls' and baselines' per-step traces in the run's
            ``recall_trace.npz`` (the paper's sweeps turn it off: 1100 runs of traces).
        render: draw the world's pictures of the run (:mod:`mirrorsim.outputs.render`: the
        humanoid's
            ``fig2_demonstration.png``, the B21's ``fig7_arena.png``, ``recall.mp4``); the
            paper's sweeps turn it off.
        mirror_activation: in recall, the network also recognises the imitator's own state
            where the world has a self-view (:mod:`mirrorsim.engine.mirror_activation`: the
            humanoid); it changes no action, only adds ``mirror_index`` and its kin to
            ``metrics.json``.
        compiled_recall: step a recall episode in one compiled loop where the world has one for
            the run's components (both built-in worlds do, for the paper's model:
            ``plugins/humanoid/fused.py``, ``plugins/b21/fused.py``), the Python loop's numbers
            bit for bit; ``false`` keeps the Python loop.
    """

    world: Any = None
    attention: Any = None
    schema: Any = None
    perception: Any = None
    inverse_model: Any = None
    plugins: PluginsConfig = field(default_factory=PluginsConfig)
    seed: int = 0
    figures: bool = True
    datasets_dir: str | None = None
    controls: list[str] = field(
        default_factory=lambda: ["shuffled", "nearest", "snapshot", "world"]
    )
    baselines: list[str] = field(default_factory=lambda: ["world"])
    cloning: CloningConfig = field(default_factory=CloningConfig)
    control_traces: bool = True
    render: bool = True
    mirror_activation: bool = True
    compiled_recall: bool = True
