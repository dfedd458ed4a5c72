"""stable-baselines3's tooling on the adapter with the project's training chain, moviepy
installed (tests/envs/test_sb3_adapter.py covers the adapter's API without it)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

pytestmark = pytest.mark.clients


def test_vec_video_recorder_writes_a_video(tmp_path, fast):
    import moviepy  # noqa: F401  (VecVideoRecorder needs it)
    from stable_baselines3.common.vec_env import VecVideoRecorder

    from tether_gym.envs import make_sb3_vec_env

    vec = make_sb3_vec_env("deploy", 2, render_mode="rgb_array", **fast)
    rec = VecVideoRecorder(vec, str(tmp_path), record_video_trigger=lambda s: s == 0,
                           video_length=5, name_prefix="tether")  # fmt: skip
    rec.seed(0)
    rec.reset()
    for _ in range(7):
        rec.step(np.zeros((2, 2), np.float32))
    rec.close()
    videos = sorted(tmp_path.glob("tether*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000


def test_eval_callback_env_method_and_pickle_on_the_training_chain(tmp_path, fast):
    """PPO on agents.training's chain (adapter, VecMonitor, residual, dropped time_left,
    VecNormalize) with an EvalCallback on the same chain; the adapter under it pickles."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback

    from agents.training import make_env

    norm = {"gamma": 0.99, "norm_obs": True, "norm_reward": True}
    residual = {"name": "tension-limited", "kwargs": {}}
    train = make_env("deploy", 2, fast, ["time_left"], norm, seed=0, residual=residual)
    evaluation = make_env("deploy", 1, fast, ["time_left"], norm, training=False,
                          residual=residual)  # fmt: skip
    model = PPO("MlpPolicy", train, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    callback = EvalCallback(evaluation, eval_freq=8, n_eval_episodes=2, warn=False,
                            best_model_save_path=str(tmp_path))  # fmt: skip
    model.learn(48, callback=callback)
    assert np.isfinite(callback.last_mean_reward) and (tmp_path / "best_model.zip").is_file()
    assert train.observation_space.shape == (22,)
    assert train.env_method("get_wrapper_attr", "render_mode") == [None, None]
    assert train.get_attr("np_random_seed") == [0, 1]

    adapter = train.unwrapped
    clone = pickle.loads(pickle.dumps(adapter))
    actions = np.full((2, 2), 0.1, np.float32)
    for _ in range(3):
        a, b = adapter.step(actions), clone.step(actions)
        np.testing.assert_array_equal(a[0], b[0])
        np.testing.assert_array_equal(a[1], b[1])
    evaluation.close()
    train.close()
