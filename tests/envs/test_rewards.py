"""Reward scaling with the control interval, and the retrieval time limit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
import tether_gym  # noqa: F401
from tether_gym.tasks.base import RewardWeights, TaskConfig


@pytest.mark.parametrize("interval", [5.0, 10.0, 20.0])
def test_penalties_are_capped_and_normalised_by_the_step_count(interval):
    """Slow pay-out with 12 km out in the 95th-percentile wind overloads the cable: each step's
    tension and dynamic-pressure penalties equal the documented capped excess x weight / N,
    N = time limit / interval, and the time cost is -time / N."""
    env = gym.make(
        "tether_gym/Deploy-v2",
        wind_percentile=95,
        control_interval_s=interval,
        max_episode_s=3000,
        initial_cable_length_m=12000.0,
    )
    env.reset(seed=0)
    w, t = RewardWeights(), TaskConfig().tension_threshold
    q_lim = TaskConfig().dynamic_pressure_limit_pa
    n = 3000 / interval
    assert env.unwrapped.task.config.max_steps == n
    seen_tension = seen_q = False
    for _ in range(int(n)):
        _o, _r, term, trunc, info = env.step(np.array([0.05, -1.0], np.float32))
        excess = min(max(info["tension_ratio_peak"] - t, 0.0) / (1.0 - t), 1.0)
        want_t = -w.tension * excess**2 / n
        q_excess = min(max(info["dynamic_pressure_pa"] / q_lim - 1.0, 0.0), 1.0)
        want_q = -w.dynamic_pressure * q_excess / n
        assert info["reward_tension"] == pytest.approx(want_t, rel=1e-12, abs=1e-15)
        assert info["reward_dynamic_pressure"] == pytest.approx(want_q, rel=1e-12, abs=1e-15)
        assert info["reward_time"] == pytest.approx(-w.time / n, rel=1e-12)
        seen_tension |= want_t < 0.0
        seen_q |= want_q < 0.0
        if term or trunc:
            break
    assert seen_tension and seen_q, "the episode never reached the penalised region"


def test_reward_options_are_checked():
    for options, name in (
        ({"gamma": 0.0}, "gamma"),
        ({"gamma": 1.5}, "gamma"),
        ({"station_window_s": -1.0}, "station_window_s"),
        ({"reward_weights": {"time": -1}}, "reward_weights.time"),
    ):
        with pytest.raises(ValueError, match=name):
            gym.make("tether_gym/Deploy-v2", **options)
    assert RewardWeights().margin() == 130.0 and RewardWeights().budget == 70.0


def test_returns_do_not_depend_on_the_interval():
    """The same constant-rate launch at 5 s and 10 s intervals: the tension penalty summed over
    the episode agrees within a few per cent (the physics is the same; only sampling differs)."""
    totals = {}
    for interval in (5.0, 10.0):
        env = gym.make(
            "tether_gym/Deploy-v2",
            wind_percentile=90,
            control_interval_s=interval,
            max_episode_s=4000,
        )
        env.reset(seed=0)
        total = 0.0
        while True:
            _o, _r, term, trunc, info = env.step(np.array([4.0 / 15.0, -1.0], np.float32))
            total += info["reward_tension"]
            if term or trunc:
                break
        totals[interval] = total
    assert totals[10.0] < 0.0
    assert totals[5.0] == pytest.approx(totals[10.0], rel=0.05), totals


def test_retrieval_limit_fits_the_papers_slowest_retrieval():
    """The paper's slow retrieval (0.25 m/s, 20 % of the helium valved) ends in success before
    the default 150,000 s limit in the 75-percentile wind."""
    assert TaskConfig(task="retrieve").episode_seconds == 150_000.0
    env = gym.make("tether_gym/Retrieve-v2", wind_percentile=75)
    obs, info = env.reset(seed=0)
    agent = agents.make_agent("constant-slow", "retrieve")
    agent.reset(seed=0)
    while True:
        obs, _r, term, trunc, info = env.step(agent.act(obs))
        if term or trunc:
            break
    assert info["is_success"] and not trunc, info["time_s"]
    assert 100_000.0 < info["time_s"] < 150_000.0


def test_time_limit_counts_steps_without_drift():
    """0.1 s steps: the episode truncates after exactly limit / dt steps (time = steps x dt)."""
    env = gym.make(
        "tether_gym/Deploy-v2",
        control_interval_s=0.1,
        max_episode_s=2000.0,
        initial_cable_length_m=30000.0,
    )
    env.reset(seed=0)
    steps = 0
    while True:
        _o, _r, term, trunc, info = env.step(np.array([0.0, -1.0], np.float32))
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and steps == 20_000, (steps, info["time_s"])
    assert info["time_s"] == pytest.approx(2000.0, abs=1e-9)
