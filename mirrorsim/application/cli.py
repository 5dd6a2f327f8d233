"""The ``mirrorsim`` and ``mirrorsim-plugins`` commands.

``mirrorsim`` is a Hydra app: ``mirrorsim +world=b21 attention.novelty=0.3`` runs learning then
recall; ``mirrorsim -m ... attention.novelty=0.1,0.2`` sweeps. Before Hydra takes over, the plug-ins
are loaded (they register config groups) and the first job's config is composed and checked, so a
bad world, value or plug-in ends in one line on stderr and exit status 2, not a traceback.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from omegaconf import DictConfig

from mirrorsim.application import execute as app
from mirrorsim.application import hydra_internals, interrupt
from mirrorsim.application.assembly import conf_dir, plugin_options, registry
from mirrorsim.application.execute import summary_line

# the checks were this module's before mirrorsim.application.overrides held them (their callers keep
# working)
from mirrorsim.application.overrides import (  # noqa: F401
    check_config,
    check_launcher,
    check_locations,
    check_overrides,
    name_inverse_model,
)
from mirrorsim.engine import stop_request
from mirrorsim.errors import MirrorsimError, quiet_on_closed_pipe
from mirrorsim.outputs import logs
from mirrorsim.outputs.progress import on_terminal

log = logging.getLogger(__name__)

#: Hydra flags after which nothing is run, so nothing needs checking.
_INFO_FLAGS = {"--help", "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "--shell-completion"}
#: Hydra's modes, of which a command may name one (Hydra would raise a traceback otherwise).
_MODES = {
    "--multirun": "--multirun",
    "-m": "--multirun",
    "--cfg": "--cfg",
    "-c": "--cfg",
    "--info": "--info",
    "-i": "--info",
    "--shell-completion": "--shell-completion",
    "-sc": "--shell-completion",
}


def _fail(message: str) -> int:
    print(f"mirrorsim: error: {message}", file=sys.stderr)
    return 2


def _task(cfg: DictConfig) -> dict:
    """One Hydra job. Module-level, so launchers that pickle it (joblib, submitit) can.

    Hydra has pointed logging at the job's ``mirrorsim.log`` and the console
    (``conf/hydra/job_logging/mirrorsim.yaml``): what the job says goes to both, once.
    """
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    hc = HydraConfig.get()
    sweep = hc.mode == RunMode.MULTIRUN
    run_dir = Path(hc.runtime.output_dir)
    try:
        # the command has said which plug-ins failed: the job's log records it, quietly
        reg = registry(tuple(cfg.plugins.paths), bool(cfg.plugins.strict), announce=False)
        if not (run_dir / "metrics.json").is_file():  # a finished job's log stays as it was
            for line in reg.failures:
                log.warning(line, extra=logs.FILE_ONLY)
        datasets = Path(hc.sweep.dir) / "datasets" if sweep else None
        result = app.execute(cfg, reg, run_dir, datasets, progress=not sweep and on_terminal())
    except MirrorsimError as exc:
        log.error(str(exc))
        raise SystemExit(2) from None
    except interrupt.RunInterrupted:
        raise
    except KeyboardInterrupt:  # before the run began: Hydra's record of it is all there is
        if not sweep:
            interrupt.discard_unfinished(run_dir, None)
        raise
    interrupt.run_finished(result.run_dir)
    m = result.metrics
    # on a terminal a sweep shows its progress bar instead; a job a resumed sweep had already
    # finished is counted when the sweep starts, not printed again
    shown = not (sweep and on_terminal()) and not (sweep and result.reused)
    if shown or not result.reused:
        world_cls = reg.get("world", m["world"]).factory
        line = f"{result.run_dir}: {summary_line(m, world_cls)}"
        log.info(line, extra=logs.SHOWN if shown else logs.FILE_ONLY)
    return m


def _hydra_main():
    import hydra

    hydra_internals.validate_first_job_only()
    return hydra.main(config_path=str(conf_dir()), config_name="config", version_base=None)(_task)


@quiet_on_closed_pipe
def main(argv: list[str] | None = None) -> int:
    """Entry point of ``mirrorsim``."""
    with interrupt.signals():  # SIGTERM and SIGHUP end it as Ctrl-C does
        return _main(argv)


def _main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["export"]:  # `mirrorsim export minari <overrides>`: no Hydra app
        from mirrorsim.store import minari_export as export

        return export.main(argv[1:])
    flags = {a.split("=", 1)[0] for a in argv}
    overrides = [a for a in argv if not a.startswith("-")]
    modes = sorted({_MODES[f] for f in flags if f in _MODES})
    if len(modes) > 1:
        return _fail(f"{' and '.join(modes)} cannot be combined: give one of them")
    try:
        with logs.console():  # the plug-ins that failed, once, before Hydra takes over
            reg = registry(*plugin_options(overrides))
        named = name_inverse_model(overrides, reg)
        if named != overrides:
            i = argv.index(overrides[0])
            argv = [*argv[:i], *[a for a in argv[i:] if a.startswith("-")], *named]
            overrides = named
        if not flags & _INFO_FLAGS:
            check_overrides(overrides, reg, multirun="--multirun" in modes)
    except MirrorsimError as exc:
        return _fail(str(exc))
    except KeyboardInterrupt:  # while the plug-ins load or the config is checked
        interrupt.print_line("interrupted before the run started: nothing was written")
        return interrupt.exit_status()
    sys.argv = [sys.argv[0] if sys.argv else "mirrorsim", *argv]
    if "--multirun" in modes:
        interrupt.shield_workers()
    try:
        _hydra_main()()
        stop_request.check()  # a signal taken where nothing could be raised (numba compiling)
    except KeyboardInterrupt as exc:
        interrupt.ignore_further()
        interrupt.print_line(interrupt.message(exc))
        return interrupt.exit_status()
    return 0


@quiet_on_closed_pipe
def plugins_main(argv: list[str] | None = None) -> int:
    """Entry point of ``mirrorsim-plugins``: what is loaded, from where, and what it provides."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        reg = registry(*plugin_options(argv), announce=False)  # FAILED lines below
    except MirrorsimError as exc:
        return _fail(str(exc))
    provided: dict[str, list[str]] = {}
    for kind, regs in reg.components.items():
        for name, r in regs.items():
            provided.setdefault(r.plugin, []).append(f"{kind}={name}")
    for name, info in sorted(reg.info.items()):
        print(f"{name}")
        print(f"  from:       {info.source}")
        print(f"  hooks:      {', '.join(info.hooks) or '-'}")
        print(f"  components: {', '.join(sorted(provided.get(name, []))) or '-'}")
    for line in reg.failures:
        print(f"FAILED {line}")
    return 1 if reg.failures else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
