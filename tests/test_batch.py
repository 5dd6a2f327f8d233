"""The ``mirrorsim`` launcher's batches: each job's config and ``.hydra/`` record are what Hydra's
own compose and ``run_job`` give that job, byte for byte."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from omegaconf import OmegaConf, open_dict

from mirrorsim.application import batch
from mirrorsim.application import execute as app

SWEEP = ["+experiment=fig9", "attention.novelty=0.2,0.3", "seed=0,1,2", "world.recall.steps=40"]
JOBS = [
    ["+experiment=fig9", f"attention.novelty={n}", f"seed={s}", "world.recall.steps=40"]
    for n in (0.2, 0.3)
    for s in (0, 1, 2)
]


@pytest.fixture
def hydra(tmp_path):
    """Hydra set up for the sweep ``SWEEP`` as ``mirrorsim -m`` sets it up: (context, master)."""
    from hydra._internal.callbacks import Callbacks
    from hydra._internal.hydra import Hydra
    from hydra._internal.utils import create_config_search_path
    from hydra.core.global_hydra import GlobalHydra
    from hydra.types import HydraContext, RunMode

    app.registry()
    GlobalHydra.instance().clear()
    h = Hydra.create_main_hydra2("mirrorsim", create_config_search_path(str(app.conf_dir())))
    master = h.compose_config(
        "config",
        [*SWEEP, f"hydra.sweep.dir={tmp_path / 'sweep'}"],
        run_mode=RunMode.MULTIRUN,
        with_log_configuration=False,
    )
    yield HydraContext(config_loader=h.config_loader, callbacks=Callbacks(master)), master
    GlobalHydra.instance().clear()


def _record(folder):
    return {p.name: p.read_bytes() for p in sorted((folder / ".hydra").iterdir())}


def test_each_job_gets_hydras_config_and_record(hydra):
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.utils import run_job

    context, master = hydra
    seen = []

    def task(cfg):
        seen.append(OmegaConf.to_yaml(cfg))
        return len(seen)

    job = batch.JobConfig(context, master, JOBS[0])
    for idx, overrides in enumerate(JOBS):
        assert job.move_to(overrides)
        ours = batch.run_one(job, idx, context, task)
        folder = Path(job.cfg.hydra.runtime.output_dir)
        our_record = _record(folder)
        expected = context.config_loader.load_sweep_config(master, list(overrides))
        with open_dict(expected):
            expected.hydra.job.id, expected.hydra.job.num = f"mirrorsim_{idx}", idx
        HydraConfig.instance().set_config(expected)
        theirs = run_job(
            hydra_context=context,
            config=expected,
            task_function=task,
            job_dir_key="hydra.sweep.dir",
            job_subdir_key="hydra.sweep.subdir",
        )
        assert _record(folder) == our_record
        assert seen[-1] == seen[-2]  # the task saw the same config
        assert OmegaConf.to_yaml(job.cfg) == OmegaConf.to_yaml(expected)
        assert ours.overrides == theirs.overrides == overrides
        assert ours.return_value == len(seen) - 1
    assert len(set(seen)) == len(JOBS)  # each job its own config


def test_a_job_that_changes_a_config_group_is_composed_afresh(hydra):
    context, master = hydra
    job = batch.JobConfig(context, master, JOBS[0])
    assert not job.move_to([*JOBS[0][:-1], "schema=sequence"])  # a group, not a value
    assert not job.move_to([*JOBS[0], "+extra=1"])  # a key more
    assert not job.move_to(["+experiment=fig5_6", *JOBS[0][1:]])  # a different experiment
    assert OmegaConf.to_yaml(job.cfg) == OmegaConf.to_yaml(
        context.config_loader.load_sweep_config(master, JOBS[0])
    )


def test_a_task_cannot_leave_a_change_for_the_next_job(hydra):
    context, master = hydra
    job = batch.JobConfig(context, master, JOBS[0])

    def meddle(cfg):
        cfg.seed = 99

    ret = batch.run_one(job, 0, context, meddle)
    assert ret.status.name == "FAILED"
    assert job.task.seed == 0


def test_batches_are_runs_of_consecutive_jobs_a_few_per_worker():
    jobs = [(i, [f"attention.novelty={i}"]) for i in range(10)]  # no seeds: equal runs
    parts = batch.batches(jobs, workers=2, per_worker=2)
    assert [len(p) for p in parts] == [3, 3, 3, 1]
    assert [j for p in parts for j in p] == jobs
    seeded = [(i, [f"seed={i}"]) for i in range(10)]  # a seed each: shrinking runs
    parts = batch.batches(seeded, workers=2, per_worker=2)
    assert [len(p) for p in parts] == [3, 2, 2, 1, 1, 1]
    assert [j for p in parts for j in p] == seeded
    assert batch.batches([], 2) == []


def test_with_few_seeds_the_batches_that_start_together_are_on_different_seeds():
    # fig9's shape: 15 thresholds x 5 seeds on 2 workers, 4 batches a worker
    grid = [(n, s) for n in range(15) for s in range(5)]
    jobs = batch.by_seed(
        [(i, [f"attention.novelty={n}", f"seed={s}"]) for i, (n, s) in enumerate(grid)]
    )
    parts = batch.batches(jobs, workers=2, per_worker=4)
    seeds = [[batch._seed(j) for j in p] for p in parts]
    assert seeds == [[s] * 8 for s in range(5)] + [[s] * 7 for s in range(5)]
    assert sorted(j for p in parts for j in p) == sorted(jobs)


def test_whole_seed_batches_shrink_to_one_seed_so_the_workers_finish_together():
    # fig5_6's shape: 22 thresholds x 50 seeds on 2 workers
    grid = [(n, s) for n in range(22) for s in range(50)]
    jobs = batch.by_seed(
        [(i, [f"attention.novelty={n}", f"seed={s}"]) for i, (n, s) in enumerate(grid)]
    )
    parts = batch.batches(jobs, workers=2, per_worker=4)
    assert [j for p in parts for j in p] == jobs  # every job once, in the given order
    seeds = [[batch._seed(j) for j in p] for p in parts]
    assert all(len(set(s)) * 22 == len(s) for s in seeds)  # whole seeds only
    owners = [set(s) for s in seeds]
    assert sum(len(o) for o in owners) == 50  # no seed in two batches
    sizes = [len(p) for p in parts]
    assert sizes == sorted(sizes, reverse=True)
    assert sizes[0] >= len(jobs) / 8  # the first batch: an eighth of the sweep
    assert sizes[-4:] == [22] * 4  # the last: a seed each (a short wait for the other worker)
    assert len(parts) < 25  # not a batch a seed: a compose each


def test_a_seeds_jobs_go_together_and_come_back_in_job_order():
    # Hydra's order for novelty x seed: novelty first
    grid = [(n, s) for n in (0.1, 0.2, 0.3) for s in range(4)]
    jobs = [
        (i, ["+experiment=x", f"attention.novelty={n}", f"seed={s}"])
        for i, (n, s) in enumerate(grid)
    ]
    ordered = batch.by_seed(jobs)
    assert [o[-1] for _, o in ordered] == [f"seed={s}" for s in range(4) for _ in range(3)]
    assert [o[1] for _, o in ordered[:3]] == [f"attention.novelty={n}" for n in (0.1, 0.2, 0.3)]
    parts = batch.batches(ordered, workers=2, per_worker=1)
    # the batches start on different seeds, and each seed is in one batch only
    firsts = {p[0][1][-1] for p in parts}
    assert len(firsts) == len(parts) >= 2
    seeds_in = [{o[-1] for _, o in p} for p in parts]
    assert sum(map(len, seeds_in)) == len(set().union(*seeds_in)) == 4
    results = [[f"ret{i}" for i, _ in p] for p in parts]
    assert batch.in_job_order(jobs, parts, results) == [f"ret{i}" for i, _ in jobs]
    # with at least as many seeds as batches, a seed's jobs are in one batch only
    many = batch.by_seed(
        [(i, [f"attention.novelty={n}", f"seed={s}"]) for i, (n, s) in enumerate(
            (n, s) for n in range(3) for s in range(8))]
    )  # fmt: skip
    parts = batch.batches(many, workers=2, per_worker=2)
    assert len(parts) >= 3
    owners = [{o[-1] for _, o in p} for p in parts]
    assert all(not (a & b) for i, a in enumerate(owners) for b in owners[i + 1 :])
    # jobs without a seed keep their order
    plain = [(i, [f"attention.novelty={i}"]) for i in range(5)]
    assert batch.by_seed(plain) == plain


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(0, 30), min_size=1, max_size=300),
    st.integers(1, 8),
    st.integers(1, 6),
)
def test_batches_hold_every_job_once_in_order_and_whole_seeds_when_there_are_enough(
    seeds, workers, per_worker
):
    jobs = batch.by_seed(
        [(i, [f"attention.novelty={i}", f"seed={s}"]) for i, s in enumerate(seeds)]
    )
    parts = batch.batches(jobs, workers, per_worker)
    assert all(parts)
    count = workers * per_worker
    if len(set(seeds)) < count:  # each seed cut into pieces, which go out a round at a time
        assert sorted(j for p in parts for j in p) == sorted(jobs)
        owners = [{batch._seed(j) for j in p} for p in parts]
        assert all(len(o) == 1 for o in owners)  # a piece holds one seed's jobs
        for p in parts:  # consecutive jobs of its seed
            start = jobs.index(p[0])
            assert jobs[start : start + len(p)] == p
        first = [o.pop() for o in owners]
        together = min(len(set(seeds)), workers)
        assert len(set(first[:together])) == together  # those that start together: all seeds
        seen: list[int] = []
        for s in first:  # every seed's first piece before any seed's second
            if s in seen:
                assert set(seen) == set(seeds)
            seen.append(s)
        sizes = {}
        for p in parts:  # a seed's pieces of one length, the last no longer
            sizes.setdefault(batch._seed(p[0]), []).append(len(p))
        assert all(set(v[:-1]) <= {v[0]} and v[-1] <= v[0] for v in sizes.values())
        return
    assert [j for p in parts for j in p] == jobs
    owners = [{batch._seed(j) for j in p} for p in parts]
    assert sum(map(len, owners)) == len(set(seeds))  # no seed in two batches
    left = len(jobs)
    for p in parts[:-1]:  # each at least its share of what was left, and no more seeds than that
        share = -(-left // count)
        assert len(p) >= share
        without_last = len(p) - sum(1 for j in p if batch._seed(j) == batch._seed(p[-1]))
        assert without_last < share
        left -= len(p)


#: (the first job's override, the next job's): whether the next job's config is the first's with
#: a value set (True) or composed afresh (False)
MOVES = [
    ("attention.novelty=0.2", "attention.novelty=0.5", True),
    ("seed=0", "seed=7", True),
    ("figures=true", "figures=false", True),
    ("render=true", "render=false", True),
    ("datasets_dir=a", "datasets_dir=b", True),
    ("world.recall.steps=40", "world.recall.steps=50", True),
    ("attention.novelty=0.2", "attention.novelty=null", False),  # null: merged, Hydra's
    ("controls=[shuffled]", "controls=[nearest]", False),  # a list
    ("schema=single_target", "schema=sequence", False),  # a config group
    ("attention=gwr", "attention=gwr_marsland", False),
    ("hydra.job.chdir=false", "hydra.job.chdir=true", False),  # Hydra's own node
    ("++seed=0", "++seed=3", False),  # not a plain change
]


@pytest.mark.parametrize(("old", "new", "plain"), MOVES)
def test_the_command_and_the_launcher_take_one_rule_for_a_plain_value(hydra, old, new, plain):
    """The command's checks (one config per swept value) and the launcher's batches (one config
    moved from job to job) decide alike which job needs a compose of its own."""
    from hydra.core.global_hydra import GlobalHydra

    from mirrorsim.application import overrides

    context, master = hydra
    first = ["+experiment=fig9", "world.recall.steps=40", old]
    if old.split("=")[0] == "world.recall.steps":
        first = first[:1] + [old]
    job = [*first[:-1], new]
    launcher = batch.JobConfig(context, master, first).move_to(job)
    GlobalHydra.instance().clear()  # the command composes with Hydra's compose API
    cfg = overrides.compose(first)
    groups = set(overrides.compose(first, hydra=True).hydra.runtime.choices)
    command = overrides.sets_in_place(cfg, new, groups)
    assert launcher == command == plain
