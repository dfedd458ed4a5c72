"""N-link Lagrangian dynamics of the balloon-tether chain (paper Eqs. 1-13), batched.

Coordinates and kinematics
--------------------------
Plane motion, flat non-rotating earth, winch at the origin, x downwind, z up. The cable is N
rigid links of equal length l = L/N hinged without friction; link i (i = 1 at the winch) makes
the angle phi_i with the horizontal, counter-clockwise positive. With the optional pitch degree
of freedom the harness (length l_h, from the top of the cable to the balloon's centre) is one
more segment whose angle is theta + pi/2; without it the balloon's centre sits a fixed l_h above
the top of the cable (the paper holds the pitch constant). All segments are handled alike: with
angles psi_j, lengths lambda_j and unit vectors u_j = (cos psi_j, sin psi_j),
u'_j = (-sin psi_j, cos psi_j), every mass point is r = sum_j alpha_j lambda_j u_j with
alpha in {0, 1/2, 1}, so its velocity is linear in the angle rates (paper Eqs. 3, 4, 6, 7):

    v = J(psi) psi_dot + b(psi) L_dot.

External loads on a link (``SystemConfig.load_rule``; see :func:`load_rules`): either all at
the link's centre (the paper's Fig. 3; the distributed drag's moment about the centre
neglected), or integrated along the straight link by Gauss-Legendre quadrature (by default one
point per 1.5 km of the link's present length, at least 2, blended between counts so that the
loads stay continuous in the length). A point
at fraction u of link j from its lower hinge moves with that hinge plus u times the link's own
motion, so a force F there contributes lambda_i u'_i . F to the generalized force of every
link i < j below it and u lambda_j u'_j . F to link j's own (1/2 at the centre). The link's
weight acts at its centre of mass with the quadrature rule (its midpoint with the centre rule);
the kinetic energy keeps each link's mass at its midpoint with inertia m l^2 / 12 (the paper's
Eq. 5), which is exact for an untapered link and leaves statics untouched.

Equations of motion
-------------------
T = sum_p m_p |v_p|^2 / 2 + sum_j I_j psi_dot_j^2 / 2 with time-varying link masses m_i(L(t))
and lengths l(t). Lagrange's equations d/dt(dT/dpsi_dot) - dT/dpsi = Q (paper Eqs. 1, 2, 12,
13), with L(t) a prescribed (rheonomic) function, reduce exactly to

    sum_p J_p^T (m_p a_p + m_dot_p v_p) + I_dot psi_dot + I psi_ddot = sum_p J_p^T F_p,

where a_p is the true acceleration of point p. The m_dot v terms are the paper's length-rate
terms: cable paid out of the drum enters the chain at rest and must be accelerated (equivalent
to mass accreting with zero velocity); the re-meshing of equal links moves mass between links
with the same rule. Writing a_p = J_p psi_ddot + a_bias,p gives the linear system

    M(psi) psi_ddot = G,   M_jk = lambda_j lambda_k cos(psi_j - psi_k) W_jk + delta_jk I_j,

with W_jk = S_k + m_k/2 (j < k), W_kk = S_k + m_k/4 and S_k the mass above segment k (cable
links above plus the balloon's effective mass); G = sum_p J_p^T (F_p - m_p a_bias,p -
m_dot_p v_p) - I_dot psi_dot. Link inertia about its centre is m l^2/12 (paper Eq. 5).

Forces
------
* Gravity on every link and on the balloon's structure, payload and helium.
* Cable drag on each link by the cross-flow principle (see :mod:`tether_gym.physics.tether`),
  at each load point with the local diameter, air density, wind and cable velocity (the
  velocity varies linearly along the link).
* Balloon: buoyancy, drag and added mass per :mod:`tether_gym.physics.balloon`.

Tension (paper Eq. 16)
----------------------
The force on the hinge at the bottom of segment k is the sum, over everything above it, of
m a + m_dot v - F (Newton's law for that subsystem; F a link's total load, the sum of its
quadrature forces); the tension is its magnitude. At the top
of the cable the same sum covers only the balloon (and harness): the balloon's force balance.

Everything here is pure numpy over a leading batch dimension and has no Gymnasium import; each
system's arithmetic is element-wise, so its result does not depend on the rest of the batch.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from tether_gym.physics.atmosphere import temperature_pressure_density
from tether_gym.physics.balloon import (
    _LOG_SPHERE_RE,
    _SPHERE_CD,
    R_HELIUM,
    helium_capacity_kg,
)


@dataclass(frozen=True)
class ChainParams:
    """Numbers the kernel needs, gathered once from a SystemConfig (SI units)."""

    n_links: int
    pitch: bool
    gravity: float
    # cable
    cable_nodes: np.ndarray  # s nodes (with a far node appended), m
    cable_area: np.ndarray  # area at the nodes, m^2
    cable_cum_mass: np.ndarray  # cumulative mass at the nodes, kg
    cable_density: float
    cable_strength_per_area: float
    cd_normal: float
    cf_tangential: float
    # balloon
    design_volume: float
    structural_mass: float
    harness_length: float
    harness_mass: float
    drag_coefficient: float
    smooth_sphere_drag: bool
    added_mass_coefficient: float
    # wind: tables on a uniform altitude grid, one row per registered profile
    wind_dz: float
    wind_tables: np.ndarray  # (P, G) m/s
    # US76 air density on the same grid (kg/m^3), for the cable's loads (see density_at)
    density_table: np.ndarray | None = None
    # loads along a link (see load_quadrature): a fixed number of Gauss-Legendre points per
    # link (1: the paper's centre rule), or 0: by the link's length, one per load_spacing m;
    # and where the weight acts
    load_points: int = 1
    load_spacing: float = 1500.0
    load_max_points: int = 16
    weight_at_cm: bool = False  # at the link's centre of mass (else its midpoint)

    @property
    def n_segments(self) -> int:
        """Number of generalized coordinates (links, plus the harness with pitch on)."""
        return self.n_links + (1 if self.pitch else 0)


LOAD_BLEND = 0.25
"""Width, in units of the point spacing, over which the adaptive load rule blends from q - 1 to
q Gauss points as a link grows (so that the loads stay continuous in the link length)."""


@functools.lru_cache(maxsize=128)
def gauss_legendre(q: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes on [0, 1] (as fractions of a link) and weights summing to 1."""
    x, w = np.polynomial.legendre.leggauss(q)
    return 0.5 * (1.0 + x), 0.5 * w


def load_rules(link: float, points: int, spacing: float, max_points: int):
    """The Gauss rules ((q, factor), ...) whose blend integrates the loads on a link of length
    ``link``: ``points`` of them when ``points`` > 0; otherwise q = ceil(link / spacing) (at
    least 2, at most ``max_points``), blended linearly with q - 1 points over the first
    LOAD_BLEND of each step in q, so that the loads are continuous in the link length."""
    if points > 0:
        return ((points, 1.0),)
    x = link / spacing
    k = math.ceil(x - 1e-12)
    hi = min(max(k, 2), max_points)
    lo = min(max(k - 1, 2), max_points)
    alpha = (x - (k - 1)) / LOAD_BLEND
    if lo == hi or alpha >= 1.0:
        return ((hi, 1.0),)
    if alpha <= 0.0:
        return ((lo, 1.0),)
    return ((lo, 1.0 - alpha), (hi, alpha))


def load_quadrature(link: float, points: int, spacing: float, max_points: int):
    """Fractions u (from the link's lower hinge) and weights (summing to 1) of the points at
    which the loads on a link of length ``link`` are sampled (see :func:`load_rules`)."""
    us, ws = [], []
    for q, factor in load_rules(link, points, spacing, max_points):
        u, w = gauss_legendre(q)
        us.append(u)
        ws.append(factor * w)
    return np.concatenate(us), np.concatenate(ws)


def _interp_cable(p: ChainParams, s: np.ndarray):
    """Area [m^2] and cumulative mass [kg] at arc lengths s (any shape)."""
    nodes = p.cable_nodes
    s = np.clip(s, 0.0, nodes[-1])
    i = np.clip(np.searchsorted(nodes, s, side="right") - 1, 0, nodes.size - 2)
    s0 = nodes[i]
    h = nodes[i + 1] - s0
    d = s - s0
    a0 = p.cable_area[i]
    slope = (p.cable_area[i + 1] - a0) / h
    area = a0 + slope * d
    cum = p.cable_cum_mass[i] + p.cable_density * (a0 * d + 0.5 * slope * d * d)
    return area, cum


def density_at(p: ChainParams, z: np.ndarray) -> np.ndarray:
    """Air density [kg/m^3] at altitudes z for the cable's loads: the US76 density tabulated
    on the wind's grid and interpolated linearly (relative error below 1.5e-4 next to the
    layer boundaries, 6.5e-5 elsewhere, at the 25 m grid; a fifth of the time of the full US76
    formulas; the balloon uses the exact ones). Without a
    table, the exact density."""
    if p.density_table is None:
        return temperature_pressure_density(z)[2]
    g = p.density_table.size
    fz = np.clip(z / p.wind_dz, 0.0, g - 1.000001)
    i = fz.astype(np.intp)
    f = fz - i
    lo = p.density_table[i]
    return lo + f * (p.density_table[i + 1] - lo)


def wind_at(p: ChainParams, wind_index: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Mean wind speed [m/s] at altitudes z (B, n) for each system's profile row (B,)."""
    g = p.wind_tables.shape[1]
    fz = np.clip(z / p.wind_dz, 0.0, g - 1.000001)
    i = fz.astype(np.intp)
    f = fz - i
    rows = p.wind_tables[wind_index]
    lo = np.take_along_axis(rows, i, axis=1)
    hi = np.take_along_axis(rows, i + 1, axis=1)
    return lo + f * (hi - lo)


@dataclass
class ChainEval:
    """Everything one evaluation of the equations of motion produced (arrays over the batch)."""

    psi_ddot: np.ndarray  # (B, K) rad/s^2
    hinge: np.ndarray  # (B, N+1, 2) positions of the cable's hinges, winch first, m
    balloon_pos: np.ndarray  # (B, 2) m
    balloon_vel: np.ndarray  # (B, 2) m/s
    link_mass: np.ndarray  # (B, N) kg
    helium_held: np.ndarray  # (B,) kg
    volume: np.ndarray  # (B,) m^3
    rho_balloon: np.ndarray  # (B,) kg/m^3
    wind_balloon: np.ndarray  # (B,) m/s
    balloon_mass: np.ndarray  # (B,) effective (with added mass) kg
    buoyancy: np.ndarray  # (B,) N
    q_balloon: np.ndarray  # (B,) Pa
    hinge_area: np.ndarray  # (B, N+1) cable cross-section at the hinges, m^2
    drag_rate: np.ndarray | None = None  # (B,) 1/s, largest linearised drag damping rate
    force_above: np.ndarray | None = None  # (B, K, 2) force transmitted through each centre, N
    generalized_force: np.ndarray | None = None  # (B, K) right-hand side G, N m
    tension_vec: np.ndarray | None = None  # (B, N+1, 2) force on each hinge from below, N
    kinetic_energy: np.ndarray | None = None  # (B,) J
    potential_energy_grav: np.ndarray | None = None  # (B,) J (without buoyancy)
    point_z: np.ndarray | None = None


def evaluate(
    p: ChainParams,
    psi: np.ndarray,
    psi_dot: np.ndarray,
    length: np.ndarray,
    length_rate: np.ndarray,
    length_accel: np.ndarray,
    helium: np.ndarray,
    wind_index: np.ndarray,
    gust_factor: np.ndarray,
    *,
    full: bool = False,
) -> ChainEval:
    """Evaluate the equations of motion for a batch of systems.

    Args:
        psi, psi_dot: segment angles (B, K) [rad] and rates [rad/s].
        length, length_rate, length_accel: deployed length L [m], L_dot [m/s], L_ddot [m/s^2].
        helium: helium mass in the balloon [kg] (capped at full volume here).
        wind_index: row of ``p.wind_tables`` for each system (B,).
        gust_factor: multiplies the mean wind (1 + intensity xi), (B,).
        full: also compute hinge forces and energies (diagnostics).
    """
    n = p.n_links
    bsz = psi.shape[0]
    g = p.gravity
    cos = np.cos(psi)
    sin = np.sin(psi)
    u = np.stack((cos, sin), axis=-1)  # (B, K, 2)
    up = np.stack((-sin, cos), axis=-1)

    # Segment lengths and their rates.
    link = length / n
    link_rate = length_rate / n
    link_acc = length_accel / n
    k_seg = p.n_segments
    lam = np.empty((bsz, k_seg))
    lam[:, :n] = link[:, None]
    lam_d = np.zeros((bsz, k_seg))
    lam_d[:, :n] = link_rate[:, None]
    lam_dd = np.zeros((bsz, k_seg))
    lam_dd[:, :n] = link_acc[:, None]
    if p.pitch:
        lam[:, n] = p.harness_length

    # Cable link masses from the cable's mass profile: link i spans s in [L(N-i)/N, L(N-i+1)/N].
    frac = np.arange(n, -1, -1, dtype=float) / n  # hinge k (k = 0 winch .. N top) at s = L frac_k
    s_hinge = length[:, None] * frac[None, :]  # (B, N+1)
    area_h, cum_h = _interp_cable(p, s_hinge)
    m_link = cum_h[:, :-1] - cum_h[:, 1:]  # (B, N)
    mprime_h = p.cable_density * area_h
    m_link_dot = length_rate[:, None] * (mprime_h[:, :-1] * frac[:-1] - mprime_h[:, 1:] * frac[1:])

    # Segment masses at centres (links; harness rod) and rates.
    m_seg = np.zeros((bsz, k_seg))
    m_seg[:, :n] = m_link
    m_seg_dot = np.zeros((bsz, k_seg))
    m_seg_dot[:, :n] = m_link_dot
    if p.pitch:
        m_seg[:, n] = p.harness_mass

    # Kinematics: increments per segment, cumulative along the chain.
    lp = lam[..., None]
    dpos = lp * u
    dvel = lp * psi_dot[..., None] * up + lam_d[..., None] * u
    dacc = (
        -lp * (psi_dot**2)[..., None] * u
        + 2.0 * (lam_d * psi_dot)[..., None] * up
        + lam_dd[..., None] * u
    )
    pos_end = np.cumsum(dpos, axis=1)
    vel_end = np.cumsum(dvel, axis=1)
    acc_end = np.cumsum(dacc, axis=1)
    pos_c = pos_end - 0.5 * dpos
    vel_c = vel_end - 0.5 * dvel
    acc_c = acc_end - 0.5 * dacc

    if p.pitch:
        pos_q = pos_end[:, -1]
    else:
        pos_q = pos_end[:, -1] + np.array([0.0, p.harness_length])
    vel_q = vel_end[:, -1]
    acc_q_bias = acc_end[:, -1]

    # Cable drag on the links (cross-flow principle), integrated along each link: at the
    # quadrature points u_q (fractions of the link from its lower hinge, weights w_q) with the
    # local air, wind, diameter and velocity (which is linear along the link). f_c is each
    # segment's total force, mom_c its first moment sum_q u_q F_q: a force at fraction u moves
    # with the lower hinge plus u times the link's own motion, so it enters the generalized
    # force of its own link weighted by u, and those of the links below in full.
    # The points (B, Q) of each system's rule, padded with zero weights to a common Q.
    rules = [
        load_quadrature(float(lb), p.load_points, p.load_spacing, p.load_max_points) for lb in link
    ]
    nq = max(r[0].size for r in rules)
    uq = np.full((bsz, nq), 0.5)
    wq = np.zeros((bsz, nq))
    for b, (ub, wb) in enumerate(rules):
        uq[b, : ub.size] = ub
        wq[b, : wb.size] = wb
    lo_pos = pos_end[:, :n] - dpos[:, :n]  # lower hinges (B, N, 2)
    lo_vel = vel_end[:, :n] - dvel[:, :n]
    pts = lo_pos[:, :, None, :] + uq[:, None, :, None] * dpos[:, :n, None, :]  # (B, N, Q, 2)
    vel_pts = lo_vel[:, :, None, :] + uq[:, None, :, None] * dvel[:, :n, None, :]
    s_pts = s_hinge[:, :-1, None] - uq[:, None, :] * link[:, None, None]  # (B, N, Q)
    area_pts, cum_pts = _interp_cable(p, s_pts)
    diam = np.sqrt(4.0 * area_pts / np.pi)
    rho = density_at(p, pts[..., 1])
    wind = wind_at(p, wind_index, pts[..., 1].reshape(bsz, n * nq)).reshape(bsz, n, nq)
    wind = wind * gust_factor[:, None, None]
    u_l = u[:, :n, None, :]
    rel = np.stack((wind - vel_pts[..., 0], -vel_pts[..., 1]), axis=-1)
    ut = np.einsum("bkqi,bkqi->bkq", rel, u_l)
    rel_n = rel - ut[..., None] * u_l
    un_mag = np.sqrt(np.einsum("bkqi,bkqi->bkq", rel_n, rel_n))
    qfac = 0.5 * rho * diam * link[:, None, None] * wq[:, None, :]
    f_pts = (qfac * p.cd_normal * un_mag)[..., None] * rel_n + (
        qfac * (p.cf_tangential * np.pi) * np.abs(ut) * ut
    )[..., None] * u_l
    f_c = np.zeros((bsz, k_seg, 2))
    mom_c = np.zeros((bsz, k_seg, 2))
    f_c[:, :n] = f_pts.sum(axis=2)
    mom_c[:, :n] = np.einsum("bq,bkqi->bki", uq, f_pts)
    # Weight: the link's mass (the integral of the cable's mass per length) at its midpoint,
    # or at its centre of mass u_cm = int_0^1 (mass of the link above u) du / m.
    arm = np.full((bsz, k_seg), 0.5)
    if p.weight_at_cm:
        above_u = np.einsum("bq,bkq->bk", wq, cum_pts - cum_h[:, 1:, None])
        arm[:, :n] = above_u / m_link
    f_c[:, :, 1] -= m_seg * g
    mom_c[:, :, 1] -= arm * m_seg * g

    # Balloon.
    t_q, p_q, rho_q = temperature_pressure_density(pos_q[:, 1])
    wind_q = wind_at(p, wind_index, pos_q[:, 1:2])[:, 0] * gust_factor
    cap = helium_capacity_kg(p.design_volume, p_q, t_q)
    he = np.minimum(helium, cap)
    vol = he * R_HELIUM * t_q / p_q
    radius = np.cbrt(3.0 * vol / (4.0 * np.pi))
    rel_q = np.stack((wind_q - vel_q[:, 0], -vel_q[:, 1]), axis=-1)
    speed_q = np.sqrt(np.einsum("bi,bi->b", rel_q, rel_q))
    if p.smooth_sphere_drag:
        _t, _p, _r = t_q, p_q, rho_q
        mu = 1.458e-6 * t_q**1.5 / (t_q + 110.4)
        re = rho_q * speed_q * 2.0 * radius / mu
        cd = np.interp(np.log(np.maximum(re, 1.0)), _LOG_SPHERE_RE, _SPHERE_CD)
    else:
        cd = p.drag_coefficient
    dq = 0.5 * rho_q * cd * np.pi * radius**2 * speed_q  # drag = dq * rel_q
    buoy = rho_q * g * vol
    f_q = dq[:, None] * rel_q
    f_q[:, 1] += buoy - (p.structural_mass + he) * g
    m_q = p.structural_mass + he + p.added_mass_coefficient * rho_q * vol

    # Generalized forces G_j = lambda_j u'_j . (mom_cj - inert_j / 2 + sum_{i>j} eff_ci + eff_q)
    # - I_dot psi_dot, with the inertial terms inert = m a + m_dot v at the segment's centre
    # and eff = f - inert (mom_cj = f_cj / 2 with the centre rule).
    inert_c = m_seg[..., None] * acc_c + m_seg_dot[..., None] * vel_c
    eff_c = f_c - inert_c
    eff_q = f_q - m_q[:, None] * acc_q_bias
    suffix = np.cumsum(eff_c[:, ::-1], axis=1)[:, ::-1] - eff_c  # sum over i > j
    r = mom_c - 0.5 * inert_c + suffix + eff_q[:, None, :]
    rhs = lam * np.einsum("bki,bki->bk", up, r)
    inertia = m_seg * lam**2 / 12.0
    inertia_dot = (m_seg_dot * lam**2 + 2.0 * m_seg * lam * lam_d) / 12.0
    if p.pitch:
        # Thin spherical envelope about its centre (quasi-static in the radius).
        inertia[:, n] += (2.0 / 3.0) * p.structural_mass * radius**2
    rhs -= inertia_dot * psi_dot

    # Mass matrix.
    above = np.cumsum(m_seg[:, ::-1], axis=1)[:, ::-1] - m_seg + m_q[:, None]  # S_k
    kk = np.maximum.outer(np.arange(k_seg), np.arange(k_seg))
    w = above[:, kk] + 0.5 * m_seg[:, kk]
    diag = np.arange(k_seg)
    w[:, diag, diag] = above + 0.25 * m_seg
    cosd = cos[:, :, None] * cos[:, None, :] + sin[:, :, None] * sin[:, None, :]
    mass = lam[:, :, None] * lam[:, None, :] * cosd * w
    mass[:, diag, diag] += inertia
    psi_ddot = np.linalg.solve(mass, rhs[..., None])[..., 0]

    # Linearised drag damping rates (for the integrator's step choice).
    mu_pts = p.cable_density * area_pts
    rate_cable = rho * p.cd_normal * diam * (un_mag + np.abs(ut)) / mu_pts
    rate_cable = np.where(wq[:, None, :] > 0.0, rate_cable, 0.0)  # padding points excluded
    rate_balloon = 2.0 * dq / m_q
    drag_rate = np.maximum(rate_cable.max(axis=(1, 2)), rate_balloon)

    hinge = np.concatenate((np.zeros((bsz, 1, 2)), pos_end[:, :n]), axis=1)
    ev = ChainEval(
        psi_ddot=psi_ddot,
        hinge=hinge,
        balloon_pos=pos_q,
        balloon_vel=vel_q,
        link_mass=m_link,
        helium_held=he,
        volume=vol,
        rho_balloon=rho_q,
        wind_balloon=wind_q,
        balloon_mass=m_q,
        buoyancy=buoy,
        q_balloon=0.5 * rho_q * speed_q**2,
        drag_rate=drag_rate,
        force_above=r,
        generalized_force=rhs,
        hinge_area=area_h,
    )
    if full:
        dacc2 = lp * psi_ddot[..., None] * up
        acc_end2 = acc_end + np.cumsum(dacc2, axis=1)
        acc_c2 = acc_end2 - 0.5 * (dacc + dacc2)
        acc_q = acc_end2[:, -1]
        g_c = m_seg[..., None] * acc_c2 + m_seg_dot[..., None] * vel_c - f_c
        g_q = m_q[:, None] * acc_q - f_q
        above_force = np.cumsum(g_c[:, ::-1], axis=1)[:, ::-1] + g_q[:, None, :]  # (B, K, 2)
        # Hinges 0..N-1 are the bottoms of links 1..N; hinge N is the top of the cable.
        top = g_q + (g_c[:, n] if p.pitch else 0.0)
        ev.tension_vec = np.concatenate((above_force[:, :n], top[:, None, :]), axis=1)
        ke = 0.5 * (
            np.einsum("bk,bki,bki->b", m_seg, vel_c, vel_c)
            + np.einsum("bk,bk->b", inertia, psi_dot**2)
            + m_q * np.einsum("bi,bi->b", vel_q, vel_q)
        )
        ev.kinetic_energy = ke
        z_weight = pos_c[..., 1] + (arm - 0.5) * dpos[..., 1]  # where the weight acts
        ev.potential_energy_grav = g * (
            np.einsum("bk,bk->b", m_seg, z_weight) + (p.structural_mass + he) * pos_q[:, 1]
        )
    return ev
