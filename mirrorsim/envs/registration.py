"""Registers mirrorsim's Gymnasium environments, without importing Gymnasium before it is used.

``import mirrorsim`` calls :func:`register_on_import`: if Gymnasium is imported already (as in
``gymnasium.make("mirrorsim:mirrorsim/B21-v0")``, which imports ``mirrorsim`` itself) the ids are
registered at once; otherwise a one-shot import hook registers them the moment Gymnasium is
imported. Importing mirrorsim thus does not import Gymnasium (and numpy with it) when nobody uses
it. The ids point at entry-point strings, so neither MuJoCo nor pymunk is
imported before an environment is made.
"""

from __future__ import annotations

import sys

#: Environment id -> entry point.
ENVS = {
    "mirrorsim/B21-v0": "mirrorsim.envs.b21:B21Env",
    "mirrorsim/Humanoid-v0": "mirrorsim.envs.humanoid:HumanoidEnv",
}


def register() -> None:
    """Register every id of :data:`ENVS` with Gymnasium (again: a no-op)."""
    from gymnasium.envs.registration import register as gym_register
    from gymnasium.envs.registration import registry

    for env_id, entry_point in ENVS.items():
        if env_id not in registry:
            # no max_episode_steps (no TimeLimit): the episode's length is the config's
            # (world.recall.steps), the environment truncates it itself and its spec says it
            gym_register(id=env_id, entry_point=entry_point, nondeterministic=False)


class _RegisterAfterImport:
    """Finds ``gymnasium`` through the other finders and registers the ids once it has run.

    A meta path finder by its ``find_spec`` alone (no ``importlib.abc``: one import fewer).
    """

    def find_spec(self, name, path=None, target=None):
        if name != "gymnasium":
            return None
        sys.meta_path.remove(self)  # one shot; also keeps the search below from finding us
        for finder in sys.meta_path:
            find = getattr(finder, "find_spec", None)
            spec = find(name, path, target) if find else None
            if spec is not None:
                break
        else:
            return None
        loader = spec.loader
        exec_module = loader.exec_module

        def exec_and_register(module):
            exec_module(module)
            register()

        loader.exec_module = exec_and_register
        return spec


def register_on_import() -> None:
    """Register the ids now if Gymnasium is imported, else as soon as it is."""
    if "gymnasium" in sys.modules:
        try:
            register()
        except ImportError:  # a half-imported or broken Gymnasium: the envs are just not there
            pass
    elif not any(isinstance(f, _RegisterAfterImport) for f in sys.meta_path):
        sys.meta_path.insert(0, _RegisterAfterImport())
