"""Native batched vector environments (Gymnasium ``VectorEnv``) and a stable-baselines3 adapter.

Both step all sub-environments through one batched simulator (no loop over single envs). Each
sub-environment owns a random generator seeded like Gymnasium's sync vector env (``seed + i``),
so sub-environment i plays exactly the episodes of a single env reset with ``seed + i``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from tether_gym.envs.core import TetherTask, check_actions
from tether_gym.envs.tether_env import DeployEnv, RetrieveEnv


def _seeds(seed, n: int) -> list[int | None]:
    if seed is None:
        return [None] * n
    if isinstance(seed, (int, np.integer)):
        return [int(seed) + i for i in range(n)]
    seeds = list(seed)
    if len(seeds) != n:
        raise ValueError(f"seed must be an int or a list of {n} seeds, got {len(seeds)}")
    return seeds


class _BatchedBase:
    """Shared state of the batched faces: the task, generators and spaces."""

    task_name = "deploy"

    def _init_batched(self, num_envs: int, options: dict[str, Any]) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        self.task = TetherTask(int(num_envs), task=self.task_name, **options)
        self.single_observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.task.obs_dim,), dtype=np.float32
        )
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._rngs: list[np.random.Generator | None] = [None] * int(num_envs)
        self._throwaway = np.random.default_rng(0)

    def _reset_systems(self, index, seeds, options) -> None:
        for i, s in zip(index, seeds, strict=True):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        self.task.reset(index, [self._rngs[i] for i in index], options)

    def _step_rngs(self, skip: np.ndarray) -> list[np.random.Generator]:
        # Systems about to be reset must not consume their generator in the discarded step.
        return [self._throwaway if skip[i] else self._rngs[i] for i in range(len(self._rngs))]


class TetherVectorEnv(_BatchedBase, VectorEnv):
    """Batched deployment/retrieval environments with Gymnasium's next-step autoreset.

    Args:
        num_envs: number of sub-environments.
        render_mode: ``"rgb_array"`` renders sub-environment 0, or None.
        **options: the single environment's keyword arguments (see ``DeployEnv``).
    """

    metadata = {
        "render_modes": ["rgb_array"],
        "render_fps": 10,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(self, num_envs: int = 1, render_mode: str | None = None, **options: Any):
        self._init_batched(num_envs, options)
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._renderer = None

    def reset(self, *, seed=None, options: dict | None = None):
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        index = np.arange(self.num_envs) if mask is None else np.flatnonzero(mask)
        seeds = _seeds(seed, self.num_envs)
        self._reset_systems(index, [seeds[i] for i in index], options or None)
        self._autoreset[index] = False
        obs = self.task.observe()
        info = self.task.info_arrays(step=False)
        return obs, _vector_info(info, self.num_envs)

    def step(self, actions):
        a = check_actions(actions, self.num_envs)
        resetting = self._autoreset.copy()
        reward, terminated, truncated = self.task.step(a, self._step_rngs(resetting))
        if np.any(resetting):
            # The rows reset now report their fresh diagnostics and zero step terms.
            idx = np.flatnonzero(resetting)
            self._reset_systems(idx, [None] * idx.size, None)
            reward[idx] = 0.0
            terminated[idx] = False
            truncated[idx] = False
        self._autoreset = terminated | truncated
        return (
            self.task.observe(),
            reward,
            terminated,
            truncated,
            _vector_info(self.task.info_arrays(), self.num_envs),
        )

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            from tether_gym.envs.render import Renderer

            self._renderer = Renderer()
        t = self.task
        return self._renderer.frame(
            t.last_diag,
            0,
            t.sim.wind_profile(int(t.state.wind_index[0])),
            t.config.dynamic_pressure_limit_pa,
            float(t.helium0[0]),
        )

    def close_extras(self, **kwargs):
        self._renderer = None


class DeployVectorEnv(TetherVectorEnv):
    """Native vector version of :class:`~tether_gym.envs.DeployEnv`."""

    task_name = "deploy"


class RetrieveVectorEnv(TetherVectorEnv):
    """Native vector version of :class:`~tether_gym.envs.RetrieveEnv`."""

    task_name = "retrieve"


def _vector_info(info: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    out = dict(info)
    for key in info:
        out["_" + key] = np.ones(n, dtype=bool)
    return out


def make_sb3_vec_env(task: str = "deploy", num_envs: int = 1, **options: Any):
    """A stable-baselines3 ``VecEnv`` on the batched simulator (same-step autoreset).

    ``infos[i]`` holds the single env's info; at an episode's end also ``terminal_observation``
    and ``TimeLimit.truncated``, as SB3's own vector envs do. Episode i equals a single env
    reset with ``seed + i`` after ``vec_env.seed(seed)``.
    """
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    single = {"deploy": DeployEnv, "retrieve": RetrieveEnv}
    if task not in single:
        raise ValueError(f"task must be 'deploy' or 'retrieve', got {task!r}")

    class TetherSB3VecEnv(_BatchedBase, VecEnv):
        task_name = task

        def __init__(self) -> None:
            self._init_batched(num_envs, options)
            self.render_mode = None
            VecEnv.__init__(
                self, int(num_envs), self.single_observation_space, self.single_action_space
            )
            self._actions = None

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
            return None

        def get_attr(self, attr_name, indices=None):
            return [getattr(self, attr_name, None) for _ in self._get_indices(indices)]

        def set_attr(self, attr_name, value, indices=None) -> None:
            setattr(self, attr_name, value)

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            raise AttributeError(f"TetherSB3VecEnv has no per-env method {method_name!r}")

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False for _ in self._get_indices(indices)]

        def get_images(self):
            return [None for _ in range(self.num_envs)]

    return TetherSB3VecEnv()
