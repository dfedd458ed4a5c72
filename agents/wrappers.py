"""Observation filtering shared by training and the policy agent.

A learned policy may be trained without some observation components (the shipped ones drop
``time_left``: they are trained with a shorter time limit than the environments' default, and
``time_left`` is scaled by the limit, so it would read differently at evaluation).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from tether_gym.envs import observation_names


def kept_indices(
    drop: Sequence[str], n_links: int = 3, observe_wind_percentile: bool = False
) -> np.ndarray:
    """Indices of the observation components that remain after dropping the named ones."""
    names = observation_names(n_links, observe_wind_percentile)
    unknown = sorted(set(drop) - set(names))
    if unknown:
        raise ValueError(f"drop_observations: unknown component(s) {unknown}; known: {names}")
    return np.array([i for i, n in enumerate(names) if n not in set(drop)], dtype=np.intp)


class DropObservations(VecEnvWrapper):
    """Remove named components from a VecEnv's observations (terminal observations too)."""

    def __init__(
        self,
        venv: VecEnv,
        drop: Sequence[str],
        n_links: int = 3,
        observe_wind_percentile: bool = False,
    ) -> None:
        self.keep = kept_indices(drop, n_links, observe_wind_percentile)
        expected = len(observation_names(n_links, observe_wind_percentile))
        if venv.observation_space.shape[0] != expected:
            raise ValueError(
                "DropObservations: n_links/observe_wind_percentile do not match the env's "
                f"observation size {venv.observation_space.shape}"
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
