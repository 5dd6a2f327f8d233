"""Pictures of the B21 world with matplotlib: the paper's Fig 7 and the recall video.

``fig7_arena.png`` is the paper's Fig 7, the wall-following environment from above at a moment of
the recording: the walls, the robot with its 20 sonar rays drawn to the range each reads (its
number written at the ray's end; a ray that hears no echo is dashed), the human and the camera's
field of view (its angle and range, up to the walls), with the paths of both so far. ``recall.mp4``
is the mirror system's recall from above: the robot's path so far, its sonar, the winning node and
the perceptual state it stands for (or "wandering" when no node wins: the rule inverse model then
wanders), what moves the robot this step (the command, or the world's interrupt or obstacle
avoidance), and the interrupts and avoidance triggers so far, marked where they happened.

The video's frames are drawn by blitting: the arena is drawn once, the path and its marks are
added to it frame by frame, and every frame draws only the robot and its sonar on top, so a frame
costs a few milliseconds.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from mirrorsim.outputs.frames import Frame, Rendering

#: Steps between kept frames: the record's (Fig 7 picks one), the recall's (each a video frame:
#: 50 steps = 12 s of the robot's time; at 20 frames a second the video is a 240 x time-lapse,
#: the path since the last frame drawn bold so the motion reads). 50, not 40: after the speed
#: work a frame every 40 steps made the drawing cost 1.08 x the run (bench_render.py).
RENDER_EVERY = {"record": 5, "recall": 50}
VIDEO_FPS = 20
#: The recording's moment Fig 7 shows: the first kept step from here on with the human in sight,
#: and how much of the recording it steps again to find it (with the paths of the last
#: :data:`FIG7_TRAIL` steps drawn).
FIG7_FROM_STEP = 300
RECORD_STEPS = 600
FIG7_TRAIL = 200
_COMMANDS = {-1: "stand still", 0: "forward", 1: "turn left", 2: "turn right"}
ROBOT, HUMAN, FOV = "tab:blue", "tab:orange", "gold"


def render(out_dir: Path, rendering: Rendering, config) -> list[Path]:
    """Fig 7 (from the demonstration's frames) and the recall video into ``out_dir``."""
    out_dir = Path(out_dir)
    paths = []
    if rendering.demonstration:
        paths.append(arena_figure(out_dir / "fig7_arena.png", rendering.demonstration, config))
    if rendering.recall:
        paths.append(recall_video(out_dir / "recall.mp4", rendering, config))
    return paths


def _rays(pose, ranges, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Each sonar's ray as a segment from the robot's rim to its reading, and the bearings."""
    x, y, heading = pose
    count = len(ranges)
    angles = heading + 2 * np.pi * np.arange(count) / count
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    start = np.array([x, y]) + radius * unit
    end = start + np.asarray(ranges, float)[:, None] * unit
    return np.stack([start, end], axis=1), angles


def _walls(ax, size: float) -> None:
    ax.plot([0, size, size, 0, 0], [0, 0, size, size, 0], color="black", lw=3, zorder=1)
    ax.set_xlim(-0.15, size + 0.15)
    ax.set_ylim(-0.15, size + 0.15)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def _body(ax, pose, radius: float, colour: str, label: str, zorder: int = 4):
    from matplotlib.patches import Circle

    x, y, heading = pose
    disc = Circle(
        (x, y), radius, facecolor=colour, edgecolor="black", lw=1, label=label, zorder=zorder
    )
    ax.add_patch(disc)
    (nose,) = ax.plot(
        [x, x + radius * math.cos(heading)],
        [y, y + radius * math.sin(heading)],
        color="black",
        lw=1.5,
        zorder=zorder + 1,
    )
    return disc, nose


def arena_figure(path: Path, frames: list[Frame], config) -> Path:
    """The paper's Fig 7 at one moment of the recording; returns ``path``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure
    from matplotlib.patches import Wedge

    chosen = next(
        (f for f in frames if f.step >= FIG7_FROM_STEP and f.state["in_sight"]), frames[-1]
    )
    state = chosen.state
    size, radius = config.arena_size, config.robot_radius
    fig = Figure(figsize=(6.6, 6.9))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    _walls(ax, size)
    upto = [f for f in frames if chosen.step - FIG7_TRAIL <= f.step <= chosen.step]
    robot_path = np.array([f.state["pose"][:2] for f in upto])
    human_path = np.array([f.state["human"][:2] for f in upto if f.state["human"] is not None])
    ax.plot(
        *robot_path.T, color=ROBOT, lw=0.8, ls=":", label=f"robot's path, last {FIG7_TRAIL} steps"
    )
    if len(human_path):
        ax.plot(
            *human_path.T,
            color=HUMAN,
            lw=0.8,
            ls=":",
            label=f"human's path, last {FIG7_TRAIL} steps",
        )
    x, y, heading = state["pose"]
    half = config.camera_fov_deg / 2
    # the camera's view, clipped by the walls (the arena's square)
    wedge = Wedge(
        (x, y),
        config.camera_range,
        math.degrees(heading) - half,
        math.degrees(heading) + half,
        facecolor=FOV,
        alpha=0.25,
        edgecolor="none",
        label=f"camera's field of view ({config.camera_fov_deg:g} degrees)",
    )
    ax.add_patch(wedge)
    clip = ax.plot([0, size, size, 0, 0], [0, 0, size, size, 0], lw=0)[0]
    from matplotlib.patches import Rectangle

    box = Rectangle((0, 0), size, size, transform=ax.transData, visible=False)
    ax.add_patch(box)
    wedge.set_clip_path(box)
    clip.remove()
    ranges = np.asarray(state["ranges"], float)
    segments, angles = _rays(state["pose"], ranges, radius)
    # a reading within the sonar's noise of its cap heard nothing
    echo = ranges < config.sonar_max_range - 3 * config.sonar_noise - 1e-9
    ax.add_collection(
        LineCollection(
            segments[echo],
            colors="tab:red",
            lw=1.0,
            zorder=3,
            label="sonar ray (to the wall it hears)",
        )
    )
    ax.add_collection(
        LineCollection(
            segments[~echo],
            colors="tab:red",
            lw=0.7,
            alpha=0.5,
            linestyles="dashed",
            zorder=3,
            label=f"no echo within {config.sonar_max_range:g} m",
        )
    )
    for i, (seg, angle) in enumerate(zip(segments, angles, strict=True)):
        # the number short of the wall it hears, on the ray and off the wall's line (beyond
        # the tip of a ray that hears none), on a white ground so crossing rays don't hide it
        inward = -min(0.25, 0.4 * ranges[i]) if echo[i] else 0.14
        tip = seg[1] + inward * np.array([math.cos(angle), math.sin(angle)])
        ax.annotate(
            f"{ranges[i]:.2f}",
            tip,
            fontsize=6,
            ha="center",
            va="center",
            color="darkred",
            zorder=6,
            annotation_clip=True,
            bbox={"boxstyle": "round,pad=0.12", "fc": "white", "ec": "none", "alpha": 0.85},
        )
    _body(ax, state["pose"], radius, ROBOT, "B21 robot (its heading: black line)")
    if state["human"] is not None:
        _body(ax, state["human"], config.human_radius, HUMAN, "human (the demonstrator)")
    sight = "in sight" if state["in_sight"] else "out of sight"
    ax.set_title(
        f"Fig 7: the arena from above, recording step {chosen.step} (human {sight})\n"
        f"the B21's {len(ranges)} sonar ranges (m, from its rim) at the rays' ends",
        fontsize=10,
    )
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=7.5, frameon=False)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.png")
    fig.savefig(tmp, format="png", dpi=110)
    os.replace(tmp, path)
    return path


def recall_video(path: Path, rendering: Rendering, config) -> Path:
    """The mirror system's recall from above as ``path`` (H.264); returns ``path``."""
    from mirrorsim.outputs.video import write_mp4

    return write_mp4(path, _VideoFrames(rendering, config), VIDEO_FPS)


class _VideoFrames:
    """Iterates over the recall's video frames (RGB arrays), drawn by blitting."""

    def __init__(self, rendering: Rendering, config) -> None:
        self.rendering = rendering
        self.config = config

    def __iter__(self):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure

        from mirrorsim.outputs.video import TextStamp

        r, c = self.rendering, self.config
        labels = r.node_labels or []
        fig = Figure(figsize=(7.2, 4.8), dpi=100)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes((0.08, 0.1, 0.6, 0.84))
        _walls(ax, c.arena_size)
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_size(8)
        ax.yaxis.label.set_size(8)
        (path_line,) = ax.plot([], [], color="#6fa8d6", lw=0.8, animated=True)
        (recent,) = ax.plot([], [], color="#0b3d91", lw=2.0, animated=True)
        (interrupts,) = ax.plot([], [], "D", color="tab:purple", ms=5, animated=True)
        (avoids,) = ax.plot([], [], "x", color="tab:red", ms=6, mew=1.5, animated=True)
        rays = LineCollection([], colors="tab:red", lw=0.8, animated=True)
        ax.add_collection(rays)
        disc, nose = _body(ax, (0, 0, 0), c.robot_radius, ROBOT, "robot")
        disc.set_animated(True)
        nose.set_animated(True)
        stamp = TextStamp((13, 15))
        left = int(0.71 * fig.bbox.width)
        fig.text(
            0.71,
            0.2,
            "path: blue line (bold: since the\nlast frame)\nsonar: red rays\n"
            "interrupt: purple diamond\navoidance trigger: red cross",
            va="top",
            fontsize=8,
            color="0.3",
        )
        fig.suptitle("B21 recall, from above", x=0.38, y=0.99, fontsize=10)
        canvas.draw()
        arena = canvas.copy_from_bbox(fig.bbox)
        episodes = len(r.traces)
        episode, shown = -1, 0
        for frame in r.recall:
            trace = r.traces[frame.episode]
            t = min(frame.step, len(trace["x"]) - 1)
            if frame.episode != episode:  # a new episode starts on the empty arena
                episode, shown, trail = frame.episode, 0, arena
            # the path and the marks so far stay drawn in ``trail``: each frame adds its part
            canvas.restore_region(trail)
            x, y = trace["x"][shown : t + 1], trace["y"][shown : t + 1]
            path_line.set_data(x, y)
            onset = np.asarray(trace["interrupt_onset"][shown : t + 1]) > 0
            interrupts.set_data(x[onset], y[onset])
            triggered = np.asarray(trace["avoidance_onset"][shown : t + 1]) > 0
            avoids.set_data(x[triggered], y[triggered])
            for artist in (path_line, interrupts, avoids):
                fig.draw_artist(artist)
            trail, shown = canvas.copy_from_bbox(fig.bbox), t
            pose = frame.state["pose"]
            rays.set_segments(_rays(pose, frame.state["ranges"], c.robot_radius)[0])
            disc.center = pose[:2]
            nose.set_data(
                [pose[0], pose[0] + c.robot_radius * math.cos(pose[2])],
                [pose[1], pose[1] + c.robot_radius * math.sin(pose[2])],
            )
            winner = frame.winner
            if winner < 0:
                node = "no node wins:\n  wandering"
            else:
                state = labels[winner] if winner < len(labels) else ""
                node = f"winning node {winner}\n  ({state})"
            if trace["interrupt"][t] > 0:
                moving = "interrupt"
            elif trace["avoidance"][t] > 0:
                moving = "obstacle avoidance"
            else:
                moving = _COMMANDS.get(int(trace["command"][t]), "?")
            energy = float(np.sum(trace["energy"][: t + 1]))
            interrupted = int(np.sum(trace["interrupt_onset"][: t + 1] > 0))
            avoided = int(np.sum(trace["avoidance_onset"][: t + 1] > 0))
            recent.set_data(x, y)  # the path since the last frame, on top of the trail
            for artist in (recent, rays, disc, nose):
                fig.draw_artist(artist)
            black, grey = (0, 0, 0), (90, 90, 90)
            lines = [
                (f"recall episode {frame.episode + 1}/{episodes}", 15, black),
                (f"step {frame.step}   t = {frame.step * c.dt / 60:4.1f} min", 13, black),
                ("", 13, black),
                *[(part, 15, (20, 70, 160)) for part in node.split("\n")],
                ("", 13, black),
                (f"moves: {moving}", 13, black),
                ("", 13, black),
                (f"interrupts: {interrupted}", 13, (120, 40, 160)),
                (f"avoidance triggers: {avoided}", 13, (200, 30, 30)),
                (f"energy so far: {energy:.0f}", 13, grey),
            ]
            placed = [
                ((left, 30 + 19 * k), text, size, colour)
                for k, (text, size, colour) in enumerate(lines)
            ]
            yield stamp.stamp(np.array(np.asarray(canvas.buffer_rgba())[:, :, :3]), placed)
