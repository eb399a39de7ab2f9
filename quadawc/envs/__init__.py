"""Reinforcement-learning environments on the step-wise API (the ``gym`` extra: Gymnasium).

Importing this package registers ``quadawc/Mission-v0`` (:class:`.mission.MissionEnv`) with
Gymnasium, so that ``gymnasium.make("quadawc/Mission-v0")`` and ``gymnasium.make_vec(...)``
build it; ``gymnasium.make("quadawc.envs:quadawc/Mission-v0")`` imports this package itself.
"""

import gymnasium

from quadawc.envs.mission import MissionEnv

__all__ = ["MissionEnv"]

if "quadawc/Mission-v0" not in gymnasium.registry:
    gymnasium.register(id="quadawc/Mission-v0", entry_point="quadawc.envs.mission:MissionEnv",
                       max_episode_steps=None)
