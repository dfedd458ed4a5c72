"""Fuzz of the environments: random options and random action streams, as a new user or an
untrained policy would drive them. Nothing diverges, nothing is NaN or infinite, and no step
both breaks the cable and fails its integration (a failed step is never reported as a break).
No step reports a tension/strength ratio of 1 or more without a break (the three ids, N from 1
to 8, launches run into the drum's end at the top rate, where a lagged Jacobian once gave a
step of T/S 3.5e5 reported as ground contact).

The default run draws a few dozen episodes; ``-m slow`` draws many more.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tether_gym  # noqa: F401

MAX_STEPS = 12


@st.composite
def _case(draw):
    task = draw(st.sampled_from(["Deploy", "Retrieve", "Mission"]))  # Mission: drift, forecast
    options = {
        "n_links": draw(st.sampled_from([1, 2, 3, 5, 10, 20])),
        "control_interval_s": draw(st.sampled_from([0.1, 1.0, 10.0, 60.0, 300.0, 600.0])),
        "wind_percentile": draw(st.sampled_from([50.0, 75.0, 90.0, 95.0, 99.0])),
        "gusts": draw(st.booleans()),
        "observe_wind_percentile": draw(st.booleans()),
        "observe_goal": draw(st.booleans()),
        "observe_forecast_h": draw(st.sampled_from([(), (1.0,), (0.5, 3.0)])),
    }
    if draw(st.booleans()):
        options["initial_cable_length_m"] = draw(st.sampled_from([10.0, 40.0, 500.0, 8000.0]))
    kind = draw(st.sampled_from(["uniform", "extreme", "sticky"]))
    seed = draw(st.integers(0, 2**16))
    return task, options, kind, seed


def _actions(kind: str, rng: np.random.Generator) -> np.ndarray:
    if kind == "uniform":
        return rng.uniform(-1.0, 1.0, (MAX_STEPS, 2))
    if kind == "extreme":  # bang-bang: the largest rates and the valve fully open or shut
        return rng.choice([-1.0, 1.0], (MAX_STEPS, 2))
    a = np.repeat(rng.uniform(-1.0, 1.0, (3, 2)), MAX_STEPS // 3 + 1, axis=0)
    return a[:MAX_STEPS]


def _run(case) -> None:
    task, options, kind, seed = case
    env = gym.make(f"tether_gym/{task}-v2", **options)
    obs, info = env.reset(seed=seed)
    assert np.all(np.isfinite(obs)), (case, obs)
    for a in _actions(kind, np.random.default_rng(seed)):
        obs, reward, terminated, truncated, info = env.step(a.astype(np.float32))
        assert not info["diverged"], f"diverged: {case}"
        assert np.all(np.isfinite(obs)) and np.isfinite(reward), (case, obs, reward)
        assert env.observation_space.contains(obs), (case, obs)
        if options["observe_goal"]:  # the goal offset is the info's altitude above the goal
            offset = (info["altitude_m"] - info["goal_altitude_m"]) / 30_480.0
            offset = offset if np.isfinite(offset) else 0.0  # no goal: reads 0, as NaN does
            at = -1 - len(options["observe_forecast_h"])  # the forecast's leads come after
            assert obs[at] == pytest.approx(offset, rel=1e-5, abs=1e-6), (case, obs[at])
        assert not (info["broken"] and info["diverged"]), case
        assert not (info["broken"] and info["ground_contact"]), case
        for key, value in info.items():
            if isinstance(value, (float, np.floating)):
                assert np.isfinite(value), (case, key, value)
        if terminated or truncated:
            break
    env.close()


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_case())
def test_fuzz_options_and_actions(case):
    _run(case)


@pytest.mark.slow
@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_case())
def test_fuzz_options_and_actions_long(case):
    _run(case)


IDS = (
    "tether_gym/Deploy-v2",
    "tether_gym/Retrieve-v2",
    "tether_gym/Station-v2",
    "tether_gym/Mission-v2",
)
DRUM_M = 32_655.57  # the paper tether's length (just above: a start at the drum's end)


@st.composite
def _overload_case(draw):
    env_id = draw(st.sampled_from(IDS))
    options = {
        "n_links": draw(st.integers(1, 8)),
        "wind_percentile": draw(st.sampled_from([75.0, 90.0, 95.0, 99.0])),
        "gusts": draw(st.booleans()),
        "max_episode_s": 1500.0,
    }
    if env_id.startswith("tether_gym/Deploy") and draw(st.booleans()):
        # near the drum's end: the winch brakes to rest there within the episode
        options["initial_cable_length_m"] = draw(st.sampled_from([29_000.0, 31_500.0]))
    kind = draw(st.sampled_from(["uniform", "extreme", "sticky", "pay-out"]))
    return env_id, options, kind, draw(st.integers(0, 2**16))


def _overload_run(case) -> None:
    env_id, options, kind, seed = case
    env = gym.make(env_id, **options)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    steps = 150
    if kind == "pay-out":
        actions = np.tile([1.0, -1.0], (steps, 1))
    elif kind == "sticky":
        actions = np.repeat(rng.uniform(-1.0, 1.0, (5, 2)), steps // 5, axis=0)
    elif kind == "extreme":
        actions = rng.choice([-1.0, 1.0], (steps, 2))
    else:
        actions = rng.uniform(-1.0, 1.0, (steps, 2))
    for a in actions:
        _obs, _r, terminated, truncated, info = env.step(a.astype(np.float32))
        ratio = max(info["tension_ratio_peak"], info["tension_ratio_max"])
        assert ratio < 1.0 or info["broken"], (case, "T/S >= 1 without a break", ratio, info)
        assert not (info["broken"] and info["ground_contact"]), (case, info)
        assert not info["diverged"], case
        if terminated or truncated:
            assert terminated or not info["broken"], case
            break
    env.close()


def test_the_brake_to_the_tie_down_on_two_links_integrates():
    """The case the long fuzz found (2026-12-22): reeled in at 3.56 m/s with 0.9 kg/s vented,
    the step from 36.9 m of cable, braking to the 10 m tie-down, failed ROS34PW2's six
    halvings and ended the episode ``diverged``. With twelve the whole sequence plays: the
    balloon held at the tie-down for 50 s, then paid out again to 3.4 km."""
    case = ("tether_gym/Deploy-v2",
            {"n_links": 2, "wind_percentile": 90.0, "gusts": False, "max_episode_s": 1500.0},
            "sticky", 1)  # fmt: skip
    env_id, options, _kind, seed = case
    env = gym.make(env_id, **options)
    env.reset(seed=seed)
    actions = np.repeat(np.random.default_rng(seed).uniform(-1.0, 1.0, (5, 2)), 30, axis=0)
    lengths = []
    for a in actions:
        *_, terminated, truncated, info = env.step(a.astype(np.float32))
        assert not info["diverged"], len(lengths)
        lengths.append(info["cable_length_m"])
        if terminated or truncated:
            break
    assert len(lengths) == len(actions)
    assert min(lengths) == pytest.approx(10.0)  # reeled in to the tie-down...
    assert lengths[-1] > 3000.0  # ...and out again


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_overload_case())
def test_no_step_reports_an_overload_without_a_break(case):
    _overload_run(case)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_overload_case())
def test_no_step_reports_an_overload_without_a_break_long(case):
    _overload_run(case)
