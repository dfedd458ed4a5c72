"""U.S. Standard Atmosphere 1976 (US76) below 86 km geometric altitude, vectorised with NumPy.

Model
    The seven lower layers of US76, defined on geopotential altitude ``H`` with a piecewise-linear
    molecular-scale temperature (bases 0, 11, 20, 32, 47, 51, 71 km; lapse rates -6.5, 0, +1.0,
    +2.8, 0, -2.8, -2.0 K/km; top 84.852 km geopotential = 86 km geometric). Pressure follows the
    barometric equation in each layer (power law where the lapse rate is non-zero, exponential
    where the layer is isothermal); the layer-base pressures are computed from these formulas at
    import, starting from p0 = 101325 Pa, not copied from a table. Density is the ideal-gas value
    and dynamic viscosity is Sutherland's law.

Source
    NOAA/NASA/USAF, *U.S. Standard Atmosphere, 1976*, NOAA-S/T 76-1562 (1976), Part 1
    (defining equations and constants for 0-86 km).

Validity range
    Geometric altitude -5 km to 86 km (``Z_MIN_M`` to ``Z_MAX_M``). US76 itself tabulates from
    -5 km; the lowest layer is simply continued downwards.

Assumptions
    Dry air of constant molar mass M0 = 0.0289644 kg/mol, hydrostatic equilibrium, perfect gas,
    inverse-square gravity g(z) = g0 (r0 / (r0 + z))^2 folded into the geopotential
    H = r0 z / (r0 + z) with r0 = 6356766 m. Standard day only: no humidity, season or latitude.
    The temperature returned is US76's molecular-scale temperature T_M, which is what fixes p and
    rho in the standard; it equals the kinetic temperature below 80 km. Between 80 and 86 km US76
    lets the molar mass fall slightly (M/M0 = 0.999579 at 86 km), so its tabulated kinetic
    temperature is lower than T_M by up to 0.042 % (186.87 K vs 186.95 K at 86 km); pressure and
    density are unaffected, and that difference is ignored here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from tether_gym._numba import njit

__all__ = [
    "G0",
    "GAMMA_AIR",
    "M0",
    "P0",
    "R0_EARTH",
    "R_AIR",
    "R_STAR",
    "T0",
    "Z_MAX_M",
    "Z_MIN_M",
    "AtmosphereState",
    "atmosphere",
    "speed_of_sound",
    "temperature_pressure_density",
]

# --- US76 constants (Table 1 of the standard) -------------------------------------------------
G0: float = 9.80665
"""Standard gravity at sea level, m/s^2 (also the geopotential metre's reference value)."""
R_STAR: float = 8.31432
"""Universal gas constant as fixed by US76, J/(mol K) (not CODATA's, so the tables are matched)."""
M0: float = 0.0289644
"""Sea-level mean molar mass of air, kg/mol (constant below 86 km)."""
R_AIR: float = R_STAR / M0
"""Specific gas constant of air, J/(kg K) = R*/M0 (about 287.053)."""
T0: float = 288.15
"""Sea-level temperature, K."""
P0: float = 101325.0
"""Sea-level pressure, Pa."""
R0_EARTH: float = 6356766.0
"""Effective Earth radius used by US76 for the geopotential conversion, m."""
GAMMA_AIR: float = 1.4
"""Ratio of specific heats of air used by US76 for the speed of sound (dimensionless)."""

Z_MIN_M: float = -5000.0
"""Lowest geometric altitude accepted by :func:`atmosphere`, m."""
Z_MAX_M: float = 86000.0
"""Highest geometric altitude accepted by :func:`atmosphere`, m (top of the US76 lower layers)."""

# Sutherland's law constants (US76): mu = BETA T^1.5 / (T + S).
_SUTHERLAND_BETA: float = 1.458e-6  # kg/(m s K^0.5)
_SUTHERLAND_S: float = 110.4  # K


@njit(cache=True)
def sutherland_viscosity(temperature):
    """Dynamic viscosity of air, kg/(m s), at ``temperature`` (K, a float or an array), by
    Sutherland's law with the US76 constants. The one definition: the compiled kernels, the
    balloon's static force and :func:`atmosphere` all call it."""
    return _SUTHERLAND_BETA * temperature**1.5 / (temperature + _SUTHERLAND_S)


# g0 M0 / R*, K/m: the hydrostatic constant that appears in every barometric exponent.
_GMR: float = G0 * M0 / R_STAR

# --- Layer tables (module-level constant arrays, built once at import) -------------------------
_LAYER_BASE_H: np.ndarray = np.array(
    [0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0], dtype=np.float64
)
"""Geopotential altitude of each layer base, m'."""
_LAYER_LAPSE: np.ndarray = np.array(
    [-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3], dtype=np.float64
)
"""Temperature gradient dT/dH in each layer, K/m'."""
_LAYER_ISOTHERMAL: np.ndarray = _LAYER_LAPSE == 0.0
"""True for the isothermal layers (exponential pressure law)."""
# Barometric exponent g0 M0 / (R* L) per layer; 0 as a harmless placeholder in isothermal layers
# (there T == T_base, so (T_base / T) ** 0 == 1 and the power-law branch is discarded anyway).
_LAYER_EXPONENT: np.ndarray = np.where(
    _LAYER_ISOTHERMAL, 0.0, _GMR / np.where(_LAYER_ISOTHERMAL, 1.0, _LAYER_LAPSE)
)
"""Power-law exponent g0 M0 / (R* L) per layer (0 in isothermal layers), dimensionless."""


def _build_base_states() -> tuple[np.ndarray, np.ndarray]:
    """Integrate T and p layer by layer from (T0, P0) to get each layer's base values (K, Pa)."""
    n = _LAYER_BASE_H.size
    t_base = np.empty(n, dtype=np.float64)
    p_base = np.empty(n, dtype=np.float64)
    t_base[0], p_base[0] = T0, P0
    for i in range(n - 1):  # 7 layers, import time only
        dh = _LAYER_BASE_H[i + 1] - _LAYER_BASE_H[i]
        t_top = t_base[i] + _LAYER_LAPSE[i] * dh
        if _LAYER_ISOTHERMAL[i]:
            p_top = p_base[i] * np.exp(-_GMR * dh / t_base[i])
        else:
            p_top = p_base[i] * (t_base[i] / t_top) ** _LAYER_EXPONENT[i]
        t_base[i + 1], p_base[i + 1] = t_top, p_top
    return t_base, p_base


_LAYER_BASE_T, _LAYER_BASE_P = _build_base_states()
_LAYER_BASE_T.setflags(write=False)
_LAYER_BASE_P.setflags(write=False)
for _arr in (_LAYER_BASE_H, _LAYER_LAPSE, _LAYER_ISOTHERMAL, _LAYER_EXPONENT):
    _arr.setflags(write=False)
del _arr


@dataclass(frozen=True)
class AtmosphereState:
    """Standard-day air properties at the requested altitudes (all arrays of the input's shape).

    Attributes:
        temperature: air temperature, K (US76 molecular-scale; kinetic below 80 km).
        pressure: static pressure, Pa.
        density: air density, kg/m^3 (drives buoyancy and aerodynamic drag).
        viscosity: dynamic viscosity, Pa s (for Reynolds numbers of tether and balloon).
    """

    temperature: np.ndarray
    pressure: np.ndarray
    density: np.ndarray
    viscosity: np.ndarray


def temperature_pressure_density(z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fast, unvalidated US76 kernel: geometric altitude z [m] -> (T [K], p [Pa], rho [kg/m^3]).

    Used by the simulator's inner loop, several times per integration step, so it does no input
    checking. Any shape of float64 array is accepted and each output has that shape. Outside
    [Z_MIN_M, Z_MAX_M] the end layers are extrapolated (lowest layer's -6.5 K/km downwards, top
    layer's -2.0 K/km upwards), so an integrator stage that briefly steps out of range gets finite,
    positive, continuous values instead of NaN. The extrapolation stays finite and positive up to
    about 183 km geometric, where the continued top-layer temperature would reach 0 K; beyond that
    it returns NaN. Written with plain element-wise arithmetic on module-level tables so that it
    ports directly to numba.
    """
    z = np.asarray(z, dtype=np.float64)
    h = R0_EARTH * z / (R0_EARTH + z)  # geopotential altitude, m'
    # Layer index: last base <= h; below 0 -> layer 0, above 71 km' -> layer 6 (extrapolation).
    idx = np.clip(np.searchsorted(_LAYER_BASE_H, h, side="right") - 1, 0, _LAYER_BASE_H.size - 1)
    dh = h - _LAYER_BASE_H[idx]
    t_b = _LAYER_BASE_T[idx]
    p_b = _LAYER_BASE_P[idx]
    t = t_b + _LAYER_LAPSE[idx] * dh
    p = np.where(
        _LAYER_ISOTHERMAL[idx],
        p_b * np.exp(-_GMR * dh / t_b),
        p_b * (t_b / t) ** _LAYER_EXPONENT[idx],
    )
    rho = p / (R_AIR * t)
    return np.asarray(t), np.asarray(p), np.asarray(rho)


def atmosphere(z: ArrayLike) -> AtmosphereState:
    """US76 temperature, pressure, density and viscosity at geometric altitude ``z`` [m].

    Args:
        z: geometric altitude above mean sea level, metres; scalar or array-like.

    Returns:
        An :class:`AtmosphereState` whose fields have z's shape (0-d arrays for a scalar z).

    Raises:
        ValueError: if any value of z is not finite or lies outside [Z_MIN_M, Z_MAX_M] m; the
            message names ``z`` and the accepted range.
        TypeError: if z cannot be converted to real floating-point numbers.

    This is the checked entry point for set-up code and analysis; the integrator calls
    :func:`temperature_pressure_density` directly (same physics, no checks).
    """
    try:
        z_arr = np.asarray(z, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"z must be real numbers (geometric altitude in m); got {z!r}") from exc
    bad = ~(np.isfinite(z_arr) & (z_arr >= Z_MIN_M) & (z_arr <= Z_MAX_M))
    if np.any(bad):
        first = z_arr[bad].flat[0]
        raise ValueError(
            f"z (geometric altitude) must be finite and within [{Z_MIN_M}, {Z_MAX_M}] m; "
            f"got {int(np.count_nonzero(bad))} value(s) outside it, first: {float(first)!r}"
        )
    t, p, rho = temperature_pressure_density(z_arr)
    mu = np.asarray(sutherland_viscosity(np.asarray(t, dtype=float)))
    return AtmosphereState(temperature=t, pressure=p, density=rho, viscosity=mu)


def speed_of_sound(temperature: ArrayLike) -> np.ndarray:
    """Speed of sound sqrt(gamma R_AIR T) [m/s] for temperature [K] (US76, gamma = 1.4).

    Unvalidated: negative temperatures give NaN. Useful for Mach numbers of the balloon in wind.
    """
    return np.asarray(np.sqrt(GAMMA_AIR * R_AIR * np.asarray(temperature, dtype=np.float64)))
