"""The rule-based controllers do what their docstrings say (rates, valving, tension response)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import agents
from agents.base import MAX_PAYOUT_MPS, MAX_REEL_IN_MPS
from agents.evaluation import resolve_agents
from agents.rule_based import ConstantRate, RandomAgent, TensionLimited, tuned_parameters
from tether_gym.envs import observation_names

NAMES = observation_names(3)


def _obs(**values) -> np.ndarray:
    """A synthetic observation: every component 0 except the named ones."""
    obs = np.zeros(len(NAMES), dtype=np.float32)
    obs[NAMES.index("helium_left")] = 1.0
    for key, v in values.items():
        obs[NAMES.index(key)] = v
    return obs


def _winch_mps(action) -> float:
    a = float(action[0])
    return a * MAX_PAYOUT_MPS if a >= 0 else a * MAX_REEL_IN_MPS


@pytest.mark.parametrize(
    ("speed", "deploy_mps", "retrieve_mps"),
    [("slow", 2.5, 0.25), ("intermediate", 5.0, 0.5), ("fast", 10.0, 1.0)],
)
def test_constant_rates_are_the_stated_ones(speed, deploy_mps, retrieve_mps):
    dep = agents.make_agent(f"constant-{speed}", "deploy")
    ret = agents.make_agent(f"constant-{speed}", "retrieve")
    assert dep.name == ret.name == f"constant-{speed}"
    a = dep.act(_obs())
    assert a.dtype == np.float32 and a.shape == (2,)
    assert _winch_mps(a) == pytest.approx(deploy_mps)
    assert a[1] <= 0.0  # launches never vent
    assert _winch_mps(ret.act(_obs(helium_left=0.5))) == pytest.approx(-retrieve_mps)


def test_any_constant_rate_by_name():
    """``constant-<rate>mps`` builds that rate, named as the agent names itself, for both
    tasks; a rate out of the winch's range or not a number is refused by name."""
    dep = agents.make_agent("constant-15mps", "deploy")
    assert dep.name == "constant-15mps"
    assert _winch_mps(dep.act(_obs())) == pytest.approx(15.0)
    ret = agents.make_agent("constant-0.75mps", "retrieve")
    assert ret.name == "constant-0.75mps"
    assert _winch_mps(ret.act(_obs(helium_left=0.5))) == pytest.approx(-0.75)
    with pytest.raises(ValueError, match=r"rate_mps must be in \(0, 15"):
        agents.make_agent("constant-16mps", "deploy")
    with pytest.raises(ValueError, match=r"rate_mps must be in \(0, 5"):
        agents.make_agent("constant-6mps", "retrieve")
    with pytest.raises(ValueError, match="needs a number of m/s"):
        agents.make_agent("constant-fastmps", "deploy")
    (entry,), _ = resolve_agents(["constant-15mps"], "deploy")  # evaluate.py --agent
    assert entry.name == "constant-15mps"


def test_constant_rate_retrieval_valves_until_twenty_percent_is_gone():
    agent = ConstantRate("retrieve", "fast")
    assert agent.act(_obs(helium_left=1.0))[1] == 1.0  # full valve flow at the start
    assert agent.act(_obs(helium_left=0.81))[1] == 1.0
    assert agent.act(_obs(helium_left=0.8))[1] <= 0.0
    assert agent.act(_obs(helium_left=0.7))[1] <= 0.0


def test_constant_rate_valving_in_the_environment():
    """In Retrieve-v2 the agent vents 20 % (+ at most one step's 10 kg) at 1 kg/s, then stops."""
    env = gym.make("tether_gym/Retrieve-v2", wind_percentile=75)
    obs, info = env.reset(seed=0)
    helium0 = info["helium_mass_kg"]
    agent = agents.make_agent("constant-fast", "retrieve")
    vents = []
    for _ in range(60):
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        vents.append(info["vent_rate_kgps"])
        assert not (terminated or truncated)
    vented = info["helium_vented_kg"] / helium0
    assert 0.2 <= vented <= 0.2 + 10.0 / helium0 + 1e-9
    assert vents[0] == pytest.approx(1.0)
    assert vents[-1] == 0.0
    assert info["winch_rate_mps"] == pytest.approx(-1.0)


def test_constant_rate_rejects_bad_arguments():
    with pytest.raises(ValueError, match="speed"):
        ConstantRate("deploy", "warp")
    with pytest.raises(ValueError, match="rate_mps"):
        ConstantRate("retrieve", rate_mps=7.0)
    with pytest.raises(ValueError, match="task"):
        ConstantRate("launch")


def test_tension_limited_retrieval_slows_as_the_ratio_rises():
    agent = TensionLimited("retrieve")
    ratios = np.linspace(0.3, 0.9, 25)
    speeds = [-_winch_mps(agent.act(_obs(tension_ratio_worst=r))) for r in ratios]
    assert np.all(np.diff(speeds) <= 1e-9), "reel-in must not speed up as the ratio rises"
    assert speeds[0] == pytest.approx(agent.reel_in_mps)  # full speed with a wide margin
    assert speeds[-1] == pytest.approx(agent.floor * agent.reel_in_mps)  # floor past the set point
    assert min(speeds) > 0  # never pays back out
    mid = agent.set_fraction - agent.band / 2
    assert -_winch_mps(agent.act(_obs(tension_ratio_worst=mid))) < agent.reel_in_mps


def test_tension_limited_vents_only_above_the_set_fraction_and_up_to_its_cap():
    agent = TensionLimited("retrieve", set_fraction=0.6, max_vented_fraction=0.3)
    assert agent.act(_obs(tension_ratio_worst=0.59))[1] <= 0.0
    low, high = (agent.act(_obs(tension_ratio_worst=r))[1] for r in (0.62, 0.8))
    assert 0.0 < low < high == pytest.approx(1.0)
    assert agent.act(_obs(tension_ratio_worst=0.8, helium_left=0.7))[1] <= 0.0  # cap reached


def test_tension_limited_launch_renders_as_the_ratio_rises():
    """In deployment holding back loads the cable: pay-out rises from cruise to 15 m/s."""
    agent = TensionLimited("deploy", cruise_mps=10.0)
    ratios = np.linspace(0.2, 0.9, 20)
    rates = [_winch_mps(agent.act(_obs(tension_ratio_worst=r))) for r in ratios]
    assert np.all(np.diff(rates) >= -1e-9)
    assert rates[0] == pytest.approx(10.0)
    assert rates[-1] == pytest.approx(15.0)
    assert all(agent.act(_obs(tension_ratio_worst=r))[1] <= 0.0 for r in ratios)


def test_tension_limited_keeps_a_retrieval_within_strength():
    """A 90-percentile retrieval (steady wind, 30 s steps to keep it short) ends intact."""
    env = gym.make("tether_gym/Retrieve-v2", wind_percentile=90, control_interval_s=30.0)
    obs, info = env.reset(seed=0)
    agent = agents.make_agent("tension-limited", "retrieve")
    while True:
        obs, _, terminated, truncated, info = env.step(agent.act(obs))
        if terminated or truncated:
            break
    assert info["is_success"] and not info["broken"]
    assert info["episode_peak_tension_ratio"] < 1.0


def test_random_agent_is_seeded_and_in_range():
    a, b = RandomAgent("deploy"), RandomAgent("deploy")
    a.reset(seed=3)
    b.reset(seed=3)
    xs = np.stack([a.act(_obs()) for _ in range(50)])
    ys = np.stack([b.act(_obs()) for _ in range(50)])
    np.testing.assert_array_equal(xs, ys)
    assert xs.dtype == np.float32 and np.all(np.abs(xs) <= 1.0)
    assert xs.std(axis=0).min() > 0.3


def test_registry_names_and_errors():
    names = agents.list_agents()
    for name in ("constant-slow", "constant-intermediate", "constant-fast", "tension-limited"):
        assert name in names
        for task in ("deploy", "retrieve"):
            assert agents.make_agent(name, task).name == name
    assert "random" in names
    with pytest.raises(ValueError, match="unknown agent"):
        agents.make_agent("no-such-agent", "deploy")
    with pytest.raises(ValueError, match="observation must have"):
        agents.make_agent("tension-limited", "deploy").act(np.zeros(5))


def test_agents_follow_the_layout_for_other_link_counts():
    names = observation_names(5, observe_wind_percentile=True)
    obs = np.zeros(len(names), dtype=np.float32)
    obs[names.index("helium_left")] = 1.0
    obs[names.index("tension_ratio_worst")] = 0.9
    agent = agents.make_agent(
        "tension-limited", "retrieve", n_links=5, observe_wind_percentile=True
    )
    a = agent.act(obs)
    assert a[1] > 0  # it read the ratio and the helium from their places


@pytest.mark.parametrize("task", ["deploy", "retrieve"])
@settings(max_examples=25, deadline=None)
@given(
    data=st.data(),
    set_fraction=st.floats(0.3, 0.95),
    band_ratio=st.floats(0.05, 0.95),
    floor=st.floats(0.0, 1.0),
)
def test_tension_limited_batch_is_its_single_action(task, data, set_fraction, band_ratio, floor):
    """act_batch is act row by row, bit for bit, over random observations and parameters."""
    agent = TensionLimited(
        task, set_fraction=set_fraction, band=band_ratio * set_fraction, floor=floor
    )
    n = len(agent.obs_names)
    rows = data.draw(
        st.lists(
            st.lists(st.floats(-0.5, 1.5, width=32), min_size=n, max_size=n),
            min_size=1,
            max_size=8,
        )
    )
    obs = np.array(rows, dtype=np.float32)
    batch = agent.act_batch(obs)
    assert batch.dtype == np.float32
    np.testing.assert_array_equal(batch, np.stack([agent.act(o) for o in obs]))


def test_tuned_controller_loads_its_parameters():
    for task in ("deploy", "retrieve"):
        tuned = agents.make_agent("tension-limited-tuned", task)
        assert tuned.name == "tension-limited-tuned"
        params = tuned_parameters(task)
        assert params  # the JSON has an entry per task
        for key, value in params.items():
            assert getattr(tuned, key) == value
        assert params != {k: getattr(TensionLimited(task), k) for k in params}
    slower = agents.make_agent("tension-limited-tuned", "deploy", cruise_mps=3.0)
    assert slower.cruise_mps == 3.0
