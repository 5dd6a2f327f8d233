"""The scheduler: steps the world and the agents in a fixed, seeded order through the phases.

A run goes record -> learn -> recall, then the controls (:mod:`mirrorsim.controls`) and each of
the world's baselines under the same recall protocol. Every step of a live phase is, in this order::

    observation = world.observe()
    for agent in schedule.agents:      # demonstrator first, then the learner
        agent.step()                   # controllers read the observation and act
    world.before_step(); world.step(); world.after_step()

Learning needs no physics: the recorded stimuli are replayed into the mirror system.

Randomness: one seed per run; every component gets its own generator derived from it by name
(:meth:`Run.rng`), so adding a draw in one component never shifts another's numbers.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from mirrorsim import cloning as cloning_
from mirrorsim.components import InverseModel, Perception
from mirrorsim.config import CloningConfig
from mirrorsim.controls import (
    PER_RUN,
    ConstantRecall,
    MirrorRecall,
    Recaller,
    SharedResults,
    SnapshotRecall,
    derangement,
)
from mirrorsim.controls.nearest import sharing as nearest_sharing
from mirrorsim.engine import stop_request
from mirrorsim.engine.agent import Agent, Baseline, Demonstrator, Imitator
from mirrorsim.engine.mirror import MirrorSystem
from mirrorsim.engine.mirror_activation import RECALLS as SELF_RECOGNISED_RECALLS
from mirrorsim.engine.mirror_activation import SelfRecognition, run_measures
from mirrorsim.errors import ConfigError, MirrorsimError, PluginError, StimulusError
from mirrorsim.outputs import logs
from mirrorsim.store.datasets import Recording, actions_of, concatenated_actions
from mirrorsim.world import Observation, Phase, World

#: former names of :data:`mirrorsim.controls.nearest.sharing.MEMO` and ``WITHIN`` (deprecated)
NEAREST_MEMO, NEAREST_WITHIN = nearest_sharing.MEMO, nearest_sharing.WITHIN


def derive_rng(seed: int, name: str) -> np.random.Generator:
    """A generator for component ``name`` of the run seeded ``seed`` (stable across versions)."""
    key = zlib.crc32(name.encode())
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


class Scheduler:
    """Mesa's base scheduler, lean: agents step in the order they were added."""

    def __init__(self) -> None:
        self.agents: list[Agent] = []
        self.steps = 0

    def add(self, agent: Agent) -> None:
        self.agents.append(agent)

    def remove(self, agent: Agent) -> None:
        self.agents.remove(agent)

    def clear(self) -> None:
        self.agents.clear()

    def step(self) -> None:
        for agent in self.agents:
            agent.step()
        self.steps += 1


class Observers:
    """The plug-in observer hooks, resolved once; a hook nobody implements costs nothing.

    A hook implementation that raises ends the run with one sentence that names its plug-in
    (:class:`~mirrorsim.errors.PluginError`), not a traceback through pluggy."""

    def __init__(self, hook: Any = None) -> None:
        def caller(name: str) -> Callable[..., Any] | None:
            if hook is None:
                return None
            h = getattr(hook, name)
            return _guarded(name, h) if h.get_hookimpls() else None

        self.step_end = caller("on_step_end")
        self.episode_end = caller("on_episode_end")
        self.run_end = caller("on_run_end")
        self.node_added = caller("on_node_added")
        self.node_updated = caller("on_node_updated")
        self.node_removed = caller("on_node_removed")


def _guarded(name: str, hook: Any) -> Callable[..., Any]:
    """``hook``, whose implementations' exceptions become a :class:`PluginError` naming the
    plug-in whose function raised (found in the traceback)."""

    def call(**kwargs: Any) -> Any:
        try:
            return hook(**kwargs)
        except MirrorsimError:
            raise
        except Exception as exc:
            raise PluginError(_raised_by(name, hook, exc)) from exc

    return call


def _raised_by(name: str, hook: Any, exc: BaseException) -> str:
    codes = {impl.function.__code__: impl.plugin_name for impl in hook.get_hookimpls()}
    plugin = None
    tb = exc.__traceback__
    while tb is not None:
        plugin = codes.get(tb.tb_frame.f_code, plugin)
        tb = tb.tb_next
    who = f"plug-in {plugin!r}" if plugin else "a plug-in"
    return f"{who} raised in its {name} hook: {type(exc).__name__}: {exc}"


@dataclass
class Lengths:
    """Episodes and steps of the live phases."""

    learn_episodes: int
    learn_steps: int
    recall_episodes: int
    recall_steps: int


class Run:
    """One run of the mirror system in one world (the "model", in Mesa's terms).

    Args:
        world: the world.
        perception, attention, schema_update, inverse_model: the learner's components.
        lengths: episodes and steps of record/learn and recall.
        seed: the run's seed.
        record_seed: the demonstration's seed (shared by every run of a sweep).
        observers: plug-in observer hooks (``pm.hook``), or None.
        progress: told how many steps each episode took (a :class:`~mirrorsim.outputs.progress.
            RunProgress`), or None.
        mirror_activation: in recall, also recognise the learner's own state where the world
            has a self-view (:mod:`mirrorsim.engine.mirror_activation`); it changes no action.
        compiled_recall: let the world step a recall episode in its compiled loop where it has
            one for these components (:meth:`~mirrorsim.world.World.compiled_recall_episode`;
            the same numbers); never with observer step hooks.
    """

    def __init__(
        self,
        world: World,
        perception: Perception,
        attention: Any,
        schema_update: Any,
        inverse_model: InverseModel,
        lengths: Lengths,
        seed: int = 0,
        record_seed: int = 0,
        observers: Any = None,
        progress: Any = None,
        mirror_activation: bool = True,
        compiled_recall: bool = True,
    ) -> None:
        self.world = world
        self.compiled_recall = compiled_recall
        self.mirror_activation = mirror_activation
        #: per recall episode of the learned mirror system: its (self, demonstrator) perceptions
        self.mirror_views: list[tuple[np.ndarray, np.ndarray]] = []
        self.progress = progress
        self.perception = perception
        self.inverse_model = inverse_model
        self.lengths = lengths
        self.seed = seed
        self.record_seed = record_seed
        self.hooks = Observers(observers)
        self.self_rng = self.rng("recall/self_perception/0")  # seed_recall_episode sets it
        self.schedule = Scheduler()
        self.observation: Observation | None = None
        self.phase: Phase = "record"
        self.episode = 0
        #: what drives the learner's body in recall: ``mirror`` (the learned mirror system), a
        #: control's name or a baseline's (observer hooks see every one of those recalls)
        self.driver = "mirror"
        self.shared = SharedResults(None, "")  # per-seed results; execute() is given its own
        self.timings: dict[str, float] = {}
        #: the baselines :meth:`execute` runs, by name (the world's, then behaviour cloning's)
        self.baseline_names: list[str] = []
        #: recall episodes the world's compiled loop ran (:meth:`~mirrorsim.world.World.
        #: compiled_recall_episode` answered), and what kept the Python loop, each said once in
        #: the log (:meth:`recall_in_python`)
        self.compiled_episodes = 0
        self.python_recall: list[str] = []
        #: a :class:`~mirrorsim.outputs.frames.FrameKeeper` while rendering (``render=true``), else
        #: None
        self.frames: Any = None
        bind = self._bind_node_hook
        self.mirror = MirrorSystem(
            attention,
            schema_update,
            on_added=bind(self.hooks.node_added),
            on_updated=bind(self.hooks.node_updated),
            on_removed=bind(self.hooks.node_removed),
        )
        self.imitator = Imitator(
            "imitator", self, self.rng("imitator"), perception, self.mirror, inverse_model
        )

    def recall_in_python(self, why: str) -> None:
        """Say (once a run for each ``why``, in its log) what keeps a recall in the Python step
        loop: a world's compiled loop calls it where a component declares no kernel
        (:mod:`mirrorsim.kernels`), e.g. "the perception 'X' declares no compiled kernel"."""
        if why not in self.python_recall:
            self.python_recall.append(why)
            logs.python_recall(why)

    def _bind_node_hook(self, hook):
        if hook is None:
            return None
        return lambda **kw: hook(run=self, **kw)

    @property
    def network(self) -> Any:
        return self.mirror.attention

    def rng(self, name: str) -> np.random.Generator:
        """This run's generator for component ``name``."""
        return derive_rng(self.seed, name)

    # -- live phases ---------------------------------------------------------------------------
    def begin_episode(self, phase: Phase, episode: int, learner: Agent, seed: int) -> None:
        """Start live episode ``episode`` of ``phase``: the world in its start state, seeded as
        the protocol seeds it, and the schedule (the world's demonstrator, then ``learner``).

        The step loop is :meth:`_episode`'s; :mod:`mirrorsim.envs` steps it from outside.
        """
        world = self.world
        self.phase, self.episode = phase, episode
        world.initialize_episode(phase, episode, derive_rng(seed, f"{phase}/world/{episode}"))
        self.schedule.clear()
        demo = world.demonstrator(phase)
        if demo is not None:
            self.schedule.add(
                Demonstrator(
                    "demonstrator", self, derive_rng(seed, f"{phase}/demo/{episode}"), demo
                )
            )
        self.schedule.add(learner)

    def seed_recall_episode(self, episode: int) -> None:
        """Seed the imitator's perception noise and the inverse model for recall ``episode``
        (every recall, the mirror system's, a control's, a Gymnasium loop's, seeds them so)."""
        self.imitator.rng = self.rng(f"recall/perception/{episode}")
        self.self_rng = self.rng(f"recall/self_perception/{episode}")  # the self-view's noise
        self.inverse_model.reset(self.rng(f"recall/inverse_model/{episode}"))

    def _self_recognition(self, phase: Phase, learner: Agent) -> SelfRecognition | None:
        """What recognises the learner's own state this episode: in the recall of the mirror
        system and of the ``shuffled`` control, where the world has a self-view (the other
        controls' recalls, ``nearest``'s included, are shared by a seed's jobs, whose networks
        differ, so they get none)."""
        if phase != "recall" or not self.mirror_activation or not isinstance(learner, Imitator):
            return None
        if self.driver not in SELF_RECOGNISED_RECALLS:
            return None
        if self.world.self_stimulus() is None:
            return None
        recall = getattr(self.world.config, "recall", None)
        if getattr(recall, "mode", "watch") == "solo":
            return None  # what it perceives is its own body already: nothing else to recognise
        from_network = isinstance(learner.recaller, MirrorRecall)
        keep = self.driver == "mirror"
        return SelfRecognition(
            self.network, self.perception, self.self_rng, learner, from_network, keep
        )

    def _episode(self, phase: Phase, episode: int, steps: int, learner: Agent, seed: int, trace):
        """Step one live episode; return the stacked trace (or None)."""
        world = self.world
        self.begin_episode(phase, episode, learner, seed)
        selfrec = self._self_recognition(phase, learner)
        keep_own = keep_seen = None  # what the mirror activation keeps each step (if it runs)
        if selfrec is not None:
            keep_own, keep_seen = selfrec.keepers(world.self_stimulus)
        step_end = self.hooks.step_end
        keep = None if self.frames is None else self.frames.keeper(self, phase, episode, learner)
        out = None
        if self.compiled_recall and step_end is None and phase == "recall" and trace:
            # the same steps in the world's compiled loop, where it has one for these components
            if keep is None:
                out = world.compiled_recall_episode(self, learner, steps, selfrec)
            else:  # (a world written before frames were handed to it gets none)
                out = world.compiled_recall_episode(self, learner, steps, selfrec, keep=keep)
            if out is not None:
                self.compiled_episodes += 1
        if out is None:
            out = self._steps(steps, learner, trace, keep_own, keep_seen, keep, phase, episode)
        stop_request.check()  # a Ctrl-C that a compiling kernel's callback swallowed
        if self.hooks.episode_end is not None:
            self.hooks.episode_end(run=self, phase=phase, episode=episode)
        if self.progress is not None:
            self.progress.advance(steps, phase)
        if not trace:
            return None
        if selfrec is not None:  # the own body's nodes, recognised once the episode is over
            out.update(selfrec.finish(out["winner"]))
            if selfrec.views is not None:
                self.mirror_views.append(selfrec.views)
        return out

    def _steps(self, steps, learner, trace, keep_own, keep_seen, keep, phase, episode):
        """The step loop of :meth:`_episode`, in Python; the stacked trace (or None)."""
        world = self.world
        rows: list[dict[str, Any]] = []
        step_end = self.hooks.step_end
        # bound once: the loop runs ~10^4 times an episode
        observe, agents_step = world.observe, self.schedule.step
        before, physics, after, world_trace = (
            world.before_step,
            world.step,
            world.after_step,
            world.trace,
        )
        for step in range(steps):
            if stop_request.requested is not None:  # a Ctrl-C that a callback swallowed
                stop_request.check()
            self.observation = observe()
            if keep_own is not None:  # the own body at the observation's instant
                keep_own()
            agents_step()
            if keep_seen is not None:  # what the imitator perceived of the demonstrator
                keep_seen()
            before()
            physics()
            after()
            if trace:
                row = world_trace()
                row["winner"] = learner.winner
                rows.append(row)
            if keep is not None and step % keep.every == 0:
                keep(step)
            if step_end is not None:
                step_end(run=self, phase=phase, episode=episode, step=step)
        if not trace:
            return None
        return {key: np.asarray([row[key] for row in rows]) for key in rows[0]}

    def record(self) -> Recording:
        """Watch the demonstrator for the learning phase's length; return the recording."""
        parts = [self.record_episode(ep) for ep in range(self.lengths.learn_episodes)]
        return Recording(
            np.concatenate([p.stimuli for p in parts]),
            np.concatenate([p.in_context for p in parts]),
            np.concatenate([p.episode for p in parts]),
            actions=concatenated_actions(parts),
        )

    def record_episode(self, episode: int) -> Recording:
        """Watch episode ``episode`` of the demonstration; return its part of the recording.

        Episodes are independent (each is seeded from the record seed and its index), so they
        can be recorded in any order, or by different processes, and give the same recording.
        """
        t0 = time.perf_counter()
        imitator = self.imitator
        imitator.watching = True
        imitator.recorded = []
        imitator.innate = self.world.innate_behaviour("record")
        imitator.rng = derive_rng(self.record_seed, f"record/innate/{episode}")
        steps, seed = self.lengths.learn_steps, self.record_seed
        self._episode("record", episode, steps, imitator, seed, False)
        recorded, imitator.recorded = imitator.recorded, []
        stimuli = np.array([s for s, _, _ in recorded], dtype=float)
        context = np.array([c for _, c, _ in recorded], dtype=bool)
        actions = actions_of([a for _, _, a in recorded])
        self.timings["record_s"] = self.timings.get("record_s", 0.0) + time.perf_counter() - t0
        episodes = np.full(len(recorded), episode, dtype=np.int32)
        return Recording(stimuli, context, episodes, actions=actions)

    def learn(self, recording: Recording) -> int:
        """Replay the recording's in-context stimuli into the mirror system; return steps learnt."""
        t0 = time.perf_counter()
        if not np.isfinite(recording.stimuli).all():
            raise StimulusError("the recorded stimuli hold NaN or inf")
        learnable = recording.learnable
        if len(learnable) < 2:
            raise StimulusError(
                f"the demonstration gave {len(learnable)} in-context steps; "
                "learning needs at least 2"
            )
        self.perception.fit(learnable)
        stimuli = self.perception(learnable, self.rng("learn/perception"))
        # what was learnt, as the network saw it and in world units (the controls' targets)
        self.learnt, self.learnable = stimuli, learnable
        episodes = recording.episode[recording.in_context]
        step_end, episode_end = self.hooks.step_end, self.hooks.episode_end
        self.phase = "learn"
        if step_end is None:
            # a whole episode per call (compiled for the GWR), episode_end between them
            ends = [*np.flatnonzero(np.diff(episodes)) + 1, len(stimuli)]
            start = 0
            for end in ends:
                self.episode = int(episodes[start])
                self.mirror.learn_sequence(stimuli[start:end])
                stop_request.check()
                if episode_end is not None:
                    episode_end(run=self, phase="learn", episode=self.episode)
                start = end
        else:
            learn = self.mirror.learn
            for i, x in enumerate(stimuli):
                if i == 0 or episodes[i] != episodes[i - 1]:
                    self.mirror.begin_sequence()  # no schema links two episodes
                self.episode = int(episodes[i])
                learn(x)
                step_end(run=self, phase="learn", episode=self.episode, step=i)
                if episode_end is not None and (
                    i + 1 == len(stimuli) or episodes[i + 1] != episodes[i]
                ):
                    episode_end(run=self, phase="learn", episode=self.episode)
        self.timings["learn_s"] = time.perf_counter() - t0
        if self.progress is not None:
            self.progress.advance(self.lengths.learn_episodes * self.lengths.learn_steps, "learn")
        return len(stimuli)

    def recall(
        self, recaller: Recaller | None = None, name: str = "mirror"
    ) -> list[dict[str, np.ndarray]]:
        """The imitator imitates through its fixed mirror system (or ``recaller``, control
        ``name`` standing in for it, under the same protocol and seeds); one trace per episode."""
        t0 = time.perf_counter()
        imitator = self.imitator
        imitator.watching = False
        imitator.innate = None
        imitator.recaller = recaller or MirrorRecall(self.mirror, self.perception)
        self.driver = name
        if name == "mirror":
            self.mirror_views = []
        traces = []
        for ep in range(self.lengths.recall_episodes):
            self.seed_recall_episode(ep)
            imitator.recaller.reset(ep)
            traces.append(
                self._episode("recall", ep, self.lengths.recall_steps, imitator, self.seed, True)
            )
        if recaller is None:
            self.timings["recall_s"] = time.perf_counter() - t0
        return traces

    def control_recaller(self, name: str) -> Recaller:
        """The recaller of control ``name`` (:mod:`mirrorsim.controls`), for this learnt run."""
        if name == "shuffled":
            perm = derangement(len(self.network), self.rng("controls/shuffled"))
            return MirrorRecall(self.mirror, self.perception, perm)
        if name == "nearest":  # given the seed's remembered search, where there is one
            return nearest_sharing.recaller(self.learnt, self.network, self.perception, self.shared)
        if name == "snapshot":
            return SnapshotRecall(
                self.learnable, lambda ep: self.rng(f"recall/controls/snapshot/{ep}")
            )
        if name in self.world.constant_controls:
            return ConstantRecall(self.world.constant_target(name))
        raise ConfigError(f"controls: unknown control {name!r}")

    def _add_reference(self, metrics: dict, name: str, measures: dict, traces) -> None:
        self.reference_traces[name] = traces
        for key, value in measures.items():
            metrics[f"{key}_{name}"] = value

    def recall_baseline(self, name: str, controller) -> list[dict[str, np.ndarray]]:
        """Run a baseline behaviour under the same recall protocol and world seeds."""
        self.driver = name
        traces = []
        for ep in range(self.lengths.recall_episodes):
            agent = Baseline(name, self, self.rng(f"recall/{name}/{ep}"), controller)
            traces.append(
                self._episode("recall", ep, self.lengths.recall_steps, agent, self.seed, True)
            )
        return traces

    def recall_cloned(self, name: str, recording: Recording, options: Any):
        """Behaviour-cloning baseline ``name`` (:mod:`mirrorsim.cloning`) trained on
        ``recording``'s in-context steps as this run learnt them, recalled under the same
        protocol: a command it chooses drives the learner as a baseline does, a target it
        chooses goes to the inverse model as a control's does."""
        from mirrorsim.cloning.drivers import ClonedTargets  # (numba: with the first one)

        driver = cloning_.build(name, self, recording, options)
        if isinstance(driver, ClonedTargets):
            return self.recall(driver, name)
        return self.recall_baseline(name, driver)

    def execute(
        self,
        recording: Recording,
        controls: Sequence[str] = (),
        shared: SharedResults | None = None,
        baselines: Sequence[str] | None = None,
        cloning: Any = None,
    ) -> dict[str, Any]:
        """Learn from ``recording``, recall, run the ``controls`` and the ``baselines``, measure;
        return the metrics.

        ``shared`` caches what depends only on the world, the seed and the inverse model (the
        controls outside :data:`~mirrorsim.controls.PER_RUN`, the baselines) across a sweep.
        ``baselines`` names the world's baselines and the behaviour-cloning ones to run
        (:func:`mirrorsim.cloning.resolve`'s; None: the world's), ``cloning`` the latter's
        options (:class:`~mirrorsim.config.CloningConfig`; None: its defaults).
        """
        learnt = self.learn(recording)
        self.traces = self.recall()
        measure = self.world.measure
        metrics: dict[str, Any] = dict(measure(self.traces))
        shared = self.shared = shared or SharedResults(None, "")
        #: every reference behaviour's traces (controls, then baselines), by name
        self.reference_traces: dict[str, list[dict[str, np.ndarray]]] = {}

        def measured(traces):
            return dict(measure(traces)), traces

        t0 = time.perf_counter()
        for name in controls:

            def compute(name=name):
                return measured(self.recall(self.control_recaller(name), name))

            if name == "nearest":  # shared by the seed's jobs whose thresholds make its recall
                results = nearest_sharing.shared_recall(
                    self.network,
                    shared,
                    lambda: self.control_recaller("nearest"),
                    lambda recaller: measured(self.recall(recaller, "nearest")),
                )
            else:
                results = compute() if name in PER_RUN else shared.get(name, compute)
            self._add_reference(metrics, name, *results)
        self.timings["controls_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        own = self.world.baselines()
        self.baseline_names = list(own) if baselines is None else list(baselines)
        options = CloningConfig() if cloning is None else cloning
        for name in self.baseline_names:
            if name in own:

                def compute_baseline(name=name, controller=own[name]):
                    return measured(self.recall_baseline(name, controller))

                results = shared.get(name, compute_baseline)
            else:  # behaviour cloning: learnt from this recording, as this run perceived it

                def compute_baseline(name=name):
                    return measured(self.recall_cloned(name, recording, options))

                # (once: two jobs of a seed running at once do not both fit it)
                key = cloning_.shared_name(name, options)
                results = shared.get(key, compute_baseline, once=True)
            self._add_reference(metrics, name, *results)
        self.timings["baselines_s"] = time.perf_counter() - t0
        self.driver = "mirror"
        if self.traces and "self_winner" in self.traces[0]:
            metrics.update(run_measures(self.traces, self.reference_traces, self.mirror_views))
        net = self.network
        winners = np.concatenate([t["winner"] for t in self.traces])
        metrics.update(
            nodes=len(net),
            edges=int(len(net.edges)),
            record_steps=int(len(recording.stimuli)),
            gated_steps=int(recording.in_context.sum()),
            learn_steps=learnt,
            recall_steps=int(len(winners)),
            recall_no_node_fraction=float(np.mean(winners < 0)),
        )
        return metrics

    def close(self) -> None:
        """Let go of what the run holds, now: the world's physics (:meth:`World.close`), the
        learnt stimuli, the traces, the last observation. A run and its agents refer to each
        other (``Imitator(..., run, ...)``), a cycle only the cyclic garbage collector frees,
        and that runs seldom: a sweep worker held several finished jobs' learnt stimuli at once
        (16 MB each on fig5_6), and its memory grew by seed. The run is not used after."""
        self.world.close()
        self.learnt = self.learnable = None
        self.traces, self.mirror_views, self.observation = [], [], None
        self.reference_traces = {}

    def end(self, metrics: dict) -> None:
        """Call the plug-ins' ``on_run_end`` with the run's whole record (``metrics``, what
        ``metrics.json`` will hold: :meth:`execute`'s measures and counts, and the identity and
        timings its caller adds); a key a hook adds is kept in ``metrics``."""
        if self.hooks.run_end is not None:
            self.hooks.run_end(run=self, metrics=metrics)
