"""The compiled evaluation's statics outputs (generalized forces G, force through each
segment's centre) against the numpy oracle, which computes them from chain.py's statement
independently. The equilibrium solve iterates on them, so an error here moves every reset."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from reference.numpy_oracle import NumpySimulator

from tether_gym.physics import Simulator, SystemConfig


@pytest.mark.parametrize("n_links", [1, 3, 5])
@pytest.mark.parametrize("pitch", [False, True])
def test_statics_outputs_match_the_numpy_oracle(n_links, pitch):
    cfg = SystemConfig.paper(wind_percentile=90, n_links=n_links, pitch_dof=pitch)
    sim = Simulator(cfg, batch_size=4)
    ref = NumpySimulator(dataclasses.replace(cfg, integrator="rk4"), batch_size=4)
    rng = np.random.default_rng(n_links)
    k = sim.params.n_segments
    psi = rng.uniform(0.2, 1.4, size=(4, k))  # not an equilibrium: G is far from zero
    psi_dot = rng.uniform(-0.01, 0.01, size=(4, k))
    length = np.array([300.0, 5_000.0, 20_000.0, 32_000.0])
    rate = np.array([5.0, -2.0, 0.0, 10.0])
    accel = np.array([0.0, 0.1, -0.1, 0.0])
    helium = np.full(4, cfg.balloon.helium_mass_kg)
    widx = np.zeros(4, dtype=np.intp)
    gust = np.array([0.0, 0.5, -0.5, 1.0])
    args = (psi, psi_dot, length, rate, accel, helium, widx, gust)
    got = sim._evaluate(*args, full=True)
    want = ref._evaluate(*args, full=True)
    scale_g = np.max(np.abs(want.generalized_force), axis=1, keepdims=True)
    np.testing.assert_allclose(
        got.generalized_force / scale_g, want.generalized_force / scale_g, atol=1e-10
    )
    scale_f = np.max(np.abs(want.force_above), axis=(1, 2), keepdims=True)
    np.testing.assert_allclose(got.force_above / scale_f, want.force_above / scale_f, atol=1e-10)
    assert np.all(np.abs(want.generalized_force) > 0.0)  # the check compares something
