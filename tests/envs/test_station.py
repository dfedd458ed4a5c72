"""Station-v2: options, its reward contract on real episodes, and the tension-feedback
baseline against doing nothing and constant actions.

Contract (the task's docstring, "Station reward"): (a) every episode that lasts to the time
limit returns more than every episode that breaks the cable or loses the balloon; (c) every
per-step term stays within its documented bound. The baseline check measures time on station
and breaks over whole 6 h episodes at the 75th and 90th percentiles.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tether_gym
from agents.station import TensionFeedback
from tether_gym.tasks import get_task
from tether_gym.tasks.runtime import TetherTask

STATION = "tether_gym/Station-v2"
HOUR = {"max_episode_s": 3600.0}


def test_station_is_registered_and_documented():
    spec = get_task("station")
    assert STATION in tether_gym.tasks.env_ids() and STATION in gym.registry
    env = gym.make(STATION)
    assert env.spec.max_episode_steps == 2160  # 6 h at 10 s
    assert "## Station reward" in spec.doc
    _obs, info = env.reset(seed=0)
    assert info["cable_length_m"] == pytest.approx(31_000.0)
    assert info["goal_altitude_m"] == pytest.approx(info["altitude_m"])  # starts on station


BAD = [
    ({"station_band_m": 0.0}, ValueError, "station_band_m"),
    ({"station_band_m": "x"}, TypeError, "station_band_m"),
    ({"station_cable_length_m": 40_000.0}, ValueError, "station_cable_length_m"),
    ({"station_cable_length_m": math.nan}, ValueError, "station_cable_length_m"),
    ({"station_reward": -1.0}, ValueError, "station_reward"),
    ({"station_reward": True}, TypeError, "station_reward"),
    ({"target_altitude_m": 20_000.0}, TypeError, "'target_altitude_m'"),  # deployment's
    ({"initial_helium": 0.7}, ValueError, "initial_helium"),
    ({"wind_drift": "slow"}, TypeError, "wind_drift"),
    ({"gusts": "yes"}, TypeError, "gusts"),
    ({"max_episode_s": 15.0}, ValueError, "max_episode_s"),
]


@pytest.mark.parametrize(("options", "err", "text"), BAD)
def test_bad_station_option_raises_naming_it(options, err, text):
    with pytest.raises(err) as info:
        gym.make(STATION, **options)
    assert text in str(info.value)


def test_station_runs_with_a_steady_wind_and_without_gusts():
    env = gym.make(STATION, wind_drift=None, gusts=False, **HOUR)
    env.reset(seed=0)
    for _ in range(20):
        _o, r, term, trunc, info = env.step(np.array([0.0, -1.0]))
        assert not (term or trunc)
        assert info["wind_percentile"] == 75.0 and info["on_station"]
        assert r == pytest.approx(100.0 / 360.0)


# ---------------------------------------------------------------------------- contract
# Doing nothing, reeling in fast, venting, paying out fast: lasting and failing episodes.
CONSTANT = ((0.0, -1.0), (-1.0, -1.0), (0.0, 0.3), (1.0, -1.0))


def _run(percentile: float, gusts: bool, action, seeds, **options):
    """Episodes of one policy (a TensionFeedback or a constant action), batched; per episode
    its return, whether it broke/came down, whether it lasted, and its terms' extremes."""
    b = len(seeds)
    task = TetherTask(b, task="station", wind_percentile=percentile, gusts=gusts, **options)
    rngs = [np.random.default_rng(s) for s in seeds]
    task.reset(np.arange(b), rngs, None)
    agents = [TensionFeedback() for _ in seeds] if action == "feedback" else None
    ret, lost, lasted = np.zeros(b), np.zeros(b, bool), np.zeros(b, bool)
    done = np.zeros(b, bool)
    worst: dict[str, list[float]] = {}
    n = task.config.max_steps
    while not done.all():
        obs = task.observe()
        if agents is None:
            act = np.tile(np.asarray(action, float), (b, 1))
        else:
            act = np.stack([a.act(o) for a, o in zip(agents, obs, strict=True)]).astype(float)
        r, te, tr = task.step(act, rngs)
        info = task.info_arrays()
        live = ~done
        ret[live] += r[live]
        lost |= live & (info["broken"] | info["ground_contact"])
        lasted |= live & tr
        for key in ("reward_station", "reward_tension", "reward_dynamic_pressure"):
            v = info[key][live]
            lo, hi = worst.get(key, [math.inf, -math.inf])
            worst[key] = [min(lo, float(v.min())), max(hi, float(v.max()))]
        for key in ("reward_progress", "reward_time"):
            assert np.all(info[key][live] == 0.0), key  # no shaping, no time cost
        done |= te | tr
    return ret, lost, lasted, worst, n


@pytest.mark.parametrize("gusts", [False, True], ids=["steady", "gusts"])
def test_station_contract(gusts):
    survivors, failures = [], []
    for pct in (50.0, 75.0, 90.0, 95.0, 99.0):
        for action in ("feedback", *CONSTANT):
            ret, lost, lasted, worst, n = _run(pct, gusts, action, [0, 1], **HOUR)
            survivors += ret[lasted].tolist()
            failures += ret[lost].tolist()
            lo, hi = worst["reward_station"]
            assert -100.0 <= lo and hi <= 100.0 / n + 1e-12, (pct, action, worst)
            lo, hi = worst["reward_tension"]
            assert -10.0 / n - 1e-12 <= lo <= hi <= 0.0
            lo, hi = worst["reward_dynamic_pressure"]
            assert -10.0 / n - 1e-12 <= lo <= hi <= 0.0
    assert survivors and failures, "no episode broke (or none lasted): the test shows nothing"
    assert min(survivors) > max(failures), (min(survivors), max(failures))
    assert min(survivors) >= -40.0 and max(failures) <= -100.0


# ---------------------------------------------------------------------------- baseline
BASELINE_CONSTANT = ((0.0, -1.0), (0.05, -1.0), (-0.05, -1.0), (0.0, 0.05))


def _on_station(percentile: float, action, seeds) -> tuple[np.ndarray, np.ndarray]:
    b = len(seeds)
    task = TetherTask(b, task="station", wind_percentile=percentile)
    rngs = [np.random.default_rng(s) for s in seeds]
    task.reset(np.arange(b), rngs, None)
    agents = [TensionFeedback() for _ in seeds] if action == "feedback" else None
    on, broken, done = np.zeros(b), np.zeros(b, bool), np.zeros(b, bool)
    while not done.all():
        obs = task.observe()
        if agents is None:
            act = np.tile(np.asarray(action, float), (b, 1))
        else:
            act = np.stack([a.act(o) for a, o in zip(agents, obs, strict=True)]).astype(float)
        _r, te, tr = task.step(act, rngs)
        info = task.info_arrays()
        on += info["on_station"] & ~done
        broken |= info["broken"] & ~done
        done |= te | tr
    return on / task.config.max_steps, broken


@pytest.mark.parametrize("percentile", [75.0, 90.0])
def test_tension_feedback_keeps_station_better_than_doing_nothing_or_constants(percentile):
    seeds = [0, 1, 2]
    fb, fb_broken = _on_station(percentile, "feedback", seeds)
    assert not fb_broken.any()
    for action in BASELINE_CONSTANT:
        other, _ = _on_station(percentile, action, seeds)
        # Measured (seeds 0-2): p75 feedback 1.00 on station, nothing 0.82, pay-out 0.05
        # (0.75 m/s) 0.47, reel-in 0.30, vent 0.26; p90 feedback 0.85 (0.96, 0.93, 0.67),
        # nothing 0.40, pay-out 0.31 (a break), reel-in 0.43, vent 0.20 (a break).
        assert fb.mean() >= other.mean() + MARGIN[percentile], (percentile, action, fb, other)
        assert np.all(fb >= other - 1e-9), (percentile, action, fb, other)


MARGIN = {75.0: 0.1, 90.0: 0.25}
