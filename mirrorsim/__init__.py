"""mirrorsim: a mirror system that grows perception-action structures by watching a demonstrator.

An implementation of Marom, Maistros & Hayes (2002), "Towards a Mirror System for the Development of
Socially-Mediated Skills". See the README for the command line; from Python::

    import mirrorsim
    result = mirrorsim.run(["+world=b21", "attention.novelty=0.3"])
    result.metrics["energy"], result.run_dir

The top of the package is what a plug-in author imports (``hookspecs``, ``components``, ``world``,
``kernels``, ``config``, ``errors``, ``testing``, ``plugins``); the rest is laid out by concern:
``engine/`` (scheduler, agents, mirror system), ``gwr/``, ``controls/``, ``compiled/`` (what the
compiled loops share), ``store/``, ``outputs/``, ``application/`` (commands, sweeps), ``envs/``,
``cloning/`` (the behaviour-cloning baselines).
"""

from mirrorsim import _moved
from mirrorsim.envs.registration import register_on_import
from mirrorsim.hookspecs import hookimpl

__version__ = "0.1.0"
__all__ = ["hookimpl", "policy", "run", "__version__"]

# gymnasium.make("mirrorsim/B21-v0") and ("mirrorsim/Humanoid-v0"): registered now if Gymnasium
# is imported, else when it is (importing Gymnasium here would cost every command ~0.15 s)
register_on_import()
# the modules' old paths (before the package was laid out by concern) still import
_moved.install()


def run(overrides=None, *, run_dir=None):
    """Run learning then recall for the config ``overrides`` select
    (:func:`mirrorsim.application.execute.run`)."""
    from mirrorsim.application.execute import run as _run

    return _run(overrides or [], run_dir=run_dir)


def policy(run_dir, *, action=None):
    """The learned mirror system of the finished run in ``run_dir`` as a Gymnasium policy
    (:class:`mirrorsim.envs.policy.MirrorPolicy`): ``policy(run_dir).act(observation)``."""
    from mirrorsim.envs.policy import MirrorPolicy

    return MirrorPolicy(run_dir, action=action)
