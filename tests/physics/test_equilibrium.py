"""Static equilibrium of the N-link balloon-tether chain against independent references.

Every reference here is computed in the test from the model's stated physics, not from the
package's kernel: the external forces are rebuilt from the geometry the simulator returns, and
the continuous cable is integrated by the RK4 solver of :mod:`tether_gym.physics.statics`
(tension T, angle phi above the horizontal, x downwind, z up; the cable at rest in a
horizontal wind V(z)):

    dT/ds = w sin(phi) - D_t,   T dphi/ds = D_n + w cos(phi),   dx/ds = cos(phi),
    dz/ds = sin(phi)            (s from the winch upward)

with w = m'(s) g, D_n = 0.5 rho Cd_n d V^2 sin^2(phi) and D_t = 0.5 rho C_f pi d |V cos phi|
V cos phi. It is integrated from the balloon end down, starting from the balloon's force
(T cos phi = drag, T sin phi = net lift), and the top altitude is root-found so that the cable
ends at the ground. The solver itself is validated against the closed-form weightless cable.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import pytest

from tether_gym.physics import Simulator, SystemConfig, WindProfile, atmosphere
from tether_gym.physics.atmosphere import R_AIR
from tether_gym.physics.balloon import R_HELIUM
from tether_gym.physics.statics import ContinuousCable, Medium, continuous_equilibrium

# ---------------------------------------------------------------------------------------------
# Configurations
# ---------------------------------------------------------------------------------------------


def _config(n_links: int, wind: WindProfile | None = None, cf: float | None = 0.0) -> SystemConfig:
    """The paper's system (designed tether, Summer I 75 wind) with N links, another wind, and
    the cable's tangential drag coefficient set to ``cf`` (None: keep the default)."""
    cfg = SystemConfig.paper(wind_percentile=75, n_links=n_links)
    if wind is not None:
        cfg = dataclasses.replace(cfg, wind=wind)
    if cf is not None:
        cfg = dataclasses.replace(
            cfg, tether=dataclasses.replace(cfg.tether, tangential_drag_coefficient=cf)
        )
    return cfg


def _solve(cfg: SystemConfig, length: float):
    sim = Simulator(cfg, batch_size=1)
    state = sim.equilibrium(cable_length=length)
    return state, sim.diagnostics(state)


def _balloon_forces(cfg: SystemConfig, z: float, helium: float) -> tuple[float, float, float]:
    """(drag, buoyancy, weight) in N of the balloon at rest with its centre at altitude z."""
    air = atmosphere(z)
    t, p, rho = float(air.temperature), float(air.pressure), float(air.density)
    b = cfg.balloon
    held = min(helium, p * b.design_volume_m3 / (R_HELIUM * t))
    vol = min(helium * R_HELIUM * t / p, b.design_volume_m3)
    radius = (3.0 * vol / (4.0 * math.pi)) ** (1.0 / 3.0)
    v = float(cfg.wind.speed(z))
    drag = 0.5 * rho * b.drag_coefficient * math.pi * radius**2 * v * v
    buoyancy = rho * cfg.gravity * vol
    weight = (b.structural_mass_kg + held) * cfg.gravity
    return drag, buoyancy, weight


# ---------------------------------------------------------------------------------------------
# 1. Force and moment balance of the whole system
# ---------------------------------------------------------------------------------------------


def _external_forces(cfg: SystemConfig, length: float, diag) -> tuple[np.ndarray, np.ndarray]:
    """External forces (K, 2) and their points of application (K, 2): N link weights (at the
    link midpoints, or at their centres of mass, found here by fine sampling of the mass per
    length), the links' normal drag (at the link centres, or at each point of the configured
    quadrature with the local air, wind and diameter), and the balloon's buoyancy, weight and
    drag."""
    n = cfg.n_links
    tether = cfg.tether
    hinges = diag.hinge_positions[0]  # (N+1, 2), winch first
    u_q, w_q, weight_at_cm = cfg.load_quadrature(length / n)
    assert sum(w_q) == pytest.approx(1.0, rel=1e-12)
    forces, points = [], []
    for i in range(n):  # link i+1 from the winch spans s in [L(N-i-1)/N, L(N-i)/N]
        s_lo, s_hi = length * (n - i - 1) / n, length * (n - i) / n
        a, b = hinges[i], hinges[i + 1]
        seg = b - a
        link = float(np.hypot(*seg))
        assert link == pytest.approx(length / n, rel=1e-9), (
            f"link {i + 1}: hinge distance {link} m != L/N = {length / n} m"
        )
        u = seg / link
        mass = float(tether.cumulative_mass(s_hi) - tether.cumulative_mass(s_lo))
        u_cm = 0.5
        if weight_at_cm:
            s = np.linspace(s_lo, s_hi, 4001)
            mp = tether.mass_per_length(s)
            moment, total = (
                float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(s))) for f in (mp * (s_hi - s), mp)
            )
            u_cm = moment / total / link
        forces.append(np.array([0.0, -mass * cfg.gravity]))
        points.append(a + u_cm * seg)
        for uq, wq in zip(u_q, w_q, strict=True):
            point = a + uq * seg  # fraction uq of the link from its lower hinge
            zc = float(point[1])
            rho = float(atmosphere(zc).density)
            wind = np.array([float(cfg.wind.speed(zc)), 0.0])  # relative air (cable at rest)
            u_n = wind - (wind @ u) * u
            d = float(tether.diameter(s_hi - uq * link))
            cd_n = tether.normal_drag_coefficient
            forces.append(0.5 * rho * cd_n * d * link * wq * float(np.hypot(*u_n)) * u_n)
            points.append(point)
    zb = float(diag.balloon_position[0, 1])
    drag, buoyancy, weight = _balloon_forces(cfg, zb, cfg.balloon.helium_mass_kg)
    for f in ((drag, 0.0), (0.0, buoyancy), (0.0, -weight)):
        forces.append(np.array(f))
        points.append(diag.balloon_position[0])
    return np.array(forces), np.array(points)


def _check_force_and_moment_balance(cfg: SystemConfig, length: float, d, label: str) -> None:
    forces, points = _external_forces(cfg, length, d)
    winch = d.hinge_forces[0, 0]  # force of the winch on the bottom of the cable
    t_winch = float(d.tensions[0, 0])
    assert t_winch == pytest.approx(float(np.hypot(*winch)), rel=1e-12)

    resid = forces.sum(axis=0) + winch
    rel = float(np.hypot(*resid)) / t_winch
    assert rel < 1e-3, (
        f"{label}: external forces {forces.sum(axis=0)} N + winch reaction {winch} N = "
        f"{resid} N, |.|/T_winch = {rel:.3e} (T_winch {t_winch:.1f} N)"
    )
    # The winch holds the cable down and upwind.
    assert winch[1] < 0.0 and winch[0] < 0.0, f"{label}: winch reaction {winch} N"

    # The top hinge force is the balloon's force balance (the balloon is at rest).
    f_balloon = forces[-3:].sum(axis=0)
    top = d.hinge_forces[0, -1]
    err = float(np.hypot(*(top + f_balloon))) / float(np.hypot(*f_balloon))
    assert err < 1e-3, (
        f"{label}: top hinge force {top} N != -(balloon forces) {-f_balloon} N "
        f"(relative error {err:.3e})"
    )

    # Moments about the winch (the reaction acts there and has none).
    if cfg.pitch_dof:
        # Free pitch: the massless harness is a two-force member, so it lies along the
        # balloon's resultant, and the balloon's forces act at its centre.
        rod = d.balloon_position[0] - d.hinge_positions[0, -1]
        harness = cfg.balloon.harness_length_m
        assert float(np.hypot(*rod)) == pytest.approx(harness, rel=1e-9)
        cross = float(rod[0] * f_balloon[1] - rod[1] * f_balloon[0])
        sin_mis = cross / (harness * float(np.hypot(*f_balloon)))
        assert abs(sin_mis) < 1e-6, f"{label}: harness {rod} m not along {f_balloon} N"
    else:
        # Pitch held (the paper): the balloon's centre is rigidly l_h above the top of the
        # cable and the constraint that holds the pitch carries the couple l_h x F_balloon,
        # so the chain balances the balloon's forces as if applied at the top of the cable.
        points = points.copy()
        points[-3:] = d.hinge_positions[0, -1]
    moment = float(np.sum(points[:, 0] * forces[:, 1] - points[:, 1] * forces[:, 0]))
    scale = t_winch * length
    assert abs(moment) / scale < 1e-3, (
        f"{label}: moment of the external forces about the winch {moment:.4e} N m, "
        f"relative to T_winch*L = {abs(moment) / scale:.3e}"
    )


@pytest.mark.parametrize("load_rule", ["gauss", "centre"])
@pytest.mark.parametrize("pitch_dof", [False, True], ids=["pitch_held", "pitch_free"])
@pytest.mark.parametrize("n_links", [3, 10])
@pytest.mark.parametrize(
    ("wind_name", "length"), [("summer_i_75", 20_000.0), ("uniform_20", 5_000.0)]
)
def test_force_and_moment_balance(
    wind_name: str, length: float, n_links: int, pitch_dof: bool, load_rule: str
) -> None:
    wind = WindProfile.summer_i(75) if wind_name == "summer_i_75" else WindProfile.uniform(20.0)
    cfg = dataclasses.replace(_config(n_links, wind), pitch_dof=pitch_dof, load_rule=load_rule)
    _state, d = _solve(cfg, length)
    label = f"{wind_name}, L={length:.0f} m, N={n_links}, pitch_dof={pitch_dof}, {load_rule}"
    _check_force_and_moment_balance(cfg, length, d, label)


def test_equilibrium_with_excess_helium_at_full_length_is_an_equilibrium() -> None:
    cfg = SystemConfig.paper(helium_ratio=1.5, n_links=3)
    cfg = dataclasses.replace(
        cfg, tether=dataclasses.replace(cfg.tether, tangential_drag_coefficient=0.0)
    )
    length = cfg.tether.length_m
    _state, d = _solve(cfg, length)
    angles = np.degrees(d.link_angles[0])
    assert np.all((angles > 0.0) & (angles < 90.0)), (
        f"link angles {angles.round(2).tolist()} deg, balloon at {d.balloon_position[0]} m"
    )
    _check_force_and_moment_balance(cfg, length, d, "helium x1.5, full length, N=3")


# ---------------------------------------------------------------------------------------------
# Independent continuous-cable reference
# ---------------------------------------------------------------------------------------------

# ---------------------------------------------------------------------------------------------
# 2. The reference solver against the weightless closed form; the N-link chain converging
# ---------------------------------------------------------------------------------------------


def test_reference_solver_matches_weightless_closed_form() -> None:
    rho, v, d, cd_n = 0.2, 25.0, 0.02, 1.1
    length, tension, phi_top = 20_000.0, 2.0e4, math.radians(70.0)  # phi: 70 -> 30 deg
    k = 0.5 * rho * cd_n * d * v * v
    ref = ContinuousCable(
        length,
        lambda s: np.zeros_like(s),
        lambda s: np.full_like(s, d),
        cd_n,
        0.0,
        Medium.constant(rho, v),
    )
    z_top = 15_000.0
    prof = ref.integrate(tension, phi_top, z_top, record=True)
    assert prof is not None
    # s_up = L - s is measured upward from the bottom, where cot(phi) = u0.
    u_top = 1.0 / math.tan(phi_top)
    u0 = u_top + (k / tension) * length
    s_up = length - prof.s
    u = u0 - (k / tension) * s_up
    z_an = (tension / k) * (math.asinh(u0) - np.arcsinh(u))
    x_an = (tension / k) * (math.sqrt(1.0 + u0 * u0) - np.sqrt(1.0 + u * u))
    # The solver's origin is the top; the closed form's is the bottom.
    z_num = prof.z - prof.z[-1]
    x_num = prof.x - prof.x[-1]
    span = float(np.hypot(x_an[0], z_an[0]))
    errs = {
        "T": float(np.max(np.abs(prof.tension / tension - 1.0))),
        "cot(phi)": float(np.max(np.abs(1.0 / np.tan(prof.phi) - u)) / max(abs(u0), 1.0)),
        "z": float(np.max(np.abs(z_num - z_an))) / span,
        "x": float(np.max(np.abs(x_num - x_an))) / span,
    }
    print(f"\nweightless closed form, max relative errors: {errs}")
    assert all(e < 1e-6 for e in errs.values()), f"relative errors vs closed form: {errs}"
    # The closed form's top height must match the integration's own drop.
    assert (prof.z[0] - prof.z[-1]) == pytest.approx(z_an[0], rel=1e-6)


_N_VALUES = (3, 5, 10, 20)
_CONVERGENCE_CASES = {
    "summer_i_75_L20km": (None, 20_000.0),
    "uniform_25_L10km": (WindProfile.uniform(25.0), 10_000.0),
}


@pytest.mark.parametrize("case", list(_CONVERGENCE_CASES))
def test_chain_converges_to_continuous_cable(case: str) -> None:
    wind, length = _CONVERGENCE_CASES[case]
    nlink = {}
    for n in _N_VALUES:
        _state, d = _solve(_config(n, wind), length)
        nlink[n] = d.balloon_position[0].copy()
    cfg = _config(20, wind)
    cont = continuous_equilibrium(cfg, length, nlink[20][1] - cfg.balloon.harness_length_m)
    ref = cont.balloon
    errors = {n: float(np.hypot(*(nlink[n] - ref)) / np.hypot(*ref)) for n in _N_VALUES}
    lines = [
        f"{case}: continuous balloon (x, z) = ({ref[0]:.2f}, {ref[1]:.2f}) m",
        "   N      x [m]      z [m]   |dr|/|r|",
        *(f"{n:4d} {nlink[n][0]:10.2f} {nlink[n][1]:10.2f}   {errors[n]:.3e}" for n in _N_VALUES),
    ]
    table = "\n".join(lines)
    print("\n" + table)
    assert errors[20] < 1e-2, f"N = 20 error {errors[20]:.3e} >= 1 %\n{table}"
    for n0, n1 in itertools.pairwise(_N_VALUES):
        # Non-increasing, with slack only where both errors are already tiny.
        assert errors[n1] <= errors[n0] * 1.02 + 2e-5, (
            f"error grows from N = {n0} ({errors[n0]:.3e}) to N = {n1} ({errors[n1]:.3e})\n{table}"
        )


# The paper's system (designed tether, C_f = 0.01) with its default load rule (Gauss
# quadrature along each link) against the continuous cable at p75, p90 and p95, full cable
# and 20 km deployed. Measured (scripts/convergence_table.py), worst over these cases: N = 3
# within 1.9 % in altitude, 3.0 % in winch tension, 1.4 % in top tension and 1.5 deg in winch
# angle; N = 5 within 0.6 %, 1.3 %, 0.5 %, 0.5 deg. The centre rule fails these limits (N = 3:
# up to 5.8 %, 12 %, 3.1 %, 10.6 deg; N = 5: 1.6 %, 5.2 %, 1.6 %, 3.4 deg). N = 3 cannot reach
# 2 % in the winch tension at p75 with any load rule: with the loads integrated exactly the
# straight links' geometry is what remains.
_PAPER_LIMITS = {  # N: (altitude %, winch tension %, top tension %, winch angle deg)
    3: (2.5, 3.5, 2.0, 2.0),
    5: (1.0, 2.0, 1.0, 1.0),
}


def _paper_errors(percentile: float, full_length: bool, n_links: list[int]):
    """(N, (altitude %, winch tension %, top tension %, winch angle deg)) of the paper's system
    at ``percentile`` against the continuous cable, full cable or 20 km deployed."""
    base = SystemConfig.paper(wind_percentile=percentile)
    assert base.load_rule == "gauss"
    length = base.tether.length_m if full_length else 20_000.0
    rows, cont = [], None
    for n in n_links:
        cfg = dataclasses.replace(base, n_links=n)
        _state, d = _solve(cfg, length)
        z = float(d.balloon_position[0, 1])
        if cont is None:
            cont = continuous_equilibrium(cfg, length, z - cfg.balloon.harness_length_m)
        prof = cont.profile
        fx, fz = d.hinge_forces[0, 0]  # the cable's pull on the winch is -(fx, fz)
        errs = (
            100.0 * (z / cont.balloon[1] - 1.0),
            100.0 * (float(d.tensions[0, 0]) / prof.tension[-1] - 1.0),
            100.0 * (float(d.tensions[0, -1]) / prof.tension[0] - 1.0),
            math.degrees(math.atan2(-fz, -fx) - prof.phi[-1]),
        )
        rows.append((n, errs))
    return length, rows


def _check_limits(percentile, length, rows, limits) -> None:
    table = "\n".join(
        f"N = {n}: altitude {e[0]:+.3f} %, T winch {e[1]:+.3f} %, T top {e[2]:+.3f} %, "
        f"winch angle {e[3]:+.3f} deg (limits {limits[n]})"
        for n, e in rows
    )
    print(f"\np{percentile}, L = {length:.0f} m:\n{table}")
    for n, errs in rows:
        assert all(abs(e) < lim for e, lim in zip(errs, limits[n], strict=True)), table


@pytest.mark.parametrize("full_length", [True, False], ids=["full_cable", "L20km"])
@pytest.mark.parametrize("percentile", [75, 90, 95])
def test_paper_chain_matches_continuous_cable(percentile: int, full_length: bool) -> None:
    length, rows = _paper_errors(percentile, full_length, list(_PAPER_LIMITS))
    _check_limits(percentile, length, rows, _PAPER_LIMITS)


# The fidelity goal (within 2 % in altitude and both tensions) over every tabulated Summer I
# percentile, p50 to p99, not only the three of the launches: N = 6 is the smallest N that
# meets it (measured, full cable: N = 6 worst 1.9 % altitude at p99, -1.4 % winch tension at
# p50; N = 5 misses at p50, -2.1 % in winch tension; N = 4 -3.3 %; N = 3 -5.3 %, and +6.3 %
# in altitude at p99). The winch angle is held to 1 deg.
_WIDE_LIMITS = {6: (2.0, 2.0, 2.0, 1.0)}


@pytest.mark.parametrize("full_length", [True, False], ids=["full_cable", "L20km"])
@pytest.mark.parametrize("percentile", [50, 75, 85, 90, 95, 99])
def test_six_links_meet_the_two_percent_goal_at_every_percentile(
    percentile: int, full_length: bool
) -> None:
    length, rows = _paper_errors(percentile, full_length, list(_WIDE_LIMITS))
    _check_limits(percentile, length, rows, _WIDE_LIMITS)


# ---------------------------------------------------------------------------------------------
# 3. The designed tether at its design condition
# ---------------------------------------------------------------------------------------------


def test_designed_tether_at_design_condition() -> None:
    cfg = SystemConfig.paper()  # the designed tether, C_f = 0.01 included in the reference
    tether = cfg.tether
    length = tether.length_m
    target = cfg.float_altitude_m - cfg.balloon.harness_length_m
    cont = continuous_equilibrium(cfg, length, target)
    assert cont.z_top == pytest.approx(target, rel=5e-3), (
        f"continuous top altitude {cont.z_top:.2f} m vs design {target:.2f} m"
    )
    s = np.linspace(0.0, length, 50)
    t_ref = np.interp(s, cont.profile.s, cont.profile.tension)
    fs = tether.strength(s) / t_ref
    worst = int(np.argmax(np.abs(fs - 2.0)))
    assert np.all(np.abs(fs / 2.0 - 1.0) < 5e-3), (
        f"strength / static tension: min {fs.min():.5f}, max {fs.max():.5f}; worst "
        f"{fs[worst]:.5f} at s = {s[worst]:.0f} m from the balloon (top at {cont.z_top:.2f} m)"
    )

    _state, d = _solve(dataclasses.replace(cfg, n_links=20), length)
    ratio = d.tensions[0] / d.strengths[0]
    assert np.all(np.abs(ratio - 0.5) < 0.01), (
        f"N = 20 tension/strength at the hinges (winch first): {np.round(ratio, 5).tolist()}"
    )
    print(
        f"\ndesigned tether: continuous top {cont.z_top:.2f} m (design {target:.2f} m); "
        f"strength/T in [{fs.min():.5f}, {fs.max():.5f}]; N=20 T/S in "
        f"[{ratio.min():.5f}, {ratio.max():.5f}], balloon at {d.balloon_position[0]} m"
    )


# ---------------------------------------------------------------------------------------------
# 4. Gas volume: inverse density ratio below full volume, capped above
# ---------------------------------------------------------------------------------------------


def test_volume_ratio_is_inverse_density_ratio_below_full() -> None:
    cfg = _config(10, cf=None)
    lengths = np.array([1_000.0, 5_000.0, 10_000.0, 20_000.0])
    sim = Simulator(cfg, batch_size=lengths.size)
    state = sim.equilibrium(cable_length=lengths)
    d = sim.diagnostics(state)
    z = d.balloon_position[:, 1]
    rho = atmosphere(z).density
    assert np.all(d.gas_volume < cfg.balloon.design_volume_m3), (
        f"balloon not below full volume: {d.gas_volume} m^3 at z = {z} m"
    )
    np.testing.assert_array_equal(state.helium_vented_ducts, 0.0)
    assert np.all(np.diff(z) > 0), f"altitudes should rise with the length: {z}"
    displaced = d.gas_volume * rho
    expected = cfg.balloon.helium_mass_kg * R_HELIUM / R_AIR
    rel = np.abs(displaced / expected - 1.0)
    assert np.all(rel < 1e-9), (
        f"rho V = {displaced} kg at z = {z} m, expected {expected} kg (rel err {rel})"
    )
    # V(z)/V(z0) = rho(z0)/rho(z).
    ratio = (d.gas_volume / d.gas_volume[0]) / (rho[0] / rho)
    assert np.all(np.abs(ratio - 1.0) < 1e-9), f"V ratio / inverse density ratio: {ratio}"


def test_volume_capped_and_ducts_vent_above_full() -> None:
    cfg = SystemConfig.paper(helium_ratio=1.5, n_links=10)
    length = 30_000.0
    sim = Simulator(cfg, batch_size=1)
    state = sim.equilibrium(cable_length=length)
    d = sim.diagnostics(state)
    z = float(d.balloon_position[0, 1])
    assert z > 27_000.0, f"balloon at {z:.0f} m, expected above full-volume altitude ~27 km"
    angles = np.degrees(d.link_angles[0])
    assert np.all((angles > 0.0) & (angles < 90.0)), f"link angles {angles.round(2)} deg"
    # Above full volume: the air the full envelope displaces is less than the launch helium's
    # below-full displaced mass m_He R_He / R_air.
    rho_vd = float(atmosphere(z).density) * cfg.balloon.design_volume_m3
    assert rho_vd < cfg.balloon.helium_mass_kg * R_HELIUM / R_AIR, (
        f"rho V_design = {rho_vd:.1f} kg at {z:.0f} m: the balloon is not above full volume"
    )
    vd = cfg.balloon.design_volume_m3
    assert float(d.gas_volume[0]) == pytest.approx(vd, rel=1e-12), (
        f"gas volume {float(d.gas_volume[0]):.1f} m^3 vs design {vd:.1f} m^3 at {z:.0f} m"
    )
    vented = float(state.helium_vented_ducts[0])
    assert vented > 0.0, f"helium_vented_ducts = {vented} kg at {z:.0f} m"
    air = atmosphere(z)
    cap = float(air.pressure) * vd / (R_HELIUM * float(air.temperature))
    held = float(state.helium_mass[0])
    assert held == pytest.approx(cap, rel=1e-12), f"helium held {held} kg vs capacity {cap} kg"
    assert held + vented == pytest.approx(cfg.balloon.helium_mass_kg, rel=1e-12), (
        f"held {held} + vented {vented} != initial {cfg.balloon.helium_mass_kg} kg"
    )
