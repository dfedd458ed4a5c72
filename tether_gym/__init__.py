"""tether_gym: a high-altitude tethered-balloon simulator and winch-control RL benchmark.

Importing the package registers the Gymnasium environments of the built-in tasks,
``tether_gym/Deploy-v1`` and ``tether_gym/Retrieve-v1`` (the environment and task modules
themselves load only when one is made); :mod:`tether_gym.tasks` registers more
(``register_task``).
"""

from tether_gym.tasks import env_ids as _env_ids
from tether_gym.tasks import register_builtin_envs as _register_builtin_envs

__version__ = "0.1.0"

_register_builtin_envs()

ENV_IDS = _env_ids()
"""The built-in tasks' Gymnasium ids (``tether_gym.tasks.env_ids()``: registered ones too)."""


def make_vec(task: str, num_envs: int = 1, **options):
    """The native vector environment (a Gymnasium ``VectorEnv``) of ``num_envs`` systems of
    a task, by name (``tether_gym.tasks.task_names()``) or Gymnasium id: the same as
    ``gymnasium.make_vec(env_id, num_envs, vectorization_mode="vector_entry_point",
    **options)``."""
    import gymnasium as gym

    from tether_gym.tasks import get_task

    spec = get_task(task)
    return gym.make_vec(spec.env_id, num_envs, vectorization_mode="vector_entry_point", **options)
