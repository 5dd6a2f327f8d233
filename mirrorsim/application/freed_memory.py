"""Memory a finished sweep job freed, given back to the system.

A sweep worker runs job after job in one process. glibc's allocator keeps what a job frees for
the next (its heap top, and the free chunks between live ones), so a worker's resident size grows
with the largest moments of its jobs and stays there. ``malloc_trim(0)`` hands the free pages back
after each job (measured on fig5_6's shape, one process: after-job size flat at ~340 MB and peak
451 MB over five seeds, against a peak growing 434 -> 500 MB without it; ~1 ms a call). Elsewhere
(another C library, another system) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import sys


@functools.cache
def _malloc_trim():
    """glibc's ``malloc_trim``, or None where the C library has none."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):
        return None
    trim.argtypes, trim.restype = [ctypes.c_size_t], ctypes.c_int
    return trim


def give_back() -> bool:
    """Return the allocator's free pages to the system; whether it could (glibc only)."""
    trim = _malloc_trim()
    if trim is None:
        return False
    trim(0)
    return True
