"""Episodes end exactly at the time limit, the spec's ``max_episode_steps`` says how many steps
that is (so Gymnasium's time wrappers work), and the observation space has finite bounds."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.wrappers import TimeAwareObservation, TimeLimit

import tether_gym
from tether_gym.envs import DeployEnv, DeployVectorEnv, TaskConfig

DEPLOY, RETRIEVE = tether_gym.ENV_IDS[:2]
ZERO = np.zeros(2, np.float32)


def _wrappers(env) -> list[type]:
    out = []
    while isinstance(env, gym.Wrapper):
        out.append(type(env))
        env = env.env
    return out


@pytest.mark.parametrize(
    ("task", "kwargs", "steps"),
    [
        ("deploy", {}, 2000),
        ("retrieve", {}, 15000),
        ("deploy", {"control_interval_s": 30.0}, 667),  # 20,000 s rounded up to 20,010 s
        ("retrieve", {"control_interval_s": 30.0}, 5000),
        ("deploy", {"max_episode_s": 90.0, "control_interval_s": 30.0}, 3),
        ("deploy", {"max_episode_s": 1.2, "control_interval_s": 0.1}, 12),  # 11.999...98
    ],
)
def test_time_limit_is_a_whole_number_of_steps(task, kwargs, steps):
    tc = TaskConfig(task=task, **kwargs)
    assert tc.max_episode_steps == steps
    assert tc.episode_seconds == pytest.approx(steps * tc.control_interval_s, rel=1e-12)


def test_episode_ends_exactly_at_max_episode_s():
    env = DeployEnv(max_episode_s=60.0, control_interval_s=20.0, initial_cable_length_m=5000.0)
    env.reset(seed=0)
    for k in range(1, 4):
        _, _, terminated, truncated, info = env.step(ZERO)
        assert not terminated
        assert truncated == (k == 3)
    assert info["time_s"] == 60.0


@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_spec_max_episode_steps_follows_the_time_limit(env_id):
    default = gym.make(env_id)
    want = TaskConfig(task="deploy" if env_id == DEPLOY else "retrieve").max_episode_steps
    assert default.spec.max_episode_steps == want
    custom = gym.make(env_id, max_episode_s=500.0, control_interval_s=5.0)
    assert custom.spec.max_episode_steps == 100
    assert custom.unwrapped.spec.max_episode_steps == 100
    assert custom.unwrapped.max_episode_steps == 100
    # The environment truncates itself: no TimeLimit on top to disagree with it.
    assert TimeLimit not in _wrappers(custom)


@pytest.mark.parametrize("kwargs", [{}, {"max_episode_s": 50.0}])
def test_time_aware_observation(kwargs):
    env = TimeAwareObservation(gym.make(DEPLOY, initial_cable_length_m=5000.0, **kwargs))
    steps = env.unwrapped.max_episode_steps
    assert env.max_timesteps == steps == (5 if kwargs else 2000)
    obs, _ = env.reset(seed=0)
    assert obs[-1] == 0.0
    for k in range(1, 6):
        obs, _, terminated, truncated, _ = env.step(ZERO)
        assert obs[-1] == k  # the step count (normalize_time=False)
        if terminated or truncated:
            break
    if kwargs:
        assert truncated and k == steps


def test_sb3_contrib_time_feature_reads_the_spec():
    """sb3-contrib's TimeFeatureWrapper takes max_steps from env.spec.max_episode_steps."""
    tfw = pytest.importorskip("sb3_contrib.common.wrappers").TimeFeatureWrapper
    env = tfw(gym.make(DEPLOY, max_episode_s=50.0))
    assert env._max_steps == 5


def test_vector_spec_max_episode_steps():
    vec = gym.make_vec(DEPLOY, 2, vectorization_mode="vector_entry_point", max_episode_s=50.0)
    assert vec.spec.max_episode_steps == 5 == vec.unwrapped.max_episode_steps


def test_a_max_episode_steps_given_to_make_still_wins():
    env = gym.make(DEPLOY, max_episode_s=100.0, max_episode_steps=4)
    assert env.spec.max_episode_steps == 4
    env.reset(seed=0)
    for _ in range(4):
        *_, truncated, _ = env.step(ZERO)
    assert truncated


@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
@pytest.mark.parametrize("observe", [False, True])
def test_env_checker_gives_no_warnings(env_id, observe):
    env = gym.make(env_id, max_episode_s=100.0, observe_wind_percentile=observe).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_observations_stay_in_the_bounds():
    vec = DeployVectorEnv(
        4, max_episode_s=300.0, wind_percentile=(50, 99), observe_wind_percentile=True
    )
    space = vec.single_observation_space
    assert np.isfinite(space.low).all() and np.isfinite(space.high).all()
    obs, _ = vec.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):
        for o in obs:
            assert space.contains(o), (o, space.low, space.high)
        obs, *_ = vec.step(rng.uniform(-1, 1, (4, 2)).astype(np.float32))
