"""Hydra's plug-in for the ``mirrorsim`` launcher (``hydra/launcher=mirrorsim``): a sweep's jobs
in batches, one config compose per batch (:mod:`mirrorsim.application.batch`)."""
