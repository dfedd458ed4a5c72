"""The Lagrange multiplier of cost-constrained training (agents/constrained.py)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from agents.constrained import LagrangeConfig, LagrangianReward, find_lagrangian


class _CostEnv(gym.Env):
    """Reward 1 a step; cost 1 in every step when ``risky``; episodes of ``length`` steps."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def __init__(self, risky: bool, length: int = 4) -> None:
        self.risky, self.length, self.t = risky, length, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        info = {"cost": 1.0 if self.risky else 0.0}
        return np.zeros(1, np.float32), 1.0, False, self.t >= self.length, info


def _venv(risky: bool, config: LagrangeConfig) -> LagrangianReward:
    venv = DummyVecEnv([lambda r=r: _CostEnv(r) for r in (risky, risky)])
    return LagrangianReward(venv, config)


def _rollout(env: LagrangianReward, steps: int) -> np.ndarray:
    env.reset()
    total = np.zeros(env.num_envs)
    for _ in range(steps):
        _, rew, _, _ = env.step(np.zeros((env.num_envs, 1)))
        total += rew
    return total


def test_multiplier_rises_on_violation_and_penalises_cost():
    env = _venv(True, LagrangeConfig(cost_limit=1.0, lr=0.5))
    assert np.allclose(_rollout(env, 4), 4.0)  # lambda = 0: the reward is untouched
    assert env.update() == pytest.approx(4.0)  # two episodes of cost 4 each
    assert env.multiplier == pytest.approx(0.5 * (4.0 - 1.0))
    # Now every costly step pays lambda: reward 1 - 1.5 per step.
    assert np.allclose(_rollout(env, 4), 4 * (1.0 - 1.5))


def test_multiplier_falls_to_zero_when_safe_and_is_bounded():
    env = _venv(False, LagrangeConfig(cost_limit=2.0, lr=1.0, initial=3.0))
    _rollout(env, 4)
    env.update()
    assert env.multiplier == pytest.approx(1.0)  # 3 + 1 * (0 - 2)
    _rollout(env, 4)
    env.update()
    assert env.multiplier == 0.0  # projected onto lambda >= 0
    hot = _venv(True, LagrangeConfig(cost_limit=0.0, lr=100.0, max_multiplier=7.0))
    _rollout(hot, 4)
    hot.update()
    assert hot.multiplier == 7.0


def test_no_episode_ended_holds_the_multiplier():
    env = _venv(True, LagrangeConfig(cost_limit=0.0, lr=1.0, initial=2.0))
    _rollout(env, 3)  # episodes of 4 steps: none ended
    assert env.update() is None
    assert env.multiplier == 2.0
    assert find_lagrangian(env) is env


@pytest.mark.parametrize(
    "kwargs",
    [
        {"cost_limit": -1.0},
        {"lr": float("nan")},
        {"initial": 5.0, "max_multiplier": 1.0},
        {"max_multiplier": float("inf")},
    ],
)
def test_bad_settings_raise(kwargs):
    with pytest.raises(ValueError, match="lagrangian"):
        LagrangeConfig(**kwargs)
    with pytest.raises(ValueError, match="unknown keys"):
        LagrangeConfig.from_dict({"cost_limt": 1.0})
