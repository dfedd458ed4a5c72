"""The cable's distributed loads on the links (SystemConfig.load_rule).

* The default rule integrates the drag along each straight link: its generalized forces match
  a 4,000-point midpoint sum written here (local air, wind from the profile, diameter of the
  tapered cable, velocity linear along the moving link; a force at fraction u of link j weighs
  u on link j's own angle and 1 on the angles below), through the jet of the p90 wind.
* The adaptive rule's loads are continuous in the link length where it changes its number of
  points (the winch changes the length continuously).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from reference import numpy_oracle

from tether_gym.physics import Simulator, SystemConfig, atmosphere, lookups

_PSI = np.radians([25.0, 40.0, 60.0])  # a chain through the jet, not in equilibrium
_PSI_DOT = np.array([0.01, -0.02, 0.015])  # rad/s


def _generalized_force(sim: Simulator, params, length: float, psi_dot) -> np.ndarray:
    one = np.ones(1)
    ev = numpy_oracle.evaluate(
        params,
        _PSI[None, :],
        np.asarray(psi_dot, dtype=float)[None, :],
        np.array([length]),
        np.zeros(1),
        np.zeros(1),
        np.array([sim.cfg.balloon.helium_mass_kg]),
        np.zeros(1, dtype=np.intp),
        one,
    )
    return ev.generalized_force[0]


def _drag_generalized_force(cfg: SystemConfig, length: float) -> np.ndarray:
    """The cable drag's share of the generalized forces: the evaluation with the cable's drag
    coefficients minus the one without (weight, balloon and inertia cancel)."""
    sim = numpy_oracle.NumpySimulator(dataclasses.replace(cfg, integrator="rk4"))
    no_drag = dataclasses.replace(sim.params, cd_normal=0.0, cf_tangential=0.0)
    return _generalized_force(sim, sim.params, length, _PSI_DOT) - _generalized_force(
        sim, no_drag, length, _PSI_DOT
    )


def _reference_drag_generalized_force(cfg: SystemConfig, length: float, m: int = 4000):
    n = cfg.n_links
    tether = cfg.tether
    link = length / n
    u_dir = np.stack((np.cos(_PSI), np.sin(_PSI)), axis=1)
    u_perp = np.stack((-np.sin(_PSI), np.cos(_PSI)), axis=1)
    hinge = np.vstack((np.zeros(2), np.cumsum(link * u_dir, axis=0)))
    hinge_vel = np.vstack((np.zeros(2), np.cumsum(link * _PSI_DOT[:, None] * u_perp, axis=0)))
    frac = (np.arange(m) + 0.5) / m
    g = np.zeros(n)
    for j in range(n):
        pts = hinge[j] + frac[:, None] * link * u_dir[j]
        vel = hinge_vel[j] + frac[:, None] * link * _PSI_DOT[j] * u_perp[j]
        s = length * (n - j) / n - frac * link  # arc length from the balloon end
        rho = atmosphere(pts[:, 1]).density
        rel = np.stack((cfg.wind.speed(pts[:, 1]) - vel[:, 0], -vel[:, 1]), axis=1)
        ut = rel @ u_dir[j]
        rel_n = rel - ut[:, None] * u_dir[j]
        q = 0.5 * rho * tether.diameter(s) * (link / m)
        force = (q * tether.normal_drag_coefficient * np.hypot(*rel_n.T))[:, None] * rel_n + (
            q * tether.tangential_drag_coefficient * math.pi * np.abs(ut) * ut
        )[:, None] * u_dir[j]
        g[j] += link * u_perp[j] @ (frac @ force)  # its own link, weighted by u
        for i in range(j):  # the links below carry it in full
            g[i] += link * u_perp[i] @ force.sum(axis=0)
    return g


def test_link_drag_is_the_integral_along_the_link() -> None:
    cfg = SystemConfig.paper(wind_percentile=90, n_links=3)
    assert cfg.load_rule == "gauss"
    length = cfg.tether.length_m
    ref = _reference_drag_generalized_force(cfg, length)
    scale = float(np.max(np.abs(ref)))
    errs = {}
    for rule in ("gauss", "centre"):
        got = _drag_generalized_force(dataclasses.replace(cfg, load_rule=rule), length)
        errs[rule] = float(np.max(np.abs(got - ref))) / scale
    print(f"\ndrag generalized forces vs a 4000-point sum: {ref.round(0)} N m; errors {errs}")
    assert errs["gauss"] < 3e-3, errs
    assert errs["centre"] > 10.0 * errs["gauss"], errs  # the check can tell the rules apart


@pytest.mark.parametrize("steps", [2.0, 2.25, 3.0, 5.25, 7.0])
def test_adaptive_rule_is_continuous_in_the_link_length(steps: float) -> None:
    """At a link length of ``steps`` point spacings the rule changes its blend or its count."""
    cfg = SystemConfig.paper(wind_percentile=90, n_links=3)
    length = 3 * steps * cfg.load_point_spacing_m
    sim = numpy_oracle.NumpySimulator(dataclasses.replace(cfg, integrator="rk4"))
    counts = [cfg.load_quadrature(length * f / 3)[0].size for f in (1 - 1e-6, 1 + 1e-6)]
    g = [
        _generalized_force(sim, sim.params, length * (1.0 + eps), _PSI_DOT) for eps in (-1e-9, 1e-9)
    ]
    jump = float(np.max(np.abs(g[1] - g[0]))) / float(np.max(np.abs(g[0])))
    assert jump < 1e-7, f"at {length:.0f} m ({counts} points): relative jump {jump:.2e}"


def test_tabulated_density_for_the_cable_loads_is_within_its_stated_error() -> None:
    """The cable's loads read US76 density from a 25 m table (the oracle's density_at, and the
    kernel's copy of it in the parameter vector): within 1.5e-4 of the full formulas from 0 to
    59 km, and the kernel's interpolation equals the numpy one."""
    from tether_gym.physics.atmosphere import temperature_pressure_density

    sim = Simulator(SystemConfig.paper(wind_percentile=75))
    z = np.linspace(0.0, 59_000.0, 20_001)
    exact = temperature_pressure_density(z)[2]
    table = numpy_oracle.density_at(sim.params, z)
    assert np.max(np.abs(table / exact - 1.0)) < 1.5e-4  # the worst next to the layer kinks
    prm = sim.kernel_tables()[0]
    kernel = np.array([lookups.density(prm, sim.params.wind_dz, float(v)) for v in z[::97]])
    np.testing.assert_allclose(kernel, table[::97], rtol=1e-14, atol=0.0)
