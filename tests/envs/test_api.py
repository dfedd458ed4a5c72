"""The Gymnasium API of Deploy-v2 and Retrieve-v2: checkers, registration, spaces, info,
rewards, input validation and the safety-gymnasium wrapper."""

from __future__ import annotations

import math
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import tether_gym
from tether_gym.envs import INFO_KEYS, SafetyGymnasiumWrapper

DEPLOY = "tether_gym/Deploy-v2"
RETRIEVE = "tether_gym/Retrieve-v2"
FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}
REWARD_TERMS = (
    "reward_progress",
    "reward_tension",
    "reward_dynamic_pressure",
    "reward_helium",
    "reward_break",
    "reward_ground",
    "reward_success",
    "reward_time",
    "reward_cable_on_ground",
)
# Documented step-info entries beyond INFO_KEYS (see the environments' docstrings).
EXTRA_STEP_KEYS = (
    "cost",
    "is_success",
    "diverged",
    "ground_contact",
    "cable_on_ground",
    "wind_percentile",
    "tension_ratio_peak",
    "episode_peak_tension_ratio",
    "winch_rate_mps",
    "vent_rate_kgps",
    "helium_vented_kg",
    "time_s",
    "station_altitude_m",
    "goal_altitude_m",
    "station_time_s",
)


# --------------------------------------------------------------------------- registration


def test_the_builtin_ids_are_registered():
    assert tether_gym.ENV_IDS == (
        DEPLOY,
        RETRIEVE,
        "tether_gym/Station-v2",
        "tether_gym/Mission-v2",
    )
    for env_id in tether_gym.ENV_IDS:
        spec = gym.spec(env_id)
        assert spec.vector_entry_point is not None, f"{env_id} has no vector_entry_point"


@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE, "tether_gym/Station-v2"])
def test_gymnasium_env_checker(env_id):
    # The default configuration (short time limit only), so the checker sees the real spaces.
    env = gym.make(env_id, max_episode_s=50.0)
    with warnings.catch_warnings():
        # The observation Box is unbounded by design; the checker warns about +-inf bounds.
        warnings.filterwarnings("ignore", message=".*infinity.*")
        gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_sb3_env_checker(env_id):
    env = gym.make(env_id, max_episode_s=50.0)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        sb3_check_env(env, warn=True)
    env.close()


def test_gymnasium_checker_with_rgb_render():
    env = gym.make(DEPLOY, render_mode="rgb_array", **FAST)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*infinity.*")
        gym_check_env(env.unwrapped)
    env.close()


def test_make_with_module_prefix_in_a_fresh_interpreter(tmp_path):
    code = (
        "import sys\n"
        "import gymnasium as gym\n"
        "assert 'tether_gym' not in sys.modules, 'tether_gym imported before make'\n"
        "env = gym.make('tether_gym:tether_gym/Deploy-v2', max_episode_s=20, "
        "initial_cable_length_m=5000)\n"
        "obs, info = env.reset(seed=0)\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "obs, r, te, tr, info = env.step(env.action_space.sample())\n"
        "print('OK', type(env.unwrapped).__name__, obs.shape, te, tr)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, f"rc={proc.returncode}\nstdout:{proc.stdout}\nstderr:{proc.stderr}"
    assert "OK DeployEnv (23,) False True" in proc.stdout, proc.stdout


# --------------------------------------------------------------------------- spaces


@pytest.mark.parametrize(
    ("options", "dim"),
    [
        ({}, 23),
        ({"observe_wind_percentile": True}, 24),
        ({"n_links": 5}, 14 + 3 * 5),
        ({"n_links": 1, "observe_wind_percentile": True}, 14 + 3 + 1),
    ],
)
@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_observation_shape_dtype_and_finiteness(env_id, options, dim, action_rng):
    env = gym.make(env_id, **FAST, **options)
    assert env.observation_space.shape == (dim,), (
        f"{options}: observation_space.shape {env.observation_space.shape}, expected ({dim},)"
    )
    assert env.observation_space.dtype == np.float32
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    obs, _ = env.reset(seed=3)
    observations = [obs]
    for _ in range(3):
        obs, *_ = env.step(action_rng.uniform(-1, 1, 2).astype(np.float32))
        observations.append(obs)
    for k, o in enumerate(observations):
        assert isinstance(o, np.ndarray), f"step {k}: observation is {type(o)}"
        assert o.dtype == np.float32, f"step {k}: observation dtype {o.dtype}"
        assert o.shape == (dim,), f"step {k}: observation shape {o.shape}, expected ({dim},)"
        assert np.all(np.isfinite(o)), f"step {k}: non-finite observation {o}"
        assert env.observation_space.contains(o), f"step {k}: observation outside its space"
    env.close()


def test_observation_layout_matches_the_docstring_table():
    n = 3
    env = gym.make(DEPLOY, observe_wind_percentile=True, wind_percentile=90.0, **FAST)
    obs, info = env.reset(seed=0)
    zt = 30_480.0
    assert obs[0] == pytest.approx(info["altitude_m"] / zt, rel=1e-6), "obs[0] altitude / 30480"
    assert obs[1] == pytest.approx(info["downrange_m"] / zt, rel=1e-6), "obs[1] downrange"
    assert obs[4 + 3 * n] == pytest.approx(info["cable_length_m"] / 32_655.6, rel=1e-4), (
        f"obs[{4 + 3 * n}] cable length / drum capacity: {obs[4 + 3 * n]}"
    )
    assert obs[5 + 3 * n] == 0.0, "winch at rest at the start"
    assert obs[9 + 3 * n] == pytest.approx(1.0), "all the helium is left at the start"
    assert obs[12 + 3 * n] == pytest.approx(1.0), "all the time is left at the start"
    assert obs[13 + 3 * n] == pytest.approx(n / 10.0), "number of links / 10"
    assert obs[14 + 3 * n] == pytest.approx((90.0 - 50.0) / 49.0), "wind percentile"
    sin, cos = obs[4 : 4 + n], obs[4 + n : 4 + 2 * n]
    np.testing.assert_allclose(sin**2 + cos**2, 1.0, rtol=1e-5, err_msg="sin^2 + cos^2 of links")
    obs, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    assert obs[12 + 3 * n] == pytest.approx(0.9), f"time left after 10 of 100 s: {obs[12 + 3 * n]}"
    assert obs[5 + 3 * n] == pytest.approx(info["winch_rate_mps"] / 15.0, rel=1e-6)
    assert info["winch_rate_mps"] > 0.0, "a full pay-out command moves the winch"


# --------------------------------------------------------------------------- info and rewards


@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_info_keys_and_reward_is_sum_of_terms(env_id, action_rng):
    env = gym.make(env_id, **FAST)
    _, info = env.reset(seed=1)
    missing = [k for k in INFO_KEYS if k not in info]
    assert not missing, f"reset info lacks {missing}"
    nonzero_terms: set[str] = set()
    for k in range(6):
        a = action_rng.uniform(-1, 1, 2).astype(np.float32)
        if k == 2:
            a[1] = 1.0  # vent: the helium term must show up
        _, reward, _, _, info = env.step(a)
        missing = [key for key in (*INFO_KEYS, *EXTRA_STEP_KEYS, *REWARD_TERMS) if key not in info]
        assert not missing, f"step {k}: info lacks {missing}"
        terms = {key: v for key, v in info.items() if key.startswith("reward_")}
        assert set(terms) == set(REWARD_TERMS), f"reward terms in info: {sorted(terms)}"
        total = math.fsum(terms.values())
        assert abs(reward - total) <= 1e-9, (
            f"step {k}: reward {reward!r} != sum of terms {total!r} ({terms})"
        )
        assert isinstance(reward, float), f"reward is {type(reward)}"
        assert info["cost"] in (0.0, 1.0), f"cost {info['cost']!r}"
        nonzero_terms |= {key for key, v in terms.items() if v != 0.0}
        for key in INFO_KEYS:
            assert np.all(np.isfinite(np.asarray(info[key], dtype=float))), f"{key} not finite"
        assert np.shape(info["tensions_n"]) == np.shape(info["strengths_n"])
    assert {"reward_progress", "reward_helium"} <= nonzero_terms, (
        f"expected progress and venting terms to be exercised, got {sorted(nonzero_terms)}"
    )
    env.close()


def test_cost_follows_cost_threshold():
    """cost is 1 exactly when the step's peak tension ratio reaches cost_threshold."""
    for threshold in (0.01, 0.99):
        env = gym.make(DEPLOY, cost_threshold=threshold, **FAST)
        env.reset(seed=0)
        for k in range(3):
            _, _, _, _, info = env.step(np.array([0.5, -1.0], dtype=np.float32))
            expected = 1.0 if info["tension_ratio_peak"] >= threshold else 0.0
            assert info["cost"] == expected, (
                f"threshold {threshold}, step {k}: peak ratio {info['tension_ratio_peak']:.4f}, "
                f"cost {info['cost']}"
            )
        assert info["cost"] == (1.0 if threshold == 0.01 else 0.0), (
            f"threshold {threshold}: cost {info['cost']} at peak {info['tension_ratio_peak']:.3f}"
        )
        env.close()


def test_cost_threshold_is_inclusive():
    """A threshold equal to the step's peak ratio charges cost; one just above it does not."""
    action = np.array([0.8, -1.0], np.float32)
    ref = gym.make(DEPLOY, **FAST)
    ref.reset(seed=0)
    peak = ref.step(action)[4]["tension_ratio_peak"]
    assert 0.0 < peak < 1.0, f"reference peak ratio {peak}"
    for threshold, expected in ((peak, 1.0), (peak * (1 + 1e-9), 0.0), (peak * 0.99, 1.0)):
        env = gym.make(DEPLOY, cost_threshold=threshold, **FAST)
        env.reset(seed=0)
        info = env.step(action)[4]
        assert info["tension_ratio_peak"] == peak
        assert info["cost"] == expected, (
            f"cost {info['cost']} with threshold {threshold!r} and peak ratio {peak!r}"
        )


# --------------------------------------------------------------------------- input errors


@pytest.fixture
def fast_env():
    env = gym.make(DEPLOY, **FAST)
    env.reset(seed=0)
    yield env
    env.close()


@pytest.mark.parametrize(
    "action",
    [[np.nan, 0.0], [0.0, np.nan], [np.inf, 0.0], [0.0, -np.inf]],
    ids=["nan-winch", "nan-vent", "inf-winch", "-inf-vent"],
)
def test_non_finite_action_raises(fast_env, action):
    with pytest.raises(ValueError, match=r"finite") as err:
        fast_env.unwrapped.step(np.array(action, dtype=np.float32))
    assert "[-1, 1]" in str(err.value), f"message gives no range: {err.value}"


@pytest.mark.parametrize(
    "action",
    [np.zeros(3, np.float32), np.float32(0.5), 0.5, np.zeros((1, 2)), np.zeros((2, 2)), []],
    ids=["shape3", "np-scalar", "py-scalar", "shape1x2", "shape2x2", "empty"],
)
def test_wrong_shape_action_raises(fast_env, action):
    with pytest.raises(ValueError, match=r"\(2,\)"):
        fast_env.unwrapped.step(action)


def test_non_numeric_action_raises(fast_env):
    with pytest.raises(TypeError, match="action must hold real numbers"):
        fast_env.unwrapped.step(["fast", "slow"])


def test_step_before_reset_raises():
    env = gym.make(DEPLOY, **FAST).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))


@pytest.mark.parametrize(
    ("options", "name"),
    [
        ({"wind_percentile": 120}, "wind_percentile"),
        ({"wind_percentile": 10}, "wind_percentile"),
        ({"wind_percentile": (75, 120)}, "wind_percentile"),
        ({"wind_percentile": ()}, "wind_percentile"),
        ({"wind_percentile_range": (90, 60)}, "wind_percentile_range"),
        ({"n_links": 0}, "n_links"),
        ({"n_links": 2.5}, "n_links"),
        ({"control_interval_s": -1}, "control_interval_s"),
        ({"control_interval_s": 0}, "control_interval_s"),
        ({"initial_helium": 0.1}, "initial_helium"),
        ({"max_episode_s": 0}, "max_episode_s"),
        ({"cost_threshold": 0}, "cost_threshold"),
        ({"tension_threshold": 1.0}, "tension_threshold"),
        ({"dynamic_pressure_limit_pa": -5}, "dynamic_pressure_limit_pa"),
        ({"initial_cable_length_m": 1}, "initial_cable_length_m"),
        ({"reward_weights": {"progress": -1}}, "reward_weights.progress"),
    ],
)
@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_constructor_options_out_of_range_raise(env_id, options, name):
    with pytest.raises(ValueError, match=name):
        gym.make(env_id, **options)


@pytest.mark.filterwarnings("ignore:.*render_mode.*")
@pytest.mark.parametrize("env_id", [DEPLOY, RETRIEVE])
def test_unknown_render_mode_raises(env_id):
    with pytest.raises(ValueError, match="render_mode"):
        gym.make(env_id, render_mode="ascii")


def test_reset_options_out_of_range_raise():
    env = gym.make(DEPLOY, **FAST)
    with pytest.raises(ValueError, match="wind_percentile"):
        env.reset(seed=0, options={"wind_percentile": 120})
    with pytest.raises(ValueError, match="initial_helium"):
        env.reset(seed=0, options={"initial_helium": 3.0})
    env.close()


@pytest.mark.parametrize(
    ("make_kwargs", "reset_options"),
    [({"initial_cable_length_m": 40_000.0}, None), ({}, {"initial_cable_length_m": 5.0})],
    ids=["constructor-above-drum", "reset-option-below-min"],
)
def test_initial_cable_length_error_names_the_option(make_kwargs, reset_options):
    with pytest.raises(ValueError, match="initial_cable_length_m"):
        env = gym.make(DEPLOY, **make_kwargs)
        env.reset(seed=0, options=reset_options)


def test_actions_outside_the_box_are_clipped(assert_obs_equal, assert_info_equal):
    """[5, 5] behaves as [1, 1] and [-7, -3] as [-1, -1], step by step, bit for bit."""
    clipped = gym.make(DEPLOY, **FAST)
    inside = gym.make(DEPLOY, **FAST)
    o1, _ = clipped.reset(seed=5)
    o2, _ = inside.reset(seed=5)
    assert_obs_equal(o1, o2, "reset")
    # 3 steps at +15 m/s command, then 5 at -5 m/s (the winch accelerates at 0.5 m/s^2).
    schedule = [([5.0, 5.0], [1.0, 1.0])] * 3 + [([-7.0, -3.0], [-1.0, -1.0])] * 5
    for k, (big, unit) in enumerate(schedule):
        o1, r1, te1, tr1, i1 = clipped.unwrapped.step(np.array(big))
        o2, r2, te2, tr2, i2 = inside.unwrapped.step(np.array(unit))
        assert_obs_equal(o1, o2, f"step {k} {big} vs {unit}")
        assert (r1, te1, tr1) == (r2, te2, tr2), f"step {k}: {(r1, te1, tr1)} vs {(r2, te2, tr2)}"
        assert_info_equal(i1, i2, f"step {k}")
    assert i1["vent_rate_kgps"] == 0.0, "a vent command of -1 keeps the valve closed"
    assert i1["winch_rate_mps"] < 0.0, f"the winch reels in after five [-1, -1] steps: {i1}"


# --------------------------------------------------------------------------- safety wrapper


@pytest.mark.parametrize("threshold", [0.01, 0.8])
def test_safety_wrapper_six_tuple(threshold, action_rng):
    wrapped = SafetyGymnasiumWrapper(gym.make(DEPLOY, cost_threshold=threshold, **FAST))
    plain = gym.make(DEPLOY, cost_threshold=threshold, **FAST)
    wrapped.reset(seed=2)
    plain.reset(seed=2)
    costs = []
    for k in range(3):
        a = action_rng.uniform(-1, 1, 2).astype(np.float32)
        out = wrapped.step(a)
        assert isinstance(out, tuple) and len(out) == 6, f"step returned {type(out)} {len(out)}"
        obs, reward, cost, terminated, truncated, info = out
        assert isinstance(cost, float), f"cost is {type(cost)}"
        assert cost == info["cost"], f"step {k}: cost {cost} != info['cost'] {info['cost']}"
        p_obs, p_reward, p_te, p_tr, p_info = plain.step(a)
        np.testing.assert_array_equal(obs, p_obs)
        assert (reward, terminated, truncated) == (p_reward, p_te, p_tr)
        assert p_info["cost"] == cost, f"step {k}: unwrapped cost {p_info['cost']} vs {cost}"
        costs.append(cost)
    expected = 1.0 if threshold == 0.01 else 0.0
    assert costs == [expected] * 3, f"cost_threshold {threshold}: costs {costs}"


def test_observation_names_match_the_layout():
    from tether_gym.envs import observation_names

    for n_links, pct in [(1, False), (3, False), (5, True)]:
        env = gym.make("tether_gym/Deploy-v2", n_links=n_links, observe_wind_percentile=pct)
        names = observation_names(n_links, pct)
        obs, info = env.reset(seed=0)
        assert len(names) == env.observation_space.shape[0], (n_links, pct, len(names))
        ratio = info["tensions_n"] / info["strengths_n"]
        assert obs[names.index("tension_ratio_worst")] == np.float32(ratio.max())
        assert obs[names.index("altitude")] == np.float32(info["altitude_m"] / 30480.0)
