"""The ``nearest`` control shared by a sweep's jobs of one seed (their shared results).

Each step's nearest learnt stimulus (row and distance) depends only on the steps before (the
same world, seeds and learnt stimuli for every job of a seed), and the threshold only decides
whether it is taken. So two things are shared:

* the search itself (:data:`MEMO`): a seed's first recall keeps what it perceived and found,
  and a later job takes every step whose perception is the remembered one bit for bit
  (:mod:`mirrorsim.controls.nearest.memo`);
* the whole recall (:data:`WITHIN`): a recall that met its largest accepted squared distance
  ``lo`` and its smallest rejected one ``hi`` is, step for step, the recall of every threshold
  ``lo <= radius_sq < hi``
  (:meth:`~mirrorsim.controls.nearest.recaller.NearestRecall.radius_sq_range`); it is kept under
  that range and a job whose threshold falls in it takes it. Every fig5_6 threshold accepts every
  step of most seeds: one recall per seed instead of one per job.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mirrorsim.controls import covering_name
from mirrorsim.controls.nearest.recaller import NearestRecall
from mirrorsim.errors import ConfigError
from mirrorsim.gwr import novelty_radius_sq

#: The shared file that remembers the ``nearest`` control's search (per seed).
MEMO = "nearest-search"
#: the shared name of nearest recalls, each with the range of thresholds it serves
WITHIN = "nearest-within"


def recaller(learnt, network, perception, shared: Any) -> NearestRecall:
    """The ``nearest`` control of a run that learnt ``learnt`` (as its ``network`` saw them)
    with ``network``'s novelty threshold, given the seed's remembered search where ``shared``
    (its :class:`~mirrorsim.controls.SharedResults`) holds one.

    Raises:
        ConfigError: for a network without a novelty threshold.
    """
    novelty = getattr(network, "novelty", None)
    if novelty is None:
        raise ConfigError("the nearest control needs a network with a novelty threshold")
    return NearestRecall(learnt, float(novelty), perception, shared.arrays(MEMO))


def shared_recall(
    network, shared: Any, make: Callable[[], NearestRecall], run: Callable[[NearestRecall], Any]
) -> Any:
    """The ``nearest`` control's results (``run(make())``: its measures and traces), taken from
    the seed's shared results (``shared``) where a job whose threshold would make the same
    recall kept them; else made, its search remembered for the seed's other jobs and its
    results kept under the range of thresholds they serve."""
    made: list[NearestRecall] = []

    def compute() -> Any:
        recall = make()
        made.append(recall)
        results = run(recall)
        # the search, kept for the seed's other jobs (made once: where the perception follows
        # the learner's own actions, as the B21's does, later jobs miss it after a few steps)
        memo = recall.memo_out()
        if memo:
            shared.save_arrays(MEMO, memo)
        return results

    novelty = getattr(network, "novelty", None)
    if novelty is None or shared.folder is None:
        return compute()
    name = shared.name_covering(WITHIN, novelty_radius_sq(float(novelty)))
    if name is not None:
        return shared.get(name, compute)
    results = compute()
    lo, hi = made[-1].radius_sq_range()
    return shared.get(covering_name(WITHIN, lo, hi), lambda: results)
