"""The ``nearest`` control, all of it: every learnt stimulus a node, the nearest one taken.

* :mod:`~mirrorsim.nearest.recaller`: the recaller a recall asks each step (:class:`NearestRecall`);
* :mod:`~mirrorsim.nearest.index`: its exact search, compiled;
* :mod:`~mirrorsim.nearest.step`: its step as the worlds' compiled recall loops take it;
* :mod:`~mirrorsim.nearest.memo`: an earlier recall's search, remembered;
* :mod:`~mirrorsim.nearest.sharing`: the search and the recall shared by a seed's jobs.

:mod:`mirrorsim.controls` holds the other controls and the shared results store;
``mirrorsim._nearest_kernel`` and the nearest part of ``mirrorsim._recall_kernel`` are
re-exports of these, for older imports.
"""
