"""Fuzz of the public entry points with bad inputs: every one is refused with a TypeError or a
ValueError whose message names the parameter, none is accepted silently.

Each entry point's parameters are declared below with what they accept (a real number in a
range, an integer in a range, a bool, ...); hypothesis draws values that break the declaration
(wrong types: strings, None, bools, complex numbers, nested lists; NaN and infinities; values
just outside the range) and calls the entry point with one bad value at a time. A call that
returns instead of raising is a silent acceptance and fails the test. The tables of
``tests/envs/test_options.py`` pin the exact messages; this file searches for what they miss.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import tether_gym  # noqa: F401  (registers the environments)
from tether_gym.envs import WindDrift
from tether_gym.physics import GustModel, Simulator, SystemConfig

IDS = {
    "deploy": "tether_gym/Deploy-v2",
    "retrieve": "tether_gym/Retrieve-v2",
    "station": "tether_gym/Station-v2",
}
SETTINGS = settings(
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)


@dataclass(frozen=True)
class Real:
    """A real number in [low, high] (open ends where said); ``none`` if None is accepted."""

    low: float
    high: float
    low_open: bool = False
    high_open: bool = False
    none: bool = False


@dataclass(frozen=True)
class Int:
    """An integer (not a bool) in [low, high]."""

    low: int
    high: int


@dataclass(frozen=True)
class Bool:
    """True or False."""


WRONG_TYPES = st.sampled_from(
    ["3", "yes", b"1", 1 + 2j, np.complex128(1.0), [[1.0, 2.0]], {"a": 1}, object()]
)


def bad_values(spec) -> st.SearchStrategy:
    """Values that break ``spec``."""
    if isinstance(spec, Bool):
        return st.one_of(WRONG_TYPES, st.sampled_from([0, 1, 0.5, None, "no", np.int64(1)]))
    if isinstance(spec, Int):
        return st.one_of(
            WRONG_TYPES,
            st.sampled_from([None, True, False, 2.5, math.nan, math.inf, float(spec.low)]),
            st.integers(max_value=spec.low - 1),
            st.integers(min_value=spec.high + 1, max_value=spec.high + 10**15),
        )
    outside = [math.nan, -math.inf, math.inf, True, False]
    if not spec.none:
        outside.append(None)
    if spec.low_open:
        outside.append(spec.low)
    if spec.high_open:
        outside.append(spec.high)
    options = [WRONG_TYPES, st.sampled_from(outside)]
    if math.isfinite(spec.low):
        below = st.floats(max_value=spec.low, exclude_max=True, allow_nan=False)
        options.append(below.filter(lambda v: v < spec.low))
    if math.isfinite(spec.high):
        above = st.floats(min_value=spec.high, exclude_min=True, allow_nan=False)
        options.append(above.filter(lambda v: v > spec.high))
    return st.one_of(*options)


def refuses(call: Callable[[], Any], name: str, value) -> None:
    """``call()`` raises TypeError or ValueError naming ``name``; a return is a failure."""
    try:
        call()
    except (TypeError, ValueError) as err:
        assert name in str(err), f"{name}={value!r}: the error does not name it: {err}"
    else:
        pytest.fail(f"{name}={value!r} was accepted silently")


# ---------------------------------------------------------------------------- env options
PERCENT = Real(50.0, 99.0)
DRUM_M = SystemConfig.paper().drum_capacity_m  # the paper tether's designed length
ENV_OPTIONS: dict[str, dict[str, Any]] = {
    "common": {
        "wind_percentile": PERCENT,
        "n_links": Int(1, 50),
        "control_interval_s": Real(0.1, 600.0),
        "max_episode_s": Real(1.0, 1e6, none=True),
        "tension_threshold": Real(0.0, 1.0, high_open=True),
        "cost_threshold": Real(0.0, 1.0, low_open=True),
        "dynamic_pressure_limit_pa": Real(0.0, 1e4, low_open=True),
        "observe_wind_percentile": Bool(),
        "gamma": Real(0.0, 1.0, low_open=True),
        "initial_cable_length_m": Real(10.0, DRUM_M, none=True),
    },
    "deploy": {
        "initial_helium": Real(0.5, 2.0),
        "target_altitude_m": Real(1000.0, 40_000.0, none=True),
        "station_window_s": Real(0.0, 1e5),
    },
    "retrieve": {"initial_helium": Real(0.86, 2.0), "success_cable_length_m": Real(10.0, 1e4)},
    "station": {"station_cable_length_m": Real(5000.0, 32_655.0)},
}
RESET_OPTIONS = {
    "wind_percentile": PERCENT,
    "initial_helium": Real(0.86, 2.0),
    "initial_cable_length_m": Real(10.0, DRUM_M),
}
DRIFT_FIELDS = {
    "low": Real(50.0, 99.0, none=True),
    "high": Real(50.0, 99.0, none=True),
    "rate_pct_per_h": Real(0.0, 100.0),
    "reversion_h": Real(0.0, 1000.0, low_open=True),
    "quantum_pct": Real(0.05, 10.0),
}
GUST_FIELDS = {"intensity": Real(0.0, 1.0), "time_scale_s": Real(0.0, 1e6, low_open=True)}


def _option_cases():
    for task, options in ENV_OPTIONS.items():
        tasks = ("deploy", "retrieve", "station") if task == "common" else (task,)
        for name, spec in options.items():
            for t in tasks:
                yield t, name, spec


OPTION_CASES = list(_option_cases())


@pytest.mark.parametrize(("task", "name", "spec"), OPTION_CASES, ids=lambda v: str(v))
@SETTINGS
@given(data=st.data())
def test_env_options_refuse_bad_values(task, name, spec, data):
    value = data.draw(bad_values(spec), label=name)
    refuses(lambda: gym.make(IDS[task], **{name: value}), name, value)


@pytest.mark.parametrize("name", sorted(DRIFT_FIELDS))
@SETTINGS
@given(data=st.data())
def test_wind_drift_refuses_bad_fields(name, data):
    value = data.draw(bad_values(DRIFT_FIELDS[name]), label=name)
    refuses(lambda: WindDrift(**{name: value}), f"wind_drift.{name}", value)
    # as a dict option of a task: the same message (not one about the keys)
    refuses(lambda: gym.make(IDS["deploy"], wind_drift={name: value}), f"wind_drift.{name}", value)


@pytest.mark.parametrize("name", sorted(GUST_FIELDS))
@SETTINGS
@given(data=st.data())
def test_gust_model_refuses_bad_fields(name, data):
    value = data.draw(bad_values(GUST_FIELDS[name]), label=name)
    refuses(lambda: GustModel(**{name: value}), f"GustModel.{name}", value)


@SETTINGS
@given(
    start=st.floats(50.0, 99.0),
    low=st.floats(50.0, 99.0),
    width=st.floats(0.0, 49.0),
    task=st.sampled_from(["deploy", "station"]),
)
def test_a_start_percentile_outside_the_drift_is_refused(start, low, width, task):
    high = min(low + width, 99.0)
    drift = {"low": low, "high": high}
    if low <= start <= high:
        gym.make(IDS[task], wind_percentile=start, wind_drift=drift)  # accepted
        return
    refuses(
        lambda: gym.make(IDS[task], wind_percentile=start, wind_drift=drift),
        "wind_percentile",
        start,
    )


# ---------------------------------------------------------------------------- reset, actions
_ENVS: dict[str, Any] = {}


def _env(kind: str):
    """One environment per kind, built and reset once (the kernels compile once)."""
    if kind not in _ENVS:
        if kind == "vector":
            env = gym.make_vec(IDS["retrieve"], 3, vectorization_mode="vector_entry_point")
        else:
            env = gym.make(IDS[kind], max_episode_s=100.0)
        env.reset(seed=0)
        _ENVS[kind] = env
    return _ENVS[kind]


@pytest.mark.parametrize("name", sorted(RESET_OPTIONS))
@SETTINGS
@given(data=st.data())
def test_reset_options_refuse_bad_values(name, data):
    value = data.draw(bad_values(RESET_OPTIONS[name]), label=name)
    refuses(lambda: _env("retrieve").reset(seed=1, options={name: value}), name, value)
    refuses(lambda: _env("vector").reset(seed=1, options={name: value}), name, value)


def _bad_actions(batch: int | None) -> st.SearchStrategy:
    shape = (2,) if batch is None else (batch, 2)
    wrong = [
        "ab",
        None,
        np.full(shape, 0.5 + 1j),
        np.full(shape, True),
        np.full(shape, "x"),
        np.zeros((3,)),
        np.zeros((1, 2, 2)),
        [0.1, [0.2, 0.3]],
    ]
    nonfinite = st.builds(
        lambda v, i: np.where(np.arange(np.prod(shape)).reshape(shape) == i, v, 0.0),
        st.sampled_from([math.nan, math.inf, -math.inf]),
        st.integers(0, int(np.prod(shape)) - 1),
    )
    return st.one_of(st.sampled_from(wrong), nonfinite)


@SETTINGS
@given(data=st.data())
def test_actions_refuse_bad_values(data):
    env = _env("deploy")
    a = data.draw(_bad_actions(None))
    refuses(lambda: env.step(a), "action", a)
    venv = _env("vector")
    b = data.draw(_bad_actions(3))
    refuses(lambda: venv.step(b), "action", b)


@SETTINGS
@given(
    seed=st.one_of(
        st.sampled_from([1.5, "0", True, np.random.default_rng(0), [0, 1], [0, 1, 2, 3], {0}]),
        st.integers(max_value=-1),
    )
)
def test_vector_seeds_refuse_bad_values(seed):
    refuses(lambda: _env("vector").reset(seed=seed), "seed", seed)


@SETTINGS
@given(n=st.one_of(st.sampled_from([True, 0, -1, 2.0, "4", None]), st.integers(2**16 + 1)))
def test_num_envs_refuses_bad_values(n):
    make = gym.make_vec
    refuses(lambda: make(IDS["deploy"], n, vectorization_mode="vector_entry_point"), "num_envs", n)


# ---------------------------------------------------------------------------- the physics core
PAPER_ARGS = {
    "wind_percentile": PERCENT,
    "n_links": Int(1, 200),
    "helium_ratio": Real(0.0, 3.0, low_open=True),
    "design_wind_percentile": PERCENT,
    "factor_of_safety": Real(1.0, 100.0, low_open=True),
    "pitch_dof": Bool(),
    "max_step_s": Real(0.0, 600.0, low_open=True),
    "step_error_limit": Real(0.0, 10.0, low_open=True),
    "max_substep_s": Real(0.0, 100.0, low_open=True),
    "jacobian_max_age": Int(1, 10_000),
}


@pytest.mark.parametrize("name", sorted(PAPER_ARGS))
@SETTINGS
@given(data=st.data())
def test_system_config_refuses_bad_values(name, data):
    value = data.draw(bad_values(PAPER_ARGS[name]), label=name)
    refuses(lambda: SystemConfig.paper(**{name: value}), name, value)


@SETTINGS
@given(value=st.one_of(WRONG_TYPES, st.sampled_from(["yes", True, 0.1, 1])))
def test_system_config_refuses_a_gust_model_that_is_not_one(value):
    refuses(lambda: SystemConfig.paper(gusts=value), "gusts", value)


_SIM: dict[str, Any] = {}


def _sim():
    if not _SIM:
        sim = Simulator(SystemConfig.paper(n_links=3))
        _SIM["sim"], _SIM["state"] = sim, sim.equilibrium(cable_length=500.0)
    return _SIM["sim"], _SIM["state"]


STEP_ARGS = {"winch_rate": Real(-math.inf, math.inf), "vent_rate": Real(-math.inf, math.inf)}


@pytest.mark.parametrize("name", sorted(STEP_ARGS))
@SETTINGS
@given(data=st.data())
def test_simulator_step_refuses_bad_commands(name, data):
    sim, state = _sim()
    value = data.draw(bad_values(STEP_ARGS[name]), label=name)
    args = {"winch_rate": 1.0, "vent_rate": 0.0, name: value}
    refuses(lambda: sim.step(state, dt=10.0, **args), name, value)


@SETTINGS
@given(dt=bad_values(Real(0.0, 3600.0, low_open=True)))
def test_simulator_step_refuses_a_bad_dt(dt):
    sim, state = _sim()
    refuses(lambda: sim.step(state, 1.0, 0.0, dt=dt), "dt", dt)


@SETTINGS
@given(
    field=st.sampled_from(["cable_length", "helium_mass"]),
    value=st.one_of(st.floats(max_value=-1e-9), st.floats(min_value=DRUM_M + 1e-6)),
)
def test_simulator_step_refuses_a_state_off_the_drum(field, value):
    sim, state = _sim()
    if field == "helium_mass" and value > 0:
        return  # any positive helium is a state (the ducts vent what the balloon cannot hold)
    bad = dataclasses.replace(state, **{field: np.full(1, value)})
    refuses(lambda: sim.step(bad, 1.0, 0.0, 10.0), f"state.{field}", value)


@SETTINGS
@given(state=st.sampled_from([None, 3, "state", {"psi": 0.0}]))
def test_simulator_refuses_what_is_not_a_state_or_config(state):
    sim, _ = _sim()
    refuses(lambda: sim.step(state, 1.0), "state", state)
    refuses(lambda: Simulator(state), "cfg", state)


EQUILIBRIUM_ARGS = {
    "cable_length": Real(10.0, DRUM_M),
    "time": Real(0.0, 1e12),
    "tol": Real(0.0, 1e-2, low_open=True),
    "max_iter": Int(1, 10**7),
}


@pytest.mark.parametrize("name", sorted(EQUILIBRIUM_ARGS))
@SETTINGS
@given(data=st.data())
def test_equilibrium_refuses_bad_values(name, data):
    sim, _ = _sim()
    value = data.draw(bad_values(EQUILIBRIUM_ARGS[name]), label=name)
    args = {"cable_length": 500.0, name: value}
    refuses(lambda: sim.equilibrium(**args), name, value)
