"""skrl: ``wrap_env`` recognises the single env and the native vector env as Gymnasium's."""

from __future__ import annotations

import gymnasium as gym
import pytest

import tether_gym  # noqa: F401  (registers the ids)

pytestmark = pytest.mark.clients

torch = pytest.importorskip("torch")


def test_wrap_env_detects_the_single_env(fast):
    from skrl.envs.wrappers.torch import wrap_env
    from skrl.envs.wrappers.torch.gymnasium_envs import GymnasiumWrapper

    env = wrap_env(gym.make("tether_gym/Deploy-v2", **fast))
    assert isinstance(env, GymnasiumWrapper) and env.num_envs == 1
    assert env.observation_space.shape == (23,) and env.action_space.shape == (2,)
    obs, _ = env.reset()
    assert obs.shape == (1, 23) and obs.dtype == torch.float32
    for t in range(10):
        obs, reward, terminated, truncated, _ = env.step(torch.zeros((1, 2)))
        assert reward.shape == terminated.shape == truncated.shape == (1, 1)
        assert bool(truncated.any()) == (t == 9)
    env.close()


@pytest.mark.parametrize("task", ["Deploy", "Retrieve"])
def test_wrap_env_detects_the_native_vector_env(fast, task):
    from skrl.envs.wrappers.torch import wrap_env
    from skrl.envs.wrappers.torch.gymnasium_envs import GymnasiumWrapper

    vec = gym.make_vec(f"tether_gym/{task}-v2", num_envs=3,
                       vectorization_mode="vector_entry_point", autoreset_mode="SameStep",
                       **fast)  # fmt: skip
    env = wrap_env(vec)  # auto-detection ("Unknown wrapper type" before the fix)
    assert isinstance(env, GymnasiumWrapper) and env.num_envs == 3
    assert env.observation_space.shape == (23,)  # the single env's spaces
    obs, _ = env.reset()
    assert obs.shape == (3, 23)
    ends = []
    for t in range(12):
        obs, reward, _, truncated, info = env.step(torch.zeros((3, 2)))
        assert obs.shape == (3, 23) and reward.shape == (3, 1)
        if truncated.any():
            ends.append(t)
    assert ends == [9] and info["altitude_m"].shape == (3,)
    env.close()
