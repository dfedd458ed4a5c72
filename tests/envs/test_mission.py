"""Mission-v2: registration, options, its reward contract on real episodes of every outcome,
and the mission rule flying a whole mission.

Contract (the task's docstring, "Mission reward"): a mission that brings the balloon back
returns at least 60; one that ends safely at the winch without science in [-40, 0]; a late one
(the window closes with the balloon aloft) at most -50; one that breaks the cable or loses the
balloon at most -100; every step's science term within its bounds.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tether_gym
from agents.mission import MissionRule
from agents.registry import list_agents, make_agent
from tether_gym.tasks import get_task
from tether_gym.tasks.runtime import TetherTask

MISSION = "tether_gym/Mission-v2"


def test_mission_is_registered_and_documented():
    spec = get_task("mission")
    assert MISSION in tether_gym.tasks.env_ids() and MISSION in gym.registry
    env = gym.make(MISSION)
    assert env.spec.max_episode_steps == 4320  # 12 h at 10 s
    assert "## Mission reward" in spec.doc
    obs, info = env.reset(seed=0)
    assert info["cable_length_m"] == pytest.approx(200.0)
    assert info["goal_altitude_m"] == pytest.approx(25_000.0)
    assert obs.shape == (26,)  # the forecast's three leads by default
    assert "mission-rule" in list_agents("mission") and "mission-rule" not in list_agents("deploy")


BAD = [
    ({"science_altitude_m": 500.0}, ValueError, "science_altitude_m"),
    ({"science_altitude_m": math.nan}, ValueError, "science_altitude_m"),
    ({"science_reward": -1.0}, ValueError, "science_reward"),
    ({"late_penalty": "x"}, TypeError, "late_penalty"),
    ({"success_cable_length_m": 5.0}, ValueError, "success_cable_length_m"),
    ({"station_band_m": 100.0}, TypeError, "'station_band_m'"),  # station keeping's
    ({"initial_helium": 0.7}, ValueError, "initial_helium"),
    ({"observe_forecast_h": (30.0,)}, ValueError, "observe_forecast_h"),
]


@pytest.mark.parametrize(("options", "err", "text"), BAD)
def test_bad_mission_option_raises_naming_it(options, err, text):
    with pytest.raises(err) as info:
        gym.make(MISSION, **options)
    assert text in str(info.value)


def _run(action, seeds, percentile=75.0, **options):
    """Episodes of one constant action, batched: per episode its return and its outcome
    (``success``, ``safe`` at the winch without success, ``late``, ``lost``), and the science
    term's extremes."""
    b = len(seeds)
    task = TetherTask(b, task="mission", wind_percentile=percentile, **options)
    rngs = [np.random.default_rng(s) for s in seeds]
    task.reset(np.arange(b), rngs, None)
    ret, done = np.zeros(b), np.zeros(b, bool)
    outcome = np.array(["?"] * b, dtype=object)
    lo, hi = math.inf, -math.inf
    while not done.all():
        r, te, tr = task.step(np.tile(np.asarray(action, float), (b, 1)), rngs)
        info = task.info_arrays()
        live = ~done
        ret[live] += r[live]
        v = info["reward_science"][live]
        lo, hi = min(lo, float(v.min())), max(hi, float(v.max()))
        for i in np.flatnonzero(live & (te | tr)):
            if info["is_success"][i]:
                outcome[i] = "success"
            elif info["broken"][i] or info["ground_contact"][i]:
                outcome[i] = "lost"
            elif info["late"][i]:
                outcome[i] = "late"
            else:
                outcome[i] = "safe"
        done |= te | tr
    return ret, outcome, (lo, hi), task.config.max_steps


def test_mission_contract():
    cases = [  # (action, options): each outcome at least once
        ((-1.0, -1.0), {"initial_cable_length_m": 3000.0, "science_altitude_m": 1000.0}),
        ((0.0, -1.0), {}),  # never launched: safe at the winch
        ((1.0, -1.0), {}),  # paid out to the window's close: late
        ((1.0, -1.0), {"initial_cable_length_m": 31_000.0, "percentile": 99.0}),
        ((-1.0, -1.0), {"initial_cable_length_m": 31_000.0, "percentile": 99.0}),
        ((0.0, 0.3), {"initial_cable_length_m": 31_000.0, "percentile": 95.0}),
    ]
    by: dict[str, list[float]] = {}
    for action, options in cases:
        options = {"max_episode_s": 3600.0, **options}
        ret, outcome, (lo, hi), n = _run(action, [0, 1], **options)
        assert lo >= -150.0 and hi <= 100.0 / n + 1e-12, (action, options, lo, hi)
        for r, o in zip(ret, outcome, strict=True):
            by.setdefault(o, []).append(float(r))
    assert set(by) == {"success", "safe", "late", "lost"}, by  # every outcome: the test bites
    assert min(by["success"]) >= 60.0
    assert -40.0 <= min(by["safe"]) and max(by["safe"]) <= 0.0
    assert max(by["late"]) <= -50.0 and max(by["lost"]) <= -100.0


def test_the_mission_rule_flies_a_mission_and_comes_back():
    env = gym.make(MISSION, max_episode_s=6 * 3600.0)
    agent = make_agent("mission-rule", "mission", window_s=6 * 3600.0)
    assert isinstance(agent, MissionRule)
    obs, info = env.reset(seed=1)
    agent.reset()
    phases, ret = [], 0.0
    while True:
        obs, r, term, trunc, info = env.step(agent.act(obs))
        ret += r
        if not phases or phases[-1] != agent.phase:
            phases.append(agent.phase)
        if term or trunc:
            break
    assert phases[-3:] == ["launch", "hold", "retrieve"] and phases[0] in ("wait", "launch")
    assert info["is_success"] and info["station_time_s"] > 0.0 and ret >= 60.0


def test_without_the_forecast_the_rule_retrieves_by_the_clock():
    agent = MissionRule(
        observe_forecast_h=(), retrieve_time_s=3600.0, launch_time_s=0.0, window_s=7200.0
    )
    obs = np.zeros(len(agent.obs_names))
    obs[agent.idx("cable_length")] = 31_500.0 / 32_655.5728
    obs[agent.idx("time_left")] = 0.6  # 72 min left
    agent.act(obs)
    assert agent.phase == "hold"
    obs[agent.idx("time_left")] = 0.4  # 48 min left
    agent.act(obs)
    assert agent.phase == "retrieve"
    with pytest.raises(ValueError, match="retreat_percentile"):
        MissionRule(retreat_percentile=120.0)


def test_the_rule_waits_at_the_winch_while_the_forecast_is_bad():
    agent = MissionRule(launch_percentile=95.0, retreat_percentile=97.0)
    obs = np.zeros(len(agent.obs_names))
    obs[agent.idx("time_left")] = 1.0
    obs[agent.idx("cable_length")] = 200.0 / 32_655.5728
    fc = [agent.idx(n) for n in ("forecast_1h", "forecast_3h", "forecast_6h")]
    obs[fc] = (96.0 - 50.0) / 49.0
    assert np.array_equal(agent.act(obs), [0.0, -1.0]) and agent.phase == "wait"
    obs[fc] = (80.0 - 50.0) / 49.0
    agent.act(obs)
    assert agent.phase == "launch"
    obs[fc[2]] = (98.0 - 50.0) / 49.0  # the 6-h forecast turns: come down before it
    agent.act(obs)
    assert agent.phase == "retrieve"


def test_agents_read_the_missions_default_layout_and_the_evaluator_plays_it():
    from agents.base import layout_of, task_layout
    from agents.evaluation import evaluate

    assert task_layout("mission")["observe_forecast_h"] == (1.0, 3.0, 6.0)
    assert layout_of({"observe_forecast_h": ()}, "mission")["observe_forecast_h"] == ()
    assert make_agent("tension-feedback", "mission").layout == task_layout("mission")
    doc = evaluate(["mission-rule", "constant-slow"], "mission", [75.0], suite="tiny",
                   env_kwargs={"max_episode_s": 1800.0}, reps=100)  # fmt: skip
    eps = doc["agents"]["constant-slow"]["percentiles"]["75"]["episodes"]
    assert [e["return"] for e in eps] == [0.0, 0.0]  # it never flies: safe at the winch
