"""Errors a user can act on.

Every failure caused by input (a config value, a world name, a stimulus, a dataset file, a
plug-in) is raised as a :class:`MirrorsimError` whose message is one sentence. The command line
prints that sentence and exits non-zero instead of showing a traceback.
"""

from __future__ import annotations

import functools
import os
import sys
from collections.abc import Callable
from typing import Any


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


#: The exit status of a command whose standard output was closed under it (``... | head -1``):
#: 128 + SIGPIPE, what a shell reports for a program that the signal ended.
CLOSED_PIPE = 141


def quiet_on_closed_pipe(main: Callable[..., Any]) -> Callable[..., Any]:
    """A console entry point that ends quietly, with :data:`CLOSED_PIPE`, where the reader of its
    standard output went away (``mirrorsim-report SWEEP | head -1``): no ``BrokenPipeError``
    traceback, and none at exit either (stdout is flushed here, then pointed at ``/dev/null``).

    Python ignores SIGPIPE, so a write to a closed pipe raises instead of ending the process as
    it ends a C program; this is the recipe of Python's own documentation (``signal``, "Note on
    SIGPIPE")."""

    @functools.wraps(main)
    def entry(*args: Any, **kwargs: Any) -> Any:
        try:
            try:
                return main(*args, **kwargs)
            finally:
                if sys.stdout is not None:
                    sys.stdout.flush()  # what is still buffered fails here, not at exit
        except BrokenPipeError:
            try:
                devnull = os.open(os.devnull, os.O_WRONLY)
                os.dup2(devnull, sys.stdout.fileno())
                os.close(devnull)
            except (AttributeError, OSError, ValueError):  # no real stdout: nothing flushes it
                pass
            return CLOSED_PIPE

    return entry


class RunError(MirrorsimError):
    """A run failed on the system's side (a full disk, no memory); its folder is removed."""
