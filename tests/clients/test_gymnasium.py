"""Gymnasium's own wrappers that need more than the core install (moviepy)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the ids)

pytestmark = pytest.mark.clients


def test_record_video_writes_an_episode(tmp_path, fast):
    env = gym.make("tether_gym/Deploy-v2", render_mode="rgb_array", **fast)
    folder = tmp_path / "videos"
    env = gym.wrappers.RecordVideo(env, str(folder), episode_trigger=lambda e: True)
    env.reset(seed=0)
    done = False
    while not done:
        *_, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        done = terminated or truncated
    env.close()
    videos = sorted(folder.glob("*.mp4"))
    assert [v.name for v in videos] == ["rl-video-episode-0.mp4"]
    assert videos[0].stat().st_size > 1000


def test_time_aware_observation(fast):
    env = gym.wrappers.TimeAwareObservation(gym.make("tether_gym/Deploy-v2", **fast))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (24,)
    obs, *_ = env.step(np.zeros(2, np.float32))
    assert obs[-1] == 1
