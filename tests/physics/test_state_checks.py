"""A state that does not fit the simulator, or holds NaN or inf, is a ValueError naming the field.

The compiled kernels do no bounds checks: on main, a state from another Simulator (its wind
index not in this one's bank) read past the wind table, and NaN angles came back as NaN.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from reference.numpy_oracle import make_simulator

from tether_gym.physics import (
    SimState,
    Simulator,
    SystemConfig,
    WindProfile,
    advance,
    diagnostics,
    validate,
)

BACKENDS = [
    pytest.param(
        "numba",
        marks=pytest.mark.skipif(not advance.AVAILABLE, reason="numba not installed"),
    ),
    "numpy",
]
FLOAT_FIELDS = [
    ("psi", "rad"),
    ("psi_dot", "rad/s"),
    ("cable_length", "m"),
    ("winch_rate", "m/s"),
    ("helium_mass", "kg"),
    ("time", "s"),
    ("gust", None),
    ("helium_vented_valve", "kg"),
    ("helium_vented_ducts", "kg"),
]


@pytest.fixture(scope="module")
def cfg():
    return SystemConfig.paper(wind_percentile=75.0, integrator="rk4")  # both backends


@pytest.fixture(scope="module")
def other(cfg):
    """Another simulator, with four profiles in its bank, and a state using its last one."""
    sim = Simulator(cfg, batch_size=2)
    for p in (50.0, 60.0, 90.0):
        sim.register_wind(WindProfile.summer_i(p))
    return sim, sim.equilibrium(np.array([1000.0, 2000.0]), wind_index=np.array([0, 3]))


@pytest.fixture(scope="module")
def state(cfg):
    return Simulator(cfg, batch_size=2).equilibrium(np.array([1000.0, 2000.0]))


def _with(state: SimState, name: str, index, value) -> SimState:
    arr = getattr(state, name).copy()
    arr[index] = value
    return dataclasses.replace(state, **{name: arr})


@pytest.mark.parametrize("backend", BACKENDS)
def test_wind_index_of_another_simulator(cfg, other, backend):
    sim = make_simulator(cfg, batch_size=2, backend=backend)
    _, foreign = other
    msg = r"state\.wind_index must be in \[0, 0\] \(this simulator's wind bank.*got 3 for system 1"
    with pytest.raises(ValueError, match=msg):
        sim.step(foreign, 1.0)
    with pytest.raises(ValueError, match=r"got -1 for system 0"):
        sim.step(_with(foreign, "wind_index", 0, -1), 1.0)
    # Registering the profile here makes the index valid (the same bank order).
    for p in (50.0, 60.0, 90.0):
        sim.register_wind(WindProfile.summer_i(p))
    new, diag = sim.step(foreign, 1.0)
    assert np.all(np.isfinite(new.psi)) and np.all(np.isfinite(diag.tensions))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize(("name", "unit"), FLOAT_FIELDS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_non_finite_state_entries(cfg, state, backend, name, unit, value):
    sim = make_simulator(cfg, batch_size=2, backend=backend)
    index = (1, 2) if name in ("psi", "psi_dot") else 1
    bad = _with(state, name, index, value)
    at = "[1, 2]" if name in ("psi", "psi_dot") else "[1]"
    u = "" if unit is None else f" \\({re.escape(unit)}\\)"
    with pytest.raises(ValueError, match=rf"state\.{name}{re.escape(at)} must be finite{u}, got"):
        sim.step(bad, 1.0)


def test_state_of_another_chain_size(cfg, state):
    sim = Simulator(dataclasses.replace(cfg, n_links=5), batch_size=2)
    with pytest.raises(ValueError, match=r"state\.psi must have shape \(B, 5\).*got \(2, 3\)"):
        sim.step(state, 1.0)
    with pytest.raises(ValueError, match=r"state\.time must have shape \(2,\).*got \(3,\)"):
        Simulator(cfg).step(dataclasses.replace(state, time=np.zeros(3)), 1.0)


def test_packed_check_names_the_field_for_every_column(cfg, state):
    """check_packed's names follow Simulator.pack's layout, column by column."""
    sim = Simulator(cfg, batch_size=2)
    k = sim.params.n_segments
    for name, unit in FLOAT_FIELDS:
        if name == "gust":
            continue
        for index in [(1, j) for j in range(k)] if name in ("psi", "psi_dot") else [1]:
            y, aux = sim.pack(_with(state, name, index, np.nan))
            at = ", ".join(map(str, index)) if isinstance(index, tuple) else str(index)
            u = re.escape(f" ({unit})")
            with pytest.raises(ValueError, match=rf"\(state\.{name}\[{at}\]\) must be finite{u}"):
                sim.check_packed(y, aux, state.wind_index, state.gust)
    y, aux = sim.pack(state)
    with pytest.raises(ValueError, match=r"^gust\[0\] must be finite, got inf"):
        sim.check_packed(y, aux, state.wind_index, np.array([np.inf, 0.0]))
    assert validate.N_AUX == diagnostics.N_AUX == aux.shape[1]
    # (solver is the integrator's memory: one of another shape or not finite is ignored)
    checked = {name for name, _ in FLOAT_FIELDS} | {"wind_index", "diverged", "solver"}
    assert checked == {f.name for f in dataclasses.fields(SimState)}


@pytest.mark.parametrize("backend", BACKENDS)
def test_step_packed_checks_its_inputs(cfg, state, other, backend):
    sim = make_simulator(cfg, batch_size=2, backend=backend)
    y, aux = sim.pack(state)
    widx, gust = state.wind_index.astype(np.int64), state.gust.copy()
    zeros, diag = np.zeros(2), np.zeros((2, sim.diag_size()))

    def step(**kw):
        args = dict(
            y=y.copy(),
            aux=aux.copy(),
            wind_index=widx,
            gust=gust,
            winch_rate=zeros,
            vent_rate=zeros,
            dt=10.0,
            diag=diag,
        )
        args.update(kw)
        sim.step_packed(**args)

    k = sim.params.n_segments
    bad_y = y.copy()
    bad_y[1, k] = np.nan
    with pytest.raises(ValueError, match=r"y\[1, 3\] \(state\.psi_dot\[1, 0\]\) must be finite"):
        step(y=bad_y)
    bad_aux = aux.copy()
    bad_aux[0, diagnostics.A_TIME] = np.inf
    with pytest.raises(ValueError, match=r"aux\[0, 0\] \(state\.time\[0\]\) must be finite \(s\)"):
        step(aux=bad_aux)
    with pytest.raises(ValueError, match=r"wind_index must be in \[0, 0\].*got 3 for system 1"):
        step(wind_index=other[1].wind_index.astype(np.int64))
    with pytest.raises(ValueError, match=r"gust\[1\] must be finite"):
        step(gust=np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match=r"winch_rate\[0\] must be finite \(m/s\)"):
        step(winch_rate=np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"y must have shape \(2, 9\)"):
        step(y=y[:, : 2 * k])
    with pytest.raises(ValueError, match=r"diag must have shape \(2, "):
        step(diag=diag[:, :-1])
    with pytest.raises(ValueError, match=r"carry must have shape \(2, "):
        step(carry=np.zeros((2, 3)))
    step()  # and the good inputs step
