"""The compiled RK4 kernel and the test suite's numpy oracle (RK4 only) give the same results."""

from __future__ import annotations

import numpy as np
import pytest
from reference.numpy_oracle import make_simulator

from tether_gym.physics import Simulator, SystemConfig, advance

pytestmark = pytest.mark.skipif(not advance.AVAILABLE, reason="numba not installed")


def _run(backend: str, n_steps: int, n_links: int = 3):
    cfg = SystemConfig.paper(
        wind_percentile=90, n_links=n_links, helium_ratio=1.2, integrator="rk4"
    )
    sim = make_simulator(cfg, batch_size=2, backend=backend)
    state = sim.equilibrium(np.array([200.0, 3000.0]))
    rows = []
    for i in range(n_steps):
        winch = np.array([10.0, -2.0 if i < 40 else 4.0])
        vent = np.array([0.2 if i < 20 else 0.0, 0.5])
        state, d = sim.step(state, winch, vent, 10.0)
        rows.append(
            np.concatenate(
                (
                    d.balloon_position.ravel(),
                    d.tensions.ravel(),
                    d.link_angles.ravel(),
                    d.link_rates.ravel(),
                    d.helium_mass,
                    d.cable_length,
                    d.tension_ratio_peak,
                    d.substeps.astype(float),
                )
            )
        )
    return np.array(rows)


@pytest.mark.parametrize("n_links", [1, 3])
def test_compiled_matches_numpy_over_a_launch(n_links):
    fast = _run("numba", 120, n_links)
    ref = _run("numpy", 120, n_links)
    # Relative to each quantity's own magnitude over the run (rates pass through zero).
    scale = np.maximum(np.max(np.abs(ref), axis=0), 1e-300)
    worst = float(np.max(np.abs(fast - ref) / scale))
    assert worst < 1e-10, f"compiled and numpy paths differ by {worst:.3e} (relative)"


def test_backend_validation():
    with pytest.raises(ValueError, match="backend must be 'auto' or 'numba'"):
        Simulator(SystemConfig.paper(), backend="cuda")
    with pytest.raises(ValueError, match=r"tests/reference/numpy_oracle\.py"):
        Simulator(SystemConfig.paper(), backend="numpy")
    with pytest.raises(ValueError, match="implements integrator='rk4' only"):
        make_simulator(SystemConfig.paper(), backend="numpy")
