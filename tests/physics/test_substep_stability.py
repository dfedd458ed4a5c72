"""The sub-step rule's premise: the chain's fastest mode is about 2 c / l at the actual tension.

The automatic sub-step is h = courant * l / c with c = sqrt(T_max / m') from the tension at the
start of the step (module doc of ``tether_gym.physics.simulator``). If the chain's fastest mode
were not ~2 c / l, either the default (courant 0.5) would be unstable or a step well past
RK4's limit (h ~ 1.4 l / c for omega = 2 c / l) would not be: both are checked here with
forced sub-steps from a slightly disturbed equilibrium at fixed length in the 75 % wind.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tether_gym.physics import Simulator, SystemConfig


@pytest.fixture(scope="module")
def sim():
    return Simulator(SystemConfig.paper(wind_percentile=75, integrator="rk4"), batch_size=1)


def _wave_time(sim, state) -> float:
    """l / c at the state's actual tension (c = sqrt(r) c_max, r the worst hinge ratio)."""
    d = sim.diagnostics(state)
    c = sim.cfg.tether.wave_speed_bound_mps * np.sqrt(d.tension_ratio_max[0])
    return state.cable_length[0] / sim.cfg.n_links / c


def _max_rate_after(sim, state, h: float, seconds: float = 200.0) -> float:
    for _ in range(round(seconds / 10.0)):
        state, d = sim.step(state, 0.0, 0.0, 10.0, substep=h)
        if d.diverged[0]:
            return np.inf
    return float(np.abs(state.psi_dot).max())


@pytest.mark.parametrize("length", [200.0, 1000.0])
def test_default_courant_is_stable_and_twice_rk4s_limit_is_not(sim, length):
    state = sim.equilibrium(length)
    state = dataclasses.replace(state, psi_dot=state.psi_dot + 1e-3)  # excite every mode
    t_wave = _wave_time(sim, state)
    calm = _max_rate_after(sim, state, sim.cfg.courant * t_wave)
    assert calm < 1e-2, f"L={length}: the default sub-step let the chain grow to {calm:.3g} rad/s"
    wild = _max_rate_after(sim, state, 2.0 * t_wave)
    assert wild > 100 * calm, (
        f"L={length}: h = 2 l/c stayed stable ({wild:.3g} vs {calm:.3g} rad/s): the fastest "
        "mode is slower than the sub-step rule assumes"
    )
