"""RLlib: one PPO iteration with a remote env runner.

ray[rllib] pins an older Gymnasium (1.2.2), so it is not in the ``clients`` extra: the test
skips without ray; run it in a virtual environment of its own (see the README). The runner
processes do not import tether_gym, so RLlib gets the ``module:id`` form.
"""

from __future__ import annotations

import os

import pytest

pytestmark = pytest.mark.clients


def test_ppo_one_iteration_with_one_env_runner(fast):
    pytest.importorskip("ray.rllib", reason="ray[rllib] is not installed (see the README)")
    import ray
    from ray.rllib.algorithms.ppo import PPOConfig

    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report from a test
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        config = (
            PPOConfig()
            .environment("tether_gym:tether_gym/Deploy-v2", env_config=fast)
            .env_runners(num_env_runners=1, rollout_fragment_length=32)
            .training(train_batch_size=64, minibatch_size=32, num_epochs=1)
        )
        algo = config.build_algo()
        result = algo.train()
        algo.stop()
    finally:
        ray.shutdown()
    runners = result["env_runners"]
    assert runners["num_env_steps_sampled"] >= 64
    assert runners["num_episodes"] >= 1  # 10-step episodes
    assert "learners" in result
