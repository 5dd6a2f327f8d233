"""The experiment presets: each composes as a sweep; the solo ones change only what they say."""

from __future__ import annotations

import pytest

from mirrorsim.application.execute import compose, conf_dir, registry

EXPERIMENTS = sorted(p.stem for p in (conf_dir() / "experiment").glob("*.yaml"))


@pytest.fixture(scope="module", autouse=True)
def _registered():
    registry()  # the plug-ins' configs (world/b21, world/humanoid) go into Hydra's ConfigStore


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_composes_as_a_sweep(name):
    cfg = compose([f"+experiment={name}"], hydra=True)
    params = cfg.hydra.sweeper.params
    assert "attention.novelty" in params and "seed" in params
    assert cfg.render is False and cfg.figures is False


def test_the_solo_experiments_recall_alone_with_sequence_schemas_and_nothing_else_changes():
    paper = {"fig6_solo": "fig5_6", "fig9_solo": "fig9"}
    for solo, base in paper.items():
        a = compose([f"+experiment={base}"])
        b = compose([f"+experiment={solo}"])
        assert a.world.recall.mode == "watch" and a.schema.name == "single_target"
        assert b.world.recall.mode == "solo" and b.schema.name == "sequence"
        assert a.inverse_model == b.inverse_model and a.attention == b.attention
    # the humanoid's solo sweep names its two world options; everything else is the paper's world
    a, b = compose(["+experiment=fig5_6"]).world, compose(["+experiment=fig6_solo"]).world
    changed = {k for k in a if a[k] != b[k]}
    assert changed == {"recall", "velocity_encoding", "grip"}
    assert (b.velocity_encoding, b.grip) == ("tanh", "hand")
