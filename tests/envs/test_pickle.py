"""Pickling (what multiprocessing vector envs need) and stable-baselines3's SubprocVecEnv."""

from __future__ import annotations

import os
import pickle

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import SubprocVecEnv

DEPLOY = "tether_gym/Deploy-v2"
FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def _parent_threading_layer() -> str | None:
    """Step a single env and a large batch here (as a training script does before it forks)
    and return the numba threading layer that the compiled kernel then initialised, if any."""
    env = gym.make(DEPLOY, **FAST)
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))
    env.close()
    big = gym.make_vec(DEPLOY, num_envs=64, vectorization_mode="vector_entry_point", **FAST)
    big.reset(seed=0)
    big.step(np.zeros((64, 2), np.float32))
    big.close()
    try:
        import numba

        return numba.threading_layer()
    except (ImportError, ValueError):  # no numba, or no parallel region run
        return None


FORK_UNSAFE = _parent_threading_layer() == "omp"
FORK_BUG = (
    "numba is on the GNU OpenMP threading layer (NUMBA_THREADING_LAYER=omp set by the user; "
    "tether_gym selects the fork-safe workqueue layer otherwise): a fork()ed child that starts "
    "threads again is killed by libgomp"
)


def env_factory(**options):
    """An env constructor for subprocesses; the ``tether_gym:`` prefix imports the package
    in a fresh (spawned / forkserver) child, where nothing has registered the ids yet."""
    return lambda: gym.make("tether_gym:tether_gym/Deploy-v2", **options)


def make_deploy_fast():
    return gym.make("tether_gym:tether_gym/Deploy-v2", **FAST)


@pytest.mark.parametrize("env_id", [DEPLOY, "tether_gym/Retrieve-v2"])
def test_fresh_env_pickles(env_id):
    env = gym.make(env_id, **FAST)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.spec == env.spec
    assert clone.unwrapped.task.config == env.unwrapped.task.config
    obs, _ = clone.reset(seed=0)
    ref, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, ref)
    a = np.array([0.5, -1.0], np.float32)
    np.testing.assert_array_equal(clone.step(a)[0], env.step(a)[0])


def test_mid_episode_pickle_continues_bit_for_bit(action_rng, assert_obs_equal, assert_info_equal):
    options = {**FAST, "gusts": True, "wind_percentile": (75, 90, 95)}
    env = gym.make(DEPLOY, **options)
    env.reset(seed=8)
    for _ in range(3):
        env.step(action_rng.uniform(-1, 1, 2).astype(np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for k in range(9):  # through the truncation at 100 s and into a new episode
        a = action_rng.uniform(-1, 1, 2).astype(np.float32)
        out_a, out_b = env.step(a), clone.step(a)
        assert_obs_equal(out_a[0], out_b[0], f"step {k}")
        assert out_a[1:4] == out_b[1:4], f"step {k}: {out_a[1:4]} vs {out_b[1:4]}"
        assert_info_equal(out_a[4], out_b[4], f"step {k}")
        if out_a[2] or out_a[3]:
            break
    assert out_a[3], f"expected a truncation after 10 steps, stopped at {k}"
    # The generator travelled too: unseeded resets of both draw the same episode.
    obs_a, info_a = env.reset()
    obs_b, info_b = clone.reset()
    assert_obs_equal(obs_a, obs_b, "reset after unpickling")
    assert_info_equal(info_a, info_b, "reset after unpickling")


def test_rgb_renderer_does_not_block_pickling():
    env = gym.make(DEPLOY, render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    frame = env.render()
    clone = pickle.loads(pickle.dumps(env))
    assert clone.render().shape == frame.shape
    env.close()
    clone.close()


def test_sb3_subproc_vec_env_default_start_method():
    vec = SubprocVecEnv([env_factory(**FAST) for _ in range(2)])
    try:
        vec.seed(4)
        obs = vec.reset()
        assert obs.shape == (2, 23) and obs.dtype == np.float32, (obs.shape, obs.dtype)
        # Sub-process i plays the single env seeded 4 + i.
        for i in range(2):
            ref, _ = gym.make(DEPLOY, **FAST).reset(seed=4 + i)
            np.testing.assert_array_equal(obs[i], ref, err_msg=f"env {i}")
        dones = 0
        for _ in range(10):
            obs, rew, done, infos = vec.step(np.tile([0.6, -1.0], (2, 1)).astype(np.float32))
            assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
            dones += int(done.sum())
        assert dones == 2, f"expected both 10-step episodes to end, got {dones} dones"
        assert all(info["TimeLimit.truncated"] for info in infos), infos
        assert all("terminal_observation" in info for info in infos)
    finally:
        vec.close()


@pytest.mark.xfail(FORK_UNSAFE, strict=True, reason=FORK_BUG)
def test_sb3_subproc_vec_env_fork():
    """fork() after this process has stepped an env (see _parent_threading_layer)."""
    vec = SubprocVecEnv([make_deploy_fast, make_deploy_fast], start_method="fork")
    try:
        obs = vec.reset()
        assert obs.shape == (2, 23)
        obs, rew, done, infos = vec.step(np.zeros((2, 2), np.float32))
        assert obs.shape == (2, 23) and rew.shape == (2,) and not done.any()
        assert all("cost" in info for info in infos)
    finally:
        vec.close()


def _async_vs_sync(context: str | None):
    kwargs = {} if context is None else {"context": context}
    options = {**FAST, "gusts": True}
    async_vec = gym.make_vec(
        DEPLOY, num_envs=2, vectorization_mode="async", vector_kwargs=kwargs, **options
    )
    sync_vec = gym.make_vec(DEPLOY, num_envs=2, vectorization_mode="sync", **options)
    try:
        obs_a, _ = async_vec.reset(seed=6)
        obs_s, _ = sync_vec.reset(seed=6)
        np.testing.assert_array_equal(obs_a, obs_s)
        for k in range(3):
            actions = np.array([[0.5, -1.0], [-0.3, 0.2]], np.float32)
            out_a, out_s = async_vec.step(actions), sync_vec.step(actions)
            np.testing.assert_array_equal(out_a[0], out_s[0], err_msg=f"step {k}")
            np.testing.assert_array_equal(out_a[1], out_s[1], err_msg=f"step {k}")
    finally:
        async_vec.close(terminate=True)  # no waiting on a child that died
        sync_vec.close()


def test_gymnasium_async_vector_env_spawn():
    _async_vs_sync("spawn")


@pytest.mark.xfail(FORK_UNSAFE, strict=True, reason=FORK_BUG)
def test_gymnasium_async_vector_env_default_context():
    """Gymnasium's AsyncVectorEnv forks by default on Linux (Python < 3.14)."""
    _async_vs_sync(None)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
def test_forked_child_can_step_a_threaded_batch_after_the_parent_did():
    """After the parent ran the threaded kernel, a forked child can run it too."""
    big = gym.make_vec(DEPLOY, num_envs=64, vectorization_mode="vector_entry_point", **FAST)
    big.reset(seed=0)
    big.step(np.zeros((64, 2), np.float32))
    pid = os.fork()
    if pid == 0:  # pragma: no cover - runs in the child
        try:
            child = gym.make_vec(
                DEPLOY, num_envs=64, vectorization_mode="vector_entry_point", **FAST
            )
            child.reset(seed=1)
            child.step(np.zeros((64, 2), np.float32))
        finally:
            os._exit(0)
    _, status = os.waitpid(pid, 0)
    assert status == 0, f"forked child died with status {status} (threading layer problem)"
    big.close()
