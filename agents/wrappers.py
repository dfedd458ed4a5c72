"""Observation filtering and residual actions shared by training and the policy agent.

A learned policy may be trained without some observation components (the shipped ones drop
``time_left``: they are trained with a shorter time limit than the environments' default, and
``time_left`` is scaled by the limit, so it would read differently at evaluation), and may act
as a correction to a rule-based controller's action (residual policy learning).

Each comes twice: as a Gymnasium wrapper of one environment (:class:`ResidualActionsWrapper`,
:class:`DropObservationsWrapper`: what the hyperparameter files name in ``env_wrapper``, RL
Baselines3 Zoo's key, so ``python -m rl_zoo3.train`` applies them to each environment) and as
a VecEnv wrapper of the batched simulator (:class:`ResidualActions`, :class:`DropObservations`:
what ``agents.training`` builds from the same entries). The two act identically.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.base import kept_indices, make_layout
from agents.controllers import residual_base
from tether_gym.envs import observation_names


class DropObservations(VecEnvWrapper):
    """Remove named components from a VecEnv's observations (terminal observations too)."""

    def __init__(
        self,
        venv: VecEnv,
        drop: Sequence[str],
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> None:
        layout = (n_links, observe_wind_percentile, observe_goal, tuple(observe_forecast_h))
        self.keep = kept_indices(drop, *layout)
        expected = len(observation_names(*layout))
        if venv.observation_space.shape[0] != expected:
            raise ValueError(
                "DropObservations: n_links/observe_wind_percentile/observe_goal/"
                "observe_forecast_h do not match the env's observation size "
                f"{venv.observation_space.shape}"
            )
        space = spaces.Box(-np.inf, np.inf, shape=(self.keep.size,), dtype=np.float32)
        super().__init__(venv, observation_space=space)

    def reset(self):
        return self.venv.reset()[:, self.keep]

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        for info in infos:
            if "terminal_observation" in info:
                info["terminal_observation"] = info["terminal_observation"][self.keep]
        return obs[:, self.keep], rewards, dones, infos


class ResidualActions(VecEnvWrapper):
    """The policy's action is a correction added to a base controller's action (clipped).

    Residual policy learning: the untrained policy (mean action 0) acts as ``base`` does, and
    training learns where to depart from it. ``base`` must be a stateless
    :class:`agents.base.Agent` acting on the raw observations this wrapper sees, so it must sit
    below observation filters and normalisation.
    """

    def __init__(self, venv: VecEnv, base) -> None:
        if not base.stateless:
            raise ValueError(f"ResidualActions needs a stateless base agent, got {base.name!r}")
        super().__init__(venv)
        self.base = base
        self._obs: np.ndarray | None = None

    def reset(self):
        self._obs = self.venv.reset()
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        total = np.clip(np.asarray(actions) + self.base.act_batch(self._obs), -1.0, 1.0)
        self.venv.step_async(total.astype(np.float32))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        self._obs = obs
        return obs, rewards, dones, infos


# ---------------------------------------------------------------------------- Gymnasium wrappers
def env_layout(env: gym.Env) -> dict[str, Any]:
    """The observation layout (``agents.base.LAYOUT_KEYS``) of a tether_gym environment: its
    task's options where the environment below the wrappers has them, else what
    :func:`observation_layout` tells from the space's size (no goal offset)."""
    task = getattr(env.unwrapped, "task", None)
    config = getattr(task, "config", None)
    if config is not None and hasattr(task, "n_links"):
        return make_layout(
            task.n_links,
            config.observe_wind_percentile,
            config.observe_goal,
            config.observe_forecast_h,
        )
    return make_layout(*observation_layout(env.observation_space))


def observation_layout(space: spaces.Space) -> tuple[int, bool]:
    """``(n_links, observe_wind_percentile)`` of a tether_gym observation space without the
    goal offset (:func:`env_layout` reads an environment's options, the goal's included).

    The observation has 14 + 3N components, one more with the wind percentile; 3N + 1 is never a
    multiple of 3, so the size alone tells both.
    """
    shape = getattr(space, "shape", None)
    if shape is None or len(shape) != 1 or shape[0] < 17:
        raise ValueError(f"not a tether_gym observation space: {space}")
    rest = shape[0] - 14
    if rest % 3 == 2:
        raise ValueError(f"not a tether_gym observation space: {space}")
    return rest // 3, rest % 3 == 1


def _task_of(env: gym.Env) -> str:
    task = getattr(env.unwrapped, "task_name", None)
    if task in ("deploy", "retrieve"):
        return task
    spec_id = getattr(env.unwrapped.spec, "id", "") or ""
    for name in ("deploy", "retrieve"):
        if name in spec_id.lower():
            return name
    raise ValueError(f"cannot tell the task (deploy/retrieve) of {env}")


class ResidualActionsWrapper(gym.Wrapper):
    """The policy's action is a correction added to a rule-based controller's action (clipped).

    The Gymnasium counterpart of :class:`ResidualActions` for one environment: with a zero
    action the environment acts as the controller ``base`` does. ``base`` is a stateless
    rule-based agent's name (``agents.controllers.RULE_BASED``) with ``base_kwargs`` for its
    constructor; it reads the raw observations this wrapper sees, so the wrapper must sit below
    observation filters (:class:`DropObservationsWrapper`) and normalisation. In a
    hyperparameter file (RL Zoo's ``env_wrapper``)::

        env_wrapper:
          - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
          - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}
    """

    def __init__(
        self,
        env: gym.Env,
        base: str = "tension-limited",
        base_kwargs: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(env)
        self.base = residual_base(
            {"name": base, "kwargs": dict(base_kwargs or {})}, _task_of(env), env_layout(env)
        )
        if not self.base.stateless:
            raise ValueError(f"ResidualActionsWrapper needs a stateless base agent, got {base!r}")
        self._obs: np.ndarray | None = None

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action):
        if self._obs is None:
            raise RuntimeError("call reset() before step()")
        base = self.base.act_batch(np.asarray(self._obs)[None, :])[0]
        total = np.clip(np.asarray(action, dtype=np.float32) + base, -1.0, 1.0)
        obs, reward, terminated, truncated, info = self.env.step(total.astype(np.float32))
        self._obs = obs
        return obs, reward, terminated, truncated, info


class DropObservationsWrapper(gym.ObservationWrapper):
    """Remove named components (``observation_names``) from one environment's observations.

    The Gymnasium counterpart of :class:`DropObservations`.
    """

    def __init__(self, env: gym.Env, drop: Sequence[str] = ("time_left",)) -> None:
        super().__init__(env)
        self.drop = list(drop)
        self.keep = kept_indices(self.drop, **env_layout(env))
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(self.keep.size,), dtype=np.float32
        )

    def observation(self, observation):
        return np.asarray(observation, dtype=np.float32)[self.keep]
