"""Simulator.helium_held: the envelope holds what it is given until the gas fills the design
volume at the balloon's altitude; the rest is what the ducts vent (the DOP853 reference
reads it to vent as the simulator does)."""

from __future__ import annotations

import dataclasses

import numpy as np

from tether_gym.physics import Simulator, SystemConfig


def test_helium_held_below_and_at_full_volume():
    sim = Simulator(SystemConfig.paper(wind_percentile=75.0), batch_size=2)
    state = sim.equilibrium(np.array([200.0, sim.cfg.drum_capacity_m]))
    held = sim.helium_held(state)
    d = sim.diagnostics(state)
    design = sim.cfg.balloon.design_volume_m3
    assert d.gas_volume[0] < design and held[0] == state.helium_mass[0]  # low: all of it
    # Twice the helium at float altitude overfills the envelope: it holds what fills the
    # design volume there, independently of how much more it was given.
    over = dataclasses.replace(state, helium_mass=state.helium_mass * np.array([1.0, 2.0]))
    over3 = dataclasses.replace(state, helium_mass=state.helium_mass * np.array([1.0, 3.0]))
    h2, h3 = sim.helium_held(over), sim.helium_held(over3)
    assert h2[1] < over.helium_mass[1] and h2[1] == h3[1]
    np.testing.assert_allclose(sim.diagnostics(over).gas_volume[1], design, rtol=1e-12)
