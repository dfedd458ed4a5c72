"""Tasks as plug-ins, below the Gymnasium layer: each task is one module and one registry line.

* :mod:`tether_gym.tasks.registry`: :class:`TaskSpec` and ``register_task`` / ``get_task``;
* :mod:`tether_gym.tasks.base`: the options every task has (:class:`TaskConfig`,
  :class:`RewardWeights`) and :func:`make_config`;
* :mod:`tether_gym.tasks.kernel`: the compiled step every task shares (its common columns and
  the factory that fuses a task's own compiled functions into it);
* :mod:`tether_gym.tasks.runtime`: :class:`TetherTask`, B systems of a task in one batched
  simulator (reset, observation, reward, termination), which every environment face wraps;
* ``col``, ``Field``, ``Layout`` (from :mod:`tether_gym.layout`): the columns of the task rows;
* one module per task: ``deploy``, ``retrieve``, ``station``.

Nothing here imports Gymnasium: ``tether_gym.envs`` wraps these in it. See the README, "Writing
a task", and :mod:`tether_gym.tasks.retrieve` (the shortest built-in task).
"""

from tether_gym.layout import Field, Layout, col
from tether_gym.tasks.registry import (
    TaskSpec,
    env_ids,
    get_task,
    register_builtin_envs,
    register_task,
    task_names,
)

__all__ = [
    "Field",
    "Layout",
    "TaskSpec",
    "col",
    "env_ids",
    "get_task",
    "register_builtin_envs",
    "register_task",
    "task_names",
]
