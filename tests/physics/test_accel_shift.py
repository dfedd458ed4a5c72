"""The winch-acceleration shift of a full evaluation (``equations._shift_accel``) against a
direct evaluation at the new acceleration.

ROS34PW2 reuses an evaluation where the winch's acceleration jumps at a known state (the end
of a ramp, a step whose carried evaluation had another acceleration) by moving it to the new
acceleration instead of evaluating again. That is exact only if psi_ddot and the hinge forces
are affine in the acceleration and the shift's derivative is right: checked here on random
states, link counts, with and without the balloon's pitch.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from tether_gym.physics import Simulator, SystemConfig
from tether_gym.physics import equations as C

_SIMS: dict = {}


def _sim(n_links: int, pitch: bool) -> Simulator:
    key = (n_links, pitch)
    if key not in _SIMS:
        cfg = SystemConfig.paper(wind_percentile=90.0, n_links=n_links)
        _SIMS[key] = Simulator(dataclasses.replace(cfg, pitch_dof=pitch))
    return _SIMS[key]


def _full(sim: Simulator, y: np.ndarray, accel: float) -> np.ndarray:
    prm, nodes, area, cum, wt = sim.kernel_tables()
    outs, _rates, _statics = C.evaluate_full(
        prm,
        nodes,
        area,
        cum,
        wt,
        np.zeros(1, np.int64),
        np.ones(1),
        y[None].copy(),
        np.array([accel]),
    )
    return outs[0]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    n_links=st.integers(1, 8),
    pitch=st.booleans(),
    length=st.sampled_from([20.0, 200.0, 3_000.0, 30_000.0]),
    kick=st.floats(-0.2, 0.2),
    spin=st.floats(-0.02, 0.02),
    rate=st.floats(-5.0, 15.0),
    a_from=st.floats(-0.5, 0.5),
    a_to=st.floats(-0.5, 0.5),
)
@example(  # at rest in equilibrium: psi_ddot ~ 1e-18, judged on its physical scale
    n_links=1, pitch=False, length=200.0, kick=0.0, spin=0.0, rate=0.0, a_from=0.0, a_to=0.5
)
def test_shift_equals_a_direct_evaluation(n_links, pitch, length, kick, spin, rate, a_from, a_to):
    sim = _sim(n_links, pitch)
    k = sim.params.n_segments
    y, _aux = sim.pack(sim.equilibrium(length))
    y = y[0].copy()
    y[:k] += kick * np.cos(np.arange(k))  # off the equilibrium, moving
    y[k : 2 * k] = spin * np.sin(np.arange(1, k + 1))
    y[2 * k + 1] = rate
    shifted = _full(sim, y, a_from)
    C.shift_accel(sim.kernel_tables()[0], y, k, shifted, a_to - a_from, C.workspace(k))
    direct = _full(sim, y, a_to)
    n_forces = k + 2 * (n_links + 1)  # psi_ddot and the hinge forces move; the rest must not
    # psi_ddot's scale: g / link length (near zero at equilibrium, where relative errors mean
    # nothing); the tensions' scale: the largest hinge force.
    scale_a = max(np.max(np.abs(direct[:k])), 9.81 * n_links / length)
    scale_f = np.max(np.abs(direct[k:n_forces]))
    np.testing.assert_allclose(shifted[:k], direct[:k], rtol=0, atol=1e-9 * scale_a)
    np.testing.assert_allclose(
        shifted[k:n_forces], direct[k:n_forces], rtol=0, atol=1e-11 * scale_f
    )
    np.testing.assert_array_equal(shifted[n_forces:], direct[n_forces:])


def test_the_shift_is_not_trivial():
    """The acceleration does move psi_ddot and the tensions (else the test above is empty)."""
    sim = _sim(3, False)
    y, _aux = sim.pack(sim.equilibrium(700.0))
    a, b = _full(sim, y[0], -0.5), _full(sim, y[0], 0.5)
    assert np.max(np.abs(a[:3] - b[:3])) > 1e-3 * np.max(np.abs(b[:3]))
    assert abs(a[3] - b[3]) > 1e-3 * abs(b[3])
