"""Errors a user can act on.

Every failure caused by input (a config value, a world name, a stimulus, a dataset file, a
plug-in) is raised as a :class:`MirrorsimError` whose message is one sentence. The command line
prints that sentence and exits non-zero instead of showing a traceback.
"""


class MirrorsimError(Exception):
    """Base class: the message is one sentence meant for the user."""


class ConfigError(MirrorsimError, ValueError):
    """A config value is missing, of the wrong type or out of range."""


class PluginError(MirrorsimError):
    """A plug-in could not be loaded, or does not keep its hook contract."""


class DatasetError(MirrorsimError):
    """A recorded dataset file is missing, corrupt or does not match the run."""


class StimulusError(MirrorsimError, ValueError):
    """A stimulus has the wrong shape or holds NaN or inf."""
