"""Rendering a run (mirrorsim.outputs.render): frames kept only while rendering, the B21's pictures
and video, re-rendering a finished run folder, and the humanoid's GL fallback and real pictures."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import mirrorsim
from mirrorsim.application import execute as app
from mirrorsim.errors import MirrorsimError
from mirrorsim.outputs.frames import FrameKeeper
from mirrorsim.outputs.render import render_run
from mirrorsim.outputs.video import probe
from tests.conftest import ROOT

B21 = [
    "+world=b21",
    "attention.novelty=0.3",
    "world.learn.steps=600",
    "world.recall.steps=400",
    "world.recall.interrupt_every=200",
    "controls=[shuffled]",
]


def _results(metrics: dict) -> dict:
    # config_hash records the config (render= differs): not a result
    return {
        k: v
        for k, v in metrics.items()
        if not k.endswith("_s") and k not in ("dataset_recorded", "config_hash")
    }


def _png(path):
    from matplotlib.image import imread

    return (imread(path)[:, :, :3] * 255).astype(np.uint8)


def _has_colour(image: np.ndarray, rgb, tol: int = 40, least: int = 50) -> bool:
    near = np.abs(image.astype(int) - np.array(rgb)).max(axis=2) <= tol
    return int(near.sum()) >= least


def test_rendering_changes_no_result_and_draws_the_b21(in_tmp):
    drawn = mirrorsim.run(B21, run_dir=in_tmp / "drawn")
    plain = mirrorsim.run([*B21, "render=false"], run_dir=in_tmp / "plain")
    assert _results(drawn.metrics) == _results(plain.metrics)
    with (
        np.load(drawn.run_dir / "recall_trace.npz") as a,
        np.load(plain.run_dir / "recall_trace.npz") as b,
    ):
        assert a.files == b.files
        assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a.files)
    assert not (plain.run_dir / "recall.mp4").exists()
    assert not (plain.run_dir / "fig7_arena.png").exists()
    assert "render_s" not in plain.metrics and drawn.metrics["render_s"] > 0

    video = probe(drawn.run_dir / "recall.mp4")
    assert (video["codec"], video["pix_fmt"]) == ("h264", "yuv420p")
    assert int(video["width"]) % 2 == 0 and int(video["height"]) % 2 == 0
    from _mirrorsim_plugins.b21.render import RENDER_EVERY

    assert int(video["frames"]) == 400 // RENDER_EVERY["recall"]  # a frame every k recall steps
    head = (drawn.run_dir / "recall.mp4").read_bytes()
    assert head.index(b"moov") < head.index(b"mdat")  # +faststart: playable while loading

    fig7 = _png(drawn.run_dir / "fig7_arena.png")
    assert fig7.std() > 20  # not blank
    # the robot (tab:blue), the human (tab:orange), the sonar rays (tab:red)
    for rgb in ((31, 119, 180), (255, 127, 14), (214, 39, 40)):
        assert _has_colour(fig7, rgb), rgb


def test_frames_are_kept_every_kth_step_of_the_mirror_recall_only():
    reg = app.registry()
    cfg = app.compose(B21)
    run = app.build_run(cfg, reg)
    try:
        run.driver = "shuffled"
        keeper = FrameKeeper({"recall": 20})
        assert keeper.keeper(run, "recall", 0, run.imitator) is None  # a control's recall
        assert keeper.keeper(run, "record", 0, run.imitator) is None  # not asked for
        run.driver = "mirror"
        keep = keeper.keeper(run, "recall", 0, run.imitator)
        run.world.initialize_episode("recall", 0, np.random.default_rng(0))
        for step in range(0, 100, keep.every):
            keep(step)
        assert [f.step for f in keeper.of("recall")] == [0, 20, 40, 60, 80]
        assert set(keeper.frames[0].state) == {"pose", "ranges", "human", "in_sight"}
        assert keeper.frames[0].state["ranges"].shape == (20,)
    finally:
        run.world.close()


def test_render_run_redraws_a_finished_run_identically(in_tmp):
    from mirrorsim.outputs import pages

    res = mirrorsim.run(B21, run_dir=in_tmp / "r")
    before = {n: (res.run_dir / n).read_bytes() for n in ("recall.mp4", "fig7_arena.png")}
    for name in before:
        (res.run_dir / name).unlink()
    pages.run_page(res.run_dir)  # the page of a run without its pictures (a sweep's job)
    assert "recall.mp4" not in (res.run_dir / "index.html").read_text()
    paths = render_run(res.run_dir)
    assert sorted(p.name for p in paths) == ["fig7_arena.png", "recall.mp4"]
    assert {n: (res.run_dir / n).read_bytes() for n in before} == before
    page = (res.run_dir / "index.html").read_text()
    assert 'src="recall.mp4"' in page and "fig7_arena.png" in page


def test_render_run_refuses_a_changed_or_unfinished_run(in_tmp):
    res = mirrorsim.run([*B21, "render=false"], run_dir=in_tmp / "r")
    with np.load(res.run_dir / "recall_trace.npz") as data:
        arrays = dict(data)
    arrays["winner"] = arrays["winner"] + 1  # as if the code had changed since the run
    np.savez(res.run_dir / "recall_trace.npz", **arrays)
    with pytest.raises(MirrorsimError, match="differs from the saved one"):
        render_run(res.run_dir)
    assert not (res.run_dir / "recall.mp4").exists()
    (in_tmp / "empty").mkdir()
    with pytest.raises(MirrorsimError, match="no finished run"):
        render_run(in_tmp / "empty")


@pytest.mark.parametrize("experiment", ["fig9", "fig5_6"])
def test_the_papers_sweeps_render_nothing(experiment):
    app.registry()
    assert app.compose([f"+experiment={experiment}"]).render is False
    assert app.compose(["+world=b21"]).render is True


HUMANOID = [
    "+world=humanoid",
    "attention.novelty=0.5",
    "world.learn.episodes=2",
    "world.learn.steps=1500",
    "world.recall.episodes=1",
    "world.recall.steps=600",
    "controls=[]",
]


def _run_python(code: str, gl: str, cwd) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": gl, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_humanoid_without_gl_says_so_once_and_completes(typed_humanoid_run):
    folder, proc = typed_humanoid_run  # a humanoid run typed with MUJOCO_GL=disable, as CI runs
    assert proc.returncode == 0, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("mirrorsim: warning: humanoid rendering skipped: no OpenGL")
    assert "MUJOCO_GL=egl" in lines[0] and "osmesa" in lines[0]
    (run_dir,) = (folder / "runs" / "humanoid").iterdir()
    names = {p.name for p in run_dir.iterdir()}
    assert {"metrics.json", "fig4_wrist_trajectories.png"} <= names
    assert not names & {"recall.mp4", "fig2_demonstration.png"}
    assert json.loads((run_dir / "metrics.json").read_text())["complete"]


def test_humanoid_renders_both_bodies_and_the_glasses_with_egl(in_tmp):
    """A real EGL rendering (Mesa's software EGL will do): skipped only where EGL is missing."""
    code = f"""
        import json, sys
        import numpy as np
        import mujoco
        from _mirrorsim_plugins.humanoid import render as R
        problem = R.gl_problem()
        if problem:
            print("SKIP", problem)
            sys.exit(0)
        import mirrorsim
        from _mirrorsim_plugins.humanoid import model
        res = mirrorsim.run({HUMANOID!r}, run_dir="r")
        # which bodies the camera sees, by segmentation of the start posture
        scene = R.Scene(0.002, still=True)
        qpos = scene.model.qpos0.copy()
        qpos[: model.NJ] = qpos[model.NJ : 2 * model.NJ] = model.START_POSTURE
        scene.image(qpos)
        scene.renderer.enable_segmentation_rendering()
        seg = scene.renderer.render()[:, :, 0]
        m = scene.model
        seen = {{mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, int(m.geom_bodyid[g]))
                for g in np.unique(seg) if g >= 0}}
        print(json.dumps({{"seen": sorted(seen), "metrics": res.metrics}}))
    """
    proc = _run_python(code, "egl", in_tmp)
    assert proc.returncode == 0, proc.stderr
    if proc.stdout.startswith("SKIP"):
        pytest.skip(proc.stdout.strip())
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    seen = set(out["seen"])
    for body in ("demo/torso", "demo/head", "imit/torso", "imit/head", "demo_glass", "imit_glass"):
        assert body in seen, (body, seen)
    run_dir = in_tmp / "r"
    fig2 = _png(run_dir / "fig2_demonstration.png")
    assert fig2.std() > 20
    # the demonstrator's sand and the imitator's blue-grey, lit: both bodies are drawn
    assert _has_colour(fig2, (150, 128, 105), tol=35, least=500)
    assert _has_colour(fig2, (105, 128, 150), tol=35, least=500)
    video = probe(run_dir / "recall.mp4")
    assert (video["codec"], video["pix_fmt"]) == ("h264", "yuv420p")
    assert int(video["frames"]) == 600 // 75
    assert out["metrics"]["render_s"] > 0


def test_a_failing_drawing_leaves_a_complete_run_and_one_line(in_tmp, monkeypatch, caplog):
    from _mirrorsim_plugins.b21.world import B21World

    def broken(self, out_dir, rendering):
        raise OSError("No space left on device\nmore detail")

    monkeypatch.setattr(B21World, "render", broken)
    res = mirrorsim.run(B21, run_dir=in_tmp / "r")
    assert json.loads((res.run_dir / "metrics.json").read_text())["complete"]
    said = [r for r in caplog.records if "rendering" in r.getMessage()]
    assert [(r.levelname, r.getMessage()) for r in said] == [
        (
            "WARNING",
            "b21 rendering failed (OSError: No space left on device); "
            "the run's results are complete without its pictures",
        )
    ]


def test_the_plan_knows_its_script_segment_at_every_step():
    from _mirrorsim_plugins.humanoid import demonstrator as demo

    plan = demo.plan(3000, np.random.default_rng(3), posture_noise=0.02, timing_noise=0.1)
    segment = plan.segment
    assert segment[0] == 0 and segment[-1] == len(demo.SCRIPT) - 1
    assert (np.diff(segment) >= 0).all()  # the script runs in order
    assert set(segment) == set(range(len(demo.SCRIPT)))
    wants = np.array([want for _, _, want in demo.SCRIPT])
    assert np.array_equal(plan.desired, wants[segment])  # the grasp wish is the segment's own


def test_fig2_picks_the_middle_of_each_script_segment():
    from _mirrorsim_plugins.humanoid.render import _picks

    from mirrorsim.outputs.frames import Frame

    segments = [0] * 3 + [1] * 8 + [2] * 5 + [3]  # the segment of each kept frame
    frames = [Frame("record", 0, 10 * i, -1, {"segment": k}) for i, k in enumerate(segments)]
    picked = _picks(frames, 3)  # the three longest segments, in the episode's order
    assert [f.state["segment"] for f in picked] == [0, 1, 2]
    assert [f.step for f in picked] == [10, 70, 130]  # each one's middle frame
    more = _picks(frames, 6)  # fewer segments than frames: evenly spread ones fill up
    assert len(more) == 6 and {f.state["segment"] for f in more} == {0, 1, 2, 3}
    assert [f.step for f in more] == sorted(f.step for f in more)
