"""CleanRL's ``ppo_continuous_action.py`` environment chain on the ``module:id`` form.

CleanRL is a set of single-file scripts, not a package: this reproduces the script's
``make_env`` (Gymnasium 1.x spelling: ``TransformObservation`` takes the observation space) in
a fresh interpreter that never imports tether_gym itself, and runs its rollout loop's steps.
"""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.clients

SCRIPT = r"""
import json, sys
import gymnasium as gym
import numpy as np

def make_env(env_id, idx, capture_video, run_name, gamma):
    def thunk():
        if capture_video and idx == 0:
            env = gym.make(env_id, render_mode="rgb_array", **FAST)
            env = gym.wrappers.RecordVideo(env, f"videos/{run_name}")
        else:
            env = gym.make(env_id, **FAST)
        env = gym.wrappers.FlattenObservation(env)
        env = gym.wrappers.RecordEpisodeStatistics(env)
        env = gym.wrappers.ClipAction(env)
        env = gym.wrappers.NormalizeObservation(env)
        env = gym.wrappers.TransformObservation(
            env, lambda obs: np.clip(obs, -10, 10), env.observation_space
        )
        env = gym.wrappers.NormalizeReward(env, gamma=gamma)
        env = gym.wrappers.TransformReward(env, lambda reward: np.clip(reward, -10, 10))
        return env
    return thunk

FAST = json.loads(sys.argv[2])
assert "tether_gym" not in sys.modules
envs = gym.vector.SyncVectorEnv(
    [make_env(sys.argv[1], i, i == 0, "run", 0.99) for i in range(2)]
)
assert isinstance(envs.single_action_space, gym.spaces.Box), "only continuous actions"
obs, _ = envs.reset(seed=1)
episodes, max_abs_obs, max_abs_reward, finite = [], 0.0, 0.0, True
rng = np.random.default_rng(0)
for step in range(25):
    action = rng.normal(0.0, 2.0, size=(2, 2)).astype(np.float32)  # outside [-1, 1]: clipped
    obs, reward, terminations, truncations, infos = envs.step(action)
    finite &= bool(np.isfinite(obs).all() and np.isfinite(reward).all())
    max_abs_obs = max(max_abs_obs, float(np.abs(obs).max()))
    max_abs_reward = max(max_abs_reward, float(np.abs(reward).max()))
    if "episode" in infos:
        for i in np.flatnonzero(infos["_episode"]):
            episodes.append({"step": step, "env": int(i), "r": float(infos["episode"]["r"][i]),
                             "l": int(infos["episode"]["l"][i])})
envs.close()
print(json.dumps({"obs_shape": list(obs.shape), "finite": finite, "max_abs_obs": max_abs_obs,
                  "max_abs_reward": max_abs_reward, "episodes": episodes,
                  "imported": "tether_gym" in sys.modules}))
"""


@pytest.mark.parametrize("env_id", ["tether_gym:tether_gym/Deploy-v2",
                                    "tether_gym:tether_gym/Retrieve-v2"])  # fmt: skip
def test_ppo_continuous_action_env_chain(run_python, tmp_path, fast, env_id):
    (tmp_path / "cleanrl_env.py").write_text(SCRIPT)
    out = run_python(["cleanrl_env.py", env_id, json.dumps(fast)], cwd=tmp_path).stdout
    res = json.loads(out.strip().splitlines()[-1])
    assert res["imported"], "gym.make('tether_gym:...') did not import tether_gym"
    assert res["obs_shape"] == [2, 23] and res["finite"]
    assert 0.0 < res["max_abs_obs"] <= 10.0 and res["max_abs_reward"] <= 10.0
    # 10-step episodes: each env ends at step 9, resets at step 10 (SyncVectorEnv's next-step
    # autoreset) and ends again at step 20; RecordEpisodeStatistics reported each end.
    ends = sorted((e["step"], e["env"]) for e in res["episodes"])
    assert ends == [(9, 0), (9, 1), (20, 0), (20, 1)], res["episodes"]
    assert all(e["l"] == 10 for e in res["episodes"])
    videos = list((tmp_path / "videos" / "run").glob("*.mp4"))
    assert videos, "RecordVideo (capture_video) wrote no video"
