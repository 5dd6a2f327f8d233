"""The ``nearest`` control, all of it: every learnt stimulus a node, the nearest one taken.

* :mod:`~mirrorsim.controls.nearest.recaller`: the recaller a recall asks each step
  (:class:`NearestRecall`);
* :mod:`~mirrorsim.controls.nearest.index`: its exact search, compiled;
* :mod:`~mirrorsim.controls.nearest.step`: its step as the worlds' compiled recall loops take it;
* :mod:`~mirrorsim.controls.nearest.memo`: an earlier recall's search, remembered;
* :mod:`~mirrorsim.controls.nearest.sharing`: the search and the recall shared by a seed's jobs.

:mod:`mirrorsim.controls` holds the other controls and the shared results store;
``mirrorsim.controls.nearest.index`` and the nearest part of ``mirrorsim.compiled.recall_steps`` are
re-exports of these, for older imports.
"""
