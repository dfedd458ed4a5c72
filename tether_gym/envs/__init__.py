"""Gymnasium environments of tether_gym's tasks (``tether_gym/Deploy-v1``, ``Retrieve-v1``
and the others of :mod:`tether_gym.tasks`).

``import tether_gym`` registers them; ``gymnasium.make("tether_gym:tether_gym/Deploy-v1")`` works
from any codebase without the import.
"""

from tether_gym.envs.core import (
    INFO_KEYS,
    RewardWeights,
    TaskConfig,
    TetherTask,
    make_config,
    observation_dim,
    observation_names,
)
from tether_gym.envs.tether_env import DeployEnv, RetrieveEnv, TetherEnv
from tether_gym.envs.vector import (
    DeployVectorEnv,
    RetrieveVectorEnv,
    TetherVectorEnv,
    make_sb3_vec_env,
)
from tether_gym.envs.wrappers import SafetyGymnasiumWrapper
from tether_gym.physics.wind import WindDrift

__all__ = [
    "INFO_KEYS",
    "DeployEnv",
    "DeployVectorEnv",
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
    if name == "SB3VecEnv":
        from tether_gym.envs.sb3 import SB3VecEnv

        return SB3VecEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
