"""A damaged per-seed shared-results file (``<datasets>/controls/``) is computed again and
rewritten, as a corrupt recording is recorded again: truncated, empty, not an ``.npz``, keys
missing, a nearest search that does not fit the learnt stimuli (issue 22, item 7)."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import mirrorsim
from mirrorsim.errors import DatasetError
from tests.conftest import run_command

OVERRIDES = ["+world=circle", "attention.novelty=0.9", "figures=false"]
#: another novelty: another network, the same controls that ignore it
OTHER = ["+world=circle", "attention.novelty=0.8", "figures=false"]

DAMAGE = {
    "truncated": lambda data: data[: len(data) // 2],
    "empty": lambda data: b"",
    "not an npz": lambda data: b"these are not the arrays you are looking for\n" * 20,
}


def _references(metrics: dict, names) -> dict:
    return {k: v for k, v in metrics.items() if any(k.endswith(f"_{n}") for n in names)}


def _reads_whole(path) -> bool:
    """Whether every array of the ``.npz`` at ``path`` reads (its CRCs checked)."""
    try:
        with np.load(path) as z:
            return all(z[k] is not None for k in z.files)
    except (OSError, EOFError, ValueError, zipfile.BadZipFile):
        return False


@pytest.mark.parametrize("damage", DAMAGE)
def test_a_damaged_shared_result_is_computed_again_and_rewritten(circle, in_tmp, damage, caplog):
    first = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "a").metrics
    folder = in_tmp / "runs/datasets/controls"
    files = sorted(folder.iterdir())
    # the snapshot and centre controls, the nearest control's search and its recall
    assert len(files) == 4
    for path in files:
        path.write_bytes(DAMAGE[damage](path.read_bytes()))

    again = mirrorsim.run(OTHER, run_dir=in_tmp / "b").metrics
    assert again["nodes"] != first["nodes"]  # another network: the cache was all it shared
    names = ["snapshot", "centre", "nearest"]  # the circle's learner accepts every step
    assert _references(again, names) == _references(first, names)
    assert len(_references(first, names)) == 3
    said = [r.getMessage() for r in caplog.records if "does not read" in r.getMessage()]
    assert sorted(m.split()[2] for m in said) == sorted(str(p.relative_to(in_tmp)) for p in files)
    # rewritten whole, nothing else left in the folder (no temporary file)
    assert sorted(folder.iterdir()) == files
    assert all(_reads_whole(p) for p in files)


def test_a_shared_result_with_keys_missing_or_a_search_that_does_not_fit_is_made_again(
    circle, in_tmp
):
    first = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "a").metrics
    folder = in_tmp / "runs/datasets/controls"
    (snapshot,) = folder.glob("snapshot-*.npz")
    (centre,) = folder.glob("centre-*.npz")
    (search,) = folder.glob("nearest-search-*.npz")
    (within,) = folder.glob("nearest-within-*.npz")
    with np.load(snapshot) as z:  # the traces without the header
        np.savez(snapshot, **{k: z[k] for k in z.files if k != "header"})
    header = json.dumps({"measures": {"distance": 0.0}, "episodes": 1})
    np.savez(centre, header=np.array(header))  # a header without its episode's trace
    with np.load(within) as z:  # the measures as a list
        arrays = {k: z[k] for k in z.files}
    arrays["header"] = np.array(json.dumps({"measures": [1.0], "episodes": 1}))
    np.savez(within, **arrays)
    with np.load(search) as z:  # rows past the learnt stimuli: read unchecked by compiled code
        memo = {k: z[k] for k in z.files}
    memo["i/0"] = memo["i/0"] + 10**6
    np.savez(search, **memo)

    again = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "b").metrics
    names = ["snapshot", "centre", "nearest"]
    assert _references(again, names) == _references(first, names)
    assert again["distance_centre"] == 1.0  # not the 0.0 of the damaged header
    with np.load(search) as z:  # the search made again fits
        assert z["i/0"].max() < first["gated_steps"]
    with np.load(centre) as z:
        assert json.loads(str(z["header"]))["measures"] == {"distance": 1.0}


def test_a_result_whose_traces_turn_out_corrupt_is_removed_and_the_next_run_makes_it(
    circle, in_tmp
):
    """The traces are read when first looked into: a damaged member (the archive's index whole)
    fails then, in one sentence naming the file, which is removed for the next run."""
    first = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "a").metrics
    (snapshot,) = (in_tmp / "runs/datasets/controls").glob("snapshot-*.npz")
    with zipfile.ZipFile(snapshot) as z:
        member = next(i for i in z.infolist() if i.filename != "header.npy")
    data = bytearray(snapshot.read_bytes())
    start = member.header_offset + 30 + len(member.filename) + len(member.extra)
    for k in range(start + 4, start + 40):
        data[k] ^= 0xFF
    snapshot.write_bytes(bytes(data))

    with pytest.raises(DatasetError) as failed:
        mirrorsim.run(OVERRIDES, run_dir=in_tmp / "b")
    message = str(failed.value)
    assert snapshot.name in message and "corrupt" in message and "\n" not in message
    assert not snapshot.exists()
    again = mirrorsim.run(OVERRIDES, run_dir=in_tmp / "c").metrics
    assert again["distance_snapshot"] == first["distance_snapshot"]
    assert _reads_whole(snapshot)


B21 = [
    "+world=b21",
    "world.learn.steps=400",
    "world.recall.steps=300",
    "world.recall.episodes=1",
    "world.recall.interrupt_every=100",
    "figures=false",
]


@pytest.mark.slow  # ~13 s; the circle world's tests above cover each damage in ~1 s
def test_a_b21_run_after_its_seeds_cache_was_truncated_gives_the_same_controls(tmp_path):
    """Through the command, as the issue met it: every file under the seed's ``controls/``
    truncated (the baselines ``handcrafted`` and ``random``, the constants ``nowall`` and
    ``wallleft``, ``snapshot``, the nearest control's search and recall), then a run of another
    novelty succeeds, with the controls' numbers of the first run."""

    def metrics(name):
        return json.loads((tmp_path / name / "metrics.json").read_text())

    made = run_command(*B21, "hydra.run.dir=first", cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    folder = tmp_path / "runs/datasets/controls"
    files = sorted(folder.iterdir())
    assert {p.name.split("-")[0] for p in files} >= {"handcrafted", "nowall", "snapshot"}
    for path in files:
        path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])

    again = run_command(*B21, "attention.novelty=0.35", "hydra.run.dir=second", cwd=tmp_path)
    assert again.returncode == 0, again.stderr
    assert "Traceback" not in again.stderr and "does not read" in again.stderr, again.stderr
    first, second = metrics("first"), metrics("second")
    shared = [
        n for n in [*first["baselines"], *first["controls"]] if n not in ("shuffled", "nearest")
    ]
    assert set(shared) >= {"handcrafted", "random", "snapshot", "nowall", "wallleft"}
    assert _references(second, shared) == _references(first, shared)
    assert second["nodes"] != first["nodes"]  # another network: the cache was all it shared
    # the nearest control, its search read from a truncated file, as computed from nothing
    alone = run_command(
        *B21,
        "attention.novelty=0.35",
        "hydra.run.dir=alone",
        "datasets_dir=elsewhere",
        cwd=tmp_path,
    )
    assert alone.returncode == 0, alone.stderr
    nearest = _references(metrics("alone"), ["nearest"])
    assert nearest and _references(second, ["nearest"]) == nearest
    # what the second run read is whole again (a nearest recall kept for the first run's
    # thresholds only is made again by the run that reads it)
    assert all(_reads_whole(p) for p in folder.iterdir() if "nearest-within" not in p.name)
    assert any(_reads_whole(p) for p in folder.glob("nearest-within-*"))


def test_the_shared_results_key_changes_with_every_engine_module_the_results_come_from(
    tmp_path, monkeypatch
):
    # a copy of the engine's recall modules (kernels and the nearest control's home included):
    # an edit of any of them, a kernel's or the nearest index's, is another key (issue 21)
    import shutil
    from pathlib import Path

    from mirrorsim import controls
    from mirrorsim.compiled import recall_steps as _recall_kernel

    engine = Path(controls.__file__).parents[1]
    copy = tmp_path / "mirrorsim"
    copy.mkdir()
    for name in controls.ENGINE_FILES:
        source = engine / name
        if source.is_dir():
            ignore = shutil.ignore_patterns("__pycache__")
            shutil.copytree(source, copy / name, ignore=ignore, dirs_exist_ok=True)
        else:
            shutil.copy(source, copy / name)
    monkeypatch.setattr(controls, "__file__", str(copy / "controls" / "__init__.py"))
    covered = {p.relative_to(copy) for p in controls._source_files([])}
    # the nearest control's every module, and every file the compiled loops' kernels inline
    nearest = Path("controls", "nearest")
    assert {nearest / p.name for p in (engine / nearest).glob("*.py")} <= covered
    needed = {Path(f).resolve().relative_to(engine) for f in _recall_kernel.DEPENDS}
    assert needed <= covered, needed - covered
    controls._fingerprint.cache_clear()
    before = controls.controls_hash({"seed": 0})
    edited = ("controls/nearest/index.py", "controls/nearest/step.py", "engine/recognition.py")
    for module in (*edited, "gwr/kernel.py", "kernels.py"):
        path = copy / module
        path.write_text(path.read_text() + "\n# edited\n")
        controls._fingerprint.cache_clear()
        after = controls.controls_hash({"seed": 0})
        assert after != before, module
        before = after
    controls._fingerprint.cache_clear()
