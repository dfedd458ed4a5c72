"""Gymnasium environments of tether_gym's tasks (``tether_gym/Deploy-v2``, ``Retrieve-v2``
and the others of :mod:`tether_gym.tasks`).

``import tether_gym`` registers them; ``gymnasium.make("tether_gym:tether_gym/Deploy-v2")`` works
from any codebase without the import.
"""

from tether_gym.envs.batched import MAX_NUM_ENVS, DeferredInterrupt
from tether_gym.envs.tether_env import DeployEnv, RetrieveEnv, TetherEnv
from tether_gym.envs.vector import DeployVectorEnv, RetrieveVectorEnv, TetherVectorEnv
from tether_gym.envs.wrappers import SafetyGymnasiumWrapper
from tether_gym.physics.wind import ForecastError, WindDrift
from tether_gym.tasks.base import INFO_KEYS, RewardWeights, TaskConfig, make_config
from tether_gym.tasks.observation import observation_dim, observation_names
from tether_gym.tasks.runtime import TetherTask

__all__ = [
    "INFO_KEYS",
    "MAX_NUM_ENVS",
    "DeferredInterrupt",
    "DeployEnv",
    "DeployVectorEnv",
    "ForecastError",
    "RetrieveEnv",
    "RetrieveVectorEnv",
    "RewardWeights",
    "SB3VecEnv",
    "SafetyGymnasiumWrapper",
    "TaskConfig",
    "TetherEnv",
    "TetherTask",
    "TetherVectorEnv",
    "WindDrift",
    "make_config",
    "make_sb3_vec_env",
    "observation_dim",
    "observation_names",
]


def __getattr__(name: str):
    # The SB3 adapter imports stable-baselines3 (and torch): only when asked for.
    if name in ("SB3VecEnv", "make_sb3_vec_env"):
        from tether_gym.envs import sb3

        return getattr(sb3, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
