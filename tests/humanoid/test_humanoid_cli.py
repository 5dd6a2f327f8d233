"""The humanoid world from the command line, as a user types it: a short run, end to end."""

from __future__ import annotations

import json

from tests.conftest import HUMANOID_SHORT

SHORT = HUMANOID_SHORT[1:]


def test_a_short_humanoid_run_writes_its_measures_and_figures(typed_humanoid_run):
    folder, proc = typed_humanoid_run  # mirrorsim +world=humanoid <SHORT>, typed
    assert proc.returncode == 0, proc.stderr
    (metrics_file,) = (folder / "runs" / "humanoid").glob("*/metrics.json")
    metrics = json.loads(metrics_file.read_text())
    assert metrics["complete"] is True and metrics["world"] == "humanoid"
    assert metrics["novelty"] == 0.3 and metrics["nodes"] >= 2 and metrics["edges"] >= 1
    assert metrics["record_steps"] == 1200 and metrics["recall_steps"] == 600
    for key in ("wrist_distance", "score", "demonstrator_score", "scaled_score"):
        assert isinstance(metrics[key], float), key
    assert 0 < metrics["wrist_distance"] < 0.5
    assert 0 <= metrics["score"] <= 4 and 0 <= metrics["demonstrator_score"] <= 4
    run_dir = metrics_file.parent
    for name in ("fig3a_network", "fig3b_activation", "fig4_wrist_trajectories"):
        png = run_dir / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    assert (run_dir / "network.npz").is_file() and (run_dir / "recall_trace.npz").is_file()
    assert list((folder / "runs" / "datasets").glob("humanoid-*.npz"))


def test_paper_length_learning_with_a_network_of_30_or_more_nodes(in_tmp):
    """Issue 4: a paper-length learning phase gives a network in the paper's best region (>= 30
    nodes); the paper's model follows the movement (one recall episode, to keep the test short)
    and, since issue 20, does the task as the paper's 30+ node networks do."""
    import mirrorsim

    result = mirrorsim.run(
        ["+world=humanoid", "figures=false", "world.recall.episodes=1", "attention.novelty=0.8"],
        run_dir=in_tmp / "run",
    )
    m = result.metrics
    assert m["record_steps"] == 60000 and m["novelty"] == 0.8
    assert m["inverse_model"] == "humanoid_pid"
    assert 30 <= m["nodes"] <= 80
    assert m["wrist_distance"] < 0.06
    assert m["scaled_score"] > 0.5  # (the full fig5_6: 0.97 at 30+ nodes)


def test_humanoid_reach_is_selected_by_name(in_tmp):
    """``inverse_model=humanoid_reach`` (beyond the paper) runs; the default is the paper's."""
    import mirrorsim

    for overrides, name in (([], "humanoid_pid"), (["inverse_model=humanoid_reach"], None)):
        result = mirrorsim.run(
            ["+world=humanoid", "figures=false", *overrides, *SHORT], run_dir=in_tmp / str(name)
        )
        assert result.metrics["inverse_model"] == (name or "humanoid_reach")
