"""The forecast observation (``observe_forecast_h``): it is of the future the episode flies,
its error is the documented model's, and it changes nothing else about an episode."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401
from tether_gym.envs import ForecastError, observation_names
from tether_gym.physics import WindProfile
from tether_gym.tasks.forecast import Forecaster, _ar1, lead_name
from tether_gym.tasks.runtime import TetherTask

PERFECT = {"sigma_0_mps": 0.0, "growth_mps_per_h": 0.0}


def _task(batch=3, **options) -> TetherTask:
    options = {"task": "station", "max_episode_s": 3 * 3600.0, **options}
    return TetherTask(batch_size=batch, **options)


def _play(task: TetherTask, seeds, steps: int, actions=None):
    """Reset with generators of ``seeds``, step ``steps`` times; the drift's percentile, the
    observations and the rewards after each step."""
    rngs = [np.random.default_rng(s) for s in seeds]
    task.reset(np.arange(len(seeds)), rngs, None)
    act_rng = np.random.default_rng(99)
    drift, obs, rewards = [task._drift_p.copy()], [task.observe()], []
    for _ in range(steps):
        a = act_rng.uniform(-1, 1, (len(seeds), 2)) if actions is None else actions
        r, _, _ = task.step(a, rngs)
        drift.append(task._drift_p.copy())
        obs.append(task.observe())
        rewards.append(r)
    return np.array(drift), np.array(obs), np.array(rewards)


@pytest.mark.parametrize("gusts", [True, False])
def test_the_path_is_the_drift_the_episode_flies(gusts):
    # Played forward from copies of the generators at reset, bit for bit.
    task = _task(observe_forecast_h=(1.0,), gusts=gusts)
    drift, _, _ = _play(task, [0, 1, 2], 300)
    assert np.array_equal(task.forecaster.path[:, : drift.shape[0]], drift.T)


def test_a_perfect_forecast_says_the_percentile_lead_hours_on():
    task = _task(
        batch=2, observe_forecast_h=(0.5, 1.0), forecast_error=PERFECT, control_interval_s=60.0
    )
    drift, obs, _ = _play(task, [3, 4], 150)
    for j, lead_steps in enumerate((30, 60)):
        said = obs[:-lead_steps, :, -2 + j].astype(float) * 49.0 + 50.0
        assert np.allclose(said, drift[lead_steps:], atol=2e-4)  # float32 observation
    assert np.ptp(drift) > 1.0  # the drift moved: the check has teeth


def test_an_episode_is_the_same_with_and_without_the_forecast():
    plain = _task(gusts=True)
    fc = _task(gusts=True, observe_forecast_h=(1.0, 6.0))
    d0, o0, r0 = _play(plain, [5, 6, 7], 120)
    d1, o1, r1 = _play(fc, [5, 6, 7], 120)
    assert np.array_equal(d0, d1) and np.array_equal(r0, r1)
    assert np.array_equal(o0, o1[..., : o0.shape[-1]])


def test_the_same_seed_gives_the_same_forecast_and_another_another():
    a = _play(_task(batch=2, observe_forecast_h=(2.0,)), [8, 9], 20)[1]
    b = _play(_task(batch=2, observe_forecast_h=(2.0,)), [8, 9], 20)[1]
    c = _play(_task(batch=2, observe_forecast_h=(2.0,)), [10, 11], 20)[1]
    assert np.array_equal(a, b)
    assert not np.array_equal(a[..., -1], c[..., -1])


def test_the_error_has_the_models_size_and_correlation():
    model = ForecastError()
    dt = 600.0
    a, b = model.ar_coefficients(dt)
    z = np.random.default_rng(0).standard_normal((4, 200_000))
    xi = np.empty_like(z)
    _ar1(xi, z, a, b)
    assert np.std(xi) == pytest.approx(1.0, abs=0.02)
    lag = round(10 * 3600 / dt)  # one correlation time: exp(-1)
    r = np.mean([np.corrcoef(x[:-lag], x[lag:])[0, 1] for x in xi])
    assert r == pytest.approx(np.exp(-1.0), abs=0.03)
    assert model.sigma([0.0, 6.0, 24.0]) == pytest.approx([1.8, 2.31, 3.84])


def test_the_forecast_error_in_speed_is_sigma_of_the_lead():
    # Many systems: the speed the forecast says minus the true future's is N(0, sigma(L)).
    task = _task(batch=400, observe_forecast_h=(3.0, 12.0), max_episode_s=600.0)
    task.reset(np.arange(400), [np.random.default_rng(s) for s in range(400)], None)
    f = task.forecaster
    steps = np.zeros(400)
    speed = np.interp(f.percentiles(steps), f.p_grid, f.u_grid)
    true = np.interp(f.true_percentiles(steps), f.p_grid, f.u_grid)
    inside = (f.percentiles(steps) > f.p_grid[0] + 1) & (f.percentiles(steps) < f.p_grid[-1] - 1)
    err = np.where(inside, speed - true, np.nan)  # the clipped tails read their bound
    sd = np.nanstd(err, axis=0)
    assert sd == pytest.approx(ForecastError().sigma([3.0, 12.0]), rel=0.15)


def test_without_a_drift_the_forecast_is_of_the_episodes_percentile():
    task = TetherTask(
        batch_size=1, task="deploy", observe_forecast_h=(1.0,), forecast_error=PERFECT
    )
    task.reset([0], [np.random.default_rng(0)], {"wind_percentile": 90.0})
    assert task.observe()[0, -1] * 49.0 + 50.0 == pytest.approx(90.0, abs=1e-4)
    task.step(np.zeros((1, 2)), [np.random.default_rng(0)])
    assert task.observe()[0, -1] * 49.0 + 50.0 == pytest.approx(90.0, abs=1e-4)


def test_the_jet_speed_curve_inverts():
    f = Forecaster((1.0,), ForecastError(), None, (50.0, 99.0), WindProfile.summer_i, 10.0, 10, 1)
    assert np.all(np.diff(f.u_grid) > 0)  # Summer I: faster jets at higher percentiles
    p = np.array([50.0, 62.3, 75.0, 98.9])
    assert np.interp(np.interp(p, f.p_grid, f.u_grid), f.u_grid, f.p_grid) == pytest.approx(p)


def test_a_snapshot_carries_the_forecast():
    task = _task(batch=2, observe_forecast_h=(1.0,))
    rngs = [np.random.default_rng(s) for s in (1, 2)]
    task.reset([0, 1], rngs, None)
    for _ in range(3):
        task.step(np.zeros((2, 2)), rngs)
    snap = task.snapshot(0)
    other = _task(batch=2, observe_forecast_h=(1.0,))
    other.reset([0, 1], [np.random.default_rng(7), np.random.default_rng(7)], None)
    other.restore(snap)
    assert np.array_equal(other.forecaster.path[1], task.forecaster.path[0])
    assert np.array_equal(other.observe()[1], task.observe()[0])


def test_the_env_observes_it_in_its_space_and_names_it():
    env = gym.make("tether_gym/Station-v2", observe_forecast_h=[1, 3, 6], max_episode_s=600)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (26,) and env.observation_space.contains(obs)
    names = observation_names(3, observe_forecast_h=(1.0, 3.0, 6.0))
    assert names[-3:] == ["forecast_1h", "forecast_3h", "forecast_6h"]
    assert lead_name(0.5) == "forecast_0p5h"
    for _ in range(3):
        obs, *_ = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"observe_forecast_h": (0.0,)}, "observe_forecast_h"),
        ({"observe_forecast_h": (25.0,)}, "observe_forecast_h"),
        ({"observe_forecast_h": (1.0, 1.0)}, "distinct"),
        ({"observe_forecast_h": tuple(range(1, 10))}, "at most 8"),
        ({"observe_forecast_h": (1.001,)}, "whole number of control intervals"),
        ({"observe_forecast_h": "1h"}, "tuple of leads"),
        ({"observe_forecast_h": (float("nan"),)}, "observe_forecast_h"),
        ({"forecast_error": {"sigma": 1.0}}, "forecast_error keys"),
        ({"forecast_error": 2.0}, "ForecastError"),
        ({"forecast_error": {"sigma_0_mps": -1.0}}, "sigma_0_mps"),
        ({"forecast_error": {"correlation_h": 0.0}}, "correlation_h"),
        (
            {"observe_forecast_h": (1.0,), "wind_profile": WindProfile((0.0,), (10.0,))},
            "percentile wind",
        ),
    ],
)
def test_bad_forecast_options_are_refused_by_name(options, message):
    with pytest.raises((ValueError, TypeError), match=message):
        gym.make("tether_gym/Station-v2", **options)


def test_one_lead_as_a_number_is_a_tuple_of_one():
    env = gym.make("tether_gym/Deploy-v2", observe_forecast_h=2)
    assert env.unwrapped.task.config.observe_forecast_h == (2.0,)
    assert env.unwrapped.task.obs_dim == 24
