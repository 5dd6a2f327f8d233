"""Gymnasium environments of mirrorsim's worlds, and the learned mirror system as their policy.

``gymnasium.make("mirrorsim/B21-v0")`` (:class:`~mirrorsim.envs.b21.B21Env`) and
``gymnasium.make("mirrorsim/Humanoid-v0")`` (:class:`~mirrorsim.envs.humanoid.HumanoidEnv`) are
registered when ``mirrorsim`` is imported (:mod:`mirrorsim.envs.registration`);
:func:`mirrorsim.policy` runs a finished run's mirror system in them
(:class:`~mirrorsim.envs.policy.MirrorPolicy`). Nothing here imports Gymnasium, MuJoCo or pymunk
until an environment or a policy is made.
"""

from mirrorsim.envs.registration import ENVS, register

__all__ = ["ENVS", "register"]
