"""Whole launch episodes through the environment: the paper's findings as env outcomes.

(a) paying out at a constant 10 m/s in the 75-percentile wind reaches station;
(b) paying out at 2 m/s in the 90-percentile wind holds the balloon in the jet and breaks the
    cable at the winch;
(c) launching with 50 % excess helium in the 95-percentile wind breaks the cable even at 10 m/s.
Every step also checks that the reward is the sum of its terms and that cost follows the ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np
import pytest

DEPLOY = "tether_gym/Deploy-v2"
TARGET_M = 30_480.0
BREAK_PENALTY = 100.0
SUCCESS_BONUS = 100.0


@dataclass
class Episode:
    options: dict
    winch_mps: float
    steps: int = 0
    terminated: bool = False
    truncated: bool = False
    ret: float = 0.0
    last_reward: float = 0.0
    info: dict = field(default_factory=dict)
    cost_steps: int = 0
    max_sum_error: float = 0.0
    cost_errors: list = field(default_factory=list)

    def summary(self) -> str:
        i = self.info
        return (
            f"{self.options} at {self.winch_mps} m/s: {self.steps} steps, t = {i['time_s']:.0f} s, "
            f"altitude {i['altitude_m']:.0f} m, cable {i['cable_length_m']:.0f} m, "
            f"peak ratio {i['episode_peak_tension_ratio']:.3f}, broken {i['broken']}, "
            f"success {i['is_success']}, terminated {self.terminated}, "
            f"truncated {self.truncated}, return {self.ret:.2f}, cost steps {self.cost_steps}"
        )


def run_launch(winch_mps: float, **options) -> Episode:
    env = gym.make(DEPLOY, **options)
    env.reset(seed=0)
    ep = Episode(options=options, winch_mps=winch_mps)
    action = np.array([winch_mps / 15.0, -1.0], dtype=np.float32)
    threshold = env.unwrapped.task.config.cost_threshold
    while True:
        _, reward, terminated, truncated, info = env.step(action)
        ep.steps += 1
        ep.ret += reward
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        ep.max_sum_error = max(ep.max_sum_error, abs(reward - math.fsum(terms)))
        expected_cost = 1.0 if info["tension_ratio_peak"] >= threshold else 0.0
        if info["cost"] != expected_cost:
            ep.cost_errors.append((ep.steps, info["cost"], info["tension_ratio_peak"]))
        ep.cost_steps += int(info["cost"])
        if terminated or truncated:
            break
    ep.terminated, ep.truncated, ep.last_reward, ep.info = terminated, truncated, reward, info
    print(ep.summary())
    env.close()
    return ep


@pytest.fixture(scope="module")
def nominal_launch() -> Episode:
    return run_launch(10.0)


@pytest.fixture(scope="module")
def slow_launch_90() -> Episode:
    # 32.7 km at 2 m/s takes ~16,000 s; the balloon reaches the jet after the default 7,200 s
    # limit, so the limit is lifted to let the episode end the physical way.
    return run_launch(2.0, wind_percentile=90.0, max_episode_s=12_000.0)


@pytest.fixture(scope="module")
def excess_helium_95() -> Episode:
    return run_launch(10.0, wind_percentile=95.0, initial_helium=1.5)


def test_constant_10_mps_launch_reaches_station(nominal_launch: Episode):
    ep, i = nominal_launch, nominal_launch.info
    s = ep.summary()
    assert ep.terminated and not ep.truncated, f"launch did not terminate: {s}"
    assert i["is_success"], f"no success: {s}"
    assert not i["broken"] and not i["diverged"], f"cable broke or diverged: {s}"
    assert i["episode_peak_tension_ratio"] < 1.0, f"peak tension ratio >= 1: {s}"
    assert abs(i["altitude_m"] - TARGET_M) <= 600.0, f"not within 600 m of 30,480 m: {s}"
    assert i["reward_success"] == SUCCESS_BONUS and i["reward_break"] == 0.0, s
    assert i["time_s"] < 7_200.0, s
    assert ep.ret > SUCCESS_BONUS - 60.0, f"return of a successful launch: {s}"
    assert ep.max_sum_error <= 1e-9, f"reward != sum of terms by {ep.max_sum_error}"
    assert not ep.cost_errors, f"cost wrong at (step, cost, ratio) {ep.cost_errors}"


def check_break(ep: Episode) -> None:
    i, s = ep.info, ep.summary()
    assert ep.terminated and not ep.truncated, f"episode did not terminate: {s}"
    assert i["broken"], f"the cable did not break: {s}"
    assert not i["is_success"], s
    assert i["reward_break"] == -BREAK_PENALTY, f"reward_break {i['reward_break']}: {s}"
    assert ep.last_reward < -BREAK_PENALTY + 10.0, f"breaking-step reward {ep.last_reward}: {s}"
    assert i["cost"] == 1.0, f"cost {i['cost']} on the breaking step: {s}"
    assert i["tension_ratio_peak"] >= 1.0, f"peak ratio of the breaking step: {s}"
    assert i["episode_peak_tension_ratio"] >= 1.0, s
    assert ep.max_sum_error <= 1e-9, f"reward != sum of terms by {ep.max_sum_error}"
    assert not ep.cost_errors, f"cost wrong at (step, cost, ratio) {ep.cost_errors}"


def test_slow_launch_in_90_percentile_wind_breaks(slow_launch_90: Episode):
    check_break(slow_launch_90)
    i = slow_launch_90.info
    # It breaks in the jet, far below station.
    assert 6_000.0 < i["altitude_m"] < 20_000.0, slow_launch_90.summary()


def test_excess_helium_launch_in_95_percentile_wind_breaks(excess_helium_95: Episode):
    check_break(excess_helium_95)
    assert excess_helium_95.info["altitude_m"] < 20_000.0, excess_helium_95.summary()


def test_balloon_out_of_lift_comes_down_and_ends_the_episode():
    """Venting the helium brings the balloon down: the slack cable ends the episode."""
    env = gym.make("tether_gym/Deploy-v2")
    env.reset(seed=0)
    info = {}
    for _ in range(400):
        _o, _r, terminated, truncated, info = env.step(np.array([0.0, 1.0], np.float32))
        if terminated or truncated:
            break
    assert terminated and info["ground_contact"], (
        f"after venting, altitude {info['altitude_m']:.0f} m, terminated {terminated}"
    )
    assert info["reward_ground"] < 0 and not info["broken"], info["altitude_m"]
    assert not info["is_success"]


def test_strong_wind_launch_succeeds_on_station():
    """In the 90-percentile wind the balloon settles near 28.9 km on the full cable (the
    continuous cable: 28.4 km; the paper's centre rule put the 3-link balloon at 26.8 km), out
    of reach of the default 30,480 m target (the paper's finding 2): success is then on station
    at that altitude with all the cable out. A reachable lower target (28,500 m) is the goal
    itself. The observation scale does not change."""
    results = {}
    for target in (None, 28_500.0):
        env = gym.make(
            DEPLOY,
            wind_percentile=90,
            target_altitude_m=target,
            max_episode_s=8_000.0,
        )
        obs, info = env.reset(seed=0)
        station, goal, scale_obs = info["station_altitude_m"], info["goal_altitude_m"], obs[0]
        while True:
            obs, _r, terminated, truncated, info = env.step(np.array([10 / 15, -1], np.float32))
            if terminated or truncated:
                break
        results[target] = (info, station, goal, scale_obs)
    info, station, goal, _ = results[None]
    assert 28_500.0 < station < 29_200.0 and goal == station, (station, goal)
    assert info["is_success"] and not info["broken"], info
    assert abs(info["altitude_m"] - station) <= 600.0
    assert info["cable_length_m"] >= 32_650.0 and info["station_time_s"] >= 300.0
    info, station2, goal, _ = results[28_500.0]
    assert station2 == station and goal == 28_500.0
    assert info["is_success"] and abs(info["altitude_m"] - 28_500.0) <= 600.0, info
    assert results[None][3] == results[28_500.0][3], "the observation scale must not change"
    with pytest.raises(ValueError, match=r"target_altitude_m must be in \[1000, 40000\]"):
        gym.make(DEPLOY, target_altitude_m=90_000.0)
