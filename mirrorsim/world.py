"""The world contract: what a simulated environment offers the scheduler and the agents.

A world owns the physics of one experiment (MuJoCo for the humanoid, pymunk for the B21). It holds
the demonstrator's body and the learner's body, tells the learner what it perceives, applies the
learner's motor commands and measures the recalled behaviour. Lifecycle names follow dm-control's
composer: ``initialize_episode`` then, every step, ``before_step`` (controllers act), the physics
``step`` and ``after_step``.

A world plug-in registers a :class:`World` subclass (see :mod:`mirrorsim.hookspecs`); the checks in
:mod:`mirrorsim.testing` tell a plug-in author whether theirs keeps this contract.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

#: The three phases of a run, always in this order.
Phase = Literal["record", "learn", "recall"]
PHASES: tuple[Phase, ...] = ("record", "learn", "recall")


@dataclass
class Observation:
    """What the learner perceives at one step.

    Attributes:
        stimulus: the learner's raw view of the demonstrator and the environment, a float64 vector
            of length ``World.stimulus_dim`` (before the perception plug-in scales it).
        in_context: the social context: ``True`` while the demonstrator is in sight. The learner
            only learns from steps in context (the paper's B21 gating); worlds without gating
            always say ``True``.
        state: anything else the world's inverse model needs (proprioception, sonar, poses).
    """

    stimulus: np.ndarray
    in_context: bool = True
    state: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepFigure:
    """One figure of a sweep: a measure against network size (the paper's Figs 5, 6 and 9).

    Attributes:
        measure: the ``metrics.json`` key on the y axis.
        label: the y axis label, with units.
        title: the figure's title.
        references: measures drawn as horizontal reference levels (e.g. the baselines' energy),
            each ``(metrics key, legend label)``.
        scale: factor applied to the measure and references before plotting (e.g. 100 for m->cm).
        from_zero: start the y axis at 0, so that small differences are not read as large ones.
    """

    measure: str
    label: str
    title: str = ""
    references: tuple[tuple[str, str], ...] = ()
    scale: float = 1.0
    from_zero: bool = False


@dataclass(frozen=True)
class PairRun:
    """One of the two runs a sweep's report picks for its pair figure (the paper's Fig 4 a, b).

    Attributes:
        role: ``"best"`` or ``"poor"``: where the run stands in the world's
            :attr:`~World.pair_ranking` among the sweep's runs.
        metrics: the run's ``metrics.json``.
        traces: its recall traces, one dict of stacked per-step arrays per recall episode (as
            :meth:`World.measure` gets them), read back from ``recall_trace.npz``.
        config: the world's config of the run (its registered dataclass).
    """

    role: str
    metrics: Mapping[str, Any]
    traces: list[dict[str, np.ndarray]]
    config: Any


#: A controller turns an observation into a motor command for one body. The command's type is
#: the world's own (an action index for the B21, joint-angle targets for the humanoid).
Controller = Callable[[Observation, np.random.Generator], Any]


class World(ABC):
    """One experiment's environment. Subclass it in a world plug-in.

    Class attributes a subclass sets:
        name: the name under which it is registered (``+world=<name>``).
        stimulus_dim: length of ``Observation.stimulus``.
        stimulus_layout: the stimulus's quantities, name -> slice (or indices), for a perception
            that scales per quantity (``perception.scale=quantity``); empty: one quantity.
        default_inverse_model: the inverse model used when the config says ``inverse_model: world``.
        has_demonstrator_in_recall: whether the demonstrator performs again during recall (humanoid)
            or the learner acts alone (B21).
        figure_names: file stems for the network and activation figures.
        sweep_figures: what ``mirrorsim-report`` plots against network size for a sweep.
        headline_measures: the measures the one-line summary of a run shows, each with its
            controls and baselines beside it.
        constant_controls: names of the world's constant-target controls (the inverse model's
            own behaviour under one fixed target: no task); :meth:`constant_target` gives each.
        render_every: steps between the frames kept for :meth:`render`, per phase (``record``:
            the demonstration's first episode, ``recall``: the mirror system's recall); empty:
            the world draws nothing.
        render_record_steps: how many steps of the demonstration's episode the pictures need
            (None: all; fewer spare stepping the rest again).
        pair_ranking: how a sweep's report orders the runs to pick the two that
            :meth:`pair_figure` draws (``figure_names["pair"]`` names its file).

    Args:
        config: the world's config node (its registered dataclass, filled in by Hydra).
    """

    name: str = ""
    stimulus_dim: int = 0
    stimulus_layout: Mapping[str, Any] = {}
    default_inverse_model: str = ""
    has_demonstrator_in_recall: bool = False
    #: File stems of the generic figures, after the paper's numbering (e.g. ``"fig8a_network"``).
    figure_names: Mapping[str, str] = {"network": "network", "activation": "activation"}
    #: The sweep figures (measure against network size) the report draws for this world:
    #: file stem -> :class:`SweepFigure`.
    sweep_figures: Mapping[str, SweepFigure] = {}
    #: What the run's one-line summary shows (``metrics.json`` keys), with their references.
    headline_measures: tuple[str, ...] = ()
    #: Constant-target controls this world names (``controls=[...]``; ``world`` means all).
    constant_controls: tuple[str, ...] = ()
    #: Steps between kept frames per phase (:mod:`mirrorsim.outputs.render`); empty: no rendering.
    render_every: Mapping[str, int] = {}
    #: Steps of the demonstration's episode the pictures need (None: all of it).
    render_record_steps: int | None = None
    #: How a sweep's report ranks the runs to pick a good and a poor one for :meth:`pair_figure`:
    #: ``(metrics key, higher is better)`` pairs, the first deciding, the next breaking its ties.
    pair_ranking: tuple[tuple[str, bool], ...] = ()

    def __init__(self, config: Any) -> None:
        self.config = config

    # -- lifecycle -----------------------------------------------------------------------------
    @abstractmethod
    def initialize_episode(self, phase: Phase, episode: int, rng: np.random.Generator) -> None:
        """Put bodies and objects in their start state for an episode of ``phase``."""

    def before_step(self) -> None:
        """Called once per step after the controllers acted and before ``step``."""

    @abstractmethod
    def step(self) -> None:
        """Advance the physics by one control step."""

    def after_step(self) -> None:
        """Called once per step after ``step`` (bookkeeping: traces, contact tests)."""

    # -- agents --------------------------------------------------------------------------------
    @abstractmethod
    def observe(self) -> Observation:
        """What the learner perceives now."""

    @abstractmethod
    def demonstrator(self, phase: Phase) -> Controller | None:
        """The scripted demonstrator's controller for ``phase``, or None if it does not act."""

    def compiled_recall_episode(
        self, run: Any, learner: Any, steps: int, selfrec: Any, keep: Any = None
    ) -> dict[str, np.ndarray] | None:
        """Optional speed-up: step the recall episode just begun (``run.begin_episode``) in one
        compiled loop and return its stacked trace, or None to have the scheduler step it in
        Python (the default). A world that has one must give the Python loop's numbers bit for
        bit, and answer None for components it does not reproduce (the humanoid's:
        ``plugins/humanoid/fused.py``). ``selfrec`` is the episode's
        :class:`~mirrorsim.engine.mirror_activation.SelfRecognition` (None without one): the loop
        keeps its views (``selfrec.keep_all``). ``keep``, where frames are kept for rendering, is to
        be called as the Python loop calls it: ``keep(step)`` after the trace of every step
        divisible by ``keep.every``, with the world (``render_state``) and ``learner.winner`` as
        they are then; a loop that cannot do that answers None."""
        return None

    def share_results(self, folder: Path | None) -> None:
        """Where the world may keep what every run of a seed shares of its own making (the
        humanoid: the demonstrator's performance of each recall episode), beside the per-seed
        controls; a run calls it once, before learning. The default keeps nothing."""

    def self_stimulus(self) -> np.ndarray | None:
        """The learner's own state as the stimulus it perceives of the demonstrator (the same
        entries, frame and units, raw), for the mirror system to recognise its own body in
        recall (:mod:`mirrorsim.engine.mirror_activation`); None: this world has no such view."""
        return None

    def innate_behaviour(self, phase: Phase) -> Controller | None:
        """The learner's built-in behaviour while it watches (the B21 follows the human)."""
        return None

    @abstractmethod
    def act_demonstrator(self, command: Any) -> None:
        """Apply the demonstrator's command for this step."""

    @abstractmethod
    def act_learner(self, command: Any) -> None:
        """Apply the learner's command for this step; ``None`` is the world's 'no command'."""

    def baselines(self) -> dict[str, Controller]:
        """Reference behaviours run under the same recall protocol (B21: handcrafted, random).

        Their measures land in ``metrics.json`` as ``<measure>_<baseline name>``.
        """
        return {}

    # -- evaluation ----------------------------------------------------------------------------
    @abstractmethod
    def trace(self) -> dict[str, float | np.ndarray]:
        """Per-step quantities to keep in ``recall_trace.npz`` (positions, contacts ...)."""

    @abstractmethod
    def measure(self, traces: list[dict[str, np.ndarray]]) -> dict[str, float]:
        """The world's measures of the recalled behaviour, from one dict of stacked traces per
        recall episode (each also holds ``winner``, the winning node per step, -1 for none)."""

    def figures(
        self,
        out_dir: Path,
        network: Any,
        traces: list[dict[str, np.ndarray]],
        metrics: Mapping[str, float],
    ) -> list[Path]:
        """Write the world's own PNG figures into ``out_dir``; return their paths."""
        return []

    @classmethod
    def pair_figure(cls, path: Path, runs: Sequence[PairRun]) -> Path | None:
        """Draw a sweep's best and poor run side by side (the paper's Fig 4 a and b) into
        ``path``, each titled with its network size and score; None: the world draws none."""
        return None

    def constant_target(self, name: str) -> np.ndarray:
        """The target, in the stimulus' world units, of constant control ``name`` (one of
        :attr:`constant_controls`)."""
        raise KeyError(f"{self.name} has no constant control {name!r}")

    def node_labels(self, vectors: np.ndarray) -> list[str] | None:
        """A state name per node vector (world units), to colour the network figure, or None."""
        return None

    # -- rendering (optional: ``render=true`` runs, see :mod:`mirrorsim.outputs.render`)
    # ----------------
    def render_state(self) -> Mapping[str, Any]:
        """What a picture of this moment needs beyond :meth:`trace` (copies, never views).

        Called after the physics of every ``render_every[phase]``-th step while rendering."""
        return {}

    def demonstration_complete(self) -> bool:
        """After a record episode: whether the demonstrator did the whole task in it (the
        demonstration's figure shows the first episode that did)."""
        return True

    def render_unavailable(self) -> str | None:
        """Why this world cannot draw here, as one sentence that says how to enable it; None
        when it can. Asked once per run before any frame is kept."""
        return None

    def render(self, out_dir: Path, rendering: Any) -> list[Path]:
        """Draw the kept frames (a :class:`~mirrorsim.outputs.frames.Rendering`) into ``out_dir``:
        the paper's demonstration and environment figures, ``recall.mp4``; return the paths."""
        return []

    def close(self) -> None:
        """Release engine resources."""
