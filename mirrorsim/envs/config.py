"""The config an environment is built from: the same Hydra composition as the command line's.

``gymnasium.make("mirrorsim/B21-v0", overrides=["world.recall.steps=500"], seed=3)`` composes
``mirrorsim +world=b21 world.recall.steps=500 seed=3``'s config; ``run_dir=...`` takes a finished
run's own config (its ``.hydra/config.yaml``) instead, ``overrides`` then set ``key=value`` on it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from mirrorsim import plugins
from mirrorsim.application import assembly
from mirrorsim.application import overrides as checks
from mirrorsim.errors import ConfigError, MirrorsimError


def run_config(run_dir: str | Path) -> DictConfig:
    """The config a finished run was made with (``<run_dir>/.hydra/config.yaml``).

    Raises:
        MirrorsimError: the folder holds no run config.
    """
    path = Path(run_dir) / ".hydra" / "config.yaml"
    if not path.is_file():
        raise MirrorsimError(f"{run_dir} is not a run folder: it has no .hydra/config.yaml")
    try:
        return OmegaConf.load(path)
    except Exception as exc:  # a broken YAML file: one line, not Hydra's traceback
        raise MirrorsimError(f"{path} does not read as a config: {exc}") from None


def compose(
    world: str,
    overrides: Sequence[str] = (),
    run_dir: str | Path | None = None,
    seed: int | None = None,
) -> tuple[DictConfig, plugins.Registry]:
    """The checked config for an environment of ``world`` and the plug-in registry it uses.

    Args:
        world: the world the environment is for (``b21``, ``humanoid``).
        overrides: command-line overrides (``+world=<world>`` is added when absent); with
            ``run_dir``, ``key=value`` items set on the run's config.
        run_dir: a finished run whose config to take, or None.
        seed: the run seed (the recall protocol's world, perception and inverse-model seeds
            derive from it), or None for the config's.

    Raises:
        ConfigError: a bad value, or a config of another world.
    """
    if isinstance(overrides, str):
        raise ConfigError(f"overrides must be a list of strings, got the string {overrides!r}")
    overrides = [str(o) for o in overrides]
    if run_dir is not None:
        cfg = run_config(run_dir)
        reg = assembly.registry(tuple(cfg.plugins.paths), bool(cfg.plugins.strict))
        if overrides:
            try:
                extra = OmegaConf.from_dotlist([o.lstrip("+") for o in overrides])
            except Exception as exc:
                raise ConfigError(f"overrides {overrides}: {exc}") from None
            cfg = OmegaConf.merge(cfg, extra)
    else:
        if not any(o.lstrip("+").startswith("world=") for o in overrides):
            overrides = [f"+world={world}", *overrides]
        reg = assembly.registry(*assembly.plugin_options(overrides))
        cfg = checks.compose(checks.name_inverse_model(overrides, reg))
    if cfg.get("world") is None or cfg.world.get("name") != world:
        got = None if cfg.get("world") is None else cfg.world.get("name")
        raise ConfigError(f"this environment is the {world} world's; the config is for {got}")
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
        cfg.seed = seed
    checks.check_config(cfg, reg)
    return cfg, reg
