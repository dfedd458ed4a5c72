"""The packed hot-loop API of Simulator equals Simulator.step bit for bit, and the sub-step rule.

``step_packed`` / ``diag_rows`` / ``diagnostics_packed`` must reproduce ``pack(step(...))`` and
the step's :class:`Diagnostics` exactly, on both backends, with and without gusts, including a
system frozen by an earlier divergence. The sub-step cap is ``max_substep_s``, and
``max_substep_winch_s`` in a step where a braking curve at a drum end may act; a ramp toward a
new command ends its sub-step exactly instead of capping it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from reference.numpy_oracle import make_simulator
from reference.substeps import substep_size

from tether_gym.physics import GustModel, Simulator, SystemConfig, advance, diagnostics

BACKENDS = [
    pytest.param(
        "numba",
        marks=pytest.mark.skipif(not advance.AVAILABLE, reason="numba not installed"),
    ),
    "numpy",
]
LENGTHS = np.array([200.0, 1000.0, 30000.0])
DT = 10.0


@pytest.fixture(scope="module")
def base_cfg() -> SystemConfig:
    """RK4: the sub-step rule tested below is RK4's (the numpy reference implements only it)."""
    return SystemConfig.paper(wind_percentile=75.0, integrator="rk4")


def _cfg_for(base_cfg: SystemConfig, backend: str, integrator: str) -> SystemConfig:
    if backend == "numpy" and integrator != "rk4":
        pytest.skip("the numpy reference implements RK4 only")
    return dataclasses.replace(base_cfg, integrator=integrator)


INTEGRATORS = ["rk4", "ros34pw2"]


def _assert_diagnostics_equal(a, b, where: str) -> None:
    for f in dataclasses.fields(a):
        va, vb = getattr(a, f.name), getattr(b, f.name)
        assert va.shape == vb.shape, f"{where}: {f.name} shapes {va.shape} vs {vb.shape}"
        assert va.dtype == vb.dtype, f"{where}: {f.name} dtypes {va.dtype} vs {vb.dtype}"
        assert np.array_equal(va, vb), f"{where}: Diagnostics.{f.name} differs: {va} vs {vb}"


def _assert_packed_equal(sim, y, aux, state, where: str) -> None:
    y_ref, aux_ref = sim.pack(state)
    assert np.array_equal(y, y_ref), f"{where}: y differs at {np.argwhere(y != y_ref).tolist()}"
    assert np.array_equal(aux, aux_ref), (
        f"{where}: aux differs at {np.argwhere(aux != aux_ref).tolist()}"
    )


@pytest.mark.parametrize("gusts", [False, True], ids=["steady", "gusts"])
@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_step_packed_matches_step(base_cfg, backend, integrator, gusts):
    cfg = _cfg_for(base_cfg, backend, integrator)
    cfg = dataclasses.replace(cfg, gusts=GustModel()) if gusts else cfg
    sim = make_simulator(cfg, batch_size=3, backend=backend)
    state = sim.equilibrium(LENGTHS)
    rng_step = [np.random.default_rng(i) for i in range(3)]
    rng_packed = [np.random.default_rng(i) for i in range(3)]
    commands = np.random.default_rng(1234)

    y, aux = sim.pack(state)
    widx = np.ascontiguousarray(state.wind_index, dtype=np.int64)
    gust = state.gust.copy()
    diag = np.zeros((3, sim.diag_size()))
    carry = np.zeros((3, sim.carry_size()))  # kept across steps: reuse must not change a bit
    _assert_packed_equal(sim, y, aux, state, "after pack")

    for i in range(40):
        winch = commands.uniform(-5.0, 15.0, 3)
        vent = commands.uniform(-0.5, 2.0, 3)
        if i % 4:  # every other step holds the previous command: steady winches reuse
            winch, vent = np.where(i % 2, winch, state.winch_rate), np.zeros(3)
        state, d = sim.step(state, winch, vent, DT, rng=rng_step if gusts else None)
        gust = sim.advance_gusts(gust, DT, rng_packed)
        sim.step_packed(y, aux, widx, gust, winch.copy(), vent.copy(), DT, diag, carry)
        where = f"{backend}, gusts={gusts}, step {i}"
        assert np.array_equal(gust, state.gust), f"{where}: gust states differ"
        _assert_packed_equal(sim, y, aux, state, where)
        rows = sim.diag_rows(d)
        assert np.array_equal(diag, rows), (
            f"{where}: diag rows differ at {np.argwhere(diag != rows).tolist()}"
        )
        _assert_diagnostics_equal(sim.diagnostics_packed(y, aux, widx, gust, diag), d, where)
        back = sim.unpack(y, aux, widx, gust)
        for f in dataclasses.fields(back):
            if f.name == "solver":  # the integrator's memory travels in the carry row
                if backend == "numba":
                    assert np.array_equal(state.solver, carry), f"{where}: solver != carry"
                continue
            assert np.array_equal(getattr(back, f.name), getattr(state, f.name)), (
                f"{where}: unpack(...).{f.name} differs from the stepped state"
            )
    # The run did move every system (not a trivially frozen comparison), gusts included.
    assert bool(np.any(gust != 0.0)) == gusts
    assert np.all(state.time[~state.diverged] == 40 * DT)
    assert not np.array_equal(state.cable_length, LENGTHS)


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_diverged_system_stays_frozen(base_cfg, backend, integrator):
    sim = make_simulator(_cfg_for(base_cfg, backend, integrator), batch_size=3, backend=backend)
    state = sim.equilibrium(LENGTHS)
    state = dataclasses.replace(state, diverged=np.array([False, True, False]))
    y, aux = sim.pack(state)
    assert aux[1, diagnostics.A_DIVERGED] == 1.0
    assert np.array_equal(aux[:, diagnostics.A_DIVERGED], [0.0, 1.0, 0.0])
    y0, aux0 = y.copy(), aux.copy()
    widx = np.ascontiguousarray(state.wind_index, dtype=np.int64)
    diag = np.zeros((3, sim.diag_size()))
    winch = np.array([5.0, 5.0, -2.0])
    vent = np.array([0.1, 0.5, 0.0])
    carry = np.zeros((3, sim.carry_size()))
    for i in range(3):
        state, d = sim.step(state, winch, vent, DT)
        sim.step_packed(y, aux, widx, state.gust, winch.copy(), vent.copy(), DT, diag, carry)
        where = f"{backend}, step {i}"
        _assert_packed_equal(sim, y, aux, state, where)
        assert np.array_equal(diag, sim.diag_rows(d)), f"{where}: diag rows differ"
        _assert_diagnostics_equal(sim.diagnostics_packed(y, aux, widx, state.gust, diag), d, where)
        # The flagged row is frozen and reports no sub-steps, the others advance.
        assert np.array_equal(y[1], y0[1]), f"{where}: the diverged row's y changed"
        assert np.array_equal(aux[1], aux0[1]), f"{where}: the diverged row's aux changed"
        assert diag[1, diagnostics.D_NSUB] == 0.0
        assert diag[1, diagnostics.D_ACCEL] == 0.0 and diag[1, diagnostics.D_VENT_RATE] == 0.0
        assert d.substeps[1] == 0 and bool(d.diverged[1])
        assert np.all(diag[[0, 2], diagnostics.D_NSUB] >= 1.0)
        assert np.array_equal(aux[[0, 2], diagnostics.A_TIME], [DT * (i + 1)] * 2)
        assert not np.any(d.diverged[[0, 2]])
        assert not np.array_equal(y[[0, 2]], y0[[0, 2]])


def _state_at(sim, length, rate):
    s = sim.equilibrium(np.array([length]))
    return dataclasses.replace(s, winch_rate=np.array([float(rate)]))


@pytest.fixture(scope="module")
def substep_sims(base_cfg):
    sims = {"numpy": make_simulator(base_cfg, batch_size=1, backend="numpy")}
    if advance.AVAILABLE:
        sims["numba"] = Simulator(base_cfg, batch_size=1, backend="numba")
    return sims


def _n_sub(substep_sims, state, cmd):
    """Sub-steps of one step from ``state`` under ``cmd`` (the same on every backend)."""
    counts = {}
    for name, sim in substep_sims.items():
        _s, d = sim.step(state, cmd, 0.0, DT)
        counts[name] = int(d.substeps[0])
        # The packed path chooses the same sub-steps.
        y, aux = sim.pack(state)
        diag = np.zeros((1, sim.diag_size()))
        widx = np.ascontiguousarray(state.wind_index, dtype=np.int64)
        sim.step_packed(y, aux, widx, state.gust, np.array([cmd]), np.zeros(1), DT, diag)
        assert int(diag[0, diagnostics.D_NSUB]) == counts[name]
        # substep_size predicts the planned count (a ramp ending inside a sub-step adds one).
        h = float(substep_size(sim, state, winch_rate=cmd, dt=DT)[0])
        planned = max(int(np.ceil(DT / h - 1e-9)), 1)
        assert counts[name] in (planned, planned + 1), (counts[name], planned)
    assert len(set(counts.values())) == 1, f"backends chose different sub-steps: {counts}"
    return counts["numpy"]


def _planned_h(substep_sims, state, cmd):
    hs = {
        n: float(substep_size(s, state, winch_rate=cmd, dt=DT)[0]) for n, s in substep_sims.items()
    }
    assert max(hs.values()) - min(hs.values()) <= 1e-12 * max(hs.values()), hs
    return hs["numpy"]


def test_substep_steady_winch_at_long_cable(base_cfg, substep_sims):
    sim = substep_sims["numpy"]
    for rate in (2.0, -2.0, 0.0):
        state = _state_at(sim, 30000.0, rate)
        n = _n_sub(substep_sims, state, rate)
        h = DT / n
        assert base_cfg.max_substep_winch_s < h <= base_cfg.max_substep_s, (rate, n)


def _ramp_length(length0, rate0, cmd, a_max, dt):
    """Cable length after dt of a winch ramping from rate0 to cmd at a_max, then holding."""
    t_r = min(abs(cmd - rate0) / a_max, dt)
    a = np.sign(cmd - rate0) * a_max
    return length0 + rate0 * t_r + 0.5 * a * t_r**2 + (rate0 + a * t_r) * (dt - t_r)


def test_substep_ramp_is_exact_and_not_capped(base_cfg, substep_sims):
    """A ramp toward a new command no longer caps the sub-step: the sub-step that the ramp
    ends in is cut at the ramp's end, so the winch keeps exactly to its acceleration limit."""
    sim = substep_sims["numpy"]
    a_max = base_cfg.winch.max_acceleration_mps2
    for rate, cmd in ((2.0, 3.0), (0.0, 1.0), (2.0, -2.0), (-1.0, 0.0), (0.0, 3.3)):
        state = _state_at(sim, 30000.0, rate)
        _n_sub(substep_sims, state, cmd)
        assert _planned_h(substep_sims, state, cmd) > base_cfg.max_substep_winch_s, (rate, cmd)
        expected = _ramp_length(30000.0, rate, cmd, a_max, DT)
        for name, s in substep_sims.items():
            for forced in (None, 0.5, 2.5):
                new, _d = s.step(state, cmd, 0.0, DT, substep=forced)
                assert abs(new.cable_length[0] - expected) < 1e-9, (name, rate, cmd, forced)
                assert abs(new.winch_rate[0] - cmd) < 1e-12, (name, rate, cmd, forced)


def test_substep_near_drum_end_uses_the_winch_cap(base_cfg, substep_sims):
    sim = substep_sims["numpy"]
    cap = base_cfg.drum_capacity_m
    a_max = base_cfg.winch.max_acceleration_mps2
    for rate in (1.0, 3.0):
        # Paying out steadily: the braking curve is within reach of this step when the distance
        # to the drum's end is at most rate^2 / (2 a_max) + rate dt.
        reach = rate * rate / (2.0 * a_max) + rate * DT
        for gap in (0.5, 0.95 * reach, reach - 0.5):
            n = _n_sub(substep_sims, _state_at(sim, cap - gap, rate), rate)
            assert DT / n <= base_cfg.max_substep_winch_s, (rate, gap, n)
        # Just out of reach, the same steady rate takes the long sub-step.
        for gap in (reach + 0.5, 200.0):
            n = _n_sub(substep_sims, _state_at(sim, cap - gap, rate), rate)
            assert DT / n > base_cfg.max_substep_winch_s, (rate, gap, n)


def test_substep_size_clips_the_command_as_step_does(base_cfg, substep_sims):
    """A command beyond the winch's rate limit predicts the sub-step of the clipped command."""
    for sim in substep_sims.values():
        state = _state_at(sim, base_cfg.drum_capacity_m - 5000.0, 15.0)
        h_over = substep_size(sim, state, winch_rate=1000.0, dt=DT)
        h_max = substep_size(sim, state, winch_rate=base_cfg.winch.max_payout_rate_mps, dt=DT)
        np.testing.assert_array_equal(h_over, h_max)


def test_winch_at_rest_at_drum_end_is_not_a_transient(base_cfg, substep_sims):
    sim = substep_sims["numpy"]
    state = _state_at(sim, base_cfg.drum_capacity_m, 0.0)
    n = _n_sub(substep_sims, state, 5.0)
    assert base_cfg.max_substep_winch_s < DT / n <= base_cfg.max_substep_s
    # Commanded back in, it is a ramp (exact at any sub-step, so not capped).
    _n_sub(substep_sims, state, -1.0)
    assert _planned_h(substep_sims, state, -1.0) > base_cfg.max_substep_winch_s
