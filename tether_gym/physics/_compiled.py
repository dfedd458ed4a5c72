"""Compiled (numba) version of the hot loop: the chain's equations and the RK4 sub-steps.

The same equations as :func:`tether_gym.physics.chain.evaluate` and the same sub-stepping as
:meth:`tether_gym.physics.system.Simulator.step`, written as scalar loops over one system and
run over the batch with ``numba.prange``. The plain numpy path stays the readable reference and
the fallback when numba is unavailable; a test checks that both agree to 1e-10 over a launch.
Each system's arithmetic depends only on its own inputs, so results never depend on the batch.
"""

from __future__ import annotations

import math
import os

import numpy as np

from tether_gym.physics import chain
from tether_gym.physics.atmosphere import (
    _GMR,
    _LAYER_BASE_H,
    _LAYER_BASE_P,
    _LAYER_BASE_T,
    _LAYER_EXPONENT,
    _LAYER_LAPSE,
    R0_EARTH,
    R_AIR,
)
from tether_gym.physics.balloon import _LOG_SPHERE_RE, _SPHERE_CD, R_HELIUM

try:  # pragma: no cover - exercised by whichever environment runs the tests
    import numba
    from numba import njit, prange

    AVAILABLE = True
    # Cache every kernel under a stamp of all the kernel files (see tether_gym._numba_cache).
    from tether_gym import _numba_cache

    _numba_cache.install()
    # Large batches run on numba's threads. GNU OpenMP (numba's usual layer here) kills a
    # fork()ed child that starts threads again, which breaks SubprocVecEnv and Gymnasium's
    # AsyncVectorEnv after the parent has stepped a batch; the workqueue layer survives fork.
    # (It does not support concurrent calls from several Python threads.) An explicit
    # NUMBA_THREADING_LAYER setting wins.
    if "NUMBA_THREADING_LAYER" not in os.environ:
        numba.config.THREADING_LAYER = "workqueue"
except ImportError:  # pragma: no cover
    AVAILABLE = False

    def njit(*args, **kwargs):
        def wrap(f):
            return f

        return wrap if not args or not callable(args[0]) else args[0]

    prange = range

_BASE_H = np.array(_LAYER_BASE_H)
_LAPSE = np.array(_LAYER_LAPSE)
_BASE_T = np.array(_LAYER_BASE_T)
_BASE_P = np.array(_LAYER_BASE_P)
_EXPONENT = np.array(_LAYER_EXPONENT)
_R0 = R0_EARTH
_R_AIR = R_AIR
_SRE = np.ascontiguousarray(_LOG_SPHERE_RE)
_SCD = np.ascontiguousarray(_SPHERE_CD)

WK_ROWS = 33


@njit(cache=True)
def workspace(k):
    """Scratch space for evaluate_one with K segments: WK_ROWS vectors plus a K x K matrix."""
    return np.empty((WK_ROWS + k, k + 1))


# Parameter vector layout (floats), built by pack_params.
P_N, P_PITCH, P_G, P_RHOC, P_SIGMA, P_CDN, P_CFT = 0, 1, 2, 3, 4, 5, 6
P_VD, P_MS, P_LH, P_MH, P_CD, P_SMOOTH, P_CA, P_WDZ = 7, 8, 9, 10, 11, 12, 13, 14
P_COURANT, P_CMAX, P_DRAGF, P_HMAX = 15, 16, 17, 18
P_AMAX, P_LMIN, P_LMAX, P_RIN, P_ROUT, P_VMAX, P_HWINCH, P_RFLOOR = 19, 20, 21, 22, 23, 24, 25, 26
P_NQ, P_WCM, P_QSPACING, P_QMAX, P_QBLEND, P_QTAB = 27, 28, 29, 30, 31, 32
N_PARAMS = 33
"""Fixed entries; then the Gauss-Legendre tables for q = 1 .. prm[P_QTAB] points (see
:func:`gauss_offset`): q fractions u, then q weights summing to 1."""


@njit(cache=True, inline="always")
def gauss_offset(q):
    """Where the q-point Gauss-Legendre table starts in the parameter vector."""
    return N_PARAMS + q * (q - 1)


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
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


@njit(cache=True, inline="always")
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


@njit(cache=True)
def evaluate_one(
    prm, nodes, area, cum, wrow, gustf, psi, psid, length, rate, accel, helium, full, out, wk
):
    """Equations of motion of one system; writes psi_ddot into out[0:K].

    With ``full`` also writes, after psi_ddot: the N+1 hinge force vectors (2 each), the
    kinetic energy and the gravitational potential energy. Returns (helium held, drag rate,
    balloon x, balloon z). ``wk`` is scratch space from :func:`workspace` (no allocation here).
    """
    n = int(prm[P_N])
    pitch = prm[P_PITCH] > 0.5
    k = n + (1 if pitch else 0)
    g = prm[P_G]
    rho_c = prm[P_RHOC]
    link = length / n
    link_d = rate / n
    link_dd = accel / n

    lam = wk[0, :k]
    lamd = wk[21, :k]
    lamd[:] = 0.0
    lamdd = wk[22, :k]
    lamdd[:] = 0.0
    for j in range(n):
        lam[j] = link
        lamd[j] = link_d
        lamdd[j] = link_dd
    if pitch:
        lam[n] = prm[P_LH]

    m = wk[23, :k]

    m[:] = 0.0
    md = wk[24, :k]
    md[:] = 0.0
    ctop = wk[27, :n]  # cumulative mass (from the balloon end) at each link's top
    a_prev, c_prev = _cable(nodes, area, cum, rho_c, length)  # hinge 0 at s = L
    frac_prev = 1.0
    area_h = wk[29, : n + 1]
    area_h[0] = a_prev
    for i in range(n):
        frac = (n - i - 1) / n
        a_top, c_top = _cable(nodes, area, cum, rho_c, length * frac)
        area_h[i + 1] = a_top
        m[i] = c_prev - c_top
        md[i] = rate * (rho_c * a_prev * frac_prev - rho_c * a_top * frac)
        ctop[i] = c_top
        a_prev, c_prev, frac_prev = a_top, c_top, frac
    if pitch:
        m[n] = prm[P_MH]

    # Kinematics (positions, velocities, bias accelerations of segment ends and centres).
    cs = wk[1, :k]
    sn = wk[2, :k]
    px = wk[3, :k]
    pz = wk[4, :k]
    vx = wk[5, :k]
    vz = wk[6, :k]
    ax = wk[7, :k]
    az = wk[8, :k]
    cx = wk[9, :k]
    cz = wk[10, :k]
    cvx = wk[11, :k]
    cvz = wk[12, :k]
    cax = wk[13, :k]
    caz = wk[14, :k]
    ex = ez = evx = evz = eax = eaz = 0.0
    for j in range(k):
        c = math.cos(psi[j])
        s = math.sin(psi[j])
        cs[j] = c
        sn[j] = s
        dpx = lam[j] * c
        dpz = lam[j] * s
        w = psid[j]
        dvx = -lam[j] * w * s + lamd[j] * c
        dvz = lam[j] * w * c + lamd[j] * s
        dax = -lam[j] * w * w * c - 2.0 * lamd[j] * w * s + lamdd[j] * c
        daz = -lam[j] * w * w * s + 2.0 * lamd[j] * w * c + lamdd[j] * s
        cx[j] = ex + 0.5 * dpx
        cz[j] = ez + 0.5 * dpz
        cvx[j] = evx + 0.5 * dvx
        cvz[j] = evz + 0.5 * dvz
        cax[j] = eax + 0.5 * dax
        caz[j] = eaz + 0.5 * daz
        ex += dpx
        ez += dpz
        evx += dvx
        evz += dvz
        eax += dax
        eaz += daz
        px[j] = ex
        pz[j] = ez
        vx[j] = evx
        vz[j] = evz
        ax[j] = eax
        az[j] = eaz
    qx = px[k - 1]
    qz = pz[k - 1] + (0.0 if pitch else prm[P_LH])
    qvx, qvz = vx[k - 1], vz[k - 1]
    qax, qaz = ax[k - 1], az[k - 1]

    # External forces on the links, integrated along each link: at the quadrature points u_q
    # (fractions of the link from its lower hinge, weights w_q) with the local air, wind,
    # diameter and velocity (linear along the link). fx, fz: each segment's total force;
    # gx, gz: its first moment sum_q u_q F_q, which enters the segment's own generalised force
    # (a point at fraction u moves with the lower hinge plus u times the link's motion). The
    # paper's centre rule is the single point u = 1/2.
    fx = wk[25, :k]
    fx[:] = 0.0
    fz = wk[26, :k]
    fz[:] = 0.0
    gx = wk[30, :k]
    gx[:] = 0.0
    gz = wk[31, :k]
    gz[:] = 0.0
    arm = wk[32, :k]  # where the weight acts, as a fraction of the segment
    arm[:] = 0.5
    drag_rate = 0.0
    wdz = prm[P_WDZ]
    cdn = prm[P_CDN]
    cft = prm[P_CFT]
    wcm = prm[P_WCM] > 0.5
    q_a, f_a, q_b, f_b = load_rules(prm, link)
    for j in range(n):
        c = cs[j]
        s = sn[j]
        dpx = lam[j] * c
        dpz = lam[j] * s
        dvx = -lam[j] * psid[j] * s + lamd[j] * c
        dvz = lam[j] * psid[j] * c + lamd[j] * s
        hz = cz[j] - 0.5 * dpz  # the lower hinge and its velocity
        hvx = cvx[j] - 0.5 * dvx
        hvz = cvz[j] - 0.5 * dvz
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
            _t, _p, rho = _atmos(zq)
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
            fx[j] += fqx
            fz[j] += fqz
            gx[j] += uq * fqx
            gz[j] += uq * fqz
            m_above += wq * (c_q - ctop[j])
            rate_j = rho * cdn * d_q * (un + abs(ut)) / (rho_c * a_q)
            if rate_j > drag_rate:
                drag_rate = rate_j
        if wcm:  # the centre of mass: u_cm = int_0^1 (mass of the link above u) du / m
            arm[j] = m_above / m[j]
    for j in range(k):
        fz[j] -= m[j] * g
        gz[j] -= arm[j] * m[j] * g

    # Balloon.
    tq, pq, rhoq = _atmos(qz)
    cap = pq * prm[P_VD] / (R_HELIUM * tq)
    he = helium if helium < cap else cap
    vol = he * R_HELIUM * tq / pq
    radius = (3.0 * vol / (4.0 * math.pi)) ** (1.0 / 3.0)
    wq = _wind(wrow, wdz, qz) * gustf
    rqx = wq - qvx
    rqz = -qvz
    spd = math.sqrt(rqx * rqx + rqz * rqz)
    if prm[P_SMOOTH] > 0.5:
        mu = 1.458e-6 * tq**1.5 / (tq + 110.4)
        re = rhoq * spd * 2.0 * radius / mu
        lre = math.log(re if re > 1.0 else 1.0)
        cd = np.interp(lre, _SRE, _SCD)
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
    rhs = wk[15, :k]
    sfx = eqx
    sfz = eqz
    inertia = wk[16, :k]
    for j in range(k - 1, -1, -1):
        ix = m[j] * cax[j] + md[j] * cvx[j]  # inertial terms, at the segment's centre
        iz = m[j] * caz[j] + md[j] * cvz[j]
        efx = fx[j] - ix
        efz = fz[j] - iz
        rx = gx[j] - 0.5 * ix + sfx
        rz = gz[j] - 0.5 * iz + sfz
        rhs[j] = lam[j] * (-sn[j] * rx + cs[j] * rz)
        sfx += efx
        sfz += efz
        inertia[j] = m[j] * lam[j] * lam[j] / 12.0
        idot = (md[j] * lam[j] * lam[j] + 2.0 * m[j] * lam[j] * lamd[j]) / 12.0
        rhs[j] -= idot * psid[j]
    if pitch:
        inertia[n] += (2.0 / 3.0) * ms * radius * radius

    # Mass matrix and its Cholesky solve (M is symmetric positive definite).
    above = wk[17, :k]
    acc_m = mq
    for j in range(k - 1, -1, -1):
        above[j] = acc_m
        acc_m += m[j]
    mm = wk[WK_ROWS : WK_ROWS + k, :k]
    for a in range(k):
        for b in range(k):
            kk = a if a > b else b
            w = above[kk] + (0.25 if a == b else 0.5) * m[kk]
            mm[a, b] = lam[a] * lam[b] * (cs[a] * cs[b] + sn[a] * sn[b]) * w
        mm[a, a] += inertia[a]
    for a in range(k):
        sdiag = mm[a, a]
        for c in range(a):
            sdiag -= mm[a, c] * mm[a, c]
        mm[a, a] = math.sqrt(sdiag)
        for b in range(a + 1, k):
            v = mm[b, a]
            for c in range(a):
                v -= mm[b, c] * mm[a, c]
            mm[b, a] = v / mm[a, a]
    y = wk[18, :k]
    for a in range(k):
        v = rhs[a]
        for c in range(a):
            v -= mm[a, c] * y[c]
        y[a] = v / mm[a, a]
    for a in range(k - 1, -1, -1):
        v = y[a]
        for c in range(a + 1, k):
            v -= mm[c, a] * out[c]
        out[a] = v / mm[a, a]

    if full:
        # Point accelerations with psi_ddot, then the hinge forces (sums over what is above).
        ex2 = ez2 = 0.0
        gcx = wk[19, :k]
        gcz = wk[20, :k]
        for j in range(k):
            dx2 = -lam[j] * out[j] * sn[j]
            dz2 = lam[j] * out[j] * cs[j]
            acx = cax[j] + ex2 + 0.5 * dx2
            acz = caz[j] + ez2 + 0.5 * dz2
            ex2 += dx2
            ez2 += dz2
            gcx[j] = m[j] * acx + md[j] * cvx[j] - fx[j]
            gcz[j] = m[j] * acz + md[j] * cvz[j] - fz[j]
        gqx = mq * (qax + ex2) - fqx
        gqz = mq * (qaz + ez2) - fqz
        topx, topz = gqx, gqz
        if pitch:
            topx += gcx[n]
            topz += gcz[n]
        base = k
        out[base + 2 * n] = topx
        out[base + 2 * n + 1] = topz
        sx, sz = gqx, gqz
        for j in range(k - 1, -1, -1):
            sx += gcx[j]
            sz += gcz[j]
            if j < n:
                out[base + 2 * j] = sx
                out[base + 2 * j + 1] = sz
        ke = mq * (qvx * qvx + qvz * qvz)
        pe = (ms + he) * qz
        for j in range(k):
            ke += m[j] * (cvx[j] * cvx[j] + cvz[j] * cvz[j]) + inertia[j] * psid[j] * psid[j]
            pe += m[j] * (cz[j] + (arm[j] - 0.5) * lam[j] * sn[j])  # where the weight acts
        out[base + 2 * (n + 1)] = 0.5 * ke
        out[base + 2 * (n + 1) + 1] = g * pe
        for i in range(n + 1):
            out[base + 2 * (n + 1) + 2 + i] = area_h[i]
        off = base + 2 * (n + 1) + 2 + (n + 1)
        out[off] = 0.0
        out[off + 1] = 0.0
        for i in range(n):
            out[off + 2 * (i + 1)] = px[i]
            out[off + 2 * (i + 1) + 1] = pz[i]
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
            out[off + 11 + i] = m[i]
    return he, drag_rate, qx, qz


@njit(cache=True, inline="always")
def _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, accel, full, out, wk):
    """evaluate_one on a packed state y = (psi, psi_dot, L, L_dot, helium)."""
    return evaluate_one(
        prm,
        nodes,
        area,
        cum,
        wrow,
        gustf,
        y[:k],
        y[k : 2 * k],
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
def _evaluate_full_all(prm, nodes, area, cum, wtables, widx, gustf, y, accel, outs, rates):
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    wk = workspace(k)
    for b in range(y.shape[0]):
        _he, rates[b], _qx, _qz = _evaluate_y(
            prm, nodes, area, cum, wtables[widx[b]], gustf[b], y[b], k, accel[b], True, outs[b], wk
        )


def evaluate_full(prm, nodes, area, cum, wtables, widx, gustf, y, accel):
    """Full evaluation (psi_ddot, hinge forces, energies, geometry) of every system: (B, size),
    and the drag damping rates (B,)."""
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    outs = np.empty((y.shape[0], full_size(n, k)))
    rates = np.empty(y.shape[0])
    _evaluate_full_all(prm, nodes, area, cum, wtables, widx, gustf, y, accel, outs, rates)
    return outs, rates


@njit(cache=True)
def _deriv(prm, nodes, area, cum, wrow, gustf, y, k, acc, va, out, dy, wk):
    _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, acc, False, out, wk)
    for j in range(k):
        dy[j] = y[k + j]
        dy[k + j] = out[j]
    dy[2 * k] = y[2 * k + 1]
    dy[2 * k + 1] = acc
    dy[2 * k + 2] = -va


@njit(cache=True)
def step_one(
    prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, out, start_drag=-1.0
):
    """Advance one system by dt in place (y = psi, psi_dot, L, L_dot, helium).

    ``res`` receives: [n_sub, peak ratio, last winch acceleration, helium vented, failed,
    duct excess, drag rate of the final state]. ``forced_h`` > 0 forces the sub-step. ``out``
    (full_size) is scratch space and, unless the step failed, ends holding the full evaluation
    of the final state (with the last winch acceleration; the duct venting leaves it
    unchanged). With ``start_drag`` >= 0, ``out`` already holds the full evaluation of ``y``
    with zero winch acceleration and this gust factor, whose drag rate is ``start_drag`` (the
    previous step's final evaluation, when that step ended steady): it is not repeated.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    wk = workspace(k)
    nv = y.size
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
    acc = 0.0
    vented = 0.0
    failed = 0.0
    k1 = np.empty(nv)
    k2 = np.empty(nv)
    k3 = np.empty(nv)
    k4 = np.empty(nv)
    yt = np.empty(nv)
    sigma = prm[P_SIGMA]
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
        for i in range(n + 1):
            tx = out[k + 2 * i]
            tz = out[k + 2 * i + 1]
            r = math.sqrt(tx * tx + tz * tz) / (sigma * out[k + 2 * (n + 1) + 2 + i])
            if r > peak:
                peak = r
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


PARALLEL_MIN_BATCH = 32
"""Smallest batch stepped with threads: below it, thread start-up costs more than it saves."""


# ---------------------------------------------------------------- packed hot loop
# The environments keep each system's state packed: y = (psi, psi_dot, L, L_dot, helium) and
# the auxiliary row below, and read a flat diagnostic row after each step (advance_batch).
A_TIME, A_VALVE, A_DUCTS, A_DIVERGED = 0, 1, 2, 3
N_AUX = 4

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
    D_NSUB,
    D_ACCEL,
    D_VENT_RATE,
) = range(15)
D_HINGE = 15
"""Diagnostic row: the scalars above, then the N+1 tensions and the N+1 strengths (N)."""


def diag_size(n: int) -> int:
    """Length of a diagnostic row for N links."""
    return D_HINGE + 2 * (n + 1)


@njit(cache=True)
def diagnose_one(prm, out, psi, peak_in, drow):
    """Fill a diagnostic row from a full evaluation ``out`` of the state with angles ``psi``.

    The same quantities as :meth:`Simulator.diagnostics` (net lift, tension ratios, the slack
    and broken flags), computed in the same order.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    sigma = prm[P_SIGMA]
    i_area = k + 2 * (n + 1) + 2
    off = i_area + (n + 1) + 2 * (n + 1)
    ratio_max = 0.0
    slack = False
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
        j = i if i < n else n - 1
        if tx * math.cos(psi[j]) + tz * math.sin(psi[j]) > 0.0:
            slack = True
    peak = max(peak_in, ratio_max)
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
    drow[D_SLACK] = 1.0 if slack else 0.0
    drow[D_BROKEN] = 1.0 if (peak >= 1.0 and not slack) else 0.0


C_VALID, C_GUSTF, C_DRAG, C_OUT = 0, 1, 2, 3
"""Carry row of advance_one: whether the evaluation kept at C_OUT (full_size) is that of the
system's present state with zero winch acceleration under gust factor C_GUSTF (drag rate
C_DRAG), so that the next step need not repeat it."""


def carry_size(n: int, k: int) -> int:
    """Length of advance_one's carry row."""
    return C_OUT + full_size(n, k)


@njit(cache=True)
def advance_one(
    prm, nodes, area, cum, wrow, gustf, y, aux, cmd, vent, dt, drow, carry, forced_h=0.0
):
    """Simulator.step for one packed system, in place, then its diagnostic row.

    A diverged system stays frozen; a system whose integration fails keeps the state it had
    at the start of the step and is flagged diverged (as Simulator.step does). ``carry``
    (carry_size; zeros at first and after any change of y from outside) passes the final
    evaluation on to the next step: the results are the same bit for bit, one evaluation
    fewer after a step that ends with the winch steady. ``forced_h`` > 0 forces the sub-step
    (tests).
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    cmd = min(max(cmd, -prm[P_RIN]), prm[P_ROUT])
    vent = min(max(vent, 0.0), prm[P_VMAX])
    res = np.zeros(7)
    alive = aux[A_DIVERGED] < 0.5
    ybk = y.copy()
    out = carry[C_OUT:]
    start_drag = -1.0
    if carry[C_VALID] > 0.5 and carry[C_GUSTF] == gustf:
        start_drag = carry[C_DRAG]
    carry[C_VALID] = 0.0
    if alive:
        step_one(
            prm, nodes, area, cum, wrow, gustf, y, cmd, vent, dt, forced_h, res, out, start_drag
        )
    failed = res[4] > 0.5
    accel = 0.0
    vent_rate = 0.0
    if failed:
        for i in range(y.size):
            y[i] = ybk[i]
        aux[A_DIVERGED] = 1.0
    elif alive:
        aux[A_TIME] += dt
        aux[A_VALVE] += res[3]
        aux[A_DUCTS] += res[5]
        accel = res[2]
        vent_rate = res[3] / dt
        if accel == 0.0:
            carry[C_VALID] = 1.0
            carry[C_GUSTF] = gustf
            carry[C_DRAG] = res[6]
    if failed or not alive:  # otherwise step_one left the final state's evaluation in out
        _evaluate_y(prm, nodes, area, cum, wrow, gustf, y, k, accel, True, out, workspace(k))
    diagnose_one(prm, out, y[:k], res[1], drow)
    drow[D_NSUB] = res[0] if alive else 0.0
    drow[D_ACCEL] = accel
    drow[D_VENT_RATE] = vent_rate


@njit(cache=True)
def _advance_serial(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h
):
    for b in range(ys.shape[0]):
        advance_one(
            prm,
            nodes,
            area,
            cum,
            wtables[widx[b]],
            gustf[b],
            ys[b],
            aux[b],
            cmd[b],
            vent[b],
            dt,
            diag[b],
            carry[b],
            forced_h,
        )


# A separate function (not a second njit of the same one): numba's on-disk cache is keyed by
# the function, so two dispatchers of one function would share one (serial) compilation.
@njit(cache=True, parallel=True)
def _advance_parallel(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h
):
    for b in prange(ys.shape[0]):
        advance_one(
            prm,
            nodes,
            area,
            cum,
            wtables[widx[b]],
            gustf[b],
            ys[b],
            aux[b],
            cmd[b],
            vent[b],
            dt,
            diag[b],
            carry[b],
            forced_h,
        )


def advance_batch(
    prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h=0.0
):
    """advance_one over the batch (threads for large batches; results independent of B)."""
    run = _advance_parallel if ys.shape[0] >= PARALLEL_MIN_BATCH else _advance_serial
    run(prm, nodes, area, cum, wtables, widx, gustf, ys, aux, cmd, vent, dt, diag, carry, forced_h)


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
        diagnose_one(prm, out, ys[b, :k], peak[b], diag[b])
        diag[b, D_NSUB] = 0.0
        diag[b, D_ACCEL] = accel[b]
        diag[b, D_VENT_RATE] = 0.0


def pack_params(p, cfg) -> np.ndarray:
    """The kernel's parameter vector from ChainParams ``p`` and a SystemConfig ``cfg``."""
    qtab = max(p.load_points, p.load_max_points)
    out = np.zeros(gauss_offset(qtab + 1))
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
