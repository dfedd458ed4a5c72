"""The default integrator (ROS34PW2) and the exact winch law.

* the winch law against its analytic form (ramps at the acceleration limit, exact braking on
  v^2 = 2 a (L_end - L), exact end values) and against a fine explicit integration of the
  rate-limited law;
* ROS34PW2 against SciPy's DOP853 at rtol 1e-10 (the same equations) and against RK4 at a
  fine sub-step;
* reel-in to the drum's minimum at the largest rate holds; a failed step is flagged diverged,
  never broken; results are bit-identical however the Jacobian was refreshed;
* a fuzz of random command streams, control intervals (0.1-600 s), link counts (1-20) and
  starting lengths: nothing diverges, nothing is NaN, up to the end of the model's validity
  (a slack cable or the balloon at the ground, where the environments end an episode).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tether_gym.physics import Simulator, SystemConfig, reference, winch

A_MAX, L_MIN, L_MAX = 0.5, 10.0, 32_000.0


def _segments(length, rate, cmd, dt, a=A_MAX, lmin=L_MIN, lmax=L_MAX):
    seg = np.zeros((winch.MAX_SEGMENTS, winch.N_SEG_COLS))
    count = winch.segments(length, rate, cmd, dt, a, lmin, lmax, seg)
    return seg[:count]


def _fine_law(length, rate, cmd, dt, a=A_MAX, lmin=L_MIN, lmax=L_MAX, h=1e-4):
    """The continuous law integrated by small explicit steps: the rate moves toward the
    command at the acceleration limit, within the braking curves of both ends."""
    ln, v = length, rate
    for _ in range(round(dt / h)):
        lo = -math.sqrt(2.0 * a * max(ln - lmin, 0.0))
        hi = math.sqrt(2.0 * a * max(lmax - ln, 0.0))
        target = min(max(cmd, lo), hi)
        v_new = v + min(max(target - v, -a * h), a * h)
        ln = min(max(ln + 0.5 * (v + v_new) * h, lmin), lmax)
        v = v_new
    return ln, v


CASES = [
    (1000.0, 0.0, 10.0, 10.0),  # ramp up, ends inside the step
    (1000.0, 0.0, 10.0, 40.0),  # ramp, then cruise
    (1000.0, 8.0, -5.0, 40.0),  # ramp down through zero into reel-in
    (L_MAX - 300.0, 10.0, 15.0, 40.0),  # pay-out into the braking curve at the drum's end
    (L_MIN + 30.0, -5.0, -5.0, 40.0),  # reel-in into the braking curve at the minimum
    (L_MAX, 0.0, 15.0, 10.0),  # at rest against the end, commanded further
    (L_MIN + 4.0, -3.0, -5.0, 20.0),  # faster than the braking curve allows (from outside)
    (5000.0, 3.0, 3.0, 600.0),  # steady for a long interval
]


@pytest.mark.parametrize(("length", "rate", "cmd", "dt"), CASES)
def test_winch_segments_are_exact(length, rate, cmd, dt):
    seg = _segments(length, rate, cmd, dt)
    assert 1 <= len(seg) <= winch.MAX_SEGMENTS
    assert math.isclose(seg[:, winch.S_T].sum(), dt, rel_tol=0, abs_tol=1e-9 * dt)
    assert np.all(seg[:, winch.S_T] >= 0.0)
    # Continuity, and each segment's end values are its start's exact quadratic motion.
    for i, s in enumerate(seg):
        t, a = s[winch.S_T], s[winch.S_A]
        beyond = rate * rate > 2 * A_MAX * min(L_MAX - length, length - L_MIN)  # set from outside
        assert abs(a) <= A_MAX * (1 + 1e-9) or (i == 0 and beyond)
        l_end = s[winch.S_L0] + s[winch.S_V0] * t + 0.5 * a * t * t
        assert math.isclose(s[winch.S_L1], l_end, abs_tol=1e-6), (i, s)
        assert math.isclose(s[winch.S_V1], s[winch.S_V0] + a * t, abs_tol=1e-9), (i, s)
        if i:
            assert seg[i - 1, winch.S_L1] == s[winch.S_L0]
            assert seg[i - 1, winch.S_V1] == s[winch.S_V0]
        assert L_MIN <= s[winch.S_L1] <= L_MAX
    l_fine, v_fine = _fine_law(length, rate, cmd, dt)
    assert math.isclose(seg[-1, winch.S_L1], l_fine, abs_tol=2e-3), (seg, l_fine)
    assert math.isclose(seg[-1, winch.S_V1], v_fine, abs_tol=2e-3), (seg, v_fine)


def test_braking_follows_the_analytic_curve_and_stops_exactly_at_the_end():
    seg = _segments(L_MAX - 200.0, 10.0, 15.0, 100.0)
    # ramp to 15 m/s, cruise, then brake at a onto L_MAX: v^2 = 2 a (L_MAX - L) on the brake.
    brake = [s for s in seg if s[winch.S_A] < 0.0]
    assert len(brake) == 1
    b = brake[0]
    assert math.isclose(b[winch.S_V0] ** 2, 2 * A_MAX * (L_MAX - b[winch.S_L0]), rel_tol=1e-9)
    for tau in np.linspace(0.0, b[winch.S_T], 7):
        ln, v = (
            b[winch.S_L0] + b[winch.S_V0] * tau + 0.5 * b[winch.S_A] * tau**2,
            b[winch.S_V0] + b[winch.S_A] * tau,
        )
        assert math.isclose(v * v, 2 * A_MAX * (L_MAX - ln), rel_tol=1e-8, abs_tol=1e-9)
    # Exact rest at the end (not an ulp short, which would restart the pay-out).
    assert b[winch.S_L1] == L_MAX and b[winch.S_V1] == 0.0
    assert seg[-1, winch.S_L1] == L_MAX and seg[-1, winch.S_V1] == 0.0
    # A ramp ends exactly on the command.
    ramp = _segments(1000.0, 0.0, 7.3, 30.0)
    assert ramp[0, winch.S_V1] == 7.3 and math.isclose(ramp[0, winch.S_T], 7.3 / A_MAX)


@pytest.fixture(scope="module")
def sim75() -> Simulator:
    return Simulator(SystemConfig.paper(wind_percentile=75.0))


def _commands(n: int, seed: int) -> list[float]:
    rng = np.random.default_rng(seed)
    return list(np.where(rng.random(n) < 0.5, rng.uniform(-5.0, 15.0, n), 10.0))


def test_matches_dop853_over_a_random_command_launch(sim75):
    state0 = sim75.equilibrium(200.0)
    cmds = _commands(40, 0)
    state, tw, alt = state0, [], []
    for c in cmds:
        state, d = sim75.step(state, c, 0.0, 10.0)
        tw.append(d.tension_winch[0])
        alt.append(d.altitude[0])
        assert not d.diverged[0]
    _states, ref, _nfev = reference.run(sim75, state0, cmds)
    rtw = np.array([d.tension_winch[0] for d in ref])
    worst = float(np.max(np.abs(np.array(tw) / rtw - 1.0)))
    assert worst < 0.01, f"worst 10 s tension sample {worst:.2e} off DOP853"
    assert abs(max(tw) / rtw.max() - 1.0) < 1e-3
    assert abs(alt[-1] / ref[-1].altitude[0] - 1.0) < 1e-3
    assert state.cable_length[0] == _states[-1].cable_length[0]  # the same exact winch


def test_breaks_are_detected_inside_the_step(sim75):
    """The reported peak tension of each step is the peak over the step (DOP853's dense
    output, 20 samples per winch segment), not only the ratio at its end: ramps and brakes
    are checked before the acceleration jumps."""
    state0 = sim75.equilibrium(200.0)
    cmds = _commands(40, 4)
    state, peaks = state0, []
    for c in cmds:
        state, d = sim75.step(state, c, 0.0, 10.0)
        peaks.append(d.tension_ratio_peak[0])
    _s, ref, _n = reference.run(sim75, state0, cmds, dense=20)
    err = np.array(peaks) / np.array([r.tension_ratio_peak[0] for r in ref]) - 1.0
    assert np.max(np.abs(err)) < 3e-3, f"per-step peak off the dense reference by {err}"


def test_matches_rk4_at_a_fine_substep():
    cfg = SystemConfig.paper(wind_percentile=90.0)
    ros = Simulator(cfg)
    rk4 = Simulator(dataclasses.replace(cfg, integrator="rk4"))
    a, b = ros.equilibrium(3000.0), rk4.equilibrium(3000.0)
    for c in _commands(20, 1):
        a, da = ros.step(a, c, 0.05, 10.0)
        b, db = rk4.step(b, c, 0.05, 10.0, substep=0.05)
    np.testing.assert_allclose(da.tensions, db.tensions, rtol=2e-3)
    np.testing.assert_allclose(da.balloon_position, db.balloon_position, rtol=1e-4, atol=0.5)
    # The winch and the valve are exact on both: the same length, rate and helium.
    assert math.isclose(a.cable_length[0], b.cable_length[0], rel_tol=1e-12)
    assert math.isclose(a.helium_mass[0], b.helium_mass[0], rel_tol=1e-12)


@pytest.mark.parametrize("start", [75.0, 500.0])
def test_reel_in_to_the_minimum_at_the_largest_rate_holds(sim75, start):
    cfg = sim75.cfg
    state = sim75.equilibrium(start)
    peak = 0.0
    for _ in range(round(start / 5.0 / 10.0) + 30):  # to the minimum, then hold 300 s
        state, d = sim75.step(state, -cfg.winch.max_reel_in_rate_mps, 0.0, 10.0)
        assert not d.diverged[0] and not d.broken[0], d.tension_ratio_peak
        assert np.all(np.isfinite(d.tensions))
        peak = max(peak, float(d.tension_ratio_peak[0]))
    assert state.cable_length[0] == cfg.winch.min_length_m and state.winch_rate[0] == 0.0
    assert peak < 0.7, f"reel-in peak tension ratio {peak:.3f}"
    assert np.max(np.abs(state.psi_dot)) < 1e-3  # held, at rest


def test_a_failed_step_is_diverged_never_broken():
    # RK4 at twice its stability limit on a short cable diverges: the step is rejected.
    sim = Simulator(SystemConfig.paper(wind_percentile=75.0, integrator="rk4"))
    state = sim.equilibrium(200.0)
    good = state
    for _ in range(30):
        state, d = sim.step(state, 0.0, 0.0, 10.0, substep=5.0)
        if d.diverged[0]:
            break
        good = state
    assert d.diverged[0], "the forced sub-step should have diverged"
    assert not d.broken[0]
    assert d.tension_ratio_peak[0] < 1.0  # from the last good state, not the failed sub-steps
    np.testing.assert_array_equal(state.psi, good.psi)


def test_results_are_bit_identical_whatever_the_refresh_history(sim75):
    def run():
        state = sim75.equilibrium(1500.0)
        out = []
        for c in _commands(25, 3):
            state, d = sim75.step(state, c, 0.02, 10.0)
            out.append((state.psi.copy(), d.tensions.copy(), state.solver.copy()))
        return out

    a, b = run(), run()
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            assert np.array_equal(u, v)
    # The carried memory is checked against the state: a changed state is never served a
    # stale evaluation (the step equals that from a fresh memory, to the integrator's error).
    state = sim75.equilibrium(1500.0)
    state, _ = sim75.step(state, 5.0, 0.0, 10.0)
    kicked = dataclasses.replace(state, psi=state.psi + 1e-3)
    _s1, d1 = sim75.step(kicked, 5.0, 0.0, 10.0)
    _s2, d2 = sim75.step(dataclasses.replace(kicked, solver=None), 5.0, 0.0, 10.0)
    np.testing.assert_allclose(d1.tensions, d2.tensions, rtol=1e-4)


def test_evaluations_per_step_are_few_and_bounded(sim75):
    state = sim75.equilibrium(sim75.cfg.drum_capacity_m)
    evals = []
    for _ in range(20):
        state, d = sim75.step(state, 0.0, 0.0, 10.0)
        evals.append(int(d.evaluations[0]))
    assert np.mean(evals[1:]) < 6.0, evals  # steady at full cable: one step of 4 evaluations


@st.composite
def _episode(draw):
    n_links = draw(st.integers(1, 20))
    dt = draw(st.sampled_from([0.1, 1.0, 10.0, 60.0, 300.0, 600.0]))
    pct = draw(st.sampled_from([50.0, 75.0, 90.0, 95.0, 99.0]))
    start = draw(st.sampled_from([10.0, 30.0, 200.0, 2_000.0, 20_000.0]))
    steps = draw(st.integers(1, 6))
    cmds = draw(st.lists(st.floats(-20.0, 20.0), min_size=steps, max_size=steps))
    vents = draw(st.lists(st.floats(0.0, 3.0), min_size=steps, max_size=steps))
    return n_links, dt, pct, start, cmds, vents


_SIMS: dict = {}


def _sim(n_links: int, pct: float) -> Simulator:
    key = (n_links, pct)
    if key not in _SIMS:
        _SIMS[key] = Simulator(SystemConfig.paper(wind_percentile=pct, n_links=n_links))
    return _SIMS[key]


def _fuzz(case) -> None:
    n_links, dt, pct, start, cmds, vents = case
    sim = _sim(n_links, pct)
    state = sim.equilibrium(start)
    for c, v in zip(cmds, vents, strict=True):
        state, d = sim.step(state, c, v, dt)
        assert not d.diverged[0], f"diverged: {case}"
        for f in dataclasses.fields(d):
            x = np.asarray(getattr(d, f.name))
            if x.dtype.kind == "f":
                assert np.all(np.isfinite(x)), f"{f.name} not finite: {case}"
        assert not (d.broken[0] and d.slack[0])
        if d.slack[0] or d.broken[0]:
            # Out of lift (a hinge in compression, or the balloon at the ground): the
            # rigid-link model no longer applies and the environments end the episode here.
            # A broken cable ends it too.
            break


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_episode())
def test_fuzz_commands_intervals_and_link_counts(case):
    _fuzz(case)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_episode())
def test_fuzz_long(case):
    _fuzz(case)
