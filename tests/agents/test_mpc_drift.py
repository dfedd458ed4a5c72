"""The planner in a drifting mean wind (Station-v2): the clairvoyant model flies the episode's
own drift and gusts bit for bit, the honest one the drift's expectation or the observed
forecast, and the station planner's credit and prior are the station's."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import agents
from agents.mpc import HOLD_ACTION, MPCPlanner, _TaskAdapter
from tether_gym.tasks.forecast import lead_name
from tether_gym.tasks.runtime import TetherTask

SMALL = {"horizon": 6, "block": 2, "population": 8, "iterations": 2, "elites": 3, "tail": 4}


def _station(seed: int = 4, **options) -> tuple[TetherTask, np.random.Generator]:
    task = TetherTask(1, task="station", **options)
    rng = np.random.default_rng(seed)
    task.reset([0], [rng], {"wind_percentile": 75.0})
    return task, rng


def test_the_scripted_model_flies_the_episodes_drift_and_gusts_bit_for_bit():
    """A model row restored from the episode and fed the generator's future normals (gusts,
    then drift, as a step draws them) steps exactly as the episode, across changes of the
    quantised percentile (each moves the row to the model's own bank row of it)."""
    source, rng = _station()
    for _ in range(30):  # away from the reset wind first: the snapshot's wind has drifted
        source.step(np.array([[0.1, -1.0]]), [rng])
    planner = MPCPlanner("station", **SMALL)
    snap = source.snapshot(0)
    model = planner._model(source, snap.percentile)
    n = 300
    gust_z, drift_z = _TaskAdapter.future_normals(source, rng, n)
    path = _TaskAdapter.drift_path(source, 0, n, "known", drift_z)
    model.restore(snap)
    actions = np.random.default_rng(9).uniform(-0.3, 0.3, n)
    seen = set()
    for t in range(n):
        a = np.array([[actions[t], -1.0]])
        model.scripted_normal, model.scripted_drift = gust_z[t], path[t]
        model.step(np.repeat(a, model.batch_size, axis=0), [None] * model.batch_size)
        source.step(a, [rng])
        assert np.array_equal(model.observe()[3], source.observe()[0]), t
        assert model.percentile[3] == source.percentile[0], t
        assert model._drift_p[3] == source._drift_p[0], t
        seen.add(float(source.percentile[0]))
    assert len(seen) >= 3, seen  # the test crossed quantised percentiles


def test_the_mean_drift_path_relaxes_toward_the_mean_and_the_forecast_path_meets_the_leads():
    source, _ = _station()
    source._drift_p[0] = 85.0  # away from its mean (75): the expectation returns toward it
    mean = _TaskAdapter.drift_path(source, 0, 2000, "mean", np.zeros(2000))
    assert 75.0 < mean[-1] < mean[0] < 85.0 and np.all(np.diff(mean) < 0)
    a, _ = source.config.wind_drift.coefficients(source.config.control_interval_s)
    assert mean[-1] == pytest.approx(75.0 + 10.0 * a**2000, rel=1e-9)
    steps, values = [360.0, 1080.0], [80.0, 70.0]
    fc = _TaskAdapter.drift_path(source, 0, 2000, "forecast", None, (steps, values))
    assert fc[359] == pytest.approx(80.0) and fc[1079] == pytest.approx(70.0)
    assert fc[0] == pytest.approx(85.0 - 5.0 / 360.0) and np.all(fc[1080:] == 70.0)


def test_the_forecast_planner_reads_the_observed_forecast():
    """``drift="forecast"`` builds its path from the observation's ``forecast_<lead>h``; a
    planner asked for it without the leads is told to pass them."""
    leads = (1.0, 3.0)
    env = gym.make("tether_gym/Station-v2", observe_forecast_h=leads, max_episode_s=60.0)
    obs, _ = env.reset(seed=2)
    planner = agents.make_agent(
        "mpc-mean", "station", observe_forecast_h=leads, drift="forecast", **SMALL
    )
    assert planner.name == "mpc-forecast" and planner.drift == "forecast"
    planner.reset(2)
    env.step(planner.act(obs))
    fc = [50.0 + 49.0 * float(obs[planner.idx(lead_name(h))]) for h in leads]
    assert 50.0 <= min(fc) and max(fc) <= 99.0
    with pytest.raises(ValueError, match="observe_forecast_h"):
        MPCPlanner("station", gusts="mean", drift="forecast")
    with pytest.raises(ValueError, match="drift"):
        MPCPlanner("station", drift="perfect")
    with pytest.raises(ValueError, match="task"):
        MPCPlanner("mission")


def test_the_station_planner_never_scores_below_holding_with_the_future_known():
    """Drift and gusts known: the model is exact and a horizon past the episode's end sees the
    whole return, so the kept plan never falls below "hold the winch"."""

    def episode(planner=None) -> float:
        env = gym.make("tether_gym/Station-v2", max_episode_s=60.0)
        obs, _ = env.reset(seed=1, options={"wind_percentile": 90.0})
        if planner is not None:
            planner.reset(1)
        ret, done = 0.0, False
        while not done:
            a = planner.act(obs) if planner is not None else HOLD_ACTION.astype(np.float32)
            obs, r, term, trunc, _ = env.step(a)
            ret, done = ret + float(r), term or trunc
        return ret

    opts = {"wind_percentile": 90.0, "max_episode_s": 60.0}
    planner = MPCPlanner("station", env_options=opts, **{**SMALL, "horizon": 8})
    assert planner.drift == "known" and planner.prior == "tension-feedback"
    assert episode(planner) >= episode() - 1e-9


def test_station_credit_is_one_in_the_band_and_falls_to_zero_a_band_outside():
    task, _ = _station()
    band, goal = task.config.station_band_m, _TaskAdapter.goal(task, 0)
    info = task.info_arrays()
    assert info["goal_altitude_m"][0] == goal
    cases = ((0.0, 1.0), (-band, 1.0), (1.5 * band, 0.5), (-3.0 * band, 0.0))

    class _Model:  # the task's config with the altitudes of the cases
        config = task.config

        @staticmethod
        def info_arrays():
            z = goal + np.array([dz for dz, _ in cases])
            return {**{k: np.repeat(v, len(cases)) for k, v in info.items()}, "altitude_m": z}

    _, phi, _ = _TaskAdapter.outcome(_Model)
    assert phi == pytest.approx([expected for _, expected in cases])


def test_the_station_rules_batch_is_its_rule_row_by_row():
    """The planner's tail flies the station rule over its rows at once (``act_batch``): the
    same actions, bit for bit, as ``act`` on each row with the same station altitude."""
    from agents.station import TensionFeedback

    rule = TensionFeedback()
    rng = np.random.default_rng(3)
    obs = rng.uniform(0.0, 1.0, (64, len(rule.obs_names))).astype(np.float32)
    obs[:, rule.idx("tension_ratio_worst")] = rng.uniform(0.4, 1.0, 64)
    rule.act(obs[0])  # remembers the first row's altitude as the station
    one = np.stack([rule.act(o) for o in obs])
    assert np.array_equal(rule.act_batch(obs), one)
    assert len({float(a) for a in one[:, 0]}) > 10  # not one branch only: many rates
