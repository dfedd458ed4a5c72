"""Invariants of the chain dynamics: energy conservation, RK4 order, settling in still air."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tether_gym.physics import Simulator, SystemConfig, WindProfile


def _frictionless(n_links: int, integrator: str = "rk4") -> SystemConfig:
    """The paper's system with every drag term and the wind switched off (RK4 by default: it
    conserves energy to its order; the L-stable default damps the fastest modes by design)."""
    cfg = SystemConfig.paper(n_links=n_links, integrator=integrator)
    return dataclasses.replace(
        cfg,
        wind=WindProfile.calm(),
        balloon=dataclasses.replace(cfg.balloon, drag_coefficient=0.0),
        tether=dataclasses.replace(
            cfg.tether, normal_drag_coefficient=0.0, tangential_drag_coefficient=0.0
        ),
    )


def _perturbed(sim: Simulator, length: float, amplitude: float):
    state = sim.equilibrium(length)
    k = state.psi.shape[1]
    kick = amplitude * np.sin(np.arange(k) + 1.0)[None, :]
    return dataclasses.replace(state, psi=state.psi + kick)


def _energy_error(sim, state, substep, duration, dt=10.0):
    """Max |E(t) - E(0)| and max kinetic energy over a run at a fixed length."""
    e0 = sim.diagnostics(state).mechanical_energy[0]
    err, ke_max = 0.0, 0.0
    for _ in range(round(duration / dt)):
        state, d = sim.step(state, 0.0, 0.0, dt, substep=substep)
        assert not d.diverged[0]
        err = max(err, abs(d.mechanical_energy[0] - e0))
        ke_max = max(ke_max, d.kinetic_energy[0])
    return err, ke_max, e0, d


def test_energy_conserved_without_drag_over_1000_s():
    cfg = _frictionless(3)
    sim = Simulator(cfg)
    state = _perturbed(sim, 5000.0, 0.05)
    err, ke_max, e0, d = _energy_error(sim, state, 0.05, 1000.0)
    assert d.gas_volume[0] < cfg.balloon.design_volume_m3, "test must stay below full volume"
    rel_ke = err / ke_max
    rel_total = err / abs(e0)
    assert ke_max > 1e4, f"the test needs real motion: max kinetic energy {ke_max:.3g} J"
    assert rel_ke < 1e-6, (
        f"energy drift {err:.3g} J over 1000 s = {rel_ke:.2e} of the max kinetic energy "
        f"{ke_max:.3g} J ({rel_total:.2e} of |E0| = {abs(e0):.3g} J)"
    )


@pytest.mark.parametrize("n_links", [1, 3])
def test_energy_error_falls_at_fourth_order(n_links):
    sim = Simulator(_frictionless(n_links))
    state = _perturbed(sim, 5000.0, 0.05)
    errors = [_energy_error(sim, state, h, 200.0)[0] for h in (0.8, 0.4, 0.2)]
    orders = [np.log2(errors[i] / errors[i + 1]) for i in range(2)]
    msg = f"energy errors {errors} at h = 0.8, 0.4, 0.2 s; observed orders {orders}"
    assert all(o > 3.5 for o in orders), msg


def test_settles_vertical_in_still_air_with_lift_balance():
    cfg = dataclasses.replace(SystemConfig.paper(n_links=3), wind=WindProfile.calm())
    sim = Simulator(cfg)
    state = _perturbed(sim, 3000.0, 0.1)
    for _ in range(200):
        state, d = sim.step(state, 0.0, 0.0, 20.0)
    tilt = np.max(np.abs(d.link_angles[0] - np.pi / 2))
    assert tilt < 1e-3, f"links still {tilt:.2e} rad off vertical after 4000 s"
    net_lift = d.net_lift[0]
    cable_weight = d.cable_mass_deployed[0] * cfg.gravity
    t_winch, t_balloon = d.tension_winch[0], d.tension_balloon[0]
    expected_winch = net_lift - cable_weight
    assert abs(t_winch / expected_winch - 1) < 5e-3, (
        f"winch tension {t_winch:.1f} N vs net lift - cable weight {expected_winch:.1f} N"
    )
    assert abs(t_balloon / net_lift - 1) < 5e-3, (
        f"balloon tension {t_balloon:.1f} N vs net lift {net_lift:.1f} N"
    )


def test_still_air_equilibrium_is_vertical_and_exact():
    cfg = dataclasses.replace(SystemConfig.paper(n_links=4), wind=WindProfile.calm())
    sim = Simulator(cfg)
    d = sim.diagnostics(sim.equilibrium(8000.0))
    assert np.allclose(d.link_angles, np.pi / 2, atol=1e-12), d.link_angles
    # Each hinge carries the net lift minus the cable hanging below the balloon down to it.
    s = np.linspace(8000.0, 0.0, 5)
    expected = d.net_lift[0] - cfg.tether.cumulative_mass(s) * cfg.gravity
    np.testing.assert_allclose(d.tensions[0], expected, rtol=1e-9)


def test_energy_conserved_with_pitch_degree_of_freedom():
    """The optional balloon pitch adds a harness segment; energy stays conserved."""
    cfg = dataclasses.replace(_frictionless(3), pitch_dof=True)
    sim = Simulator(cfg)
    state = _perturbed(sim, 5000.0, 0.05)
    err, ke_max, _e0, d = _energy_error(sim, state, None, 300.0)
    assert abs(d.pitch[0]) > 1e-3, "the pitch should move in this test"
    # The automatic sub-step is chosen for stability with drag (its accuracy is checked by
    # halving it over whole launches); undamped, it keeps the drift bounded and small.
    assert err / ke_max < 2e-2, (
        f"energy drift {err:.3g} J = {err / ke_max:.2e} of max kinetic energy with pitch on "
        "at the automatic sub-step"
    )
    err2 = _energy_error(sim, state, 0.05, 300.0)[0]
    assert err2 / ke_max < 1e-5, f"energy drift {err2 / ke_max:.2e} at a 0.05 s sub-step"


def test_slack_is_reported_when_the_balloon_loses_its_lift():
    """A rigid link can push; a cable cannot. Out of lift, the chain is flagged slack."""
    cfg = SystemConfig.paper()
    sim = Simulator(cfg)
    state = sim.equilibrium(2000.0)
    assert not sim.diagnostics(state).slack[0]
    heavy = dataclasses.replace(state, helium_mass=state.helium_mass * 0.1)
    d = sim.diagnostics(heavy)
    assert d.net_lift[0] < 0 and d.slack[0], (d.net_lift, d.hinge_forces)
    assert not d.broken[0], "a compressed chain is not a broken cable"
