"""Tests for tether_gym.physics.atmosphere (U.S. Standard Atmosphere 1976, 0-86 km)."""

from __future__ import annotations

import numpy as np
import pytest

from tether_gym.physics.atmosphere import (
    G0,
    R0_EARTH,
    R_AIR,
    Z_MAX_M,
    Z_MIN_M,
    AtmosphereState,
    atmosphere,
    speed_of_sound,
    temperature_pressure_density,
)

# Published US76 table values at geometric altitude (NOAA-S/T 76-1562, Table I).
# (z [m], T [K], p [Pa], rho [kg/m^3])
US76_TABLE = [
    (0.0, 288.150, 101325.0, 1.225000),
    (10000.0, 223.252, 26499.9, 0.4135103),
    (20000.0, 216.650, 5529.3, 0.08890964),
    (30000.0, 226.509, 1197.0, 0.01841010),
    (47000.0, 269.684, 115.85, 0.001496511),
]

# Geopotential layer bases (m'), converted to geometric altitude. 0 is included because the
# lowest layer is continued below sea level and must join the troposphere there too.
LAYER_BASES_H = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0])
LAYER_BASES_Z = R0_EARTH * LAYER_BASES_H / (R0_EARTH - LAYER_BASES_H)

RANGE_PATTERN = r"\bz\b.*\[-5000(\.0)?, 86000(\.0)?\] m"


@pytest.mark.parametrize(("z", "t_ref", "p_ref", "rho_ref"), US76_TABLE)
def test_matches_published_table(z: float, t_ref: float, p_ref: float, rho_ref: float) -> None:
    state = atmosphere(z)
    np.testing.assert_allclose(state.temperature, t_ref, rtol=1e-3)
    np.testing.assert_allclose(state.pressure, p_ref, rtol=1e-3)
    np.testing.assert_allclose(state.density, rho_ref, rtol=1e-3)


def test_density_at_100000_ft() -> None:
    np.testing.assert_allclose(atmosphere(30480.0).density, 0.01710149, rtol=1e-3)


def test_sea_level_viscosity_and_speed_of_sound() -> None:
    state = atmosphere(0.0)
    np.testing.assert_allclose(state.viscosity, 1.7894e-5, rtol=1e-3)
    np.testing.assert_allclose(speed_of_sound(state.temperature), 340.294, rtol=1e-5)


def test_below_sea_level_continues_troposphere() -> None:
    # US76 tabulates 320.676 K at -5 km geometric (the -6.5 K/km troposphere continued downwards).
    np.testing.assert_allclose(atmosphere(-5000.0).temperature, 320.676, rtol=1e-5)


def test_gas_constant_of_air() -> None:
    np.testing.assert_allclose(R_AIR, 287.0531, rtol=1e-6)


@pytest.mark.parametrize("z_b", LAYER_BASES_Z)
def test_continuous_across_layer_boundaries(z_b: float) -> None:
    below = atmosphere(z_b - 1e-3)
    above = atmosphere(z_b + 1e-3)
    assert abs(above.temperature / below.temperature - 1.0) < 1e-6
    assert abs(above.pressure / below.pressure - 1.0) < 1e-6


@pytest.mark.parametrize(
    "z", [-4000.0, 1000.0, 5000.0, 15000.0, 25000.0, 40000.0, 49000.0, 60000.0, 80000.0, 85500.0]
)
def test_hydrostatic_equilibrium(z: float) -> None:
    dz = 1.0
    _, p_lo, _ = temperature_pressure_density(np.array(z - dz))
    _, p_hi, _ = temperature_pressure_density(np.array(z + dz))
    _, _, rho = temperature_pressure_density(np.array(z))
    dp_dz = (p_hi - p_lo) / (2.0 * dz)
    g = G0 * (R0_EARTH / (R0_EARTH + z)) ** 2
    np.testing.assert_allclose(dp_dz, -rho * g, rtol=1e-5)


def test_ideal_gas_law() -> None:
    z = np.linspace(Z_MIN_M, Z_MAX_M, 301)
    state = atmosphere(z)
    np.testing.assert_allclose(
        state.pressure, state.density * R_AIR * state.temperature, rtol=1e-12
    )


def test_array_input_matches_scalar_calls() -> None:
    z = np.linspace(-3000.0, 84000.0, 12).reshape(3, 4)
    state = atmosphere(z)
    assert isinstance(state, AtmosphereState)
    for field in ("temperature", "pressure", "density", "viscosity"):
        values = getattr(state, field)
        assert isinstance(values, np.ndarray)
        assert values.shape == (3, 4)
        scalar = np.array([getattr(atmosphere(float(zi)), field) for zi in z.flat]).reshape(3, 4)
        np.testing.assert_array_equal(values, scalar)


def test_scalar_input_gives_0d_arrays() -> None:
    state = atmosphere(1234.5)
    for values in (state.temperature, state.pressure, state.density, state.viscosity):
        assert isinstance(values, np.ndarray)
        assert values.shape == ()


def test_kernel_matches_checked_entry_point() -> None:
    z = np.linspace(Z_MIN_M, Z_MAX_M, 57)
    t, p, rho = temperature_pressure_density(z)
    state = atmosphere(z)
    np.testing.assert_array_equal(t, state.temperature)
    np.testing.assert_array_equal(p, state.pressure)
    np.testing.assert_array_equal(rho, state.density)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, -6000.0, 90000.0])
def test_rejects_bad_altitude(bad: float) -> None:
    with pytest.raises(ValueError, match=RANGE_PATTERN):
        atmosphere(bad)
    with pytest.raises(ValueError, match=RANGE_PATTERN):
        atmosphere(np.array([0.0, 1000.0, bad]))


def test_accepts_range_endpoints() -> None:
    state = atmosphere(np.array([Z_MIN_M, Z_MAX_M]))
    assert np.all(np.isfinite(state.pressure))


def test_kernel_extrapolates_outside_range() -> None:
    t, p, rho = temperature_pressure_density(np.array([-6000.0, 90000.0]))
    for values in (t, p, rho):
        assert np.all(np.isfinite(values))
        assert np.all(values > 0.0)
    # Extrapolation continues the end layers: warmer and denser below, colder and thinner above.
    edge_t, edge_p, _ = temperature_pressure_density(np.array([Z_MIN_M, Z_MAX_M]))
    assert t[0] > edge_t[0] and p[0] > edge_p[0]
    assert t[1] < edge_t[1] and p[1] < edge_p[1]
