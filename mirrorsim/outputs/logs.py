"""What a run says: one line per message on the console, everything in its ``mirrorsim.log``.

Every message goes through :mod:`logging`. The console shows warnings and errors (on stderr, as
``mirrorsim: warning: ...``) and the INFO records marked for it (``extra=SHOWN``: the run's
summary line, on stdout); a run's ``mirrorsim.log`` gets every INFO record, with the time: the
warnings, the phases with their durations, the summary. A record marked ``extra=FILE_ONLY``
stays off the console: a sweep job's copy of a warning the command has shown once already.

Inside a Hydra job the handlers come from ``conf/hydra/job_logging/mirrorsim.yaml``; outside one
(the command before Hydra starts, :func:`mirrorsim.run`) from :func:`console` and
:func:`run_log`.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

#: ``extra=`` of a record that stays off the console (it still goes into the log file).
FILE_ONLY = {"console": False}
#: ``extra=`` of an INFO record that the console shows too.
SHOWN = {"console": True}
#: The log file's line: when, how grave, what.
FILE_FORMAT = "[%(asctime)s][%(levelname)s] %(message)s"
#: Loggers whose records are mirrorsim's own (the console names them ``mirrorsim:``).
OWN = ("mirrorsim", "_mirrorsim_plugins")


class ConsoleHandler(logging.Handler):
    """One line per record: WARNING and above on stderr, INFO marked :data:`SHOWN` on stdout.

    The stream is looked up at each record (not kept), so redirected or captured streams work.
    """

    def __init__(self, level: int = logging.INFO) -> None:
        super().__init__(level)

    def filter(self, record: logging.LogRecord) -> bool:
        shown = getattr(record, "console", None)
        if shown is None:
            shown = record.levelno >= logging.WARNING
        return bool(shown) and bool(super().filter(record))

    def format(self, record: logging.LogRecord) -> str:
        root = record.name.split(".", 1)[0]
        who = "mirrorsim" if root in OWN or record.name == "root" else record.name
        grave = f"{record.levelname.lower()}: " if record.levelno >= logging.WARNING else ""
        # one line: a message that spans several is joined, and no traceback is appended
        text = " ".join(record.getMessage().split())
        return f"{who}: {grave}{text}"

    def emit(self, record: logging.LogRecord) -> None:
        try:
            stream = sys.stderr if record.levelno >= logging.WARNING else sys.stdout
            # one write per line: lines of parallel jobs sharing a terminal never interleave
            stream.write(self.format(record) + "\n")
            stream.flush()
        except Exception:  # pragma: no cover - logging's own convention
            self.handleError(record)


def file_handler(path: Path) -> logging.FileHandler:
    """A handler appending INFO and above to ``path``, one timed line per record."""
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setLevel(logging.INFO)
    handler.setFormatter(logging.Formatter(FILE_FORMAT))
    return handler


@contextmanager
def _attached(handler: logging.Handler, alone: bool = False) -> Iterator[None]:
    """``handler`` on mirrorsim's loggers while the block runs (``alone``: theirs only, not
    also the root logger's handlers)."""
    loggers = [logging.getLogger(name) for name in OWN]
    saved = [(lg.level, lg.propagate) for lg in loggers]
    for lg in loggers:
        lg.addHandler(handler)
        if lg.level == logging.NOTSET or lg.level > logging.INFO:
            lg.setLevel(logging.INFO)
        if alone:
            lg.propagate = False
    try:
        yield
    finally:
        for lg, (level, propagate) in zip(loggers, saved, strict=True):
            lg.removeHandler(handler)
            lg.setLevel(level)
            lg.propagate = propagate
        handler.close()


@contextmanager
def console() -> Iterator[None]:
    """mirrorsim's records on the console, and only there, while the block runs (the command,
    before Hydra: absl, imported with dm-control, gives the root logger a stderr handler of its
    own, which would say each line a second time)."""
    with _attached(ConsoleHandler(), alone=True):
        yield


@contextmanager
def run_log(path: Path) -> Iterator[None]:
    """mirrorsim's records into the log file ``path`` while the block runs (a run from Python);
    on the console too where nothing else shows them (no handler configured at all)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with _attached(file_handler(path)):
        if logging.getLogger().handlers:
            yield
        else:
            # the file handler now stops logging's last resort, which showed warnings on stderr
            with _attached(ConsoleHandler()):
                yield


# -- a run's phases, as its log tells them ----------------------------------------------------
log = logging.getLogger("mirrorsim.run")


def _count(n: int, thing: str) -> str:
    return f"{n} {thing}" if n == 1 else f"{n} {thing}s"


def record_phase(run: Any, path: Path, recorded: int) -> None:
    """The record phase's line: what was recorded, in how long, and where it is kept."""
    n = run.lengths
    what = f"record: {_count(n.learn_episodes, 'episode')} x {n.learn_steps} steps"
    if recorded:
        took = run.timings.get("record_s", 0.0)
        by = "" if recorded == n.learn_episodes else f" ({recorded} of them here)"
        log.info("%s recorded%s in %.3f s, into %s", what, by, took, path)
    else:
        log.info("%s, recorded before: %s", what, path)


def run_phases(run: Any, metrics: dict, controls: list[str]) -> None:
    """The lines of the phases after record, each with its duration (``run.timings``)."""
    t, n = run.timings, run.lengths
    log.info(
        "learn: %d in-context steps of %d in %.3f s: %d nodes, %d edges",
        metrics["learn_steps"],
        metrics["record_steps"],
        t.get("learn_s", 0.0),
        metrics["nodes"],
        metrics["edges"],
    )
    log.info(
        "recall: %s x %d steps in %.3f s, no node won %.1f%% of the steps",
        _count(n.recall_episodes, "episode"),
        n.recall_steps,
        t.get("recall_s", 0.0),
        100 * metrics["recall_no_node_fraction"],
    )
    log.info("controls: %s in %.3f s", ", ".join(controls) or "none", t.get("controls_s", 0.0))
    names = ", ".join(run.baseline_names) or "none"
    log.info("baselines: %s in %.3f s", names, t.get("baselines_s", 0.0))


def python_recall(why: str) -> None:
    """The line that says what keeps a run's recall in the Python step loop (a component that
    declares no compiled kernel: :mod:`mirrorsim.kernels`); the run says each once."""
    log.info("recall runs in the Python loop: %s", why)
