"""Pictures of the humanoid world with MuJoCo's own renderer: Fig 2 and the recall video.

``fig2_demonstration.png`` is the paper's Fig 2: snapshots of one demonstration episode (reach,
lift the glass to the mouth, drink, put it down), left to right and top to bottom, each labelled
with its step and the task phase the world names for that moment (the phases of Fig 3a's node
colours). ``recall.mp4`` is the mirror system's recall, both humanoids in view (the imitator on
the left, the demonstrator on the right), with the winning node and its phase, the goals each has
reached and the right-wrist distance written over it.

The pictures are drawn from kept joint and glass poses (``qpos``) on a private ``MjData``, so
drawing never touches the world's physics. ``mujoco.Renderer`` needs OpenGL: headless it is EGL
(``MUJOCO_GL=egl``) or OSMesa (``MUJOCO_GL=osmesa``); the world imports MuJoCo with
``MUJOCO_GL=disable`` unless told otherwise, and then :func:`gl_problem` says so.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from mirrorsim.outputs.frames import Frame, Rendering

from . import model
from .demonstrator import SEGMENT_PHASES

#: Off values of ``MUJOCO_GL`` (MuJoCo's own list).
_OFF = ("disable", "disabled", "off", "false", "0")
#: Steps between kept frames: the filmstrip picks among the demonstration's; the video shows
#: every recall one (75 steps = 150 ms of motion: 20 frames a second is 3 x real time).
RENDER_EVERY = {"record": 10, "recall": 75}
VIDEO_FPS = 20
FILMSTRIP = (3, 4)  # rows, columns
VIDEO_SIZE = (560, 350)  # width, height: even, as H.264 in yuv420p needs
STILL_SIZE = (400, 300)
SKY = ((0.93, 0.95, 0.98), (0.62, 0.7, 0.8))  # top and horizon colours of the sky
GOALS = ("A picked up", "B drunk", "C put down")


@functools.cache
def gl_problem() -> str | None:
    """Why ``mujoco.Renderer`` cannot work in this process (one sentence with the fix), or None.

    Cached: MuJoCo picks its OpenGL back end once, when it is imported."""
    backend = os.environ.get("MUJOCO_GL", "").strip().lower()
    fix = "set MUJOCO_GL=egl (or MUJOCO_GL=osmesa) to render fig2_demonstration.png and recall.mp4"
    if backend in _OFF:
        return f"no OpenGL (MUJOCO_GL={backend}, chosen, or the default where no EGL works); {fix}"
    if backend in ("", "glfw") and not os.environ.get("DISPLAY"):
        return f"no display for MuJoCo's window back end (MUJOCO_GL={backend or 'unset'}); {fix}"
    try:
        with warnings.catch_warnings():  # a failing back end warns on the way too: one line
            warnings.simplefilter("ignore")
            renderer = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 8, 8)
            renderer.close()
    except Exception as exc:  # any back end's failure: missing library, no device
        first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        return f"OpenGL did not start (MUJOCO_GL={backend or 'unset'}: {first}); {fix}"
    return None


@functools.cache
def render_model(timestep: float) -> mujoco.MjModel:
    """The world's scene compiled for drawing only: the same bodies, joints and ``qpos`` layout,
    with a sky and an offscreen buffer of the sizes drawn here (the world's own model, and so its
    physics, stays as it is)."""
    root = model.build(timestep)
    root.asset.add(
        "texture",
        name="sky",
        type="skybox",
        builtin="gradient",
        rgb1=SKY[0],
        rgb2=SKY[1],
        width=64,
        height=64,
    )
    # the offscreen buffer is cleared every frame: as small as the largest picture (software GL)
    root.visual.get_children("global").offwidth = max(STILL_SIZE[0], VIDEO_SIZE[0])
    root.visual.get_children("global").offheight = max(STILL_SIZE[1], VIDEO_SIZE[1])
    return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())


class Scene:
    """Draws the two humanoids, the table and the glasses at kept poses.

    A figure's picture (``still``) is anti-aliased, with the model's sky; a video frame is
    neither (each would double its cost in software OpenGL), its sky painted in behind the
    bodies afterwards (:func:`_sky`).

    Args:
        timestep: the world's physics time step (the drawing model is compiled with it).
        still: a figure's picture rather than a video frame.
    """

    def __init__(self, timestep: float, still: bool) -> None:
        width, height = STILL_SIZE if still else VIDEO_SIZE
        self.model = mj_model = render_model(timestep)
        mj_model.vis.quality.offsamples = 4 if still else 0  # read when the context is made
        self.sky = None if still else _sky(width, height)
        self.data = mujoco.MjData(mj_model)
        self.renderer = mujoco.Renderer(mj_model, height, width)
        # shadows and reflections cost ~7x the frame in software OpenGL and show nothing new
        self.flags = {mujoco.mjtRndFlag.mjRND_SHADOW: 0, mujoco.mjtRndFlag.mjRND_REFLECTION: 0}
        if not still:
            self.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = 0
        cam = self.camera = mujoco.MjvCamera()
        # in front of the table, a little to the demonstrator's side and above: both bodies,
        # both glasses and the demonstrator's glass at its mouth in view
        cam.lookat[:] = (0.2, 0.0, model.BASE_HEIGHT + 0.3)
        cam.distance = 1.75
        cam.azimuth = 200.0
        cam.elevation = -12.0

    def image(self, qpos: np.ndarray) -> np.ndarray:
        """The scene with ``qpos`` (the model's full position vector) as an RGB array."""
        d = self.data
        d.qpos[:] = qpos
        mujoco.mj_kinematics(self.model, d)
        r = self.renderer
        r.update_scene(d, self.camera)
        for flag, value in self.flags.items():
            r.scene.flags[flag] = value
        image = r.render()
        if self.sky is not None:
            # nothing is drawn pure black (every surface is lit): that is the empty background
            # (or-ing the channels and copyto: ~4x faster than boolean indexing)
            empty = (image[:, :, 0] | image[:, :, 1] | image[:, :, 2]) == 0
            np.copyto(image, self.sky, where=empty[:, :, None])
        return image

    def close(self) -> None:
        self.renderer.close()


def _sky(width: int, height: int) -> np.ndarray:
    """A vertical gradient from the sky's top colour to its horizon colour, RGB uint8."""
    top, horizon = (np.array(c) * 255 for c in SKY)
    s = np.linspace(0.0, 1.0, height)[:, None]
    column = (top * (1 - s) + horizon * s).astype(np.uint8)
    return np.repeat(column[:, None, :], width, axis=1)


def render(out_dir: Path, timestep: float, rendering: Rendering, dt: float) -> list[Path]:
    """Fig 2 and the recall video into ``out_dir``; ``dt`` is a world step in seconds. Returns
    the paths written."""
    out_dir = Path(out_dir)
    paths = []
    if rendering.demonstration:
        scene = Scene(timestep, still=True)
        try:
            paths.append(filmstrip(out_dir / "fig2_demonstration.png", scene, rendering))
        finally:
            scene.close()
    if rendering.recall:
        scene = Scene(timestep, still=False)
        try:
            paths.append(recall_video(out_dir / "recall.mp4", scene, rendering, dt))
        finally:
            scene.close()
    return paths


def _picks(frames: Sequence[Frame], count: int) -> list[Frame]:
    """``count`` frames that show the task: the middle frame of each segment of the
    demonstrator's script (the longest ones when there are more segments than ``count``; evenly
    spread frames fill up when there are fewer), in the order of the episode."""
    segments: dict[int, list[int]] = {}
    for i, frame in enumerate(frames):
        segments.setdefault(frame.state["segment"], []).append(i)
    middles = sorted(segments.values(), key=len, reverse=True)[:count]
    chosen = {run[len(run) // 2] for run in middles}
    for i in np.rint(np.linspace(0, len(frames) - 1, count)).astype(int):
        if len(chosen) >= count:
            break
        chosen.add(int(i))
    return [frames[i] for i in sorted(chosen)]


def filmstrip(path: Path, scene: Scene, rendering: Rendering) -> Path:
    """The paper's Fig 2 from the demonstration's frames, tiled with Pillow, each labelled with
    its step and its segment of the demonstrator's script; returns ``path``."""
    from PIL import Image

    from mirrorsim.outputs.video import TextStamp

    rows, cols = FILMSTRIP
    frames = _picks(rendering.demonstration, rows * cols)
    phases = [SEGMENT_PHASES[f.state["segment"]] for f in frames]
    (w, h), gap, band, top = STILL_SIZE, 6, 24, 34
    sheet = np.full(
        (top + rows * (band + h) + (rows + 1) * gap, cols * w + (cols + 1) * gap, 3),
        255,
        dtype=np.uint8,
    )
    lines = [
        (
            (gap, 8),
            f"Fig 2: the demonstration (episode {frames[0].episode} of the recording): the "
            "demonstrator (right) reaches, lifts its glass to the mouth, drinks, puts it down; "
            "the imitator (left) watches",
            17,
            (0, 0, 0),
        )
    ]
    for k, (frame, phase) in enumerate(zip(frames, phases, strict=True)):
        row, col = divmod(k, cols)  # left to right, then top to bottom
        x = gap + col * (w + gap)
        y = top + gap + row * (band + h + gap)
        sheet[y + band : y + band + h, x : x + w] = scene.image(frame.state["qpos"])
        lines.append(((x + 2, y + 3), f"({k + 1})  step {frame.step}:  {phase}", 15, (0, 0, 0)))
    sheet = TextStamp((15, 17)).stamp(sheet, lines)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
    Image.fromarray(sheet).save(tmp, format="png")
    os.replace(tmp, path)
    return path


def recall_video(path: Path, scene: Scene, rendering: Rendering, dt: float) -> Path:
    """The recall as ``path`` (H.264), with its overlay; returns ``path``."""
    from mirrorsim.outputs.video import write_mp4

    overlay = _Overlay(rendering, *VIDEO_SIZE, dt)
    frames = (overlay(scene.image(f.state["qpos"]), f) for f in rendering.recall)
    return write_mp4(path, frames, VIDEO_FPS)


class _Overlay:
    """Writes one recall frame's facts over its picture."""

    def __init__(self, rendering: Rendering, width: int, height: int, dt: float) -> None:
        from mirrorsim.outputs.video import TextStamp

        self.traces = rendering.traces
        self.labels = rendering.node_labels or []
        self.episodes = len(rendering.traces)
        self.text = TextStamp((12, 14))
        self.width, self.height, self.dt = width, height, dt

    def _node(self, winner: int) -> str:
        if winner < 0:
            return "no node wins: holds its posture"
        phase = self.labels[winner] if winner < len(self.labels) else ""
        return f"winning node {winner}: {phase}" if phase else f"winning node {winner}"

    @staticmethod
    def _goals(goals: np.ndarray) -> str:
        marks = zip(GOALS, goals, strict=True)
        return "   ".join(f"{name} {'yes' if hit else 'no'}" for name, hit in marks)

    def __call__(self, image: np.ndarray, frame: Frame) -> np.ndarray:
        trace = self.traces[frame.episode]
        t = min(frame.step, len(trace["winner"]) - 1)
        gap = 100 * float(np.linalg.norm(trace["demo_wrist"][t] - trace["imit_wrist"][t]))
        w, h = self.width, self.height
        # darker bands behind the text, so it reads on the sky and on the table alike
        image = image.copy()
        for rows in (slice(0, 44), slice(h - 46, h)):
            image[rows] = (image[rows] * 0.35).astype(np.uint8)
        white, blue, sand = (255, 255, 255), (150, 190, 255), (235, 205, 160)
        solo = bool(frame.state.get("solo", False))
        who = "demonstrator (right, unseen)" if solo else "demonstrator (right)"
        demo = f"{who}: {SEGMENT_PHASES[frame.state['segment']]}"
        right = w - 8 - self.text.line(demo, 14, sand).shape[1]  # right-aligned, on line 1
        lines = [
            ((8, 4), f"recall episode {frame.episode + 1}/{self.episodes}", 14, white),
            ((150, 4), f"step {frame.step}   t = {frame.step * self.dt:.2f} s", 14, white),
            ((right, 4), demo, 14, sand),
            (
                (8, 24),
                f"imitator (left{', sees itself' if solo else ''}): {self._node(frame.winner)}",
                14,
                blue,
            ),
            ((8, h - 42), "imitator:  " + self._goals(trace["imit_goals"][t]), 12, blue),
            ((8, h - 24), "demonstrator:  " + self._goals(trace["demo_goals"][t]), 12, sand),
            ((w - 200, h - 34), f"wrist distance {gap:5.1f} cm", 14, white),
        ]
        return self.text.stamp(image, lines)
