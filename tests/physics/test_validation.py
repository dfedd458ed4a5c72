"""Bad input raises a ValueError that names the parameter and its accepted range."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tether_gym.physics import (
    BalloonConfig,
    Simulator,
    SystemConfig,
    TetherProfile,
    WinchConfig,
    WindProfile,
)


@pytest.fixture(scope="module")
def cfg():
    return SystemConfig.paper()


@pytest.mark.parametrize("n", [0, -3])
def test_links_below_one(cfg, n):
    with pytest.raises(ValueError, match=r"n_links must be an integer in \[1, "):
        dataclasses.replace(cfg, n_links=n)
    with pytest.raises(ValueError, match="n_links"):
        SystemConfig.paper(n_links=n)


def test_links_not_integer(cfg):
    with pytest.raises(ValueError, match="n_links must be an integer"):
        dataclasses.replace(cfg, n_links=2.5)


@pytest.mark.parametrize("p", [49.9, 99.5, math.nan, -1.0])
def test_percentile_out_of_range(p):
    with pytest.raises(ValueError, match=r"percentile must be in \[50, 99\]"):
        SystemConfig.paper(wind_percentile=p)
    with pytest.raises(ValueError, match=r"percentile must be in \[50, 99\]"):
        WindProfile.summer_i(p)


@pytest.mark.parametrize(
    ("field", "value", "pattern"),
    [
        ("design_volume_m3", -1.0, r"design_volume_m3 must be in \(0, inf\]"),
        ("design_volume_m3", 0.0, r"design_volume_m3 must be in \(0, inf\]"),
        ("envelope_mass_kg", -5.0, r"envelope_mass_kg must be in \[0, inf\]"),
        ("helium_mass_kg", math.nan, r"helium_mass_kg must be in \(0, inf\]"),
        ("max_vent_rate_kg_s", -0.1, r"max_vent_rate_kg_s must be in \[0, inf\]"),
        ("harness_length_m", -1.0, r"harness_length_m must be in \[0, 1000\]"),
    ],
)
def test_balloon_fields(field, value, pattern):
    with pytest.raises(ValueError, match=pattern):
        BalloonConfig(**{field: value})


def test_tether_negative_lengths_and_areas():
    with pytest.raises(ValueError, match=r"length_m must be in \(0, inf\]"):
        TetherProfile.uniform(-100.0, 0.01)
    with pytest.raises(ValueError, match=r"diameter_m must be in \(0, inf\]"):
        TetherProfile.uniform(100.0, -0.01)
    with pytest.raises(ValueError, match="arc_length_m must start at 0 and be strictly increasing"):
        TetherProfile(arc_length_m=(0.0, -5.0), area_m2=(1e-4, 1e-4))
    with pytest.raises(ValueError, match=r"area_m2 must be in \(0, inf\]"):
        TetherProfile(arc_length_m=(0.0, 5.0), area_m2=(1e-4, -1e-4))


def test_winch_fields():
    with pytest.raises(ValueError, match=r"min_length_m must be in \(0, inf\]"):
        WinchConfig(min_length_m=-1.0)
    with pytest.raises(ValueError, match=r"max_payout_rate_mps must be in \[0, 100\]"):
        WinchConfig(max_payout_rate_mps=-2.0)


def test_cable_length_out_of_range(cfg):
    sim = Simulator(cfg)
    with pytest.raises(ValueError, match=r"cable_length must be in \[10, "):
        sim.equilibrium(-50.0)
    with pytest.raises(ValueError, match="cable_length must be in"):
        sim.equilibrium(cfg.drum_capacity_m * 2)
    with pytest.raises(ValueError, match="cable_length must be in"):
        sim.equilibrium(math.nan)


def test_nan_commands_raise(cfg):
    sim = Simulator(cfg)
    state = sim.equilibrium(500.0)
    with pytest.raises(ValueError, match=r"winch_rate must be finite \(m/s\)"):
        sim.step(state, math.nan, 0.0, 10.0)
    with pytest.raises(ValueError, match=r"vent_rate must be finite \(kg/s\)"):
        sim.step(state, 1.0, math.inf, 10.0)
    with pytest.raises(ValueError, match=r"dt must be in \(0, 3600\] s"):
        sim.step(state, 1.0, 0.0, -1.0)
    with pytest.raises(ValueError, match=r"winch_rate must be a scalar or have shape \(1,\)"):
        sim.step(state, np.zeros(3), 0.0, 10.0)


def test_batch_size_invalid(cfg):
    with pytest.raises(ValueError, match=r"batch_size must be an integer in \[1, 1048576\]"):
        Simulator(cfg, batch_size=0)


def test_configs_are_frozen_and_replaceable(cfg):
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.n_links = 5
    five = dataclasses.replace(cfg, n_links=5)
    assert five.n_links == 5 and cfg.n_links == 3


def test_step_accepts_any_batch_size(cfg):
    """A state of any batch size steps on one simulator; each row equals its solo run."""
    sim = Simulator(cfg, batch_size=1)
    pair = sim.equilibrium(np.array([300.0, 800.0]))
    _, d2 = sim.step(pair, np.array([5.0, -1.0]), 0.0, 10.0)
    _, d1 = sim.step(pair.select([1]), -1.0, 0.0, 10.0)
    assert d2.altitude.shape == (2,)
    assert d2.altitude[1] == d1.altitude[0]
    with pytest.raises(ValueError, match=r"winch_rate must be a scalar or have shape \(2,\)"):
        sim.step(pair, np.zeros(3), 0.0, 10.0)


def test_equilibrium_initial_guess(cfg):
    sim = Simulator(cfg)
    ref = sim.equilibrium(5000.0)
    again = sim.equilibrium(5000.0, initial_psi=ref.psi + 0.01)
    np.testing.assert_allclose(again.psi, ref.psi, atol=1e-9)
    with pytest.raises(ValueError, match="initial_psi must be finite"):
        sim.equilibrium(5000.0, initial_psi=np.full((1, 3), np.nan))
