"""The object-interactions world: two humanoids, a table, two glasses, on dm-control / MuJoCo.

Each humanoid and its glass is simulated in a MuJoCo model of its own (:mod:`.body`): the two never
touch, so neither's motion reaches the other's numbers. One world step is, for each body that is
simulated, ``substeps`` physics steps, each with a PID update of its 11 joints, then the boundary
conditions of its hand (:mod:`.interaction`). The inner loop calls ``mujoco.mj_step2`` /
``mujoco.mj_step1`` on each body's ``model`` / ``data`` (plain MuJoCo structures) with array views
made once (no named indexing), so after ``step()`` every position (wrists, mouths, glasses) is
current.

Phases: in ``record`` the demonstrator performs its script and the imitator only watches, holding
its start posture (``innate_behaviour`` is None), both bodies simulated step by step; in ``recall``
the demonstrator performs again (``has_demonstrator_in_recall``) and the imitator acts through
``act_learner``. The demonstrator's performance of a recall episode is the same for every recall
of the seed (its script is drawn from the episode's generator, and nothing the imitator does
reaches it), so it is simulated once, in its own model, and replayed (:mod:`.performance`): what
the imitator sees of it, its part of the trace and its poses; a recall simulates only the
imitator. With ``recall.mode=solo`` (beyond the paper) the imitator perceives, in recall, only
itself: its own joints and glass in the frame and encoding it sees the demonstrator in
(``self_stimulus``). The demonstrator still performs the episode's script, unseen, as the yardstick
of the measures (the wrist distance, the demonstrator's score).

The world's state is public records it owns (:mod:`.step`: ``step_state``, ``step_params``; each
body's PID's ``pid.state``, the hands' ``hand_records``, the views' ``view_records``), and the
step's arithmetic is written once, compiled, in the modules that own it (the PID, the boundary
conditions, the view's entries, the command, the hold and the trace): this class calls them step
by step, the compiled recall loop (``fused.py``) for a whole recall episode at once, on the same
records. Both bodies are drawn in one scene (:func:`.model.scene`, for drawing and kinematics
only: :meth:`HumanoidWorld.render_state`, :meth:`HumanoidWorld.scene`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

os.environ.setdefault("MUJOCO_GL", "disable")


from mirrorsim.world import Controller, Observation, Phase, SweepFigure, World  # noqa: E402

from . import demonstrator, model, perception, performance, score, step  # noqa: E402
from . import render as drawing  # noqa: E402
from .body import Body  # noqa: E402
from .config import HumanoidConfig, as_config  # noqa: E402
from .interaction import HAND  # noqa: E402
from .pid import PostureCommand  # noqa: E402

NJ = model.NJ
TRACE_POSITIONS = ("wrist", "glass", "mouth")
#: the methods the compiled recall loop stands in for: a subclass overriding any keeps the
#: Python loop
COMPILED_METHODS = (
    "step", "observe", "before_step", "after_step", "trace", "act_learner", "act_demonstrator",
    "demonstrator", "_demonstrate", "self_stimulus",
)  # fmt: skip


class _ImitatorState(Mapping):
    """``Observation.state`` of one step, built only when an inverse model reads it.

    The paper's inverse model reads none of it, so a recall step builds no dict; one that does
    (``humanoid_reach``) reads it in the step it was observed, and gets what an eager build would
    have given. Read after the world has stepped, it would not be that step's state: that raises.
    """

    __slots__ = ("_world", "_t", "_noise", "_state")

    def __init__(self, world: HumanoidWorld, noise: np.ndarray | None) -> None:
        self._world, self._t, self._noise, self._state = world, world.t, noise, None

    def _get(self) -> dict[str, Any]:
        if self._state is None:
            if self._world.t != self._t:
                raise RuntimeError("an observation's state is read in the step it was made")
            self._state = self._world._imitator_state(self._noise)
        return self._state

    def __getitem__(self, key: str) -> Any:
        return self._get()[key]

    def __iter__(self):
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())


class HumanoidWorld(World):
    """Marom et al.'s simulated humanoids interacting with a glass each (paper section 4)."""

    name = "humanoid"
    stimulus_dim = perception.DIM
    stimulus_layout = perception.LAYOUT
    default_inverse_model = "humanoid_pid"
    has_demonstrator_in_recall = True
    headline_measures = ("scaled_score", "wrist_distance")
    #: ``rest``: the demonstrator's start posture, still, its glass on the table
    constant_controls = ("rest",)
    figure_names = {
        "network": "fig3a_network",
        "activation": "fig3b_activation",
        "pair": "fig4_pair",
        "mirror": "fig3c_mirror",
    }
    #: the sweep's pair (Fig 4 a, b): by task success, then by the form of the movement
    pair_ranking = (("scaled_score", True), ("wrist_distance", False))
    sweep_figures = {
        "fig5_distance": SweepFigure(
            "wrist_distance",
            "right-wrist distance, imitator to demonstrator (cm)",
            title="Fig 5: form of the movement against network size",
            scale=100.0,
            from_zero=True,
        ),
        "fig6_score": SweepFigure(
            "scaled_score",
            "score, imitator / demonstrator",
            title="Fig 6: task success against network size",
        ),
        # beyond the paper (mirrorsim.engine.mirror_activation): the own body recognised as the
        # other's
        "mirror_index": SweepFigure(
            "mirror_index",
            "mirror index: own node = demonstrator's node, share of steps",
            title="Mirror activation against network size (beyond the paper)",
            from_zero=True,
        ),
        "mirror_index_lag": SweepFigure(
            "mirror_index_lag",
            "mirror index within the tracking lag, share of steps",
            title="Mirror activation, the imitator's tracking lag allowed (beyond the paper)",
            from_zero=True,
        ),
    }
    render_every = drawing.RENDER_EVERY  # the frames kept for rendering (``render.py``)
    #: The task phases :meth:`node_labels` tells apart, in the order of the task.
    PHASES = (
        "rest",
        "approach",
        "grasp / release",
        "lift to mouth",
        "drink",
        "put down",
        "move away",
    )

    def __init__(self, config: HumanoidConfig | None = None) -> None:
        config = as_config(config, HumanoidConfig)
        super().__init__(config)
        step.compiled()
        self.velocity_scale = (
            perception.velocity_scales(
                config.joint_velocity_scale,
                config.glass_velocity_scale,
                config.glass_angular_velocity_scale,
            )
            if config.velocity_encoding == "tanh"
            else None
        )
        #: both hands' records (:data:`.interaction.HAND`: demonstrator, imitator)
        self.hand_records = np.zeros(2, dtype=HAND)
        #: both views' records (:data:`.perception.VIEW`): the imitator's view of the
        #: demonstrator, its view of itself (its torso frame: the imitator's trace's too)
        self.view_records = np.zeros(2, dtype=perception.VIEW)
        #: the demonstrator and the imitator, each with its glass in a model of its own
        self.bodies = tuple(
            Body(agent, config, self.hand_records[i : i + 1], self.view_records[i : i + 1],
                 self.velocity_scale)
            for i, agent in enumerate(model.AGENTS)
        )  # fmt: skip
        demo, imit = self.bodies
        #: both hands (demonstrator, imitator)
        self.hands = (demo.hand, imit.hand)
        #: what the imitator sees of the demonstrator (live: in record)
        self.view = demo.view
        #: the imitator's view of its own body and glass: the same frame and encoding
        self.self_view = imit.view
        #: the state between steps (a record of :data:`.step.STEP_STATE`; the same array for
        #: the world's life, reset in place by each episode)
        self.step_state = step.initial_state()
        self._t_field, self._desired = self.step_state["t"], self.step_state["desired"][0]  # views
        #: the step's settings (a record of :data:`.step.STEP_PARAMS`; ``perceive_self`` is set
        #: for each episode)
        self.step_params = np.zeros(1, dtype=step.STEP_PARAMS)
        self.step_params["substeps"] = config.substeps
        self.step_params["hold_current"] = config.hold_posture == "current"
        #: the demonstrator's performance this recall episode replays (None: it is simulated
        #: step by step, in record)
        self.performance: performance.Performance | None = None
        self._shared: Path | None = None  # where performances are kept (share_results)
        self._kinematics = None  # for node_labels, built when first needed
        self._scene = None  # the whole scene's data, for drawing (scene())
        self._proprio_sd = np.repeat([config.proprio_noise, config.proprio_vel_noise], NJ)
        self._noisy = bool(self._proprio_sd.any())
        self._imit_joints = (imit.data.qpos[:NJ], imit.data.qvel[:NJ])
        self._spot_imit = imit.hand.spot - imit.base
        self._solo = config.recall.mode == "solo"
        self._steps = {
            "record": config.learn.steps,
            "learn": config.learn.steps,
            "recall": config.recall.steps,
        }
        # a valid start state (and the plan, the generator, the flags) before any episode
        self.initialize_episode("record", 0, np.random.default_rng(config.record_seed))
        self._rest = self.view().copy()  # what the imitator sees of the demonstrator at rest

    # -- lifecycle -----------------------------------------------------------------------------
    def initialize_episode(self, phase: Phase, episode: int, rng: np.random.Generator) -> None:
        for body in self.bodies:
            body.reset()
        cfg = self.config
        steps = self._steps.get(phase, cfg.recall.steps)
        self.plan = demonstrator.plan(steps, rng, cfg.posture_noise, cfg.timing_noise)
        self._rng = rng
        self.step_params["perceive_self"] = self._solo and phase == "recall"
        # the proprioception noise of every observe() this episode, drawn at once: the same
        # numbers as one draw a step (a generator's normals do not depend on how they are
        # batched), and nothing else draws from ``rng`` after the plan
        self._noise_rows = max(steps, 1)
        self._noise = np.empty((0, 2 * NJ))
        self._draw = 0
        self.step_state[:] = step.initial_state()
        self.performance = self._performance(steps) if phase == "recall" else None

    def _performance(self, steps: int) -> performance.Performance:
        """The demonstrator's performance of this episode's plan: kept, or simulated now in its
        own model (which is then put back in its start state)."""
        key = performance.key(self.config, self.plan, steps, type(self))

        def simulate() -> performance.Performance:
            demo = self.bodies[0]
            done = performance.perform(self, demo, self.plan, steps)
            demo.reset()
            return done

        return performance.cached(key, self._shared, simulate)

    def share_results(self, folder: Path | None) -> None:
        """Keep the demonstrator's performances in ``folder`` (the per-seed shared results'),
        for every run of the seed; None: in this process only."""
        self._shared = None if folder is None else Path(folder)

    @property
    def t(self) -> int:
        """The steps taken this episode."""
        return int(self._t_field[0])

    def step(self) -> None:
        substeps, desired = int(self.step_params["substeps"][0]), self._desired
        demo, imit = self.bodies
        if self.performance is None:
            demo.advance(substeps, bool(desired[0]))
        elif self.t >= self.performance.steps:
            raise RuntimeError(
                f"the recall episode is {self.performance.steps} steps long; it has ended"
            )
        imit.advance(substeps, bool(desired[1]))
        self._t_field[0] += 1

    # -- agents --------------------------------------------------------------------------------
    def observe(self) -> Observation:
        noise = self.draw_observation_noise(1)
        if self.step_params["perceive_self"][0]:
            stimulus = self.self_view()
        elif self.performance is not None:  # replayed
            stimulus = self.performance.views[self.t].copy()
        else:
            stimulus = self.view()
        return Observation(stimulus, True, _ImitatorState(self, noise))

    def draw_observation_noise(self, steps: int) -> np.ndarray | None:
        """The proprioception noise of ``steps`` observations (``observe()`` draws its own, the
        compiled recall loop an episode's at once): the last one's row, or None (no noise, or
        no observation). Drawn from the episode's batches, each a whole episode's worth."""
        if not self._noisy or steps < 1:
            return None
        left = len(self._noise) - self._draw
        if steps <= left:
            self._draw += steps
        else:  # another batch (or more), the same stream
            need = steps - left
            batches = -(-need // self._noise_rows)
            for _ in range(batches):
                self._noise = self._rng.standard_normal((self._noise_rows, 2 * NJ))
            self._draw = need - (batches - 1) * self._noise_rows
        return self._noise[self._draw - 1]

    def observation_of(self, stimulus: np.ndarray, noise: np.ndarray | None, t: int) -> Observation:
        """The observation of step ``t`` of this episode (``stimulus`` as seen, ``noise`` on the
        joints): what ``observe()`` returned then; its state reads only in that step."""
        state = _ImitatorState(self, noise)
        state._t = t
        return Observation(stimulus, True, state)

    def _imitator_state(self, noise: np.ndarray | None) -> dict[str, Any]:
        """The imitator's own state now (``Observation.state``), ``noise`` on its joints."""
        proprio = np.concatenate(self._imit_joints)
        if noise is not None:
            proprio += self._proprio_sd * noise
        row = self._trace_row()
        return {
            "qpos": proprio[:NJ],
            "qvel": proprio[NJ:],
            "wrist": row["wrist"][1],
            "glass": row["glass"][1],
            "mouth": row["mouth"][1],
            "spot": self._spot_imit.copy(),
            "attached": bool(row["attached"][1]),
            "step": self.t,
        }

    def compiled_recall_episode(self, run, learner, steps, selfrec, keep=None):
        """The paper's model's recall episode in one compiled loop, bit for bit (``fused.py``);
        None where this world's step is not this class's (a subclass overriding one of
        :data:`COMPILED_METHODS`)."""
        for name in COMPILED_METHODS:
            if getattr(type(self), name) is not getattr(HumanoidWorld, name):
                return None
        from . import fused  # numba: loaded by the first recall, not by every command

        return fused.recall_episode(self, run, learner, steps, selfrec, keep)

    def self_stimulus(self) -> np.ndarray:
        """The imitator's own joints and glass as the 34-D stimulus it sees of the demonstrator:
        the same entries, frame (its own torso's) and velocity encoding, noise-free (the
        perception adds its noise, as to the demonstrator's view)."""
        return self.self_view()

    def demonstrator(self, phase: Phase) -> Controller | None:
        """The scripted demonstrator's controller; None while its performance is replayed (a
        recall episode: :attr:`performance`), where no controller acts on it."""
        return None if self.performance is not None else self._demonstrate

    def _demonstrate(self, observation: Observation, rng: np.random.Generator) -> PostureCommand:
        """The scripted demonstrator: this step's target and attachment wish from the plan."""
        t = step.script_row(self.t, len(self.plan.desired))
        return PostureCommand(self.plan.targets[t], bool(self.plan.desired[t]))

    def act_demonstrator(self, command: PostureCommand | None) -> None:
        if command is not None:
            pid = self.bodies[0].pid
            step.act(self.step_state, pid.state, 0, _posture(command), bool(command.grasp))

    def act_learner(self, command: PostureCommand | None) -> None:
        """Set the imitator's PID target and attachment wish; ``None`` holds its posture."""
        imit = self.bodies[1]
        if command is None:
            step.hold(self.step_state, self.step_params, imit.pid.state, imit.data.qpos)
            return
        step.act(self.step_state, imit.pid.state, 1, _posture(command), bool(command.grasp))

    def constant_target(self, name: str) -> np.ndarray:
        if name == "rest":
            return self._rest.copy()
        return super().constant_target(name)

    # -- evaluation ----------------------------------------------------------------------------
    def _trace_row(self):
        """This step's trace record (:data:`.step.TRACE`, :func:`.step.trace_row`): each
        body's part from its own model (the demonstrator's left unset while it is replayed)."""
        rows = np.empty(1, dtype=step.TRACE)
        records = (self.step_state, self.hand_records, self.view_records)
        for h, body in enumerate(self.bodies):
            if h == 1 or self.performance is None:
                step.trace_row(rows, 0, h, *records, *body.arrays)
        return rows[0]

    def trace(self) -> dict[str, float | np.ndarray]:
        r = self._trace_row()
        wrist, glass, mouth, goals = r["wrist"], r["glass"], r["mouth"], r["goals"].astype(bool)
        demo_attached, imit_attached = map(bool, r["attached"])
        demo_desired, imit_desired = map(bool, r["desired"])
        if self.performance is not None:  # the demonstrator's part replayed
            played, t = self.performance.trace, self.t
            wrist, glass, mouth, goals = wrist.copy(), glass.copy(), mouth.copy(), goals.copy()
            wrist[0], glass[0], mouth[0] = (played[f"demo_{k}"][t] for k in TRACE_POSITIONS)
            goals[0] = played["demo_goals"][t]
            demo_attached = bool(played["demo_attached"][t])
            demo_desired = bool(played["demo_desired"][t])
        return {
            "demo_wrist": wrist[0],
            "imit_wrist": wrist[1],
            "demo_glass": glass[0],
            "imit_glass": glass[1],
            "demo_mouth": mouth[0],
            "imit_mouth": mouth[1],
            "demo_attached": demo_attached,
            "imit_attached": imit_attached,
            "demo_desired": demo_desired,
            "imit_desired": imit_desired,
            "demo_goals": goals[0],
            "imit_goals": goals[1],
        }

    def measure(self, traces: list[dict[str, np.ndarray]]) -> dict[str, float]:
        return score.measure(traces, self.config.distance_window, self.config.bonus)

    def figures(self, out_dir: Path, network: Any, traces, metrics) -> list[Path]:
        from .figures import wrist_trajectories

        if not traces:
            return []
        spot = np.array(model.GLASS_SPOT)
        window = self.config.distance_window
        return [
            wrist_trajectories(Path(out_dir), traces[0], spot, self.config.radius, window=window)
        ]

    @classmethod
    def pair_figure(cls, path: Path, runs) -> Path | None:
        from .figures import wrist_pair

        runs = [r for r in runs if r.traces]
        if not runs:
            return None
        config = runs[0].config
        window = config.distance_window
        panels = [(r.role, r.metrics, r.traces[0]) for r in runs]
        return wrist_pair(path, panels, np.array(model.GLASS_SPOT), config.radius, window=window)

    # -- what the Gymnasium environment (mirrorsim.envs.humanoid) takes of the world ------------
    #: the command ``act_learner`` takes: a posture's joint targets and a grasp wish
    posture_command = PostureCommand
    #: the table top's height, m (where the env's camera aims)
    table_height = model.BASE_HEIGHT

    @property
    def joint_range(self) -> tuple[np.ndarray, np.ndarray]:
        """The imitator's joint ranges ``(lo, hi)``, rad, in ``model.JOINTS`` order."""
        kin = self._kinematics_of_model()
        return kin.lo.copy(), kin.hi.copy()

    @property
    def scene_model(self) -> mujoco.MjModel:
        """The whole scene, both humanoids and glasses (:func:`.model.scene`): for kinematics
        and drawing only (each body is simulated in its own model)."""
        return model.scene(self.config.timestep)

    def goal_points(self, goals: np.ndarray) -> float:
        """An episode's points for its goal flags so far (picked up, drunk, put down), with the
        world's bonus for all three, as the scaled score counts them."""
        return score.episode_score(goals, float(self.config.bonus))

    def _kinematics_of_model(self):
        from .kinematics import Kinematics

        if self._kinematics is None:
            self._kinematics = Kinematics(self.scene_model)
        return self._kinematics

    def node_labels(self, vectors: np.ndarray) -> list[str]:
        """The task phase each node vector (world units, the stimulus layout) stands for.

        From the posture's right wrist and mouth (forward kinematics) and the glass in the vector:

        * glass lifted (centre more than a boundary radius above its resting height): ``drink``
          when it is within two boundary radii of the mouth, else ``lift to mouth`` when it
          moves towards the mouth, ``put down`` when it moves away from it;
        * glass on the table: ``grasp / release`` with the wrist within a radius of it, else by the
          wrist's motion (the posture's joint velocities): ``approach`` towards the glass,
          ``move away`` from it, ``rest`` when still (slower than 1 cm/s).
        """
        kin = self._kinematics_of_model()
        vectors = perception.decode_velocities(np.atleast_2d(vectors), self.velocity_scale)
        radius = self.config.radius
        labels = []
        for v in vectors:
            q = np.clip(v[perception.JOINT_ANGLES], kin.lo, kin.hi)
            glass = v[perception.GLASS_POSITION]
            wrist = kin.wrist(q).copy()
            if glass[2] > model.GLASS_HALF_HEIGHT + radius:
                to_mouth = kin.mouth(q) - glass
                if np.linalg.norm(to_mouth) <= 2 * radius:
                    labels.append("drink")
                elif v[perception.GLASS_VELOCITY] @ to_mouth >= 0:
                    labels.append("lift to mouth")
                else:
                    labels.append("put down")
                continue
            towards = glass - wrist
            distance = np.linalg.norm(towards)
            if distance <= radius:
                labels.append("grasp / release")
                continue
            speed = kin.wrist_velocity(q, v[perception.JOINT_VELOCITIES]) @ towards / distance
            labels.append("approach" if speed > 0.01 else "move away" if speed < -0.01 else "rest")
        return labels

    # -- rendering (``render.py``) ---------------------------------------------------------------
    def render_state(self) -> dict[str, Any]:
        segments = self.plan.segment
        segment = segments[min(max(self.t - 1, 0), len(segments) - 1)]  # the step just done
        # both bodies and both glasses; the demonstrator's script segment (its task phase); whether
        # the imitator perceives only itself (solo recall: the demonstrator performs unseen)
        solo = bool(self.step_params["perceive_self"][0])
        return {"qpos": self.scene_qpos(), "segment": int(segment), "solo": solo}

    def scene_qpos(self) -> np.ndarray:
        """Both bodies' poses now in the whole scene's ``qpos`` layout (:mod:`.model`): the
        demonstrator's as replayed (a recall) or simulated, the imitator's."""
        played = self.performance
        demo = self.bodies[0].data.qpos if played is None else played.qpos[self.t]
        imit = self.bodies[1].data.qpos
        return np.concatenate([demo[:NJ], imit[:NJ], demo[NJ:], imit[NJ:]])

    def scene(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The whole scene (:attr:`scene_model`) with both bodies where they are now, positions
        computed: what a renderer draws (``mujoco.Renderer.update_scene(data)``)."""
        if self._scene is None:
            self._scene = mujoco.MjData(self.scene_model)
        d = self._scene
        d.qpos[:] = self.scene_qpos()
        mujoco.mj_kinematics(self.scene_model, d)
        return self.scene_model, d

    def render_unavailable(self) -> str | None:
        return drawing.gl_problem()

    def demonstration_complete(self) -> bool:
        return bool(self.hands[0].goals().all())  # picked up, drunk, put down

    def render(self, out_dir: Path, rendering) -> list[Path]:
        dt = self.config.timestep * self.config.substeps
        return drawing.render(out_dir, self.config.timestep, rendering, dt)

    def close(self) -> None:
        # the bodies' MuJoCo memory goes now, not when a reference cycle holding the world is
        # collected (Body.close); the world's own views of it go with it
        for body in self.bodies:
            body.close()
        self.hands, self.view, self.self_view, self._imit_joints = (), None, None, None
        self._scene = self.performance = None


def _posture(command: PostureCommand) -> np.ndarray:
    """A command's 11 joint targets as the step functions take them (float, contiguous)."""
    p = command.posture
    if type(p) is np.ndarray and p.shape == (NJ,) and p.dtype == np.float64:
        return p
    return np.ascontiguousarray(np.broadcast_to(np.asarray(p, dtype=float), (NJ,)))
