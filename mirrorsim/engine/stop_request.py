"""A signal's request that the command stop, kept until the command's run takes it.

The ``mirrorsim`` command's handlers for Ctrl-C, SIGTERM and SIGHUP raise
:class:`KeyboardInterrupt` where the command is, and also leave the request here. A raise can be
swallowed: a signal that lands in a ``ctypes`` callback (numba's LLVM object cache calls back
into Python while it compiles) has its exception printed as "ignored" and dropped, and the run
would go on for as long as it lasts. The scheduler asks :func:`check` between steps and
episodes, so a request a callback swallowed still ends the run there.
"""

from __future__ import annotations

import signal

requested: int | None = None  # the signal that asked the command to stop, until it has


def request(signum: int) -> None:
    """Remember that signal ``signum`` asked the command to stop."""
    global requested
    requested = signum


def clear() -> None:
    """Forget the request (the command has ended, or a new one starts in this process)."""
    global requested
    requested = None


def check() -> None:
    """Raise :class:`KeyboardInterrupt` when a signal asked the command to stop."""
    if requested is not None:
        raise KeyboardInterrupt(signal.Signals(requested).name)
