"""Lookups the compiled equations make at every quadrature point, scalars: the US76
atmosphere (temperature, pressure, density at an altitude), the tapered cable's area and
cumulative mass at an arc length, and the tabulated density and wind on the simulator's grid.
"""

from __future__ import annotations

import math

import numpy as np

from tether_gym._numba import njit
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
from tether_gym.physics.balloon import _LOG_SPHERE_RE, _SPHERE_CD
from tether_gym.physics.params import P_RHON, P_RHOOFF

_BASE_H = np.array(_LAYER_BASE_H)
_LAPSE = np.array(_LAYER_LAPSE)
_BASE_T = np.array(_LAYER_BASE_T)
_BASE_P = np.array(_LAYER_BASE_P)
_EXPONENT = np.array(_LAYER_EXPONENT)
_R0 = R0_EARTH
_R_AIR = R_AIR
_SRE = np.ascontiguousarray(_LOG_SPHERE_RE)
_SCD = np.ascontiguousarray(_SPHERE_CD)


@njit(cache=True, inline="always")
def atmos(z):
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
def cable_at(nodes, area, cum, rho_c, s):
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
def interp_clamped(x, xp, fp):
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


@njit(cache=True, inline="always")
def on_grid(table, off, g, dz, z):
    """table[off : off + g], sampled every dz metres from z = 0, linearly interpolated at z
    and clamped to the grid: the one lookup of the air density and the wind."""
    fz = z / dz
    if fz < 0.0:
        fz = 0.0
    top = g - 1.000001
    if fz > top:
        fz = top
    i = int(fz)
    f = fz - i
    return table[off + i] + f * (table[off + i + 1] - table[off + i])


@njit(cache=True, borrows=True)
def density(prm, dz, z):
    """chain.density_at: the tabulated US76 density at z, kg/m^3."""
    return on_grid(prm, int(prm[P_RHOOFF]), int(prm[P_RHON]), dz, z)


@njit(cache=True, borrows=True)
def wind(row, dz, z):
    """The mean wind speed of a registered profile's row at z, m/s."""
    return on_grid(row, 0, row.size, dz, z)
