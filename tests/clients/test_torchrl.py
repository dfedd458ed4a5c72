"""TorchRL: ``GymEnv`` on the registered id and ``GymWrapper`` on the native vector env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the ids)

pytestmark = pytest.mark.clients

torch = pytest.importorskip("torch")


@pytest.mark.parametrize("env_id", ["tether_gym/Deploy-v2", "tether_gym/Retrieve-v2"])
def test_gym_env_passes_check_env_specs(env_id, fast):
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv(env_id, **fast)
    assert env.observation_spec["observation"].shape == (23,)
    assert env.action_spec.shape == (2,)
    assert float(env.action_spec.space.low.min()) == -1.0
    check_env_specs(env, seed=0)
    td = env.rollout(15)  # stops at the 10-step episode's end
    assert td.batch_size == (10,) and bool(td["next", "truncated"][-1])
    assert td["next", "reward"].dtype == torch.float32
    env.close()


def test_gym_wrapper_on_the_native_vector_env_same_step(fast):
    """TorchRL refuses next-step autoreset; with SameStep the done step's next observation is
    the episode's last one and the info reader carries the info terms (batched)."""
    from torchrl.envs import GymWrapper
    from torchrl.envs.libs.gym import default_info_dict_reader
    from torchrl.envs.utils import check_env_specs

    n = 3
    vec = gym.make_vec("tether_gym/Deploy-v2", num_envs=n, vectorization_mode="vector_entry_point",
                       autoreset_mode="SameStep", **fast)  # fmt: skip
    env = GymWrapper(vec)
    assert env.batch_size == (n,)
    env.set_info_dict_reader(default_info_dict_reader())  # every info term, specs from a step
    check_env_specs(env, seed=0)
    env.set_seed(5)

    def zero_policy(td):
        td["action"] = torch.zeros(n, 2)
        return td

    td = env.rollout(15, policy=zero_policy, break_when_any_done=False)
    assert td.batch_size == (n, 15)

    single = gym.make("tether_gym/Deploy-v2", **fast)
    obs = [single.reset(seed=5)[0]]
    for _ in range(10):
        o, *_, info = single.step(np.zeros(2, np.float32))
        obs.append(o)
    reset_obs, _ = single.reset()
    done = td["next", "done"][0].squeeze(-1)
    assert done.nonzero().flatten().tolist() == [9]
    np.testing.assert_array_equal(td["observation"][0, 0].numpy(), obs[0])
    np.testing.assert_array_equal(td["next", "observation"][0, 9].numpy(), obs[10])
    np.testing.assert_array_equal(td["observation"][0, 10].numpy(), reset_obs)
    assert td["next", "altitude_m"].shape == (n, 15)
    assert td["next", "altitude_m"][0, 9].item() == info["altitude_m"]
    assert td["next", "is_success"].dtype == torch.bool
    assert td["next", "tensions_n"].shape == (n, 15, 4)
    env.close()
