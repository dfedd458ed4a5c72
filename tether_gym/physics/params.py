"""The kernels' parameter vector: one float array per system, built by :func:`pack_params`
from ChainParams and a SystemConfig (P_* name its entries)."""

from __future__ import annotations

import numpy as np

from tether_gym._numba import njit
from tether_gym.physics import chain
from tether_gym.physics.integrate import INTEGRATORS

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


@njit(cache=True, inline="always")
def gauss_offset(q):
    """Where the q-point Gauss-Legendre table starts in the parameter vector."""
    return N_PARAMS + q * (q - 1)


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
