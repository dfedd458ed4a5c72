"""Fuzz of the environments: random options and random action streams, as a new user or an
untrained policy would drive them. Nothing diverges, nothing is NaN or infinite, and no step
both breaks the cable and fails its integration (a failed step is never reported as a break).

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
    task = draw(st.sampled_from(["Deploy", "Retrieve"]))
    options = {
        "n_links": draw(st.sampled_from([1, 2, 3, 5, 10, 20])),
        "control_interval_s": draw(st.sampled_from([0.1, 1.0, 10.0, 60.0, 300.0, 600.0])),
        "wind_percentile": draw(st.sampled_from([50.0, 75.0, 90.0, 95.0, 99.0])),
        "gusts": draw(st.booleans()),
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
    env = gym.make(f"tether_gym/{task}-v1", **options)
    obs, info = env.reset(seed=seed)
    assert np.all(np.isfinite(obs)), (case, obs)
    for a in _actions(kind, np.random.default_rng(seed)):
        obs, reward, terminated, truncated, info = env.step(a.astype(np.float32))
        assert not info["diverged"], f"diverged: {case}"
        assert np.all(np.isfinite(obs)) and np.isfinite(reward), (case, obs, reward)
        assert not (info["broken"] and info["diverged"]), case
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
