"""Compiled (numba) kernels of the hot loop: the chain's equations and both integrators.

``evaluate_one`` is the chain's equations of motion for one system (as stated in
:mod:`tether_gym.physics.chain`; the package's only implementation, tested against the test
suite's numpy oracle, ``tests/reference/numpy_oracle.py``); ``ros_step_one`` is the
default ROS34PW2 step, ``step_one`` RK4's sub-steps (see :mod:`tether_gym.physics.system`);
``advance_one`` is one control step of one packed system and ``advance_batch`` runs it over a
batch (threads for 32 systems or more). Each system's arithmetic depends only on its own
inputs, so results never depend on the batch; a test keeps the compiled RK4 within 1e-10 of
the oracle's.
"""

from __future__ import annotations

import math
import os

import numba
import numpy as np

from tether_gym._numba import njit, prange
from tether_gym.physics import chain, winch
from tether_gym.physics._threads import PARALLEL_LOCK
from tether_gym.physics.atmosphere import (
    _GMR,
    _LAYER_BASE_H,
    _LAYER_BASE_P,
    _LAYER_BASE_T,
    _LAYER_EXPONENT,
    _LAYER_LAPSE,
    R0_EARTH,
    R_AIR,
    sutherland_viscosity,
)
from tether_gym.physics.balloon import _LOG_SPHERE_RE, _SPHERE_CD, R_HELIUM, sphere_radius
from tether_gym.physics.layout import AUX, DIAG

AVAILABLE = True
"""numba is a hard dependency (kept for callers that test for it)."""
# Large batches run on numba's threads. GNU OpenMP (numba's usual layer here) kills a fork()ed
# child that starts threads again, which breaks SubprocVecEnv and Gymnasium's AsyncVectorEnv
# after the parent has stepped a batch; the workqueue layer survives fork. It does not support
# concurrent calls from several Python threads: every call into a parallel kernel holds
# PARALLEL_LOCK. An explicit NUMBA_THREADING_LAYER setting wins.
if "NUMBA_THREADING_LAYER" not in os.environ:
    numba.config.THREADING_LAYER = "workqueue"

_BASE_H = np.array(_LAYER_BASE_H)
_LAPSE = np.array(_LAYER_LAPSE)
_BASE_T = np.array(_LAYER_BASE_T)
_BASE_P = np.array(_LAYER_BASE_P)
_EXPONENT = np.array(_LAYER_EXPONENT)
_R0 = R0_EARTH
_R_AIR = R_AIR
_SRE = np.ascontiguousarray(_LOG_SPHERE_RE)
_SCD = np.ascontiguousarray(_SPHERE_CD)

WK_ROWS = 35
# Rows of evaluate_one's workspace (one vector of K, or N + 1, per quantity; indexed in place:
# a view per quantity cost an atomic reference count each, about half the evaluation's time).
(
    W_LAM,
    W_CS,
    W_SN,
    W_PX,
    W_PZ,
    W_VX,
    W_VZ,
    W_AX,
    W_AZ,
    W_CX,
    W_CZ,
    W_CVX,
    W_CVZ,
    W_CAX,
    W_CAZ,
    W_RHS,
    W_INERTIA,
    W_ABOVE,
    W_Y,
    W_GCX,
    W_GCZ,
    W_LAMD,
    W_LAMDD,
    W_M,
    W_MD,
    W_FX,
    W_FZ,
    W_CTOP,
    W_AREA_H,
    W_GX,
    W_GZ,
    W_ARM,
    W_RX,
    W_RZ,
) = (
    0,
    1,
    2,
    3,
    4,
    5,
    6,
    7,
    8,
    9,
    10,
    11,
    12,
    13,
    14,
    15,
    16,
    17,
    18,
    19,
    20,
    21,
    22,
    23,
    24,
    25,
    26,
    27,
    29,
    30,
    31,
    32,
    33,
    34,
)


@njit(cache=True)
def workspace(k):
    """Scratch space for evaluate_one with K segments: WK_ROWS vectors plus a K x K matrix."""
    return np.empty((WK_ROWS + k, k + 1))


# Parameter vector layout (floats), built by pack_params.
P_N, P_PITCH, P_G, P_RHOC, P_SIGMA, P_CDN, P_CFT = 0, 1, 2, 3, 4, 5, 6
P_VD, P_MS, P_LH, P_MH, P_CD, P_SMOOTH, P_CA, P_WDZ = 7, 8, 9, 10, 11, 12, 13, 14
P_COURANT, P_CMAX, P_DRAGF, P_HMAX = 15, 16, 17, 18
P_AMAX, P_LMIN, P_LMAX, P_RIN, P_ROUT, P_VMAX, P_HWINCH, P_RFLOOR = 19, 20, 21, 22, 23, 24, 25, 26
P_INTEG, P_HSTEP, P_HRAMP, P_JAGE, P_JLEN, P_JPSI, P_SWING = 27, 28, 29, 30, 31, 32, 33
P_NQ, P_WCM, P_QSPACING, P_QMAX, P_QBLEND, P_QTAB, P_RHOOFF, P_RHON = 34, 35, 36, 37, 38, 39, 40, 41
P_ETOL = 42
N_PARAMS = 43
"""Fixed entries; then the Gauss-Legendre tables for q = 1 .. prm[P_QTAB] points (see
:func:`gauss_offset`): q fractions u, then q weights summing to 1; then, from prm[P_RHOOFF],
the air density on the wind's grid (prm[P_RHON] values, see chain.density_at)."""

INTEGRATORS = ("rk4", "ros34pw2")
"""Integrator codes of P_INTEG: 0 classic RK4 with the sub-step rule, 1 ROS34PW2."""


@njit(cache=True, inline="always")
def gauss_offset(q):
    """Where the q-point Gauss-Legendre table starts in the parameter vector."""
    return N_PARAMS + q * (q - 1)


@njit(cache=True, borrows=True)
def load_rules(prm, link):
    """chain.load_rules: up to two Gauss rules (q_a, factor_a, q_b, factor_b; q_b = 0 when
    there is one) for a link of length ``link``."""
    fixed = int(prm[P_NQ])
    if fixed > 0:
        return fixed, 1.0, 0, 0.0
    x = link / prm[P_QSPACING]
    qmax = int(prm[P_QMAX])
    k = math.ceil(x - 1e-12)
    hi = min(max(k, 2), qmax)
    lo = min(max(k - 1, 2), qmax)
    alpha = (x - (k - 1)) / prm[P_QBLEND]
    if lo == hi or alpha >= 1.0:
        return hi, 1.0, 0, 0.0
    if alpha <= 0.0:
        return lo, 1.0, 0, 0.0
    return lo, 1.0 - alpha, hi, alpha


@njit(cache=True, inline="always")
def start_ratio(prm, out):
    """Largest tension/strength ratio at the hinges of a full evaluation ``out``."""
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    i_area = k + 2 * (n + 1) + 2
    r = 0.0
    for i in range(n + 1):
        tx = out[k + 2 * i]
        tz = out[k + 2 * i + 1]
        ri = math.sqrt(tx * tx + tz * tz) / (prm[P_SIGMA] * out[i_area + i])
        if ri > r and math.isfinite(ri):  # as the numpy path: a non-finite ratio is ignored
            r = ri
    return r


@njit(cache=True, inline="always")
def braking_within_reach(length, rate, cmd, dt, a_max, lmin, lmax):
    """Whether a braking curve at an end of the drum may act within the next dt (the winch
    then follows a curve that depends on L, resolved on the finer sub-step grid). A winch at
    rest against an end of the drum, commanded further, stays at rest: no braking."""
    lo = -math.sqrt(2.0 * a_max * max(length - lmin, 0.0))
    hi = math.sqrt(2.0 * a_max * max(lmax - length, 0.0))
    target = min(max(cmd, lo), hi)
    v_out = max(rate, target, 0.0)
    v_in = max(-rate, -target, 0.0)
    reach_out = v_out * v_out / (2.0 * a_max) + v_out * dt
    reach_in = v_in * v_in / (2.0 * a_max) + v_in * dt
    return (v_out > 0.0 and lmax - length <= reach_out) or (
        v_in > 0.0 and length - lmin <= reach_in
    )


@njit(cache=True, inline="always")
def _atmos(z):
    h = _R0 * z / (_R0 + z)
    i = 0
    for k in range(1, _BASE_H.size):
        if h >= _BASE_H[k]:
            i = k
    dh = h - _BASE_H[i]
    tb = _BASE_T[i]
    pb = _BASE_P[i]
    t = tb + _LAPSE[i] * dh
    if _LAPSE[i] == 0.0:
        p = pb * math.exp(-_GMR * dh / tb)
    else:
        p = pb * (tb / t) ** _EXPONENT[i]
    return t, p, p / (_R_AIR * t)


@njit(cache=True, borrows=True)
def _cable(nodes, area, cum, rho_c, s):
    """Area and cumulative mass at arc length s (piecewise-linear area)."""
    if s < 0.0:
        s = 0.0
    if s > nodes[-1]:
        s = nodes[-1]
    lo, hi = 0, nodes.size - 1
    while hi - lo > 1:  # last node <= s
        mid = (lo + hi) >> 1
        if nodes[mid] <= s:
            lo = mid
        else:
            hi = mid
    i = lo
    if i > nodes.size - 2:
        i = nodes.size - 2
    d = s - nodes[i]
    slope = (area[i + 1] - area[i]) / (nodes[i + 1] - nodes[i])
    return area[i] + slope * d, cum[i] + rho_c * (area[i] * d + 0.5 * slope * d * d)


@njit(cache=True, borrows=True)
def _interp_clamped(x, xp, fp):
    """np.interp(x, xp, fp) for a short increasing table (the same formula, without the
    ~180 ns numba's np.interp costs per scalar call)."""
    if x <= xp[0]:
        return fp[0]
    top = xp.size - 1
    if x >= xp[top]:
        return fp[top]
    j = 0
    while xp[j + 1] <= x:
        j += 1
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


@njit(cache=True, borrows=True)
def _density(prm, dz, z):
    """chain.density_at: the tabulated US76 density at z, kg/m^3."""
    off = int(prm[P_RHOOFF])
    g = int(prm[P_RHON])
    fz = z / dz
    if fz < 0.0:
        fz = 0.0
    top = g - 1.000001
    if fz > top:
        fz = top
    i = int(fz)
    f = fz - i
    return prm[off + i] + f * (prm[off + i + 1] - prm[off + i])


@njit(cache=True, borrows=True)
def _wind(row, dz, z):
    g = row.size
    fz = z / dz
    if fz < 0.0:
        fz = 0.0
    top = g - 1.000001
    if fz > top:
        fz = top
    i = int(fz)
    f = fz - i
    return row[i] + f * (row[i + 1] - row[i])


@njit(cache=True, borrows=True)
def evaluate_one(
    prm, nodes, area, cum, wrow, gustf, psi, psid, length, rate, accel, helium, full, out, wk
):
    """Equations of motion of one system; writes psi_ddot into out[0:K].

    With ``full`` also writes, after psi_ddot: the N+1 hinge force vectors (2 each), the
    kinetic energy and the gravitational potential energy. Returns (helium held, drag rate,
    balloon x, balloon z). ``wk`` is scratch space from :func:`workspace` (no allocation here).
    """
    return _evaluate(
        prm,
        nodes,
        area,
        cum,
        wrow,
        gustf,
        psi,
        0,
        psid,
        0,
        length,
        rate,
        accel,
        helium,
        full,
        out,
        wk,
    )


@njit(cache=True, borrows=True)
def _solve_mass(wk, k, mq, dst):
    """dst[:k] = M^-1 G by Cholesky, G in the W_RHS row: the chain's mass matrix (the module
    docstring of :mod:`tether_gym.physics.chain`) from the rows W_LAM, W_CS, W_SN, W_M and
    W_INERTIA and the balloon's effective mass mq (kg); the factor is left in the rows from
    WK_ROWS (the one implementation of M, for :func:`_evaluate` and :func:`_shift_accel`)."""
    acc_m = mq
    for j in range(k - 1, -1, -1):
        wk[W_ABOVE, j] = acc_m
        acc_m += wk[W_M, j]
    for a in range(k):
        for b in range(k):
            kk = a if a > b else b
            w = wk[W_ABOVE, kk] + (0.25 if a == b else 0.5) * wk[W_M, kk]
            cc = wk[W_CS, a] * wk[W_CS, b] + wk[W_SN, a] * wk[W_SN, b]
            wk[WK_ROWS + a, b] = wk[W_LAM, a] * wk[W_LAM, b] * cc * w
        wk[WK_ROWS + a, a] += wk[W_INERTIA, a]
    for a in range(k):
        sdiag = wk[WK_ROWS + a, a]
        for c in range(a):
            sdiag -= wk[WK_ROWS + a, c] * wk[WK_ROWS + a, c]
        wk[WK_ROWS + a, a] = math.sqrt(sdiag)
        for b in range(a + 1, k):
            v = wk[WK_ROWS + b, a]
            for c in range(a):
                v -= wk[WK_ROWS + b, c] * wk[WK_ROWS + a, c]
            wk[WK_ROWS + b, a] = v / wk[WK_ROWS + a, a]
    for a in range(k):
        v = wk[W_RHS, a]
        for c in range(a):
            v -= wk[WK_ROWS + a, c] * wk[W_Y, c]
        wk[W_Y, a] = v / wk[WK_ROWS + a, a]
    for a in range(k - 1, -1, -1):
        v = wk[W_Y, a]
        for c in range(a + 1, k):
            v -= wk[WK_ROWS + c, a] * dst[c]
        dst[a] = v / wk[WK_ROWS + a, a]


@njit(cache=True, borrows=True)
def _evaluate(
    prm, nodes, area, cum, wrow, gustf, pa, ia, pb, ib, length, rate, accel, helium, full, out, wk
):
    """evaluate_one with the angles at pa[ia:ia + K] and their rates at pb[ib:ib + K] (the
    compiled callers pass a packed state and offsets: a view per call would cost two atomic
    reference counts)."""
    n = int(prm[P_N])
    pitch = prm[P_PITCH] > 0.5
    k = n + (1 if pitch else 0)
    g = prm[P_G]
    rho_c = prm[P_RHOC]
    link = length / n
    link_d = rate / n
    link_dd = accel / n

    for _i in range(k):
        wk[W_LAMD, _i] = 0.0
    for _i in range(k):
        wk[W_LAMDD, _i] = 0.0
    for j in range(n):
        wk[W_LAM, j] = link
        wk[W_LAMD, j] = link_d
        wk[W_LAMDD, j] = link_dd
    if pitch:
        wk[W_LAM, n] = prm[P_LH]

    for _i in range(k):
        wk[W_M, _i] = 0.0
    for _i in range(k):
        wk[W_MD, _i] = 0.0
    # cumulative mass (from the balloon end) at each link's top
    a_prev, c_prev = _cable(nodes, area, cum, rho_c, length)  # hinge 0 at s = L
    frac_prev = 1.0
    wk[W_AREA_H, 0] = a_prev
    for i in range(n):
        frac = (n - i - 1) / n
        a_top, c_top = _cable(nodes, area, cum, rho_c, length * frac)
        wk[W_AREA_H, i + 1] = a_top
        wk[W_M, i] = c_prev - c_top
        wk[W_MD, i] = rate * (rho_c * a_prev * frac_prev - rho_c * a_top * frac)
        wk[W_CTOP, i] = c_top
        a_prev, c_prev, frac_prev = a_top, c_top, frac
    if pitch:
        wk[W_M, n] = prm[P_MH]

    # Kinematics (positions, velocities, bias accelerations of segment ends and centres).
    ex = ez = evx = evz = eax = eaz = 0.0
    for j in range(k):
        c = math.cos(pa[ia + j])
        s = math.sin(pa[ia + j])
        wk[W_CS, j] = c
        wk[W_SN, j] = s
        dpx = wk[W_LAM, j] * c
        dpz = wk[W_LAM, j] * s
        w = pb[ib + j]
        dvx = -wk[W_LAM, j] * w * s + wk[W_LAMD, j] * c
        dvz = wk[W_LAM, j] * w * c + wk[W_LAMD, j] * s
        dax = -wk[W_LAM, j] * w * w * c - 2.0 * wk[W_LAMD, j] * w * s + wk[W_LAMDD, j] * c
        daz = -wk[W_LAM, j] * w * w * s + 2.0 * wk[W_LAMD, j] * w * c + wk[W_LAMDD, j] * s
        wk[W_CX, j] = ex + 0.5 * dpx
        wk[W_CZ, j] = ez + 0.5 * dpz
        wk[W_CVX, j] = evx + 0.5 * dvx
        wk[W_CVZ, j] = evz + 0.5 * dvz
        wk[W_CAX, j] = eax + 0.5 * dax
        wk[W_CAZ, j] = eaz + 0.5 * daz
        ex += dpx
        ez += dpz
        evx += dvx
        evz += dvz
        eax += dax
        eaz += daz
        wk[W_PX, j] = ex
        wk[W_PZ, j] = ez
        wk[W_VX, j] = evx
        wk[W_VZ, j] = evz
        wk[W_AX, j] = eax
        wk[W_AZ, j] = eaz
    qx = wk[W_PX, k - 1]
    qz = wk[W_PZ, k - 1] + (0.0 if pitch else prm[P_LH])
    qvx, qvz = wk[W_VX, k - 1], wk[W_VZ, k - 1]
    qax, qaz = wk[W_AX, k - 1], wk[W_AZ, k - 1]

    # External forces on the links, integrated along each link: at the quadrature points u_q
    # (fractions of the link from its lower hinge, weights w_q) with the local air, wind,
    # diameter and velocity (linear along the link). fx, fz: each segment's total force;
    # gx, gz: its first moment sum_q u_q F_q, which enters the segment's own generalised force
    # (a point at fraction u moves with the lower hinge plus u times the link's motion). The
    # paper's centre rule is the single point u = 1/2.
    for _i in range(k):
        wk[W_FX, _i] = 0.0
    for _i in range(k):
        wk[W_FZ, _i] = 0.0
    for _i in range(k):
        wk[W_GX, _i] = 0.0
    for _i in range(k):
        wk[W_GZ, _i] = 0.0
    # where the weight acts, as a fraction of the segment
    for _i in range(k):
        wk[W_ARM, _i] = 0.5
    drag_rate = 0.0
    wdz = prm[P_WDZ]
    cdn = prm[P_CDN]
    cft = prm[P_CFT]
    wcm = prm[P_WCM] > 0.5
    q_a, f_a, q_b, f_b = load_rules(prm, link)
    for j in range(n):
        c = wk[W_CS, j]
        s = wk[W_SN, j]
        dpx = wk[W_LAM, j] * c
        dpz = wk[W_LAM, j] * s
        dvx = -wk[W_LAM, j] * pb[ib + j] * s + wk[W_LAMD, j] * c
        dvz = wk[W_LAM, j] * pb[ib + j] * c + wk[W_LAMD, j] * s
        hz = wk[W_CZ, j] - 0.5 * dpz  # the lower hinge and its velocity
        hvx = wk[W_CVX, j] - 0.5 * dvx
        hvz = wk[W_CVZ, j] - 0.5 * dvz
        s_lo = length * (n - j) / n
        m_above = 0.0
        for t in range(q_a + q_b):
            if t < q_a:
                off = gauss_offset(q_a)
                uq = prm[off + t]
                wq = f_a * prm[off + q_a + t]
            else:
                off = gauss_offset(q_b)
                uq = prm[off + t - q_a]
                wq = f_b * prm[off + q_b + t - q_a]
            zq = hz + uq * dpz
            a_q, c_q = _cable(nodes, area, cum, rho_c, s_lo - uq * link)
            d_q = math.sqrt(4.0 * a_q / math.pi)
            rho = _density(prm, wdz, zq)
            wnd = _wind(wrow, wdz, zq) * gustf
            rx = wnd - (hvx + uq * dvx)
            rz = -(hvz + uq * dvz)
            ut = rx * c + rz * s
            rnx = rx - ut * c
            rnz = rz - ut * s
            un = math.sqrt(rnx * rnx + rnz * rnz)
            qf = 0.5 * rho * d_q * link * wq
            fqx = qf * cdn * un * rnx + qf * cft * math.pi * abs(ut) * ut * c
            fqz = qf * cdn * un * rnz + qf * cft * math.pi * abs(ut) * ut * s
            wk[W_FX, j] += fqx
            wk[W_FZ, j] += fqz
            wk[W_GX, j] += uq * fqx
            wk[W_GZ, j] += uq * fqz
            m_above += wq * (c_q - wk[W_CTOP, j])
            rate_j = rho * cdn * d_q * (un + abs(ut)) / (rho_c * a_q)
            if rate_j > drag_rate:
                drag_rate = rate_j
        if wcm:  # the centre of mass: u_cm = int_0^1 (mass of the link above u) du / m
            wk[W_ARM, j] = m_above / wk[W_M, j]
    for j in range(k):
        wk[W_FZ, j] -= wk[W_M, j] * g
        wk[W_GZ, j] -= wk[W_ARM, j] * wk[W_M, j] * g

    # Balloon.
    tq, pq, rhoq = _atmos(qz)
    cap = pq * prm[P_VD] / (R_HELIUM * tq)
    he = helium if helium < cap else cap
    vol = he * R_HELIUM * tq / pq
    radius = sphere_radius(vol)
    wq = _wind(wrow, wdz, qz) * gustf
    rqx = wq - qvx
    rqz = -qvz
    spd = math.sqrt(rqx * rqx + rqz * rqz)
    if prm[P_SMOOTH] > 0.5:
        mu = sutherland_viscosity(tq)
        re = rhoq * spd * 2.0 * radius / mu
        lre = math.log(re if re > 1.0 else 1.0)
        cd = _interp_clamped(lre, _SRE, _SCD)
    else:
        cd = prm[P_CD]
    dq = 0.5 * rhoq * cd * math.pi * radius * radius * spd
    ms = prm[P_MS]
    fqx = dq * rqx
    fqz = dq * rqz + rhoq * g * vol - (ms + he) * g
    mq = ms + he + prm[P_CA] * rhoq * vol
    rb = 2.0 * dq / mq
    if rb > drag_rate:
        drag_rate = rb

    # Generalized forces.
    eqx = fqx - mq * qax
    eqz = fqz - mq * qaz
    sfx = eqx
    sfz = eqz
    for j in range(k - 1, -1, -1):
        ix = (
            wk[W_M, j] * wk[W_CAX, j] + wk[W_MD, j] * wk[W_CVX, j]
        )  # inertial terms, at the segment's centre
        iz = wk[W_M, j] * wk[W_CAZ, j] + wk[W_MD, j] * wk[W_CVZ, j]
        efx = wk[W_FX, j] - ix
        efz = wk[W_FZ, j] - iz
        rx = wk[W_GX, j] - 0.5 * ix + sfx
        rz = wk[W_GZ, j] - 0.5 * iz + sfz
        wk[W_RHS, j] = wk[W_LAM, j] * (-wk[W_SN, j] * rx + wk[W_CS, j] * rz)
        if full:  # the force through the segment's centre (for the statics, not the stepping)
            wk[W_RX, j] = rx
            wk[W_RZ, j] = rz
        sfx += efx
        sfz += efz
        wk[W_INERTIA, j] = wk[W_M, j] * wk[W_LAM, j] * wk[W_LAM, j] / 12.0
        idot = (
            wk[W_MD, j] * wk[W_LAM, j] * wk[W_LAM, j]
            + 2.0 * wk[W_M, j] * wk[W_LAM, j] * wk[W_LAMD, j]
        ) / 12.0
        wk[W_RHS, j] -= idot * pb[ib + j]
    if pitch:
        wk[W_INERTIA, n] += (2.0 / 3.0) * ms * radius * radius

    # psi_ddot = M^-1 G (M symmetric positive definite).
    _solve_mass(wk, k, mq, out)

    if full:
        # Point accelerations with psi_ddot, then the hinge forces (sums over what is above).
        ex2 = ez2 = 0.0
        for j in range(k):
            dx2 = -wk[W_LAM, j] * out[j] * wk[W_SN, j]
            dz2 = wk[W_LAM, j] * out[j] * wk[W_CS, j]
            acx = wk[W_CAX, j] + ex2 + 0.5 * dx2
            acz = wk[W_CAZ, j] + ez2 + 0.5 * dz2
            ex2 += dx2
            ez2 += dz2
            wk[W_GCX, j] = wk[W_M, j] * acx + wk[W_MD, j] * wk[W_CVX, j] - wk[W_FX, j]
            wk[W_GCZ, j] = wk[W_M, j] * acz + wk[W_MD, j] * wk[W_CVZ, j] - wk[W_FZ, j]
        gqx = mq * (qax + ex2) - fqx
        gqz = mq * (qaz + ez2) - fqz
        topx, topz = gqx, gqz
        if pitch:
            topx += wk[W_GCX, n]
            topz += wk[W_GCZ, n]
        base = k
        out[base + 2 * n] = topx
        out[base + 2 * n + 1] = topz
        sx, sz = gqx, gqz
        for j in range(k - 1, -1, -1):
            sx += wk[W_GCX, j]
            sz += wk[W_GCZ, j]
            if j < n:
                out[base + 2 * j] = sx
                out[base + 2 * j + 1] = sz
        ke = mq * (qvx * qvx + qvz * qvz)
        pe = (ms + he) * qz
        for j in range(k):
            ke += (
                wk[W_M, j] * (wk[W_CVX, j] * wk[W_CVX, j] + wk[W_CVZ, j] * wk[W_CVZ, j])
                + wk[W_INERTIA, j] * pb[ib + j] * pb[ib + j]
            )
            pe += wk[W_M, j] * (
                wk[W_CZ, j] + (wk[W_ARM, j] - 0.5) * wk[W_LAM, j] * wk[W_SN, j]
            )  # where the weight acts
        out[base + 2 * (n + 1)] = 0.5 * ke
        out[base + 2 * (n + 1) + 1] = g * pe
        for i in range(n + 1):
            out[base + 2 * (n + 1) + 2 + i] = wk[W_AREA_H, i]
        off = base + 2 * (n + 1) + 2 + (n + 1)
        out[off] = 0.0
        out[off + 1] = 0.0
        for i in range(n):
            out[off + 2 * (i + 1)] = wk[W_PX, i]
            out[off + 2 * (i + 1) + 1] = wk[W_PZ, i]
        off += 2 * (n + 1)
        out[off] = qx
        out[off + 1] = qz
        out[off + 2] = qvx
        out[off + 3] = qvz
        out[off + 4] = he
        out[off + 5] = vol
        out[off + 6] = rhoq * g * vol
        out[off + 7] = 0.5 * rhoq * spd * spd
        out[off + 8] = wq
        out[off + 9] = rhoq
        out[off + 10] = mq
        for i in range(n):
            out[off + 11 + i] = wk[W_M, i]
    return he, drag_rate, qx, qz


@njit(cache=True, borrows=True)
def _shift_accel(prm, y, k, out, da, wk):
    """Move a full evaluation ``out`` of the packed state y from its winch acceleration a to
    a + da, in place (psi_ddot and the hinge forces; nothing else depends on it).

    Both are affine in the acceleration, which enters only as the links' length
    acceleration (the bias accelerations of the chain's points), so this is exact up to
    round-off and costs a fraction of an evaluation: the derivative is the response of the
    mass matrix (rebuilt from the angles, lengths and masses in ``out``) to those
    accelerations alone. It saves an evaluation where the acceleration jumps at a known
    state: the end of a ramp (checked with the ramp's acceleration, continued with the
    next segment's) and the start of a step whose carried evaluation had another one.
    ``wk`` is scratch (from :func:`workspace`).
    """
    n = int(prm[P_N])
    pitch = k > n
    link = y[2 * k] / n
    base = k
    off = full_size(n, k) - 11 - n
    mq = out[off + 10]
    for j in range(k):
        wk[W_CS, j] = math.cos(y[j])
        wk[W_SN, j] = math.sin(y[j])
        wk[W_LAM, j] = link if j < n else prm[P_LH]
        wk[W_M, j] = out[off + 11 + j] if j < n else prm[P_MH]
    # Unit acceleration: bias accelerations of the segments' centres and the balloon.
    ex = ez = 0.0
    for j in range(k):
        dd = 1.0 / n if j < n else 0.0
        dax = dd * wk[W_CS, j]
        daz = dd * wk[W_SN, j]
        wk[W_CAX, j] = ex + 0.5 * dax
        wk[W_CAZ, j] = ez + 0.5 * daz
        ex += dax
        ez += daz
    sfx = -mq * ex
    sfz = -mq * ez
    for j in range(k - 1, -1, -1):
        ix = wk[W_M, j] * wk[W_CAX, j]
        iz = wk[W_M, j] * wk[W_CAZ, j]
        rx = -0.5 * ix + sfx
        rz = -0.5 * iz + sfz
        wk[W_RHS, j] = wk[W_LAM, j] * (-wk[W_SN, j] * rx + wk[W_CS, j] * rz)
        sfx -= ix
        sfz -= iz
        wk[W_INERTIA, j] = wk[W_M, j] * wk[W_LAM, j] * wk[W_LAM, j] / 12.0
    if pitch:
        radius = sphere_radius(out[off + 5])
        wk[W_INERTIA, n] += (2.0 / 3.0) * prm[P_MS] * radius * radius
    # The derivative of psi_ddot = M^-1 dG/da, into the W_LAMDD row.
    _solve_mass(wk, k, mq, wk[W_LAMDD])
    # The hinge forces' derivative: the sums over what is above each hinge.
    ex2 = ez2 = 0.0
    for j in range(k):
        dx2 = -wk[W_LAM, j] * wk[W_LAMDD, j] * wk[W_SN, j]
        dz2 = wk[W_LAM, j] * wk[W_LAMDD, j] * wk[W_CS, j]
        wk[W_GCX, j] = wk[W_M, j] * (wk[W_CAX, j] + ex2 + 0.5 * dx2)
        wk[W_GCZ, j] = wk[W_M, j] * (wk[W_CAZ, j] + ez2 + 0.5 * dz2)
        ex2 += dx2
        ez2 += dz2
    gqx = mq * (ex + ex2)
    gqz = mq * (ez + ez2)
    topx, topz = gqx, gqz
    if pitch:
        topx += wk[W_GCX, n]
        topz += wk[W_GCZ, n]
    out[base + 2 * n] += da * topx
    out[base + 2 * n + 1] += da * topz
    sx, sz = gqx, gqz
    for j in range(k - 1, -1, -1):
        sx += wk[W_GCX, j]
        sz += wk[W_GCZ, j]
        if j < n:
            out[base + 2 * j] += da * sx
            out[base + 2 * j + 1] += da * sz
    for j in range(k):
        out[j] += da * wk[W_LAMDD, j]


@njit(cache=True, inline="always")
def _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, accel, full, out, wk):
    """evaluate_one on a packed state y = (psi, psi_dot, L, L_dot, helium)."""
    return _evaluate(
        prm,
        nodes,
        area,
        cum,
        wrow,
        gustf,
        y,
        0,
        y,
        k,
        y[2 * k],
        y[2 * k + 1],
        accel,
        y[2 * k + 2],
        full,
        out,
        wk,
    )


@njit(cache=True)
def full_size(n: int, k: int) -> int:
    """Length of evaluate_one's output with ``full`` (N links, K segments)."""
    return k + 2 * (n + 1) + 2 + (n + 1) + 2 * (n + 1) + 11 + n


@njit(cache=True)
def _evaluate_full_all(
    prm, nodes, area, cum, wtables, widx, gustf, y, accel, outs, rates, statics
):  # fmt: skip
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    wk = workspace(k)
    for b in range(y.shape[0]):
        _he, rates[b], _qx, _qz = _evaluate_y(
            prm, nodes, area, cum, wtables[widx[b]], gustf[b], y[b], k, accel[b], True, outs[b], wk
        )
        for j in range(k):
            statics[b, j] = wk[W_RHS, j]
            statics[b, k + j] = wk[W_RX, j]
            statics[b, 2 * k + j] = wk[W_RZ, j]


def evaluate_full(prm, nodes, area, cum, wtables, widx, gustf, y, accel):
    """Full evaluation (psi_ddot, hinge forces, energies, geometry) of every system: (B, size);
    the drag damping rates (B,); and (B, 3K) the generalized forces G (N m, the right-hand
    side of M psi_ddot = G), then the x and z components of the force through each segment's
    centre (N; at rest an equilibrium has every segment along it)."""
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    outs = np.empty((y.shape[0], full_size(n, k)))
    rates = np.empty(y.shape[0])
    statics = np.empty((y.shape[0], 3 * k))
    _evaluate_full_all(prm, nodes, area, cum, wtables, widx, gustf, y, accel, outs, rates, statics)
    return outs, rates, statics


@njit(cache=True, borrows=True)
def _deriv(prm, nodes, area, cum, wrow, gustf, y, k, acc, va, out, dy, wk):
    _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, acc, False, out, wk)
    for j in range(k):
        dy[j] = y[k + j]
        dy[k + j] = out[j]
    dy[2 * k] = y[2 * k + 1]
    dy[2 * k + 1] = acc
    dy[2 * k + 2] = -va


@njit(cache=True)
def rk4_work_size(k: int, nv: int) -> int:
    """Length of :func:`step_one`'s work row (k angles, packed state nv long)."""
    return (WK_ROWS + k) * (k + 1) + 5 * nv


@njit(cache=True, borrows=True)
def step_one(
    prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, out, start_drag, work
):
    """Advance one system by dt in place (y = psi, psi_dot, L, L_dot, helium) with RK4.

    ``work`` (:func:`rk4_work_size` long, contents irrelevant) holds its work arrays.

    ``res`` receives: [n_sub, peak ratio over the sub-steps' starts (see _tally), last winch
    acceleration, helium vented, failed, duct excess, drag rate of the final
    state, (unset), out of lift at a sub-step's start (see _out_of_lift), the cable on the
    ground at the winch before (see _cable_grounded)]. ``forced_h`` > 0 forces the sub-step. ``out``
    (full_size) is scratch space and, unless the step failed, ends holding the full evaluation
    of the final state (with the last winch acceleration; the duct venting leaves it
    unchanged). With ``start_drag`` >= 0, ``out`` already holds the full evaluation of ``y``
    with zero winch acceleration and this gust factor, whose drag rate is ``start_drag`` (the
    previous step's final evaluation, when that step ended steady): it is not repeated.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    nv = y.size
    o = (WK_ROWS + k) * (k + 1)
    wk = work[:o].reshape((WK_ROWS + k, k + 1))
    # Sub-step from the start state.
    if start_drag >= 0.0:
        drag_rate = start_drag
    else:
        _he, drag_rate, _qx, _qz = _evaluate_y(
            prm, nodes, area, cum, wrow, gustf, y, k, 0.0, True, out, wk
        )
    a_max = prm[P_AMAX]
    lmin, lmax = prm[P_LMIN], prm[P_LMAX]
    braking = braking_within_reach(y[2 * k], y[2 * k + 1], cmd, dt, a_max, lmin, lmax)
    if forced_h > 0.0:
        n_sub = max(1, round(dt / forced_h))
    else:
        link = y[2 * k] / n
        c_wave = prm[P_CMAX] * math.sqrt(max(start_ratio(prm, out), prm[P_RFLOOR]))
        h_wave = prm[P_COURANT] * link / c_wave
        if k > n:
            lh = max(prm[P_LH], 1e-3)
            h_wave = min(h_wave, prm[P_COURANT] * 2.0 * math.sqrt(link * lh / 3.0) / c_wave)
        h_drag = prm[P_DRAGF] / max(drag_rate, 1e-12)
        h_max = prm[P_HMAX]
        if braking:
            h_max = min(h_max, prm[P_HWINCH])
        h_auto = min(min(h_wave, h_drag), h_max)
        if not (h_auto > 0.0 and math.isfinite(h_auto)):
            h_auto = h_max
        n_sub = max(math.ceil(dt / h_auto - 1e-9), 1)
    h_base = dt / n_sub
    t = 0.0
    count = 0
    peak = 0.0
    slack = False
    grounded = False
    acc = 0.0
    vented = 0.0
    failed = 0.0
    k1 = work[o : o + nv]
    k2 = work[o + nv : o + 2 * nv]
    k3 = work[o + 2 * nv : o + 3 * nv]
    k4 = work[o + 3 * nv : o + 4 * nv]
    yt = work[o + 4 * nv : o + 5 * nv]
    while dt - t > 1e-9 * dt:
        h = h_base
        if dt - t < h_base * (1.0 + 1e-9):  # the last sub-step lands on dt
            h = dt - t
        ln = y[2 * k]
        rt = y[2 * k + 1]
        lo = -math.sqrt(2.0 * a_max * max(ln - lmin, 0.0))
        hi = math.sqrt(2.0 * a_max * max(lmax - ln, 0.0))
        target = min(max(cmd, lo), hi)
        diff = target - rt
        split = False
        if not braking and diff != 0.0:
            # A ramp that ends inside this sub-step: end the sub-step with it (so the winch
            # follows its acceleration limit exactly, whatever the sub-step) and re-grid the
            # rest of the step.
            t_ramp = abs(diff) / a_max
            if 1e-3 * h < t_ramp < h:
                h = t_ramp
                split = True
        a_new = min(max(diff / h, -a_max), a_max)
        va = min(vent, y[2 * k + 2] / h)
        # Stage 1 with the tension check at the start of the sub-step. (The first sub-step of
        # a steady winch starts from the evaluation that chose h: the same inputs.)
        if not (count == 0 and a_new == 0.0):
            _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, a_new, True, out, wk)
        peak, slack, grounded = _tally(prm, out, y, n, k, peak, slack, grounded)
        for j in range(k):
            k1[j] = y[k + j]
            k1[k + j] = out[j]
        k1[2 * k] = rt
        k1[2 * k + 1] = a_new
        k1[2 * k + 2] = -va
        for i in range(nv):
            yt[i] = y[i] + 0.5 * h * k1[i]
        _deriv(prm, nodes, area, cum, wrow, gustf, yt, k, a_new, va, out, k2, wk)
        for i in range(nv):
            yt[i] = y[i] + 0.5 * h * k2[i]
        _deriv(prm, nodes, area, cum, wrow, gustf, yt, k, a_new, va, out, k3, wk)
        for i in range(nv):
            yt[i] = y[i] + h * k3[i]
        _deriv(prm, nodes, area, cum, wrow, gustf, yt, k, a_new, va, out, k4, wk)
        ok = True
        for i in range(nv):
            yt[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not math.isfinite(yt[i]):
                ok = False
        for j in range(k):
            if abs(yt[k + j]) >= 100.0:
                ok = False
        if not ok:
            failed = 1.0
            break
        for i in range(nv):
            y[i] = yt[i]
        if abs(diff) <= a_max * h:  # the winch reached its target: exactly, not to an ulp
            y[2 * k + 1] = target
        y[2 * k] = min(max(y[2 * k], lmin), lmax)
        y[2 * k + 2] = max(y[2 * k + 2], 0.0)
        vented += va * h
        acc = a_new
        t += h
        count += 1
        if split and dt - t > 1e-9 * dt:
            h_base = (dt - t) / max(math.ceil((dt - t) / h_base - 1e-9), 1)
    excess = 0.0
    end_drag = -1.0
    if failed == 0.0:
        he, end_drag, _qx, _qz = _evaluate_y(
            prm, nodes, area, cum, wrow, gustf, y, k, acc, True, out, wk
        )
        excess = max(y[2 * k + 2] - he, 0.0)
        y[2 * k + 2] -= excess
    res[0] = count
    res[1] = peak
    res[2] = acc
    res[3] = vented
    res[4] = failed
    res[5] = excess
    res[6] = end_drag
    res[8] = 1.0 if slack else 0.0
    res[9] = 1.0 if grounded else 0.0


# ---------------------------------------------------------------- ROS34PW2 (the default)
# Rang & Angermann (2005), "New Rosenbrock W-methods of order 3 for partial differential
# algebraic equations of index 1", BIT 45: 3rd order, 4 stages, L-stable, stiffly accurate, a
# W-method (any approximation of the Jacobian keeps the order, so a lagged one does).
# Stages: (I - gamma h J) k_i = h f(t + c_i h, y + sum_j a_ij k_j) + h J sum_j g_ij k_j,
# y_new = y + sum_i b_i k_i.
_RW_GAMMA = 4.3586652150845900e-01
_RW_A21 = 8.7173304301691801e-01
_RW_A31 = 8.4457060015369423e-01
_RW_A32 = -1.1299064236484185e-01
_RW_G21 = -8.7173304301691801e-01
_RW_G31 = -9.0338057013044082e-01
_RW_G32 = 5.4180672388095326e-02
_RW_G41 = 2.4212380706095346e-01
_RW_G42 = -1.2232505839045147e00
_RW_G43 = 5.4526025533510214e-01
_RW_B1 = 2.4212380706095346e-01
_RW_B2 = -1.2232505839045147e00
_RW_B3 = 1.5452602553351020e00
_RW_B4 = 4.3586652150845900e-01
_RW_C2 = _RW_A21
_RW_C3 = _RW_A31 + _RW_A32
# The embedded second-order solution's weights b^ (same paper, Table 6): sum (b - b^) k_i
# estimates the step's local error.
_RW_E1 = _RW_B1 - 3.7810903145819369e-01
_RW_E2 = _RW_B2 - -9.6042292212423178e-02
_RW_E3 = _RW_B3 - 5.0000000000000000e-01
_RW_E4 = _RW_B4 - 2.1793326075422950e-01
ROS_OK, ROS_FAILED, ROS_GROUND, ROS_INACCURATE = 0, 1, 2, 3
_RW_MAX_HALVINGS = 6
"""A failed step (non-finite, a runaway rate, or an embedded error estimate above the
limit) is retried with a fresh Jacobian and half the step, at most this many times, before
the system is flagged diverged."""


@njit(cache=True)
def carry_offsets(n: int, k: int):
    """(offset of y, of the full evaluation, of the Jacobian blocks A and B, total size) in a
    carry row (see C_*)."""
    nv = 2 * k + 3
    off_y = C_Y
    off_out = off_y + nv
    off_a = off_out + full_size(n, k)
    off_b = off_a + k * k
    return off_y, off_out, off_a, off_b, off_b + k * k + k


@njit(cache=True, inline="always")
def _peak_of(prm, out, n, k, peak):
    """The largest of ``peak`` and the hinge tension ratios of a full evaluation."""
    sigma = prm[P_SIGMA]
    i_area = k + 2 * (n + 1) + 2
    for i in range(n + 1):
        tx = out[k + 2 * i]
        tz = out[k + 2 * i + 1]
        r = math.sqrt(tx * tx + tz * tz) / (sigma * out[i_area + i])
        if r > peak:  # a NaN ratio never counts
            peak = r
    return peak


LIFT_OK, LIFT_DOWN, LIFT_SLACK = 0, 1, 2
"""What :func:`_out_of_lift` finds: the balloon aloft on a cable in tension; the balloon down
at the winch's level; a hinge in compression (a slack cable)."""


@njit(cache=True, inline="always")
def _out_of_lift(out, psi, n, k):
    """Whether a full evaluation (angles psi[:K]; a packed y will do) shows the balloon out of
    lift (LIFT_*): a hinge in compression (a slack cable, which rigid links cannot represent:
    LIFT_SLACK); the balloon at or below the winch's level (LIFT_DOWN); else LIFT_OK. Either
    ends the model's validity (the environments end the episode there, as a failure)."""
    for i in range(n + 1):
        j = i if i < n else n - 1
        if out[k + 2 * i] * math.cos(psi[j]) + out[k + 2 * i + 1] * math.sin(psi[j]) > 0.0:
            return LIFT_SLACK
    if out[full_size(n, k) - 11 - n + 1] <= 0.0:
        return LIFT_DOWN
    return LIFT_OK


@njit(cache=True, inline="always")
def _cable_grounded(out, k):
    """Whether a full evaluation shows the cable on the ground at the winch: it leaves the
    winch at or below the horizontal (the force the winch's hinge carries has no downward
    component), so the cable next to the winch would lie on the ground.

    Judged by the direction of the winch hinge's force, the continuous cable's tangent at
    the winch: it converges as the links get shorter (at the paper system's 90th-percentile
    float, 36.49 / 36.41 / 36.35 degrees above the horizontal at N = 3 / 6 / 20), so the rule
    does not depend on the link count, unlike "a hinge below the winch's level", which fired
    only once a link was short enough to dip under it. Under tension the cable's vertical
    force grows along it from the winch up (its weight, and the normal drag of a wind blowing
    up the slope, add to it), so while the cable rises at the winch it is above the ground
    everywhere. A cable on the ground is not out of lift: the balloon flies on, and the model
    keeps the part that would lie on the ground as free cable (its weight, which the ground
    would carry, then loads the balloon: the model errs on the heavy side there)."""
    return out[k + 1] >= 0.0  # the winch hinge's force on the cable: downward while it rises


@njit(cache=True, inline="always")
def _tally(prm, out, psi, n, k, peak, slack, grounded):
    """(peak, slack, grounded) after one more full evaluation of a step. Until the first
    state out of lift, each state's hinge ratios count toward the peak, that first state's
    too unless a hinge is in compression there (the balloon at the ground is still held by a
    cable in tension; a compressed one's forces are not a cable's), so a break before or at
    that state is a break; after it nothing counts (the model has ended). ``grounded``: the
    cable lay on the ground at the winch at a state before (see _cable_grounded)."""
    if slack:
        return peak, slack, grounded
    lift = _out_of_lift(out, psi, n, k)
    if lift != LIFT_SLACK:
        peak = _peak_of(prm, out, n, k, peak)
    if lift == LIFT_OK:
        grounded = grounded or _cable_grounded(out, k)
    return peak, lift != LIFT_OK, grounded


# Vectors of _ros_attempt in its flat work array ws (2K each, FS and RHS2 K): the four stages,
# the stage state, the J-coupling, the new state, the stage's f and the solve's right side.
WS_K1, WS_K2, WS_K3, WS_K4, WS_YST, WS_U, WS_YNEW, WS_FS, WS_RHS2 = range(9)
WS_ROWS = 9


@njit(cache=True, borrows=True)
def carry_matches(carry, y, gustf, off_y):
    """Whether the carry row's full evaluation is that of the packed state y under gust factor
    ``gustf`` (valid, the same gust factor, y equal bit for bit): the one test both
    integrators make before reusing it (a row changed from outside is never reused)."""
    if not (carry[C_VALID] > 0.5 and carry[C_GUSTF] == gustf):
        return False
    for j in range(y.size):
        if carry[off_y + j] != y[j]:
            return False
    return True


@njit(cache=True)
def scratch_layout(n: int, k: int):
    """Offsets of ros_step_one's work arrays in one scratch row: the evaluation workspace, the
    stage vectors, the winch segments, f0, the iteration matrix and its pivots, a full
    evaluation for the Jacobian; then advance_one's result and backup vectors; the end."""
    o_wk = 0
    o_ws = o_wk + (WK_ROWS + k) * (k + 1)
    o_seg = o_ws + WS_ROWS * 2 * k
    o_f0 = o_seg + winch.MAX_SEGMENTS * winch.N_SEG_COLS
    o_mat = o_f0 + k
    o_piv = o_mat + k * k
    o_tmp = o_piv + k
    return o_wk, o_ws, o_seg, o_f0, o_mat, o_piv, o_tmp, o_tmp + full_size(n, k)


@njit(cache=True, borrows=True)
def _lu_factor(m, piv, k):
    """In-place LU factorisation with partial pivoting of m[:k, :k]; False if singular."""
    for c in range(k):
        p = c
        big = abs(m[c, c])
        for r in range(c + 1, k):
            if abs(m[r, c]) > big:
                big = abs(m[r, c])
                p = r
        if not (big > 0.0 and math.isfinite(big)):
            return False
        piv[c] = float(p)
        if p != c:
            for j in range(k):
                tmp = m[c, j]
                m[c, j] = m[p, j]
                m[p, j] = tmp
        inv = 1.0 / m[c, c]
        for r in range(c + 1, k):
            m[r, c] *= inv
            f = m[r, c]
            if f != 0.0:
                for j in range(c + 1, k):
                    m[r, j] -= f * m[c, j]
    return True


@njit(cache=True, borrows=True)
def _lu_solve(m, piv, k, x, o):
    """Solve in place for x[o:o + k] with the factors of :func:`_lu_factor`."""
    for c in range(k):
        p = int(piv[c])
        if p != c:
            tmp = x[o + c]
            x[o + c] = x[o + p]
            x[o + p] = tmp
    for r in range(k):
        v = x[o + r]
        for c in range(r):
            v -= m[r, c] * x[o + c]
        x[o + r] = v
    for r in range(k - 1, -1, -1):
        v = x[o + r]
        for c in range(r + 1, k):
            v -= m[r, c] * x[o + c]
        x[o + r] = v / m[r, r]


@njit(cache=True, borrows=True)
def _jacobian(prm, nodes, area, cum, wrow, gustf, y, k, ln, ld, acc, he, f0, ja, jb, wk, tmp):
    """Forward-difference Jacobian of psi_ddot in the angles (A) and their rates (B), K x K
    each, row-major into ``ja``/``jb``; 2K evaluations at the angles y[:K] and rates
    y[K:2K] (restored). Returns whether it is finite."""
    ok = True
    for j in range(2 * k):
        save = y[j]
        eps = 1e-7 * max(1.0, abs(save))
        y[j] = save + eps
        _evaluate(prm, nodes, area, cum, wrow, gustf, y, 0, y, k, ln, ld, acc, he, False, tmp, wk)
        y[j] = save
        jac = ja if j < k else jb
        c = j if j < k else j - k
        for r in range(k):
            jac[r * k + c] = (tmp[r] - f0[r]) / eps
    for i in range(k * k):
        if not (math.isfinite(ja[i]) and math.isfinite(jb[i])):
            ok = False
    return ok


@njit(cache=True, borrows=True)
def _ros_stage_eval(prm, nodes, area, cum, wrow, gustf, ws, m, k, seg, i, tau, acc, he, wk):
    """psi_ddot of the stage state (ws's WS_YST vector) tau s into segment i, into the WS_FS
    vector; returns the balloon's altitude there."""
    ln, ld = winch.kinematics(seg, i, tau)
    o = WS_YST * m
    fs = ws[WS_FS * m :]
    _he, _drag, _qx, qz = _evaluate(
        prm, nodes, area, cum, wrow, gustf, ws, o, ws, o + k, ln, ld, acc, he, False, fs, wk
    )
    return qz


@njit(cache=True, borrows=True)
def _ros_attempt(
    prm,
    nodes,
    area,
    cum,
    wrow,
    gustf,
    y,
    k,
    seg,
    i,
    tau,
    h,
    acc,
    he_at,
    va,
    f0,
    ja,
    jb,
    wk,
    ws,
    mat,
    piv,
):
    """One ROS34PW2 step of the angles and rates from tau to tau + h within segment i (the
    winch's L(t) exact); writes the new angles and rates into ws's WS_YNEW vector (``ws``
    flat, WS_ROWS vectors of 2K). Returns ROS_OK, or ROS_FAILED (a non-finite result or a
    link rate of 100 rad/s or more), ROS_INACCURATE (the embedded error estimate of an angle,
    rad, or of a rate, rad/s, above ``prm[P_ETOL]``), or ROS_GROUND (a stage put the balloon
    below the winch's level: out of lift, the model ends there)."""
    m = 2 * k
    gh = _RW_GAMMA * h
    # Iteration matrix of the angle-rate block: I - gamma h B - (gamma h)^2 A.
    for r in range(k):
        for c in range(k):
            mat[r, c] = -gh * jb[r * k + c] - gh * gh * ja[r * k + c]
        mat[r, r] += 1.0
    if not _lu_factor(mat, piv, k):
        return ROS_FAILED
    k1, k2, k3 = WS_K1 * m, WS_K2 * m, WS_K3 * m
    yst, u, fs, rhs2 = WS_YST * m, WS_U * m, WS_FS * m, WS_RHS2 * m
    for s in range(4):
        kk = s * m  # this stage's vector (WS_K1 .. WS_K4)
        # Stage state and its f.
        if s == 0:
            for j in range(m):
                ws[yst + j] = y[j]
            for j in range(k):
                ws[fs + j] = f0[j]
        else:
            for j in range(m):
                if s == 1:
                    ws[yst + j] = y[j] + _RW_A21 * ws[k1 + j]
                elif s == 2:
                    ws[yst + j] = y[j] + _RW_A31 * ws[k1 + j] + _RW_A32 * ws[k2 + j]
                else:
                    ws[yst + j] = y[j] + ws[k3 + j]
            c = _RW_C2 if s == 1 else (_RW_C3 if s == 2 else 1.0)
            he = max(he_at - va * c * h, 0.0)
            qz = _ros_stage_eval(
                prm, nodes, area, cum, wrow, gustf, ws, m, k, seg, i, tau + c * h, acc, he, wk
            )
            if qz <= 0.0:
                return ROS_GROUND
        # u = sum_j g_sj k_j (the J-coupling of the earlier stages).
        for j in range(m):
            if s == 0:
                ws[u + j] = 0.0
            elif s == 1:
                ws[u + j] = _RW_G21 * ws[k1 + j]
            elif s == 2:
                ws[u + j] = _RW_G31 * ws[k1 + j] + _RW_G32 * ws[k2 + j]
            else:
                ws[u + j] = _RW_G41 * ws[k1 + j] + _RW_G42 * ws[k2 + j] + _RW_G43 * ws[k3 + j]
        # rhs = h f(stage) + h J u, with J = [[0, I], [A, B]]: (r1, r2).
        for j in range(k):
            ws[kk + j] = h * (ws[yst + k + j] + ws[u + k + j])
            v = ws[fs + j]
            for c in range(k):
                v += ja[j * k + c] * ws[u + c] + jb[j * k + c] * ws[u + k + c]
            ws[kk + k + j] = h * v
        # (I - gamma h J)(x, v) = (r1, r2): M v = r2 + gamma h A r1, x = r1 + gamma h v.
        for j in range(k):
            v = ws[kk + k + j]
            for c in range(k):
                v += gh * ja[j * k + c] * ws[kk + c]
            ws[rhs2 + j] = v
        _lu_solve(mat, piv, k, ws, rhs2)
        for j in range(k):
            ws[kk + k + j] = ws[rhs2 + j]
            ws[kk + j] += gh * ws[rhs2 + j]
    ok = True
    k4 = WS_K4 * m
    ynew = WS_YNEW * m
    for j in range(m):
        v = y[j] + _RW_B1 * ws[k1 + j] + _RW_B2 * ws[k2 + j] + _RW_B3 * ws[k3 + j]
        v += _RW_B4 * ws[k4 + j]
        ws[ynew + j] = v
        if not math.isfinite(v):
            ok = False
    for j in range(k):
        if abs(ws[ynew + k + j]) >= 100.0:
            ok = False
    if not ok:
        return ROS_FAILED
    # The error estimate: a lagged Jacobian far from the present one (the winch stopped at the
    # drum's end after a pay-out, say) can leave a W-method's long step unstable without a
    # non-finite number; such a step is redone, not taken.
    etol = prm[P_ETOL]
    for j in range(m):
        e = _RW_E1 * ws[k1 + j] + _RW_E2 * ws[k2 + j] + _RW_E3 * ws[k3 + j] + _RW_E4 * ws[k4 + j]
        if not abs(e) <= etol:
            return ROS_INACCURATE
    return ROS_OK


@njit(cache=True, borrows=True)
def ros_step_one(
    prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, carry, scratch
):
    """Advance one system by dt in place with ROS34PW2 (y = psi, psi_dot, L, L_dot, helium).

    The winch follows its exact segments (:func:`tether_gym.physics.winch.segments`); each
    segment is integrated in equal steps of at most ``max_step_s`` (``max_ramp_step_s`` while
    the winch accelerates) and at most 1 / ``steps_per_swing`` of the swing period
    2 pi sqrt(L / g) on a short cable, or ``forced_h`` if > 0. The Jacobian of the angle block
    is kept in the carry row and refreshed by finite differences when it is older than
    ``jacobian_max_age`` steps, or the deployed length has changed by more than
    ``jacobian_length_change`` (relative) or a link angle by more than
    ``jacobian_angle_change_rad`` since. The carry's full evaluation of the present state
    serves as the first stage when it matches (y, gust factor, winch acceleration). A failed
    step is retried with a fresh Jacobian and half the step (at most _RW_MAX_HALVINGS times).

    ``res`` receives: [n_steps, peak ratio over the step's full evaluations (see _tally), last
    winch acceleration, helium vented, failed, duct excess, drag rate (unused: -1),
    evaluations, out of lift at any full evaluation of the step (see _out_of_lift), the cable
    on the ground at the winch at one before (see _cable_grounded)]. The carry's full
    evaluation ends as that of the final state (with the last acceleration), unless the step
    failed. Tensions are checked at the start of every step, at the end of every segment with
    a nonzero acceleration (before the jump to the next one's) and at the end of the last.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    m = 2 * k
    off_y, off_out, off_a, off_b, _size = carry_offsets(n, k)
    out = carry[off_out:off_a]
    ja = carry[off_a:off_b]
    jb = carry[off_b : off_b + k * k]
    jpsi = carry[off_b + k * k : off_b + k * k + k]  # the angles the Jacobian was taken at
    # Every work array is a view of one scratch row (see scratch_layout): no allocation here.
    o_wk, o_ws, o_seg, o_f0, o_mat, o_piv, o_tmp, _end = scratch_layout(n, k)
    wk = scratch[o_wk:o_ws].reshape((WK_ROWS + k, k + 1))
    ws = scratch[o_ws:o_seg]
    seg = scratch[o_seg:o_f0].reshape((winch.MAX_SEGMENTS, winch.N_SEG_COLS))
    mat = scratch[o_mat:o_piv].reshape((k, k))
    piv = scratch[o_piv:o_tmp]
    tmp = scratch[o_tmp:_end]
    nseg = winch.segments(
        y[2 * k], y[2 * k + 1], cmd, dt, prm[P_AMAX], prm[P_LMIN], prm[P_LMAX], seg
    )
    he0 = y[2 * k + 2]
    va = min(vent, he0 / dt)
    # Is the carried evaluation that of this state (same y, gust and first acceleration)?
    carry_ok = carry_matches(carry, y, gustf, off_y)
    have_f = False
    first = True
    ready = False  # out holds the full evaluation of the present state at ready_acc
    ready_acc = 0.0
    f_acc = 0.0
    f0 = scratch[o_f0:o_mat]
    evals = 0
    steps = 0
    peak = 0.0
    slack = False
    grounded = False
    stop = False
    t_stop = dt  # where the integration ended (earlier when the model's validity ends)
    failed = False
    acc = 0.0
    t_seg = 0.0  # time at the start of the segment
    jvalid = carry[C_JVALID] > 0.5
    for i in range(nseg):
        dur = seg[i, winch.S_T]
        acc_i = seg[i, winch.S_A]
        if dur <= 1e-9 * dt:  # a vanishing segment: only the winch's end values matter
            t_seg += dur
            y[2 * k] = seg[i, winch.S_L1]
            y[2 * k + 1] = seg[i, winch.S_V1]
            first = False
            ready = False
            continue
        # A full evaluation of the present state may serve as the segment's first stage:
        # the carried one (first segment only) or the check at the end of the last ramp,
        # moved to this segment's acceleration (exact: see _shift_accel).
        if first and carry_ok:
            have_f = True
            f_acc = carry[C_ACCEL]
        else:
            have_f = ready and seg[i, winch.S_L0] == y[2 * k] and seg[i, winch.S_V0] == y[2 * k + 1]
            f_acc = ready_acc
        if have_f and f_acc != acc_i:
            _shift_accel(prm, y, k, out, acc_i - f_acc, wk)
        first = False
        ready = False
        acc = acc_i
        cap = prm[P_HSTEP] if acc == 0.0 else prm[P_HRAMP]
        # Resolve the balloon's swing about the winch on a short cable (period about
        # 2 pi sqrt(L / g): the net lift per unit of moving mass is close to g there).
        l_short = min(seg[i, winch.S_L0], seg[i, winch.S_L1])
        cap = min(cap, 2.0 * math.pi * math.sqrt(l_short / prm[P_G]) / prm[P_SWING])
        if forced_h > 0.0:
            cap = forced_h
        h_nom = dur / max(math.ceil(dur / cap - 1e-9), 1.0)
        tau = 0.0
        halvings = 0
        while dur - tau > 1e-12 * dur and not failed:
            h = h_nom
            if dur - tau < h * (1.0 + 1e-9):
                h = dur - tau
            he_now = max(he0 - va * (t_seg + tau), 0.0)
            ln, ld = winch.kinematics(seg, i, tau)
            if not have_f:
                _evaluate(
                    prm,
                    nodes,
                    area,
                    cum,
                    wrow,
                    gustf,
                    y,
                    0,
                    y,
                    k,
                    ln,
                    ld,
                    acc,
                    he_now,
                    True,
                    out,
                    wk,
                )
                evals += 1
                have_f = True
            peak, slack, grounded = _tally(prm, out, y, n, k, peak, slack, grounded)
            for j in range(k):
                f0[j] = out[j]
            fresh = False
            stale = not jvalid or carry[C_JAGE] >= prm[P_JAGE]
            stale = stale or abs(ln - carry[C_JLEN]) > prm[P_JLEN] * carry[C_JLEN]
            for j in range(k):
                stale = stale or abs(y[j] - jpsi[j]) > prm[P_JPSI]
            if stale:
                jvalid = _jacobian(
                    prm,
                    nodes,
                    area,
                    cum,
                    wrow,
                    gustf,
                    y,
                    k,
                    ln,
                    ld,
                    acc,
                    he_now,
                    f0,
                    ja,
                    jb,
                    wk,
                    tmp,
                )
                evals += 2 * k
                carry[C_JLEN] = ln
                carry[C_JAGE] = 0.0
                for j in range(k):
                    jpsi[j] = y[j]
                fresh = True
            status = ROS_FAILED
            if jvalid:
                status = _ros_attempt(
                    prm,
                    nodes,
                    area,
                    cum,
                    wrow,
                    gustf,
                    y,
                    k,
                    seg,
                    i,
                    tau,
                    h,
                    acc,
                    he_now,
                    va,
                    f0,
                    ja,
                    jb,
                    wk,
                    ws,
                    mat,
                    piv,
                )
            evals += 3
            if status == ROS_GROUND:
                # The balloon reaches the ground (out of lift): the rigid-link model ends
                # here; the state stays the last valid one. (A hinge in compression is only
                # flagged: the chain may still be integrated, as the valve empties, say.)
                slack = True
                stop = True
                t_stop = t_seg + tau
                break
            if status == ROS_INACCURATE and not fresh:
                jvalid = False  # first redo the step with a fresh Jacobian
                continue
            if status != ROS_OK:  # failed, or inaccurate with a fresh Jacobian: halve
                if halvings >= _RW_MAX_HALVINGS:
                    failed = True
                    break
                halvings += 1
                h_nom = 0.5 * h
                if not fresh:
                    jvalid = False  # refresh before the retry
                continue
            tau += h
            if dur - tau <= 1e-12 * dur:
                tau = dur
            for j in range(m):
                y[j] = ws[WS_YNEW * m + j]
            ln, ld = winch.kinematics(seg, i, tau)
            y[2 * k] = ln
            y[2 * k + 1] = ld
            steps += 1
            carry[C_JAGE] += 1.0
            have_f = False
        if failed or stop:
            break
        t_seg += dur
        y[2 * k] = seg[i, winch.S_L1]
        y[2 * k + 1] = seg[i, winch.S_V1]
        if i < nseg - 1 and acc != 0.0:
            # The tension jumps with the winch's acceleration: check the end of a ramp or a
            # brake with its own acceleration too (the next segment starts with the new one).
            _evaluate(
                prm,
                nodes,
                area,
                cum,
                wrow,
                gustf,
                y,
                0,
                y,
                k,
                y[2 * k],
                y[2 * k + 1],
                acc,
                max(he0 - va * t_seg, 0.0),
                True,
                out,
                wk,
            )
            evals += 1
            peak, slack, grounded = _tally(prm, out, y, n, k, peak, slack, grounded)
            ready = True
            ready_acc = acc
    carry[C_JVALID] = 1.0 if jvalid else 0.0
    excess = 0.0
    if not failed:
        y[2 * k + 2] = max(he0 - va * t_stop, 0.0)
        if not have_f:
            he, _drag, _qx, _qz = _evaluate_y(
                prm, nodes, area, cum, wrow, gustf, y, k, acc, True, out, wk
            )
            evals += 1
        else:
            he = out[full_size(n, k) - 11 - n + 4]  # the evaluation's helium held
        peak, slack, grounded = _tally(prm, out, y, n, k, peak, slack, grounded)
        excess = max(y[2 * k + 2] - he, 0.0)
        y[2 * k + 2] -= excess
    res[0] = steps
    res[1] = peak
    res[2] = acc
    res[3] = va * t_stop
    res[4] = 1.0 if failed else 0.0
    res[5] = excess
    res[6] = -1.0
    res[7] = evals
    res[8] = 1.0 if slack else 0.0
    res[9] = 1.0 if grounded else 0.0


N_RES = 10
"""Length of the integrators' result row (see ros_step_one's ``res``)."""

PARALLEL_MIN_BATCH = 32
"""Smallest batch stepped with threads: below it, thread start-up costs more than it saves."""

BLOCK = 16
"""Systems per block of a threaded batch step: each block allocates one work row."""


# ---------------------------------------------------------------- packed hot loop
# The environments keep each system's state packed: y = (psi, psi_dot, L, L_dot, helium) and
# the auxiliary row, and read a flat diagnostic row after each step (advance_batch). Both rows
# are declared in tether_gym.physics.layout; the constants below are checked against it.
A_TIME, A_VALVE, A_DUCTS, A_DIVERGED = AUX.indices("time", "valve", "ducts", "diverged")
N_AUX = AUX.size(0)

(
    D_X,
    D_Z,
    D_VX,
    D_VZ,
    D_Q,
    D_WIND,
    D_NET_LIFT,
    D_CABLE_MASS,
    D_RATIO_MAX,
    D_PEAK,
    D_SLACK,
    D_BROKEN,
    D_GROUNDED,
    D_NSUB,
    D_ACCEL,
    D_VENT_RATE,
    D_NEVAL,
) = DIAG.indices(
    "x",
    "z",
    "vx",
    "vz",
    "q",
    "wind",
    "net_lift",
    "cable_mass",
    "ratio_max",
    "peak",
    "slack",
    "broken",
    "grounded",
    "nsub",
    "accel",
    "vent_rate",
    "neval",
)
D_HINGE = DIAG.offset("hinge")
"""Diagnostic row: the scalars above, then the N+1 tensions and the N+1 strengths (N)."""


def diag_size(n: int) -> int:
    """Length of a diagnostic row for N links."""
    return DIAG.size(n)


@njit(cache=True, borrows=True)
def diagnose_one(prm, out, psi, peak_in, slack_in, grounded_in, drow):
    """Fill a diagnostic row from a full evaluation ``out`` of the state with angles
    ``psi[:K]`` (a packed y will do), after a step whose peak ratio is ``peak_in``, which was
    out of lift at some state if ``slack_in`` and had the cable on the ground at the winch at
    some state if ``grounded_in`` (see _tally: this state is tallied too).

    The same quantities as :meth:`Simulator.diagnostics` (net lift, tension ratios, the slack
    and broken flags), computed in the same order. The cable breaks in a step whose peak
    reaches 1: a hinge's tension reached its strength at a state before the balloon was out
    of lift, or at the first such state if the balloon was down there, not the cable slack
    (the break comes first). Otherwise a step with a state out of lift is flagged slack (the
    balloon down or a slack cable, see _out_of_lift): the two flags never both hold.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    sigma = prm[P_SIGMA]
    i_area = k + 2 * (n + 1) + 2
    off = i_area + (n + 1) + 2 * (n + 1)
    ratio_max = 0.0
    for i in range(n + 1):
        tx = out[k + 2 * i]
        tz = out[k + 2 * i + 1]
        t = np.sqrt(tx**2 + tz**2)
        st = sigma * out[i_area + i]
        r = t / st
        if i == 0 or r > ratio_max:
            ratio_max = r
        drow[D_HINGE + i] = t
        drow[D_HINGE + n + 1 + i] = st
    peak, slack, grounded = _tally(prm, out, psi, n, k, peak_in, slack_in, grounded_in)
    broken = peak >= 1.0
    he = out[off + 4]
    g = prm[P_G]
    mass = 0.0
    for i in range(n):
        mass += out[off + 11 + i]
    drow[D_X] = out[off]
    drow[D_Z] = out[off + 1]
    drow[D_VX] = out[off + 2]
    drow[D_VZ] = out[off + 3]
    drow[D_Q] = out[off + 7]
    drow[D_WIND] = out[off + 8]
    drow[D_NET_LIFT] = out[off + 6] - (prm[P_MS] + he) * g
    drow[D_CABLE_MASS] = mass
    drow[D_RATIO_MAX] = ratio_max
    drow[D_PEAK] = peak
    drow[D_SLACK] = 1.0 if (slack and not broken) else 0.0
    drow[D_BROKEN] = 1.0 if broken else 0.0
    drow[D_GROUNDED] = 1.0 if grounded else 0.0


C_VALID, C_GUSTF, C_DRAG, C_ACCEL, C_JVALID, C_JLEN, C_JAGE, C_Y = 0, 1, 2, 3, 4, 5, 6, 7
"""Carry row of advance_one, the integrator's memory between steps (see carry_offsets): the
full evaluation of the state y kept at C_Y under gust factor C_GUSTF and winch acceleration
C_ACCEL (drag rate C_DRAG), valid if C_VALID, used as the next step's first evaluation when y,
the gust factor and the acceleration still match (so a row changed from outside is never
reused by mistake); and the Jacobian blocks of ROS34PW2, valid if C_JVALID, computed at length
C_JLEN and at the angles stored after the blocks, C_JAGE steps ago."""


def carry_size(n: int, k: int) -> int:
    """Length of advance_one's carry row."""
    return carry_offsets(n, k)[4]


@njit(cache=True)
def advance_scratch_size(n: int, k: int) -> int:
    """Length of the work row :func:`advance_into` needs (n links, k angles, the packed state
    2k + 3 long)."""
    return _work_end(n, k) + N_RES + 2 * k + 3


@njit(cache=True)
def _work_end(n: int, k: int) -> int:
    """Where advance_into's own entries start in its work row (after the integrator's)."""
    return max(scratch_layout(n, k)[7], rk4_work_size(k, 2 * k + 3))


@njit(cache=True)
def advance_one(
    prm, nodes, area, cum, wrow, gustf, y, aux, cmd, vent, dt, drow, carry, forced_h=0.0
):
    """:func:`advance_into` with a work row of its own (one allocation)."""
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    scratch = np.empty(advance_scratch_size(n, k))
    advance_into(
        prm, nodes, area, cum, wrow, gustf, y, aux, cmd, vent, dt, drow, carry, forced_h, scratch
    )


@njit(cache=True, borrows=True)
def advance_into(
    prm, nodes, area, cum, wrow, gustf, y, aux, cmd, vent, dt, drow, carry, forced_h, scratch
):
    """Simulator.step for one packed system, in place, then its diagnostic row; ``scratch``
    (at least :func:`advance_scratch_size` long, contents irrelevant) holds every work array.

    A diverged system stays frozen; a system whose integration fails keeps the state it had
    at the start of the step, is flagged diverged (never broken) and reports the diagnostics
    of that last good state (as Simulator.step does). ``carry`` (carry_size; zeros at first)
    is the integrator's memory (see C_*): the results are a pure function of (y, aux, carry)
    and the inputs, and a carry whose y no longer matches is not reused. ``forced_h`` > 0
    forces the sub-step (tests).
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    nv = y.size
    off_y, off_out, off_a, _off_b, _size = carry_offsets(n, k)
    cmd = min(max(cmd, -prm[P_RIN]), prm[P_ROUT])
    vent = min(max(vent, 0.0), prm[P_VMAX])
    end = _work_end(n, k)
    res = scratch[end : end + N_RES]
    for i in range(N_RES):
        res[i] = 0.0
    ybk = scratch[end + N_RES : end + N_RES + nv]
    for i in range(nv):
        ybk[i] = y[i]
    alive = aux[A_DIVERGED] < 0.5
    out = carry[off_out:off_a]
    rk4 = prm[P_INTEG] < 0.5
    if alive and rk4:
        start_drag = -1.0
        if carry[C_ACCEL] == 0.0 and carry_matches(carry, y, gustf, off_y):
            start_drag = carry[C_DRAG]
        carry[C_VALID] = 0.0
        step_one(
            prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, out, start_drag,
            scratch[:end],
        )  # fmt: skip
        res[7] = -1.0  # not counted by the RK4 path
    elif alive:
        ros_step_one(
            prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, carry, scratch
        )
    failed = res[4] > 0.5
    accel = 0.0
    vent_rate = 0.0
    carry[C_VALID] = 0.0
    if failed:
        for i in range(nv):
            y[i] = ybk[i]
        aux[A_DIVERGED] = 1.0
        carry[C_JVALID] = 0.0
        res[1] = 0.0  # the failed steps' values are not physical: no peak, no break
        res[8] = 0.0
        res[9] = 0.0
    elif alive:
        aux[A_TIME] += dt
        aux[A_VALVE] += res[3]
        aux[A_DUCTS] += res[5]
        accel = res[2]
        vent_rate = res[3] / dt
        if not rk4 or accel == 0.0:
            carry[C_VALID] = 1.0
            carry[C_GUSTF] = gustf
            carry[C_DRAG] = res[6]
            carry[C_ACCEL] = accel
            for j in range(nv):
                carry[off_y + j] = y[j]
    if failed or not alive:  # otherwise the step left the final state's evaluation in out
        wk = scratch[: (WK_ROWS + k) * (k + 1)].reshape((WK_ROWS + k, k + 1))
        _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, accel, True, out, wk)
    diagnose_one(prm, out, y, res[1], res[8] > 0.5, res[9] > 0.5, drow)
    if failed:
        drow[D_BROKEN] = 0.0
    drow[D_NSUB] = res[0] if alive else 0.0
    drow[D_NEVAL] = res[7] if alive else 0.0
    drow[D_ACCEL] = accel
    drow[D_VENT_RATE] = vent_rate


@njit(cache=True, borrows=True)
def _advance_row(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h,
    b, scratch,
):  # fmt: skip
    """advance_into for system b of the batch: its rows are sliced here, where slicing counts
    no references (see tether_gym._numba_cache.numba_options)."""
    advance_into(
        prm, nodes, area, cum, wtables[widx[b]], gustf[b], ys[b], aux[b], cmd[b], vent[b], dt,
        diag[b], carry[b], forced_h, scratch,
    )  # fmt: skip


@njit(cache=True)
def _advance_serial(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h
):
    n = int(prm[P_N])
    scratch = np.empty(advance_scratch_size(n, n + (1 if prm[P_PITCH] > 0.5 else 0)))
    for b in range(ys.shape[0]):
        _advance_row(
            prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry,
            forced_h, b, scratch,
        )  # fmt: skip


# A separate function (not a second njit of the same one): numba's on-disk cache is keyed by
# the function, so two dispatchers of one function would share one (serial) compilation.
@njit(cache=True, parallel=True)
def _advance_parallel(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h
):
    # Blocks of BLOCK systems, each with one work row (an allocation per block, not per system).
    nb = ys.shape[0]
    n = int(prm[P_N])
    size = advance_scratch_size(n, n + (1 if prm[P_PITCH] > 0.5 else 0))
    for c in prange((nb + BLOCK - 1) // BLOCK):
        scratch = np.empty(size)
        for b in range(c * BLOCK, min((c + 1) * BLOCK, nb)):
            _advance_row(
                prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry,
                forced_h, b, scratch,
            )  # fmt: skip


def advance_batch(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h=0.0
):
    """advance_one over the batch (threads for large batches; results independent of B)."""
    args = (prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry)
    if ys.shape[0] >= PARALLEL_MIN_BATCH:
        with PARALLEL_LOCK:  # one parallel region at a time (see tether_gym.physics._threads)
            _advance_parallel(*args, forced_h)
    else:
        _advance_serial(*args, forced_h)


@njit(cache=True)
def diagnose_batch(prm, nodes, area, cum, wtables, widx, gustf, ys, accel, peak, diag):
    """Diagnostic rows of packed states (after a reset; winch acceleration ``accel``)."""
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    out = np.empty(full_size(n, k))
    wk = workspace(k)
    for b in range(ys.shape[0]):
        _evaluate_y(
            prm, nodes, area, cum, wtables[widx[b]], gustf[b], ys[b], k, accel[b], True, out, wk
        )
        diagnose_one(prm, out, ys[b, :k], peak[b], False, False, diag[b])
        diag[b, D_NSUB] = 0.0
        diag[b, D_NEVAL] = 0.0
        diag[b, D_ACCEL] = accel[b]
        diag[b, D_VENT_RATE] = 0.0


def pack_params(p, cfg) -> np.ndarray:
    """The kernel's parameter vector from ChainParams ``p`` and a SystemConfig ``cfg``."""
    qtab = max(p.load_points, p.load_max_points)
    rho_off = gauss_offset(qtab + 1)
    out = np.zeros(rho_off + p.density_table.size)
    out[P_RHOOFF] = rho_off
    out[P_RHON] = p.density_table.size
    out[rho_off:] = p.density_table
    out[P_N] = p.n_links
    out[P_PITCH] = 1.0 if p.pitch else 0.0
    out[P_G] = p.gravity
    out[P_RHOC] = p.cable_density
    out[P_SIGMA] = p.cable_strength_per_area
    out[P_CDN] = p.cd_normal
    out[P_CFT] = p.cf_tangential
    out[P_VD] = p.design_volume
    out[P_MS] = p.structural_mass
    out[P_LH] = p.harness_length
    out[P_MH] = p.harness_mass
    out[P_CD] = p.drag_coefficient
    out[P_SMOOTH] = 1.0 if p.smooth_sphere_drag else 0.0
    out[P_CA] = p.added_mass_coefficient
    out[P_WDZ] = p.wind_dz
    out[P_COURANT] = cfg.courant
    out[P_CMAX] = cfg.tether.wave_speed_bound_mps
    out[P_DRAGF] = cfg.drag_step_factor
    out[P_HMAX] = cfg.max_substep_s
    w = cfg.winch
    out[P_AMAX] = w.max_acceleration_mps2
    out[P_LMIN] = w.min_length_m
    out[P_LMAX] = cfg.drum_capacity_m
    out[P_RIN] = w.max_reel_in_rate_mps
    out[P_ROUT] = w.max_payout_rate_mps
    out[P_VMAX] = cfg.balloon.max_vent_rate_kg_s
    out[P_HWINCH] = cfg.max_substep_winch_s
    out[P_RFLOOR] = cfg.wave_tension_floor
    out[P_INTEG] = INTEGRATORS.index(cfg.integrator)
    out[P_HSTEP] = cfg.max_step_s
    out[P_HRAMP] = cfg.max_ramp_step_s
    out[P_JAGE] = cfg.jacobian_max_age
    out[P_JLEN] = cfg.jacobian_length_change
    out[P_JPSI] = cfg.jacobian_angle_change_rad
    out[P_SWING] = cfg.steps_per_swing
    out[P_ETOL] = cfg.step_error_limit
    out[P_NQ] = p.load_points
    out[P_WCM] = 1.0 if p.weight_at_cm else 0.0
    out[P_QSPACING] = p.load_spacing
    out[P_QMAX] = p.load_max_points
    out[P_QBLEND] = chain.LOAD_BLEND
    out[P_QTAB] = qtab
    for q in range(1, qtab + 1):
        u, w = chain.gauss_legendre(q)
        off = gauss_offset(q)
        out[off : off + q] = u
        out[off + q : off + 2 * q] = w
    return out
