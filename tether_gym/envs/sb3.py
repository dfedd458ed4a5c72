"""The stable-baselines3 adapter: :class:`SB3VecEnv`, a ``VecEnv`` on the batched simulator.

A module of its own, imported only when the adapter is used, so that making a Gymnasium
environment never imports stable-baselines3 (nor torch).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from tether_gym.envs.batched import BatchedBase, check_seed, defer_sigint
from tether_gym.tasks import get_task
from tether_gym.tasks.runtime import check_actions

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]


class SB3VecEnv(BatchedBase, VecEnv):
    """A stable-baselines3 ``VecEnv`` of ``num_envs`` systems of one task stepped
    together (same-step autoreset, as SB3's own vector envs).

    ``infos[i]`` holds the single env's info; at an episode's end also ``terminal_observation``
    and ``TimeLimit.truncated``, as SB3's own vector envs do. Episode i equals a single env
    reset with ``seed + i`` after ``vec_env.seed(seed)``.

    With ``render_mode="rgb_array"``, ``get_images()`` returns one frame per sub-environment
    (and ``render()`` SB3's tiling of them), so ``VecVideoRecorder`` records it.
    ``get_attr``/``set_attr``/``env_method`` reach the sub-environments' generators
    (``np_random``), frames (``env_method("render")``) and the batched env's shared
    attributes (see :class:`~tether_gym.envs.batched.BatchedBase`). The adapter pickles
    (pickle and cloudpickle) with its episodes' state. ``reset`` and ``step_wait`` (so
    ``step``) are atomic under Ctrl-C: see :class:`~tether_gym.envs.batched.DeferredInterrupt`.

    Args:
        task: a task name (``tether_gym.tasks.task_names()``: ``"deploy"``, ``"retrieve"``,
            or a registered plug-in task) or its Gymnasium id.
        num_envs: number of sub-environments, an int in [1, ``MAX_NUM_ENVS``] (2**16).
        render_mode: ``"rgb_array"`` or None.
        **options: the single environment's keyword arguments (see ``DeployEnv``).
    """

    def __init__(
        self,
        task: str = "deploy",
        num_envs: int = 1,
        render_mode: str | None = None,
        **options: Any,
    ) -> None:
        self.task_name = get_task(task).name  # ValueError/TypeError naming the known tasks
        num_envs = self._init_batched(num_envs, render_mode, options)
        VecEnv.__init__(self, num_envs, self.single_observation_space, self.single_action_space)
        self.metadata = {**self.metadata, "render_fps": 10}
        self._actions = None

    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """As ``VecEnv.seed`` (sub-environment i gets ``seed + i`` at the next reset), refusing
        a seed that is not None or an int >= 0 (TypeError/ValueError naming ``seed``) here
        rather than with an obscure error at the reset."""
        return super().seed(check_seed(seed))

    @defer_sigint
    def reset(self):
        seeds = self._seeds
        opts = self._options
        n = self.num_envs
        plain = [i for i in range(n) if not opts[i]]
        if plain:
            self._reset_systems(plain, [seeds[i] for i in plain], None)
        for i in range(n):
            if opts[i]:
                self._reset_systems([i], [seeds[i]], opts[i])
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = [self.task.info_row(i, step=False) for i in range(n)]
        return self.task.observe()

    def step_async(self, actions) -> None:
        self._actions = check_actions(actions, self.num_envs)

    @defer_sigint
    def step_wait(self):
        n = self.num_envs
        reward, terminated, truncated = self.task.step(
            self._actions, self._step_rngs(np.zeros(n, dtype=bool))
        )
        obs = self.task.observe()
        dones = terminated | truncated
        infos = [self.task.info_row(i) for i in range(n)]
        done_idx = np.flatnonzero(dones)
        for i in done_idx:
            infos[i]["terminal_observation"] = obs[i].copy()
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if done_idx.size:
            self._reset_systems(done_idx, [None] * done_idx.size, None)
            obs = self.task.observe()
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self._close_renderer()

    def get_images(self) -> list:
        """One rgb_array frame per sub-environment (Nones, with a warning, without that
        render mode, as SB3's DummyVecEnv)."""
        if self.render_mode != "rgb_array":
            warnings.warn(
                f"The render mode is {self.render_mode}, but this method assumes it is "
                "`rgb_array` to obtain images.",
                stacklevel=2,
            )
            return [None for _ in range(self.num_envs)]
        return self._frames(range(self.num_envs))

    def get_attr(self, attr_name: str, indices=None) -> list:
        return self._sub_attr(attr_name, list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        self._sub_set(attr_name, list(self._get_indices(indices)), value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        index = list(self._get_indices(indices))
        return self._sub_call(method_name, index, method_args, method_kwargs)

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def make_sb3_vec_env(
    task: str = "deploy", num_envs: int = 1, render_mode: str | None = None, **options: Any
) -> SB3VecEnv:
    """A stable-baselines3 ``VecEnv`` on the batched simulator (same-step autoreset): an
    :class:`SB3VecEnv`. ``task``: a name of ``tether_gym.tasks.task_names()`` (or its
    Gymnasium id)."""
    return SB3VecEnv(task, num_envs, render_mode=render_mode, **options)
