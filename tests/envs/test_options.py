"""Every option is validated where it is given: a wrong type raises TypeError, a value out of
range ValueError, and the message names the parameter (and, for reset options, the keys
accepted). One table of bad inputs per face: constructors, reset options, the vector env."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import tether_gym
from tether_gym.envs import DeployEnv, DeployVectorEnv, RetrieveEnv
from tether_gym.physics import GustModel, SystemConfig, WindProfile
from tether_gym.tasks.base import INITIAL_HELIUM_MIN, RESET_OPTIONS

FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}
USER_WIND = WindProfile.summer_i(80.0)  # a user profile: it has no percentile of its own

# (env class, keyword arguments, error type, text the message must hold)
BAD_CONSTRUCTOR = [
    # gusts: a bool or a GustModel (0/1/0.5/'yes' used to pass and fail at reset)
    *((DeployEnv, {"gusts": v}, TypeError, "gusts") for v in (0, 1, 0.5, "yes", None)),
    # bools are real bools ('no' used to turn the feature on)
    *(
        (DeployEnv, {"observe_wind_percentile": v}, TypeError, "observe_wind_percentile")
        for v in ("no", 1, None)
    ),
    (DeployEnv, {"wind_profile": 42}, TypeError, "wind_profile"),
    (DeployEnv, {"wind_profile": "atlantis"}, ValueError, "wind_profile"),
    (DeployEnv, {"wind_profile": "zonal_lat_30", "wind_percentile": 60}, ValueError, "70"),
    (
        DeployEnv,
        {"wind_profile": USER_WIND, "observe_wind_percentile": True},
        ValueError,
        "observe_wind_percentile",
    ),
    (
        DeployEnv,
        {"wind_profile": USER_WIND, "wind_percentile_range": (60, 80)},
        ValueError,
        "wind_percentile_range",
    ),
    (DeployEnv, {"wind_profile": USER_WIND, "wind_percentile": (60, 80)}, ValueError, "wind_"),
    (DeployEnv, {"reward_weights": "x"}, TypeError, "reward_weights"),
    (DeployEnv, {"reward_weights": {"bogus": 1.0}}, TypeError, "reward_weights"),
    (DeployEnv, {"reward_weights": {"progress": "x"}}, TypeError, "reward_weights.progress"),
    (DeployEnv, {"reward_weights": {"progress": -1}}, ValueError, "reward_weights.progress"),
    *(
        (DeployEnv, {"wind_percentile_range": v}, TypeError, "wind_percentile_range")
        for v in ((60,), (60, 70, 80), "ab", 70, (60, "x"))
    ),
    (DeployEnv, {"wind_percentile_range": (40, 60)}, ValueError, "wind_percentile_range"),
    (DeployEnv, {"wind_percentile_range": (90, 60)}, ValueError, "wind_percentile_range"),
    *(
        (DeployEnv, {"wind_percentile": v}, TypeError, "wind_percentile")
        for v in ("x", True, None, (75, "x"))
    ),
    *(
        (DeployEnv, {"wind_percentile": v}, ValueError, "wind_percentile")
        for v in (120, 49.9, math.nan, (), (75, 120))
    ),
    *((DeployEnv, {"n_links": v}, ValueError, "n_links") for v in (0, 51, 2.5, "3", True)),
    (DeployEnv, {"integrator": 3}, TypeError, "integrator"),
    (DeployEnv, {"integrator": "euler"}, ValueError, "integrator"),
    (DeployEnv, {"task": "fly"}, TypeError, "task"),  # the env fixes the task: a duplicate
    (DeployEnv, {"render_mode": "x"}, ValueError, "render_mode"),
    # the time limit is a whole number of steps
    (DeployEnv, {"max_episode_s": 15.0}, ValueError, "max_episode_s"),
    (DeployEnv, {"max_episode_s": 100.0, "control_interval_s": 30.0}, ValueError, "multiple"),
    # retrieval from the full cable needs INITIAL_HELIUM_MIN["retrieve"] of the fill
    (RetrieveEnv, {"initial_helium": 0.7}, ValueError, "initial_helium"),
    (RetrieveEnv, {"initial_helium": 0.5}, ValueError, "[0.86, 2]"),
]
# Every other numeric option: a wrong type and values out of range.
for _name, _low, _high in [
    ("control_interval_s", 0.0, 601.0),
    ("initial_helium", 0.4, 2.1),
    ("max_episode_s", 0.0, math.inf),
    ("tension_threshold", -0.1, 1.0),
    ("cost_threshold", 0.0, 1.1),
    ("dynamic_pressure_limit_pa", 0.0, 1e5),
    ("initial_cable_length_m", 1.0, 1e6),
    ("target_altitude_m", 500.0, 5e4),
    ("target_band_m", 0.0, 2e4),
    ("settle_speed_mps", 0.0, 101.0),
    ("station_window_s", -1.0, 2e5),
    ("success_cable_length_m", 5.0, 2e4),
]:
    _cls = RetrieveEnv if _name == "success_cable_length_m" else DeployEnv  # a task's own
    BAD_CONSTRUCTOR += [
        (_cls, {_name: "x"}, TypeError, _name),
        (_cls, {_name: True}, TypeError, _name),
        (_cls, {_name: _low}, ValueError, _name),
        (_cls, {_name: _high}, ValueError, _name),
        (_cls, {_name: math.nan}, ValueError, _name),
    ]
# An option of another task is not one of this task's (TypeError naming it and the task).
BAD_CONSTRUCTOR += [
    (DeployEnv, {"success_cable_length_m": 300.0}, TypeError, "'success_cable_length_m'"),
    (RetrieveEnv, {"target_altitude_m": 20000.0}, TypeError, "'target_altitude_m'"),
    (RetrieveEnv, {"station_window_s": 0.0}, TypeError, "task 'retrieve'"),
    (DeployEnv, {"bogus_option": 1}, TypeError, "'bogus_option'"),
]


def _id(case) -> str:
    cls, kwargs, err, _ = case
    return f"{cls.__name__}-{err.__name__}-" + ",".join(f"{k}={v!r}" for k, v in kwargs.items())


@pytest.mark.parametrize("case", BAD_CONSTRUCTOR, ids=[_id(c) for c in BAD_CONSTRUCTOR])
def test_bad_constructor_option_raises_naming_it(case):
    cls, kwargs, err, text = case
    with pytest.raises(err) as info:
        cls(**kwargs)
    assert text in str(info.value), str(info.value)


def test_make_keeps_the_error_type_and_name():
    with pytest.raises(TypeError, match="gusts"):
        gym.make(tether_gym.ENV_IDS[0], gusts="yes")
    with pytest.raises(ValueError, match="initial_helium"):
        gym.make(tether_gym.ENV_IDS[1], initial_helium=0.7)


BAD_RESET = [
    ({"bogus": 1}, ValueError, "'bogus'"),
    ({"wind_pct": 80}, ValueError, "wind_percentile"),  # the message lists the accepted keys
    ({"wind_percentile": "x"}, TypeError, "wind_percentile"),
    ({"wind_percentile": True}, TypeError, "wind_percentile"),
    ({"wind_percentile": 120}, ValueError, "wind_percentile"),
    ({"initial_helium": "x"}, TypeError, "initial_helium"),
    ({"initial_helium": 0.1}, ValueError, "initial_helium"),
    ({"initial_cable_length_m": "x"}, TypeError, "initial_cable_length_m"),
    ({"initial_cable_length_m": 1}, ValueError, "initial_cable_length_m"),
    ({"initial_cable_length_m": 1e6}, ValueError, "initial_cable_length_m"),
    ({"reset_mask": np.array([True])}, ValueError, "reset_mask"),  # not a vector env
]


@pytest.mark.parametrize(("options", "err", "text"), BAD_RESET)
def test_bad_reset_option_raises_naming_it(options, err, text):
    env = DeployEnv(**FAST)
    with pytest.raises(err) as info:
        env.reset(seed=0, options=options)
    assert text in str(info.value), str(info.value)
    if err is ValueError and "'" in text:
        for key in RESET_OPTIONS:
            assert key in str(info.value)


def test_reset_options_must_be_a_dict():
    with pytest.raises(TypeError, match="options"):
        DeployEnv(**FAST).reset(seed=0, options="wind_percentile=80")


def test_retrieve_reset_helium_has_the_task_range():
    env = RetrieveEnv(max_episode_s=100.0)
    with pytest.raises(ValueError, match="initial_helium"):
        env.reset(seed=0, options={"initial_helium": 0.7})


@pytest.mark.parametrize(
    ("mask", "err"),
    [
        (1, TypeError),
        (True, ValueError),  # a bool, but not one per sub-environment
        (np.array([1, 0]), TypeError),
        ([1, 0], TypeError),
        (np.array([True]), ValueError),
        (np.array([True, False, True]), ValueError),
        ("yes", TypeError),
    ],
)
def test_bad_reset_mask_raises(mask, err):
    vec = DeployVectorEnv(2, **FAST)
    vec.reset(seed=0)
    with pytest.raises(err, match="reset_mask"):
        vec.reset(options={"reset_mask": mask})


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [({"num_envs": 0}, "num_envs"), ({"autoreset_mode": "Sometimes"}, "autoreset_mode")],
)
def test_bad_vector_option_raises(kwargs, text):
    with pytest.raises(ValueError, match=text):
        DeployVectorEnv(**kwargs)


def test_vector_unknown_reset_key_raises_even_with_an_empty_mask():
    vec = DeployVectorEnv(2, **FAST)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="bogus"):
        vec.reset(options={"reset_mask": np.zeros(2, bool), "bogus": 1})


def test_render_before_reset_raises():
    with pytest.raises(RuntimeError, match="reset"):
        DeployEnv(render_mode="rgb_array", **FAST).render()
    with pytest.raises(RuntimeError, match="reset"):
        DeployVectorEnv(2, render_mode="rgb_array", **FAST).render()


@pytest.mark.parametrize(
    ("kwargs", "err", "text"),
    [
        ({"factor_of_safety": math.inf}, ValueError, "factor_of_safety"),
        ({"factor_of_safety": 1.0}, ValueError, "factor_of_safety"),
        ({"factor_of_safety": "x"}, TypeError, "factor_of_safety"),
        ({"design_wind_percentile": 20}, ValueError, "design_wind_percentile"),
        ({"design_wind_percentile": "x"}, TypeError, "design_wind_percentile"),
    ],
)
def test_paper_config_names_the_bad_parameter(kwargs, err, text):
    with pytest.raises(err, match=text):
        SystemConfig.paper(**kwargs)


# ------------------------------------------------------------------ accepted inputs
@pytest.mark.parametrize("gusts", [True, False, np.bool_(True), GustModel()])
def test_gusts_accepts_bools_and_a_gust_model(gusts):
    env = DeployEnv(gusts=gusts, **FAST)
    env.reset(seed=0)
    env.step(np.zeros(2, np.float32))


def test_a_user_wind_profile_reports_no_percentile():
    """With a WindProfile as wind_profile the episodes have no percentile: info reports NaN,
    observing it or drawing one is refused, at construction or at reset."""
    env = DeployEnv(wind_profile=USER_WIND, **FAST)
    _, info = env.reset(seed=0)
    assert math.isnan(info["wind_percentile"])
    assert env.task.sim.wind_profile(int(env.task._widx[0])) == USER_WIND
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert math.isnan(info["wind_percentile"])
    with pytest.raises(ValueError, match="wind_percentile"):
        env.reset(options={"wind_percentile": 80})


def test_a_named_site_follows_the_percentile():
    """A site name as wind_profile: the episode's percentile picks that site's profile (and
    info reports it)."""
    env = DeployEnv(wind_profile="spaceport_america", wind_percentile=(60, 90), **FAST)
    seen = set()
    for seed in range(8):
        _, info = env.reset(seed=seed)
        p = float(info["wind_percentile"])
        seen.add(p)
        got = env.task.sim.wind_profile(int(env.task._widx[0]))
        assert got == WindProfile.named("spaceport_america", p)
    assert seen == {60.0, 90.0}
    _, info = env.reset(options={"wind_percentile": 75.5})
    assert info["wind_percentile"] == 75.5


def test_retrieve_from_the_documented_lowest_helium_in_the_strongest_wind():
    """The documented range works: retrieval starts at INITIAL_HELIUM_MIN in the 99-percentile
    wind (the bisection that set it also covered n_links 1..50)."""
    low = INITIAL_HELIUM_MIN["retrieve"]
    for n_links in (3, 50):
        env = RetrieveEnv(initial_helium=low, wind_percentile=99.0, n_links=n_links)
        _, info = env.reset(seed=0)
        assert info["cable_length_m"] == pytest.approx(env.task.full_length)
    env = DeployEnv(initial_helium=INITIAL_HELIUM_MIN["deploy"], wind_percentile=99.0)
    env.reset(seed=0)


def test_a_misspelt_option_gets_the_closest_name():
    """A near miss of an option name, in the constructor or in reset, says which was meant."""
    with pytest.raises(TypeError, match=r"did you mean 'wind_percentile'\?"):
        DeployEnv(wind_percentil=90)
    with pytest.raises(ValueError, match=r"did you mean 'initial_helium'\?"):
        DeployEnv(**FAST).reset(seed=0, options={"initial_heluim": 1.0})
    with pytest.raises(TypeError) as info:  # nothing close: the list alone
        DeployEnv(colour="red")
    assert "did you mean" not in str(info.value) and "wind_percentile" in str(info.value)
