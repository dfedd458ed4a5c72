"""Whole-trajectory tests of the simulator: launch and retrieval at the paper's settings.

* 3 links vs 5 links over a full launch (the paper's Fig. 5: three links suffice);
* a full launch and a full retrieval (with venting) stay finite and end where they should;
* halving every RK4 sub-step barely changes the result (sub-step convergence);
* bit-for-bit reproducibility, alone and inside a batch;
* the winch's rate, acceleration and length limits; the valve's limits.

The long runs are computed once per module (fixtures) and shared between the tests.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import pytest
from reference.substeps import substep_size

from tether_gym.physics import BalloonConfig, Diagnostics, SimState, Simulator, SystemConfig

DT = 10.0  # control interval of every run here, s
LAUNCH_START_M = 200.0  # cable deployed at the start of a launch, m
LAUNCH_RATE = 10.0  # pay-out rate of a launch, m/s
HOLD_S = 300.0  # time held at the full length after a launch, s
RETRIEVAL_RATE = -2.0  # reel-in rate of a retrieval, m/s
RETRIEVAL_VENT_FRACTION = 0.2  # fraction of the initial helium vented early in a retrieval

DIAG_FIELDS = tuple(f.name for f in dataclasses.fields(Diagnostics))
STATE_FIELDS = tuple(f.name for f in dataclasses.fields(SimState))


@dataclass
class Run:
    """One simulated manoeuvre of a single system (batch size 1)."""

    cfg: SystemConfig
    sim: Simulator
    initial: SimState
    final: SimState
    diags: list[Diagnostics]
    wall_s: float

    def series(self, name: str) -> np.ndarray:
        """Diagnostic ``name`` of system 0 at every step, stacked along axis 0."""
        return np.stack([np.asarray(getattr(d, name))[0] for d in self.diags])

    @property
    def times(self) -> np.ndarray:
        return self.series("time")

    @property
    def position(self) -> np.ndarray:
        """(steps, 2): downrange and altitude of the balloon's centre, m."""
        return self.series("balloon_position")


def half_substep_config(cfg: SystemConfig) -> SystemConfig:
    """The same system with every sub-step of the automatic rule halved."""
    return dataclasses.replace(
        cfg,
        courant=cfg.courant / 2,
        drag_step_factor=cfg.drag_step_factor / 2,
        max_substep_s=cfg.max_substep_s / 2,
        max_substep_winch_s=cfg.max_substep_winch_s / 2,
        max_step_s=cfg.max_step_s / 2,
        max_ramp_step_s=cfg.max_ramp_step_s / 2,
    )


def run_launch(cfg: SystemConfig) -> Run:
    """Equilibrium at 200 m, pay out at 10 m/s to the drum capacity, then hold for 300 s."""
    sim = Simulator(cfg, batch_size=1)
    state = initial = sim.equilibrium(cable_length=LAUNCH_START_M)
    cap = cfg.drum_capacity_m
    max_steps = int((cap - LAUNCH_START_M) / LAUNCH_RATE / DT) + 100
    hold_steps = round(HOLD_S / DT)
    diags: list[Diagnostics] = []
    held = 0
    t0 = time.perf_counter()
    while held < hold_steps:
        assert len(diags) < max_steps, (
            f"launch did not reach the drum capacity {cap:.1f} m in {max_steps} steps "
            f"(length {state.cable_length[0]:.1f} m)"
        )
        at_cap = state.cable_length[0] >= cap
        state, d = sim.step(state, winch_rate=0.0 if at_cap else LAUNCH_RATE, vent_rate=0.0, dt=DT)
        diags.append(d)
        if d.cable_length[0] >= cap:
            held += 1
    return Run(cfg, sim, initial, state, diags, time.perf_counter() - t0)


def run_retrieval(cfg: SystemConfig) -> Run:
    """Equilibrium at the full length, reel in at 2 m/s to the minimum length.

    The valve is open at its largest rate from the start until 20 % of the initial helium is
    gone (the last open step vents just the remainder), then closed.
    """
    sim = Simulator(cfg, batch_size=1)
    state = initial = sim.equilibrium(cable_length=cfg.drum_capacity_m)
    he0 = float(initial.helium_mass[0])
    to_vent = RETRIEVAL_VENT_FRACTION * he0
    lmin = cfg.winch.min_length_m
    max_steps = int(cfg.drum_capacity_m / abs(RETRIEVAL_RATE) / DT) + 100
    diags: list[Diagnostics] = []
    t0 = time.perf_counter()
    while state.cable_length[0] > lmin:
        assert len(diags) < max_steps, (
            f"retrieval did not reach the minimum length {lmin} m in {max_steps} steps "
            f"(length {state.cable_length[0]:.3f} m)"
        )
        vented = float(state.helium_vented_valve[0])
        vent = min(cfg.balloon.max_vent_rate_kg_s, max(to_vent - vented, 0.0) / DT)
        state, d = sim.step(state, winch_rate=RETRIEVAL_RATE, vent_rate=vent, dt=DT)
        diags.append(d)
    return Run(cfg, sim, initial, state, diags, time.perf_counter() - t0)


def rel_change(a: float, b: float) -> float:
    return abs(b - a) / abs(a)


# --------------------------------------------------------------------------------------
# Shared runs (computed once per module)
# --------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cfg3() -> SystemConfig:
    return SystemConfig.paper(wind_percentile=75, n_links=3)


@pytest.fixture(scope="module")
def launch3(cfg3: SystemConfig) -> Run:
    return run_launch(cfg3)


@pytest.fixture(scope="module")
def launch5() -> Run:
    return run_launch(SystemConfig.paper(wind_percentile=75, n_links=5))


@pytest.fixture(scope="module")
def launch3_half(cfg3: SystemConfig) -> Run:
    return run_launch(half_substep_config(cfg3))


@pytest.fixture(scope="module")
def retrieval3(cfg3: SystemConfig) -> Run:
    return run_retrieval(cfg3)


@pytest.fixture(scope="module")
def retrieval3_half(cfg3: SystemConfig) -> Run:
    return run_retrieval(half_substep_config(cfg3))


# --------------------------------------------------------------------------------------
# 1. Three links vs five links (paper Fig. 5)
# --------------------------------------------------------------------------------------
def test_three_and_five_link_launch_trajectories_agree(launch3: Run, launch5: Run) -> None:
    t3, t5 = launch3.times, launch5.times
    assert t3.shape == t5.shape and np.array_equal(t3, t5), (
        f"the runs have different time grids: {t3.size} steps to {t3[-1]} s (N=3) vs "
        f"{t5.size} steps to {t5[-1]} s (N=5)"
    )
    p3, p5 = launch3.position, launch5.position
    late = t3 > 300.0
    rel = np.linalg.norm(p3 - p5, axis=1) / np.linalg.norm(p3, axis=1)
    i = int(np.argmax(np.where(late, rel, -1.0)))
    print(
        f"\nN=3 vs N=5 launch: max |dpos|/|pos| after 300 s = {rel[i]:.4%} at t = {t3[i]:.0f} s "
        f"(N=3 at x={p3[i, 0]:.1f} z={p3[i, 1]:.1f} m, N=5 at x={p5[i, 0]:.1f} z={p5[i, 1]:.1f} m)"
    )
    assert rel[i] < 0.05, (
        f"balloon positions of N=3 and N=5 differ by {rel[i]:.3%} of |position| at t = "
        f"{t3[i]:.0f} s: N=3 (x, z) = ({p3[i, 0]:.1f}, {p3[i, 1]:.1f}) m, N=5 = "
        f"({p5[i, 0]:.1f}, {p5[i, 1]:.1f}) m (limit 5 %)"
    )
    tw3, tw5 = launch3.series("tension_winch"), launch5.series("tension_winch")
    peak3, peak5 = float(tw3.max()), float(tw5.max())
    d_peak = rel_change(peak3, peak5)
    print(
        f"peak winch tension: N=3 {peak3:.1f} N at t = {t3[tw3.argmax()]:.0f} s, "
        f"N=5 {peak5:.1f} N at t = {t5[tw5.argmax()]:.0f} s, relative difference {d_peak:.3e}"
    )
    assert d_peak < 0.05, (
        f"peak winch tension N=3 {peak3:.1f} N vs N=5 {peak5:.1f} N differ by {d_peak:.3%} "
        "(limit 5 %)"
    )


# --------------------------------------------------------------------------------------
# 2. Full launch and full retrieval at the default settings
# --------------------------------------------------------------------------------------
def assert_run_healthy(run: Run, label: str) -> None:
    """Every diagnostic finite at every step, nothing diverged or broken."""
    for k, d in enumerate(run.diags):
        for name in DIAG_FIELDS:
            arr = np.asarray(getattr(d, name))
            if arr.dtype.kind == "f":
                bad = ~np.isfinite(arr)
                assert not bad.any(), (
                    f"{label}: diagnostic {name} is not finite at step {k} "
                    f"(t = {d.time[0]} s): {arr[bad][:5]}"
                )
        assert not d.diverged.any(), (
            f"{label}: integration diverged at step {k} (t = {d.time[0]} s, cable length "
            f"{d.cable_length[0]:.3f} m, altitude {d.altitude[0]:.1f} m)"
        )
        assert not d.broken.any(), (
            f"{label}: tether broke at step {k} (t = {d.time[0]} s): peak tension ratio "
            f"{d.tension_ratio_peak[0]:.4f}"
        )


def test_full_launch_default_settings(launch3: Run) -> None:
    run, cfg = launch3, launch3.cfg
    assert_run_healthy(run, "launch")
    cap = cfg.drum_capacity_m
    length = run.series("cable_length")
    assert length[-1] == pytest.approx(cap, abs=1e-6), (
        f"launch ends at cable length {length[-1]:.6f} m, drum capacity {cap:.6f} m"
    )
    assert np.all(length <= cap) and np.all(length >= LAUNCH_START_M), (
        f"launch cable length left [{LAUNCH_START_M}, {cap:.3f}] m: "
        f"range [{length.min():.3f}, {length.max():.3f}] m"
    )
    z = run.series("altitude")
    print(
        f"\nlaunch: {len(run.diags)} steps to t = {run.times[-1]:.0f} s, final altitude "
        f"{z[-1]:.1f} m, downrange {run.series('downrange')[-1]:.1f} m, peak tension ratio "
        f"{run.series('tension_ratio_peak').max():.4f}, wall {run.wall_s:.1f} s"
    )
    assert 29_000.0 < z[-1] < 31_500.0, (
        f"launch ends at altitude {z[-1]:.1f} m, expected between 29,000 and 31,500 m"
    )


def test_full_retrieval_default_settings(retrieval3: Run) -> None:
    run, cfg = retrieval3, retrieval3.cfg
    assert_run_healthy(run, "retrieval")
    lmin = cfg.winch.min_length_m
    length = run.series("cable_length")
    assert length[-1] == pytest.approx(lmin, abs=1e-9), (
        f"retrieval ends at cable length {length[-1]:.9f} m, minimum {lmin} m"
    )
    assert np.all(length >= lmin) and np.all(length <= cfg.drum_capacity_m), (
        f"retrieval cable length left [{lmin}, {cfg.drum_capacity_m:.3f}] m: "
        f"range [{length.min():.6f}, {length.max():.3f}] m"
    )
    he0 = float(run.initial.helium_mass[0])
    vented = float(run.series("helium_vented_valve")[-1])
    vent_rate = run.series("vent_rate")
    t = run.times
    last_open = float(t[np.flatnonzero(vent_rate > 0)[-1]])
    assert vented == pytest.approx(RETRIEVAL_VENT_FRACTION * he0, rel=1e-9), (
        f"retrieval vented {vented:.6f} kg through the valve, wanted "
        f"{RETRIEVAL_VENT_FRACTION:.0%} of {he0:.3f} kg = {RETRIEVAL_VENT_FRACTION * he0:.6f} kg"
    )
    # Early on: at the valve's largest rate the 20 % is gone in about he0*0.2/rate seconds.
    expected_open = RETRIEVAL_VENT_FRACTION * he0 / cfg.balloon.max_vent_rate_kg_s
    assert last_open <= expected_open + DT, (
        f"valve still open at t = {last_open:.0f} s; at {cfg.balloon.max_vent_rate_kg_s} kg/s "
        f"it should close by {expected_open + DT:.0f} s"
    )
    z = run.series("altitude")
    print(
        f"\nretrieval: {len(run.diags)} steps to t = {t[-1]:.0f} s, vented {vented:.2f} kg by "
        f"t = {last_open:.0f} s, final altitude {z[-1]:.2f} m, "
        f"{int(run.series('substeps').sum())} sub-steps, wall {run.wall_s:.1f} s"
    )
    assert z[-1] < 100.0, (
        f"balloon centre at {z[-1]:.2f} m at the minimum cable length {lmin} m "
        f"(harness {cfg.balloon.harness_length_m} m), expected < 100 m"
    )


# --------------------------------------------------------------------------------------
# 3. Sub-step convergence
# --------------------------------------------------------------------------------------
def test_half_substep_config_halves_the_automatic_substep(cfg3: SystemConfig) -> None:
    half = half_substep_config(cfg3)
    sim, sim_half = Simulator(cfg3, 4), Simulator(half, 4)
    lengths = np.array([10.0, 200.0, 5_000.0, cfg3.drum_capacity_m])
    h = substep_size(sim, sim.equilibrium(lengths))
    h_half = substep_size(sim_half, sim_half.equilibrium(lengths))
    np.testing.assert_allclose(
        h_half,
        h / 2,
        rtol=1e-12,
        err_msg=f"half config sub-steps {h_half} s vs automatic / 2 = {h / 2} s at L = {lengths}",
    )


@pytest.mark.parametrize("manoeuvre", ["launch", "retrieval"])
def test_substep_convergence(manoeuvre: str, request: pytest.FixtureRequest) -> None:
    auto: Run = request.getfixturevalue(f"{manoeuvre}3")
    half: Run = request.getfixturevalue(f"{manoeuvre}3_half")
    n_auto, n_half = int(auto.series("substeps").sum()), int(half.series("substeps").sum())
    assert np.array_equal(auto.times, half.times), (
        f"{manoeuvre}: automatic run has {auto.times.size} steps to {auto.times[-1]} s, half "
        f"sub-step run {half.times.size} steps to {half.times[-1]} s"
    )
    assert 1.8 < n_half / n_auto < 2.2, (
        f"{manoeuvre}: the half sub-step run took {n_half} sub-steps, the automatic one "
        f"{n_auto} (ratio {n_half / n_auto:.3f}, expected about 2)"
    )
    assert_run_healthy(half, f"{manoeuvre} (half sub-step)")
    peak_a = float(auto.series("tension_winch").max())
    peak_h = float(half.series("tension_winch").max())
    z_a, z_h = float(auto.series("altitude")[-1]), float(half.series("altitude")[-1])
    d_peak, d_z = rel_change(peak_a, peak_h), rel_change(z_a, z_h)
    print(
        f"\n{manoeuvre}: sub-steps {n_auto} -> {n_half}; peak winch tension {peak_a:.4f} -> "
        f"{peak_h:.4f} N (rel. change {d_peak:.3e}); final altitude {z_a:.6f} -> {z_h:.6f} m "
        f"(rel. change {d_z:.3e}); wall {auto.wall_s:.1f} s (automatic), "
        f"{half.wall_s:.1f} s (half)"
    )
    assert d_peak < 1e-3, (
        f"{manoeuvre}: halving the sub-step changes the peak winch tension from {peak_a:.4f} N "
        f"to {peak_h:.4f} N ({d_peak:.3e} relative, limit 1e-3)"
    )
    assert d_z < 1e-3, (
        f"{manoeuvre}: halving the sub-step changes the final altitude from {z_a:.6f} m to "
        f"{z_h:.6f} m ({d_z:.3e} relative, limit 1e-3)"
    )


# --------------------------------------------------------------------------------------
# 4. Reproducibility
# --------------------------------------------------------------------------------------
def assert_diagnostics_identical(a: Diagnostics, ia: int, b: Diagnostics, ib: int, what: str):
    """System ``ia`` of ``a`` equals system ``ib`` of ``b`` bit for bit, field by field."""
    for name in DIAG_FIELDS:
        xa, xb = np.asarray(getattr(a, name))[ia], np.asarray(getattr(b, name))[ib]
        assert xa.dtype == xb.dtype and np.array_equal(xa, xb), (
            f"{what}: diagnostic {name} differs: {xa!r} vs {xb!r} "
            f"(max abs difference {np.max(np.abs(np.asarray(xa, float) - xb)):.3e})"
        )


def test_launch_is_bit_reproducible(cfg3: SystemConfig, launch3: Run) -> None:
    again = run_launch(cfg3)
    assert len(again.diags) == len(launch3.diags), (
        f"repeated launch took {len(again.diags)} steps, the first {len(launch3.diags)}"
    )
    for k, (d1, d2) in enumerate(zip(launch3.diags, again.diags, strict=True)):
        assert_diagnostics_identical(
            d1, 0, d2, 0, f"repeated launch, step {k} (t = {d1.time[0]} s)"
        )
    for name in STATE_FIELDS:
        a, b = getattr(launch3.final, name), getattr(again.final, name)
        assert np.array_equal(a, b), f"repeated launch: final state {name} {a!r} vs {b!r}"


def test_batch_gives_each_system_its_solo_result(cfg3: SystemConfig) -> None:
    # Different lengths (so different sub-step counts), winch and valve commands.
    lengths = np.array([200.0, 1_500.0, 20_000.0])
    n_steps = 30

    def commands(k: int) -> tuple[np.ndarray, np.ndarray]:
        winch = np.array([10.0, -3.0 if k < 20 else 8.0, 0.0 if k < 10 else 15.0])
        vent = np.array([0.0, 0.5, 1.0 if k % 2 else 0.0])
        return winch, vent

    batch = Simulator(cfg3, batch_size=3)
    state = batch.equilibrium(lengths)
    batch_diags = []
    for k in range(n_steps):
        w, v = commands(k)
        state, d = batch.step(state, winch_rate=w, vent_rate=v, dt=DT)
        batch_diags.append(d)
    batch_final = state
    subs = np.sum([d.substeps for d in batch_diags], axis=0)
    assert len(set(subs.tolist())) == 3, f"want different sub-step counts, got {subs}"

    for i, length in enumerate(lengths):
        solo = Simulator(cfg3, batch_size=1)
        s = solo.equilibrium(length)
        for k in range(n_steps):
            w, v = commands(k)
            s, d = solo.step(s, winch_rate=w[i], vent_rate=v[i], dt=DT)
            assert_diagnostics_identical(
                batch_diags[k], i, d, 0, f"system {i} (L0 = {length} m), step {k}"
            )
        for name in STATE_FIELDS:
            a, b = getattr(batch_final, name)[i], getattr(s, name)[0]
            assert np.array_equal(a, b), (
                f"system {i} (L0 = {length} m): final state {name} in the batch {a!r} vs solo {b!r}"
            )


# --------------------------------------------------------------------------------------
# 5. Winch limits
# --------------------------------------------------------------------------------------
def winch_run(cfg: SystemConfig, lengths: np.ndarray, command, n_steps: int):
    """Applied winch rates and cable lengths (steps + 1, B), the equilibrium first."""
    sim = Simulator(cfg, batch_size=lengths.size)
    state = sim.equilibrium(lengths)
    rates, lens = [state.winch_rate.copy()], [state.cable_length.copy()]
    for k in range(n_steps):
        state, d = sim.step(state, winch_rate=command(k), vent_rate=0.0, dt=DT)
        assert not d.diverged.any(), f"step {k}: diverged {d.diverged} at lengths {lens[-1]} m"
        rates.append(d.winch_rate.copy())
        lens.append(d.cable_length.copy())
    return np.array(rates), np.array(lens)


def test_winch_rate_acceleration_and_length_limits(cfg3: SystemConfig) -> None:
    w, cap = cfg3.winch, cfg3.drum_capacity_m
    lmin = w.min_length_m
    # Long cables (cheap sub-steps): system 0 from 200 m at +100 m/s then -100 m/s (both rate
    # limits); system 1 from 1 km below the full length at +100 m/s (stops at the drum).
    rate_a, len_a = winch_run(
        cfg3,
        np.array([200.0, cap - 1_000.0]),
        lambda k: np.array([100.0 if k < 40 else -100.0, 100.0]),
        80,
    )
    # Near the minimum length (short links: many sub-steps, so a short run): -100 m/s.
    rate_b, len_b = winch_run(cfg3, np.array([lmin + 20.0]), lambda k: -100.0, 2)
    tol = 1e-9
    for label, rate, length in (("long", rate_a, len_a), ("short", rate_b, len_b)):
        assert rate.max() <= w.max_payout_rate_mps + tol, (
            f"{label} run: applied winch rate {rate.max():.12f} m/s exceeds the pay-out limit "
            f"{w.max_payout_rate_mps} m/s"
        )
        assert rate.min() >= -w.max_reel_in_rate_mps - tol, (
            f"{label} run: applied winch rate {rate.min():.12f} m/s exceeds the reel-in limit "
            f"{w.max_reel_in_rate_mps} m/s"
        )
        d_rate = np.abs(np.diff(rate, axis=0))
        k, i = np.unravel_index(np.argmax(d_rate), d_rate.shape)
        assert d_rate[k, i] <= w.max_acceleration_mps2 * DT + tol, (
            f"{label} run: winch rate of system {i} changes by {d_rate[k, i]:.12f} m/s in step "
            f"{k} (limit {w.max_acceleration_mps2} m/s^2 x {DT} s = "
            f"{w.max_acceleration_mps2 * DT} m/s)"
        )
        assert length.min() >= lmin and length.max() <= cap, (
            f"{label} run: cable length left [{lmin}, {cap:.6f}] m: range "
            f"[{length.min():.9f}, {length.max():.9f}] m"
        )
    # The limits were actually reached (otherwise the checks above say little).
    assert rate_a[:41, 0].max() == pytest.approx(w.max_payout_rate_mps, abs=1e-9), (
        f"system 0 peaked at {rate_a[:41, 0].max()} m/s under +100 m/s, limit "
        f"{w.max_payout_rate_mps} m/s"
    )
    assert rate_a[41:, 0].min() == pytest.approx(-w.max_reel_in_rate_mps, abs=1e-9), (
        f"system 0 bottomed at {rate_a[41:, 0].min()} m/s under -100 m/s, limit "
        f"-{w.max_reel_in_rate_mps} m/s"
    )
    assert len_a[-1, 1] == pytest.approx(cap, abs=1e-9) and abs(rate_a[-1, 1]) < 1e-6, (
        f"system 1 ends at length {len_a[-1, 1]:.9f} m (capacity {cap:.9f} m), rate "
        f"{rate_a[-1, 1]:.3e} m/s"
    )
    assert len_b[-1, 0] == pytest.approx(lmin, abs=1e-9) and abs(rate_b[-1, 0]) < 1e-6, (
        f"the short run ends at length {len_b[-1, 0]:.9f} m (minimum {lmin} m), rate "
        f"{rate_b[-1, 0]:.3e} m/s"
    )


# --------------------------------------------------------------------------------------
# 6. Helium
# --------------------------------------------------------------------------------------
def test_venting_accounting_and_valve_limits(cfg3: SystemConfig) -> None:
    vmax = cfg3.balloon.max_vent_rate_kg_s
    commands = np.array([0.5 * vmax, vmax, 5.0 * vmax, -1.0])
    sim = Simulator(cfg3, batch_size=commands.size)
    state = sim.equilibrium(LAUNCH_START_M)
    he0 = state.helium_mass.copy()
    for k in range(20):
        new, d = sim.step(state, winch_rate=0.0, vent_rate=commands, dt=DT)
        assert not d.diverged.any(), f"step {k}: diverged {d.diverged}"
        assert np.all(d.helium_vented_ducts == 0.0), (
            f"step {k}: duct venting {d.helium_vented_ducts} kg at 200 m (expected none)"
        )
        lost = state.helium_mass - new.helium_mass
        np.testing.assert_allclose(
            lost,
            d.vent_rate * DT,
            rtol=0,
            atol=1e-9,
            err_msg=f"step {k}: helium lost {lost} kg vs applied vent rate {d.vent_rate} x {DT} s",
        )
        np.testing.assert_allclose(
            d.vent_rate,
            np.clip(commands, 0.0, vmax),
            rtol=0,
            atol=1e-12,
            err_msg=f"step {k}: applied vent rates {d.vent_rate} for commands {commands} kg/s",
        )
        # (the applied rate is a sum over sub-steps / dt: allow its rounding)
        assert np.all(d.vent_rate <= vmax * (1 + 1e-12)) and np.all(d.helium_mass >= 0.0), (
            f"step {k}: vent rates {d.vent_rate} (limit {vmax}), helium {d.helium_mass} kg"
        )
        state = new
    np.testing.assert_allclose(
        he0 - state.helium_mass,
        state.helium_vented_valve,
        rtol=0,
        atol=1e-9,
        err_msg=f"helium lost {he0 - state.helium_mass} kg vs valve total "
        f"{state.helium_vented_valve} kg",
    )
    assert state.helium_mass[3] == he0[3] and state.helium_vented_valve[3] == 0.0, (
        f"a negative vent command changed the helium: {he0[3]!r} -> {state.helium_mass[3]!r} kg, "
        f"valve total {state.helium_vented_valve[3]!r} kg"
    )


def test_venting_stops_at_zero_helium() -> None:
    # A valve big enough to empty the balloon within one short step.
    vmax = 1000.0
    cfg = SystemConfig.paper(
        wind_percentile=75, n_links=3, balloon=BalloonConfig(max_vent_rate_kg_s=vmax)
    )
    commands = np.array([2000.0, 500.0, 100.0])  # kg/s
    he_start = 450.0  # kg, just enough to hold 200 m of cable up
    dt = 0.5
    sim = Simulator(cfg, batch_size=commands.size)
    state = sim.equilibrium(LAUNCH_START_M, helium_mass=he_start)
    for k in range(4):
        new, d = sim.step(state, winch_rate=0.0, vent_rate=commands, dt=dt)
        assert not d.diverged.any(), f"step {k}: diverged {d.diverged}"
        for name in DIAG_FIELDS:
            arr = np.asarray(getattr(d, name))
            assert arr.dtype.kind != "f" or np.all(np.isfinite(arr)), (
                f"step {k}: diagnostic {name} not finite with helium {d.helium_mass} kg: {arr}"
            )
        lost = state.helium_mass - new.helium_mass
        assert np.all(new.helium_mass >= 0.0), f"step {k}: helium {new.helium_mass} kg < 0"
        assert np.all(d.vent_rate <= vmax * (1 + 1e-12)), (
            f"step {k}: vent rates {d.vent_rate} > {vmax} kg/s"
        )
        assert np.all(lost <= state.helium_mass), (
            f"step {k}: vented {lost} kg with only {state.helium_mass} kg left"
        )
        np.testing.assert_allclose(
            lost,
            d.vent_rate * dt,
            rtol=0,
            atol=1e-9,
            err_msg=f"step {k}: helium lost {lost} kg vs applied vent rate {d.vent_rate} x {dt} s",
        )
        state = new
    # 2000 and 500 kg/s empty the balloon (in the first and second step); 100 kg/s leaves 250 kg.
    expected = np.array([0.0, 0.0, he_start - 4 * commands[2] * dt])
    np.testing.assert_allclose(
        state.helium_mass,
        expected,
        rtol=0,
        atol=1e-9,
        err_msg=f"helium after 4 steps {state.helium_mass} kg, expected {expected} kg",
    )
    np.testing.assert_allclose(
        state.helium_vented_valve,
        he_start - expected,
        rtol=0,
        atol=1e-9,
        err_msg=f"valve totals {state.helium_vented_valve} kg, expected {he_start - expected} kg",
    )
