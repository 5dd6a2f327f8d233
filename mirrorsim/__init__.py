"""mirrorsim: a mirror system that grows perception-action structures by watching a demonstrator.

An implementation of Marom, Maistros & Hayes (2002), "Towards a Mirror System for the Development of
Socially-Mediated Skills". See the README for the command line; from Python::

    import mirrorsim
    result = mirrorsim.run(["+world=b21", "attention.novelty=0.3"])
    result.metrics["energy"], result.run_dir
"""

from mirrorsim.hookspecs import hookimpl

__version__ = "0.1.0"
__all__ = ["hookimpl", "run", "__version__"]


def run(overrides=None, *, run_dir=None):
    """Run learning then recall for the config ``overrides`` select (:func:`mirrorsim.app.run`)."""
    from mirrorsim.app import run as _run

    return _run(overrides or [], run_dir=run_dir)
