"""The stable-baselines3 adapter as SB3's tooling uses it: an importable, picklable VecEnv class
with frames (VecVideoRecorder), per-env attributes and methods, and EvalCallback's type check."""

from __future__ import annotations

import pickle
import sys
import types
import warnings

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import VecEnv, VecVideoRecorder

from tether_gym.envs import SB3VecEnv, make_sb3_vec_env

FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def test_module_level_class_isinstance_and_import():
    from tether_gym.envs.sb3 import SB3VecEnv as direct

    vec = make_sb3_vec_env("retrieve", 2, **FAST)
    assert direct is SB3VecEnv and type(vec) is SB3VecEnv
    assert isinstance(vec, SB3VecEnv) and isinstance(vec, VecEnv)
    assert isinstance(make_sb3_vec_env("deploy", 1), type(vec))  # one class for every task
    assert vec.task.config.task == "retrieve"
    vec.close()


@pytest.mark.parametrize(
    "dumps, loads", [(pickle.dumps, pickle.loads), (cloudpickle.dumps, pickle.loads)]
)
def test_pickle_round_trip_continues_the_episodes(dumps, loads, action_rng):
    vec = make_sb3_vec_env("deploy", 3, render_mode="rgb_array", **FAST)
    vec.seed(7)
    vec.reset()
    vec.get_images()  # a renderer with cached pixels must not block pickling
    for _ in range(4):
        vec.step(action_rng.uniform(-1, 1, (3, 2)).astype(np.float32))
    clone = loads(dumps(vec))
    assert type(clone) is SB3VecEnv and clone.render_mode == "rgb_array"
    for t in range(10):  # across the episodes' ends (10-step episodes)
        actions = action_rng.uniform(-1, 1, (3, 2)).astype(np.float32)
        a, b = vec.step(actions), clone.step(actions)
        for name, x, y in zip(("obs", "reward", "done"), a[:3], b[:3], strict=True):
            np.testing.assert_array_equal(x, y, err_msg=f"step {t} {name}")
        assert [sorted(i) for i in a[3]] == [sorted(i) for i in b[3]], f"step {t} info keys"
    frames = clone.get_images()
    assert len(frames) == 3 and frames[0].shape == (540, 960, 3)
    vec.close()
    clone.close()


def test_frames_render_mode_and_video_recorder(tmp_path, monkeypatch):
    vec = make_sb3_vec_env("deploy", 2, render_mode="rgb_array", **FAST)
    assert vec.render_mode == "rgb_array" and vec.metadata["render_fps"] == 10
    vec.seed(0)
    vec.reset()
    frames = vec.get_images()
    assert len(frames) == 2 and all(
        f.shape == (540, 960, 3) and f.dtype == np.uint8 for f in frames
    )
    assert vec.env_method("render", indices=[1])[0].shape == (540, 960, 3)
    tiled = vec.render()  # SB3 tiles the sub-envs' frames
    assert isinstance(tiled, np.ndarray) and tiled.ndim == 3 and tiled.size >= 2 * frames[0].size

    try:
        import moviepy  # noqa: F401

        have_moviepy = True
    except ImportError:  # VecVideoRecorder refuses to start without it: stand in for it
        monkeypatch.setitem(sys.modules, "moviepy", types.ModuleType("moviepy"))
        have_moviepy = False
    rec = VecVideoRecorder(
        vec, str(tmp_path), record_video_trigger=lambda s: s == 0, video_length=4
    )
    assert rec.frames_per_sec == 10
    rec.reset()
    for _ in range(3 if not have_moviepy else 6):
        rec.step(np.zeros((2, 2), np.float32))
    if have_moviepy:
        rec.close()
        assert list(tmp_path.glob("*.mp4")), "no video written"
    else:  # frames captured (writing them needs moviepy)
        assert len(rec.recorded_frames) == 4, len(rec.recorded_frames)
        assert rec.recorded_frames[0].shape == tiled.shape
        rec.recorded_frames, rec.recording = [], False
        rec.close()


def test_no_render_mode_gives_no_images():
    vec = make_sb3_vec_env("deploy", 2, **FAST)
    assert vec.render_mode is None
    with pytest.warns(UserWarning, match="rgb_array"):
        assert vec.get_images() == [None, None]
    with pytest.raises(ValueError, match="render_mode"):
        make_sb3_vec_env("deploy", 2, render_mode="human")


def test_get_attr_set_attr_env_method_env_is_wrapped():
    from stable_baselines3.common.monitor import Monitor

    vec = make_sb3_vec_env("deploy", 3, **FAST)
    vec.seed(3)
    vec.reset()
    single = gym.make("tether_gym/Deploy-v2", **FAST)
    single.reset(seed=4)
    gen = vec.get_attr("np_random", indices=[1])[0]
    assert gen.bit_generator.state == single.unwrapped.np_random.bit_generator.state
    assert vec.get_attr("np_random_seed") == [3, 4, 5]
    assert vec.get_attr("render_mode") == [None] * 3
    assert vec.get_attr("observation_space", indices=0) == [vec.observation_space]
    assert vec.env_method("get_wrapper_attr", "render_mode", indices=[0, 2]) == [None, None]
    assert vec.env_method("has_wrapper_attr", "np_random") == [True] * 3
    assert vec.env_method("render") == [None] * 3  # no render mode
    vec.set_attr("np_random", np.random.default_rng(1), indices=[2])
    assert vec.get_attr("np_random_seed") == [3, 4, -1]
    vec.set_attr("render_mode", None)  # a shared attribute, set for all
    with pytest.raises(ValueError, match="shared"):
        vec.set_attr("render_mode", "rgb_array", indices=[0])
    with pytest.raises(AttributeError, match="batched"):
        vec.env_method("reset")
    with pytest.raises(AttributeError):
        vec.get_attr("no_such_attribute")
    assert vec.env_is_wrapped(Monitor) == [False] * 3
    vec.close()


def test_eval_callback_sees_train_and_eval_envs_of_the_same_type():
    """EvalCallback warns when ``isinstance(train_env, type(eval_env))`` fails (it did: the
    factory made a new class per call). ``warn=False`` silences only its Monitor advice."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import EvalCallback

    train = make_sb3_vec_env("deploy", 2, **FAST)
    evaluation = make_sb3_vec_env("deploy", 1, **FAST)
    model = PPO("MlpPolicy", train, n_steps=16, batch_size=16, n_epochs=1, seed=0, device="cpu")
    callback = EvalCallback(evaluation, eval_freq=8, n_eval_episodes=1, warn=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model.learn(32, callback=callback)
    messages = [str(w.message) for w in caught]
    assert not [m for m in messages if "same type" in m], messages
    assert np.isfinite(callback.last_mean_reward), "no evaluation ran"
    evaluation.close()
    train.close()


def test_making_gymnasium_envs_does_not_import_sb3(tmp_path):
    import os
    import subprocess
    from pathlib import Path

    import tether_gym

    # The checkout under test, whichever one the editable install points at.
    root = str(Path(tether_gym.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}

    code = (
        "import sys, gymnasium as gym, tether_gym\n"
        "gym.make('tether_gym/Deploy-v2')\n"
        "gym.make_vec('tether_gym/Deploy-v2', 2, vectorization_mode='vector_entry_point')\n"
        "import tether_gym.envs\n"
        "print(tether_gym.__file__)\n"
        "print(sorted(m for m in ('stable_baselines3', 'torch') if m in sys.modules))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    where, loaded = proc.stdout.strip().splitlines()
    assert where == tether_gym.__file__, (where, tether_gym.__file__)
    assert loaded == "[]", loaded
