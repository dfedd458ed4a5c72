"""Horizontal wind: mean speed-vs-altitude profiles and an Ornstein-Uhlenbeck gust model.

Conventions: SI units throughout. Altitude is geometric altitude in metres, speed is in
m/s. The speed is the magnitude of the horizontal wind, taken as blowing along +x
(downwind); no direction information is modelled.

Profiles
--------
A :class:`WindProfile` is a table of (altitude, speed) points, interpolated linearly in
altitude and held constant beyond its end points. Tabulated profiles come from two
percentile tables shipped as package data in ``tether_gym/data/wind/`` (see the README
there for provenance): ERA5 mid-summer percentiles (``era5_summer_percentiles.csv``)
and monthly zonal percentiles from gplibrary (``gplibrary_percentiles.csv``).

The "Summer I" family
---------------------
Doyle & Vorachek (1968) used "Summer I" 75-, 90- and 95-percentile wind profiles whose
figure is lost. tether_gym substitutes :meth:`WindProfile.summer_i`:

- It is the ERA5 mid-summer (15 Jul + 15 Aug, 1979-2019) CONUS latitude row at 40.0 N
  (``site == "conus_lat_40.0"`` in ``era5_summer_percentiles.csv``), a mid-latitude site
  consistent with the paper's finding that the 90-percentile wind defeats the balloon
  (the summer jet at 12 km is about twice as strong at 40 N as at 32 N).
- At the tabulated percentiles (p50, p75, p90, p95, p99) it reproduces the table
  exactly. Between them, at each altitude, the speed is interpolated linearly in the
  standard-normal quantile x = Phi^-1(p / 100) between the bracketing tabulated
  percentiles; because the tabulated columns are non-decreasing, the family is
  monotone in p. Accepted range: [50, 99].
- The profile is used as tabulated (37 ERA5 pressure levels, about 124 m to 48.9 km);
  no surface point is added: below the lowest level (~124 m) the speed is held
  constant down to the ground, and above the highest level it is held constant too.

Caveats (from the data README):

- Percentiles are marginal, per level: a p95 profile is not a profile that occurs with
  95 % probability at every altitude at once.
- CONUS rows at >= 700 hPa (below about 3 km) are partly below terrain in the pooled
  box (122 W-71 W), so their values are partly extrapolated.
- Two days a year over 41 years give only about 82 independent synoptic samples; p99 is
  particularly uncertain. Speeds are 0.25-degree grid-box values without gusts.

Named profiles
--------------
:meth:`WindProfile.named` accepts ``"spaceport_america"``, ``"conus_lat_<lat>"`` (any
CONUS latitude row, 26.0-49.0 N in 0.25-degree steps; ERA5, Jul/Aug only, percentiles
[50, 99]) and ``"zonal_lat_<n>"`` (integer n in 20..50; gplibrary, any month, percentiles
[70, 99]). For Spaceport America the rows flagged ``below_terrain == 2`` (1000-875 hPa,
a constant below-ground fill, not winds) are dropped, so that profile starts at about
1.5 km and is held constant below it. CONUS rows keep all levels (flag 1 rows included).

Gusts
-----
:class:`GustModel` multiplies the mean wind by ``1 + intensity * xi`` where ``xi`` is a
unit-variance Ornstein-Uhlenbeck process advanced with its exact discrete update.
"""

from __future__ import annotations

import csv
import functools
import io
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from importlib import resources
from os import PathLike
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tether_gym.physics.validate import check_range

__all__ = [
    "GustModel",
    "WindProfile",
    "available_sites",
    "percentile_profile",
    "percentile_range",
]

FT_TO_M = 0.3048
"""Exact international foot, m."""

_ERA5_FILE = "era5_summer_percentiles.csv"
_GPLIB_FILE = "gplibrary_percentiles.csv"
_ERA5_PERCENTILES = (50.0, 75.0, 90.0, 95.0, 99.0)
_GPLIB_PERCENTILES = (70.0, 75.0, 80.0, 85.0, 90.0, 95.0, 99.0)
_ERA5_MONTHS = ("jul", "aug")
_MONTHS = ("jan", "feb", "mar", "apr", "may", "jun", "jul", "aug", "sep", "oct", "nov", "dec")
_ZONAL_LATS = tuple(range(20, 51))
_SUMMER_I_SITE = "conus_lat_40.0"
_STD_NORMAL = NormalDist()


# --------------------------------------------------------------------------------------
# Package data
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Table:
    """One site's percentile table: altitudes (n,), speeds (n, k) for percentiles (k,)."""

    altitudes_m: np.ndarray
    percentiles: tuple[float, ...]
    speeds_mps: np.ndarray
    latitude_deg: float


def _read_package_csv(filename: str) -> list[dict[str, str]]:
    text = (resources.files("tether_gym") / "data" / "wind" / filename).read_text("utf-8")
    return list(csv.DictReader(io.StringIO(text)))


def _freeze(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _build_tables(
    groups: dict[Any, list[dict[str, str]]], pcols: Sequence[str], ps: tuple[float, ...]
) -> dict[Any, _Table]:
    out: dict[Any, _Table] = {}
    for key, rows in groups.items():
        rows = sorted(rows, key=lambda r: float(r["altitude_m"]))
        alt = np.array([float(r["altitude_m"]) for r in rows])
        spd = np.array([[float(r[c]) for c in pcols] for r in rows])
        out[key] = _Table(_freeze(alt), ps, _freeze(spd), float(rows[0]["latitude_deg"]))
    return out


@functools.lru_cache(maxsize=1)
def _era5_tables() -> dict[str, _Table]:
    """ERA5 tables keyed by site; Spaceport America without below_terrain == 2 rows."""
    groups: dict[Any, list[dict[str, str]]] = {}
    for row in _read_package_csv(_ERA5_FILE):
        if row["site"] == "spaceport_america" and int(row["below_terrain"]) == 2:
            continue  # constant below-ground fill, not a wind
        groups.setdefault(row["site"], []).append(row)
    cols = [f"p{p:g}" for p in _ERA5_PERCENTILES]
    return _build_tables(groups, cols, _ERA5_PERCENTILES)


@functools.lru_cache(maxsize=1)
def _gplib_tables() -> dict[tuple[str, int], _Table]:
    """gplibrary tables keyed by (month, integer latitude)."""
    groups: dict[Any, list[dict[str, str]]] = {}
    for row in _read_package_csv(_GPLIB_FILE):
        groups.setdefault((row["month"], int(row["latitude_deg"])), []).append(row)
    cols = [f"p{p:g}" for p in _GPLIB_PERCENTILES]
    return _build_tables(groups, cols, _GPLIB_PERCENTILES)


def available_sites() -> list[str]:
    """Site names accepted by :meth:`WindProfile.named` (ERA5 sites, then zonal_lat_20..50)."""
    return [*_era5_tables().keys(), *(f"zonal_lat_{n}" for n in _ZONAL_LATS)]


# --------------------------------------------------------------------------------------
# Percentile interpolation
# --------------------------------------------------------------------------------------
def percentile_profile(
    percentile: float,
    table_altitudes_m: ArrayLike,
    table_percentiles: ArrayLike,
    table_speeds: ArrayLike,
) -> np.ndarray:
    """Speed (m/s) at each tabulated altitude for any percentile within the table's range.

    ``table_speeds`` has shape (len(table_altitudes_m), len(table_percentiles)); its
    columns are the tabulated percentile profiles (``table_percentiles`` strictly
    increasing, in percent). At each altitude the speed is interpolated linearly in the
    standard-normal quantile x = Phi^-1(p/100) between the bracketing columns: exact at a
    tabulated percentile, monotone in p when the columns are non-decreasing. Raises
    ValueError if ``percentile`` is NaN or outside [min, max] of ``table_percentiles``.
    """
    alt = np.asarray(table_altitudes_m, dtype=float)
    ps = np.asarray(table_percentiles, dtype=float)
    spd = np.asarray(table_speeds, dtype=float)
    if alt.ndim != 1 or ps.ndim != 1 or ps.size < 1:
        raise ValueError("table_altitudes_m and table_percentiles must be non-empty 1-D arrays")
    if spd.shape != (alt.size, ps.size):
        raise ValueError(
            f"table_speeds must have shape (n_altitudes, n_percentiles) = "
            f"({alt.size}, {ps.size}), got {spd.shape}"
        )
    if not (np.all(np.isfinite(ps)) and np.all(ps > 0.0) and np.all(ps < 100.0)):
        raise ValueError("table_percentiles must be finite and in (0, 100)")
    if np.any(np.diff(ps) <= 0.0):
        raise ValueError("table_percentiles must be strictly increasing")
    lo, hi = float(ps[0]), float(ps[-1])
    msg = f"wind percentile must be in [{lo:g}, {hi:g}], got {percentile!r}"
    try:
        p = float(percentile)
    except (TypeError, ValueError):
        raise ValueError(msg) from None
    if not lo <= p <= hi:  # also rejects NaN
        raise ValueError(msg)
    exact = np.flatnonzero(ps == p)
    if exact.size:
        return spd[:, exact[0]].copy()
    j = int(np.searchsorted(ps, p))  # ps[j-1] < p < ps[j]
    x = _STD_NORMAL.inv_cdf(p / 100.0)
    x0 = _STD_NORMAL.inv_cdf(ps[j - 1] / 100.0)
    x1 = _STD_NORMAL.inv_cdf(ps[j] / 100.0)
    w = (x - x0) / (x1 - x0)
    return (1.0 - w) * spd[:, j - 1] + w * spd[:, j]


# --------------------------------------------------------------------------------------
# Profiles
# --------------------------------------------------------------------------------------
def _as_float_tuple(values: object, field: str) -> tuple[float, ...]:
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{field} must be a 1-D sequence of numbers, got {values!r}") from None
    if arr.ndim != 1:
        raise ValueError(f"{field} must be 1-D, got shape {arr.shape}")
    return tuple(float(v) for v in arr)


def _site_table(site: str, month: str = "jul") -> tuple[str, str, _Table]:
    """("era5" or "zonal", the site's key, its percentile table) of a named site; ValueError
    for an unknown site or a month the site has no data for."""
    site_s = str(site).strip().lower()
    month_s = str(month).strip().lower()
    era5 = _era5_tables()
    key: str | None = None
    if site_s == "spaceport_america":
        key = site_s
    elif site_s.startswith("conus_lat_"):
        try:
            lat = float(site_s.removeprefix("conus_lat_"))
        except ValueError:
            lat = math.nan
        key = next(
            (k for k in era5 if k.startswith("conus_lat_") and era5[k].latitude_deg == lat),
            None,
        )
    if key is not None:
        if month_s not in _ERA5_MONTHS:
            raise ValueError(
                f"month for ERA5 site {site!r} must be 'jul' or 'aug' (the data are "
                f"15 Jul + 15 Aug only), got {month!r}"
            )
        return "era5", key, era5[key]
    m = re.fullmatch(r"zonal_lat_(\d+)", site_s)
    if m is not None and int(m.group(1)) in _ZONAL_LATS:
        if month_s not in _MONTHS:
            raise ValueError(f"month must be one of {', '.join(_MONTHS)}, got {month!r}")
        lat_i = int(m.group(1))
        return "zonal", f"zonal_lat_{lat_i}", _gplib_tables()[(month_s, lat_i)]
    lats = sorted(t.latitude_deg for k, t in era5.items() if k.startswith("conus_lat_"))
    raise ValueError(
        f"unknown wind site {site!r}; accepted: 'spaceport_america', "
        f"'conus_lat_<lat>' for lat in {lats[0]:.1f}..{lats[-1]:.1f} N in 0.25 steps "
        f"(e.g. 'conus_lat_32.0'), or 'zonal_lat_<n>' for integer n in "
        f"{_ZONAL_LATS[0]}..{_ZONAL_LATS[-1]}; see available_sites()"
    )


def percentile_range(site: str | None = None, month: str = "jul") -> tuple[float, float]:
    """The wind percentiles a named site tabulates, (lowest, highest) in percent (None: the
    Summer I family, [50, 99]; ERA5 sites [50, 99]; zonal_lat_* [70, 99])."""
    _kind, _key, table = _site_table(_SUMMER_I_SITE if site is None else site, month)
    return float(table.percentiles[0]), float(table.percentiles[-1])


@dataclass(frozen=True)
class WindProfile:
    """Mean horizontal wind speed (m/s, along +x) versus geometric altitude (m).

    Piecewise linear in altitude between the points, constant beyond the end points.
    ``altitudes_m`` must be strictly increasing and finite; ``speeds_mps`` finite and
    >= 0, of the same length (at least one point).
    """

    altitudes_m: tuple[float, ...]
    speeds_mps: tuple[float, ...]
    name: str = "custom"
    source: str = ""

    def __post_init__(self) -> None:
        alt = _as_float_tuple(self.altitudes_m, "altitudes_m")
        spd = _as_float_tuple(self.speeds_mps, "speeds_mps")
        if len(alt) != len(spd):
            raise ValueError(
                f"altitudes_m and speeds_mps must have equal lengths, got {len(alt)} and {len(spd)}"
            )
        if len(alt) < 1:
            raise ValueError("altitudes_m and speeds_mps must have at least 1 point, got 0")
        z = np.array(alt)
        v = np.array(spd)
        if not np.all(np.isfinite(z)):
            raise ValueError(f"altitudes_m must all be finite, got {alt}")
        if not np.all(np.isfinite(v)):
            raise ValueError(f"speeds_mps must all be finite, got {spd}")
        if np.any(np.diff(z) <= 0.0):
            i = int(np.flatnonzero(np.diff(z) <= 0.0)[0])
            raise ValueError(
                f"altitudes_m must be strictly increasing, got {alt[i]} then {alt[i + 1]} "
                f"at index {i + 1}"
            )
        if np.any(v < 0.0):
            raise ValueError(f"speeds_mps must be >= 0, got minimum {float(v.min())}")
        object.__setattr__(self, "altitudes_m", alt)
        object.__setattr__(self, "speeds_mps", spd)
        object.__setattr__(self, "_z", _freeze(z))
        object.__setattr__(self, "_v", _freeze(v))

    def speed(self, z: ArrayLike) -> np.ndarray:
        """Mean wind speed (m/s) at altitude(s) ``z`` (m); same shape as ``z`` (0-d for scalars)."""
        return np.asarray(np.interp(z, self._z, self._v))  # type: ignore[attr-defined]

    def scaled(self, factor: float) -> WindProfile:
        """Copy with every speed multiplied by ``factor`` (finite, >= 0)."""
        f = float(factor)
        if not (math.isfinite(f) and f >= 0.0):
            raise ValueError(f"factor must be finite and >= 0, got {factor!r}")
        return WindProfile(
            self.altitudes_m,
            tuple(s * f for s in self.speeds_mps),
            name=f"{self.name} x{f:g}",
            source=self.source,
        )

    # ---- constructors ----------------------------------------------------------------
    @classmethod
    def summer_i(cls, percentile: float = 75.0) -> WindProfile:
        """The "Summer I" profile: ERA5 15 Jul + 15 Aug 1979-2019, CONUS row 40.0 N.

        ``percentile`` in [50, 99]; tabulated at 50, 75, 90, 95, 99 and interpolated in
        the normal quantile between them (see the module docstring).
        """
        prof = cls.named(_SUMMER_I_SITE, percentile)
        return cls(
            prof.altitudes_m,
            prof.speeds_mps,
            name=f"Summer I p{float(percentile):g} (ERA5 CONUS 40.0N Jul/Aug)",
            source=prof.source,
        )

    @classmethod
    def named(cls, site: str, percentile: float = 75.0, month: str = "jul") -> WindProfile:
        """Tabulated percentile profile for a named site (see :func:`available_sites`).

        ERA5 sites (``spaceport_america``, ``conus_lat_<lat>``): Jul/Aug only (``month``
        must be "jul" or "aug" and is otherwise ignored), ``percentile`` in [50, 99].
        ``zonal_lat_<n>`` (integer n in 20..50): gplibrary month ``month`` (jan..dec),
        ``percentile`` in [70, 99].
        """
        kind, key, table = _site_table(site, month)
        speeds = percentile_profile(
            percentile, table.altitudes_m, table.percentiles, table.speeds_mps
        )
        if kind == "zonal":
            lat_i = int(key.removeprefix("zonal_lat_"))
            month_s = str(month).strip().lower()
            return cls(
                tuple(table.altitudes_m),
                tuple(speeds),
                name=f"zonal_lat_{lat_i} {month_s} p{float(percentile):g} (gplibrary)",
                source=(
                    f"gplibrary windspeeds (ERA-Interim 2005-2015, all longitudes, per "
                    f"gassolar), {month_s}, {lat_i}N; USSA76 altitudes of pressure levels; "
                    f"convexengineering/gplibrary@f152c51; {_GPLIB_FILE}"
                ),
            )
        if key == "spaceport_america":
            where = "Spaceport America box 32-34N 106-108W, below_terrain==2 rows dropped"
        else:
            where = f"CONUS 122W-71W pooled, latitude row {table.latitude_deg:g}N"
        return cls(
            tuple(table.altitudes_m),
            tuple(speeds),
            name=f"ERA5 {key} p{float(percentile):g} (Jul/Aug)",
            source=(
                f"ERA5 pressure levels, 15 Jul + 15 Aug 1979-2019, {where}; "
                f"peterdsharpe/Wind_Analysis@773ac3f; {_ERA5_FILE}"
            ),
        )

    @classmethod
    def from_table(
        cls,
        altitudes_m: ArrayLike,
        speeds_mps: ArrayLike,
        name: str = "custom",
        source: str = "user table",
    ) -> WindProfile:
        """Profile from altitudes (m, strictly increasing) and speeds (m/s, >= 0)."""
        return cls(
            _as_float_tuple(altitudes_m, "altitudes_m"),
            _as_float_tuple(speeds_mps, "speeds_mps"),
            name=name,
            source=source,
        )

    @classmethod
    def from_csv(
        cls,
        path: str | PathLike[str],
        altitude_column: str = "altitude_m",
        speed_column: str = "speed_mps",
    ) -> WindProfile:
        """Profile from a CSV file with a header row.

        Columns named ``altitude_ft`` / ``speed_fps`` (or any chosen column ending in
        ``_ft`` / ``_fps``) are converted from feet (0.3048 m/ft). With the default
        column names, ``altitude_ft`` / ``speed_fps`` are used when the metric column is
        absent. Rows must already be in strictly increasing altitude.
        """
        p = Path(path)
        with p.open(newline="", encoding="utf-8") as fh:
            reader = csv.DictReader(fh)
            header = [h.strip() for h in (reader.fieldnames or [])]
            rows = [
                {(k or "").strip(): v for k, v in r.items()}
                for r in reader
                if any((v or "").strip() for v in r.values() if isinstance(v, str))
            ]

        def pick(col: str, default: str, alt: str) -> str:
            if col in header:
                return col
            if col == default and alt in header:
                return alt
            wanted = f"{col!r}" + (f" or {alt!r}" if col == default else "")
            raise ValueError(f"{p}: missing column {wanted}; header has {header}")

        a_col = pick(altitude_column, "altitude_m", "altitude_ft")
        s_col = pick(speed_column, "speed_mps", "speed_fps")
        a_scale = FT_TO_M if a_col.endswith("_ft") else 1.0
        s_scale = FT_TO_M if s_col.endswith("_fps") else 1.0
        alt: list[float] = []
        spd: list[float] = []
        for i, r in enumerate(rows, start=2):
            try:
                alt.append(float(r[a_col]) * a_scale)
                spd.append(float(r[s_col]) * s_scale)
            except (TypeError, ValueError):
                raise ValueError(
                    f"{p}: non-numeric value in row {i}: {r.get(a_col)!r}, {r.get(s_col)!r}"
                ) from None
        return cls(tuple(alt), tuple(spd), name=p.stem, source=f"CSV file {p}")

    @classmethod
    def calm(cls) -> WindProfile:
        """Zero wind at every altitude."""
        return cls((0.0,), (0.0,), name="calm", source="zero wind")

    @classmethod
    def uniform(cls, speed_mps: float) -> WindProfile:
        """The same speed (m/s, >= 0) at every altitude."""
        s = float(speed_mps)
        if not (math.isfinite(s) and s >= 0.0):
            raise ValueError(f"speed_mps must be finite and >= 0, got {speed_mps!r}")
        return cls((0.0,), (s,), name=f"uniform {s:g} m/s", source="constant wind")


# --------------------------------------------------------------------------------------
# Gusts
# --------------------------------------------------------------------------------------
def ou_coefficients(dt: float, tau: float) -> tuple[float, float]:
    """(a, b) of the exact step of a unit-variance Ornstein-Uhlenbeck process over ``dt`` with
    time scale ``tau`` (same units): x' = a x + b N(0, 1), a = exp(-dt / tau),
    b = sqrt(1 - a^2) (by expm1, accurate for small dt). The gusts, the drift and the forecast
    error all step this way."""
    r = dt / tau
    return math.exp(-r), math.sqrt(-math.expm1(-2.0 * r))


@dataclass(frozen=True)
class GustModel:
    """Multiplicative gusts driven by a unit-variance Ornstein-Uhlenbeck process.

    ``intensity`` (dimensionless, in [0, 1]) is the gust standard deviation as a fraction
    of the local mean wind; ``time_scale_s`` (s, > 0) is the OU correlation time.
    """

    intensity: float = 0.1
    time_scale_s: float = 60.0

    def __post_init__(self) -> None:
        check_range("GustModel.intensity", self.intensity, 0.0, 1.0)
        check_range("GustModel.time_scale_s", self.time_scale_s, 0.0, 1e6, low_open=True, unit="s")

    def step(self, xi: ArrayLike, dt: float, rng: np.random.Generator) -> np.ndarray:
        """Advance the unit-variance OU state ``xi`` by ``dt`` seconds (exact update).

        Returns ``xi * exp(-dt/tau) + sqrt(1 - exp(-2 dt/tau)) * N(0, 1)``, shape of ``xi``.
        """
        if not dt >= 0.0:
            raise ValueError(f"dt must be >= 0, got {dt!r}")
        x = np.asarray(xi, dtype=float)
        a, b = ou_coefficients(dt, self.time_scale_s)
        return a * x + b * rng.standard_normal(x.shape)

    def apply(self, mean_speed: ArrayLike, xi: ArrayLike) -> np.ndarray:
        """Gusty speed (m/s): ``mean_speed * (1 + intensity * xi)``, clipped at >= 0."""
        return np.maximum(np.asarray(mean_speed) * (1.0 + self.intensity * np.asarray(xi)), 0.0)


# --------------------------------------------------------------------------------------
# A drifting mean wind
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class WindDrift:
    """A mean wind whose percentile drifts slowly over an episode: a bounded, mean-reverting
    (Ornstein-Uhlenbeck) process of the percentile, quantised.

    The percentile p starts at the episode's own (drawn at reset) and reverts to it:
    p' = p0 + (p - p0) exp(-dt / tau) + s sqrt(1 - exp(-2 dt / tau)) N(0, 1), clipped to
    [``low``, ``high``], with tau = ``reversion_h`` hours and the stationary spread
    s = ``rate_pct_per_h`` x sqrt(tau / 2 h) (so that over much less than tau the percentile
    moves by about ``rate_pct_per_h`` per sqrt(hour)). The wind the system flies is the
    profile of p rounded to ``quantum_pct``: a bounded set of wind-bank rows
    ((high - low) / quantum + 1 at most), each solved once, and the mean wind changes in steps
    of one quantum (about 1 % of the speed per 0.5 percentile near the 75th). The normal draws
    come from the episode's generator after the gusts' (same seed, same episode).

    Attributes:
        low, high: the percentile's bounds, in [50, 99]; None (the default): the wind's own
            range, which the task fills in (Summer I and the ERA5 sites [50, 99], the
            ``zonal_lat_*`` sites [70, 99]; see :func:`percentile_range`). The episode's
            start percentile must lie within them.
        rate_pct_per_h: the drift's typical rate, percentile per sqrt(hour), in [0, 100].
        reversion_h: the mean-reversion time tau, hours, in (0, 1000].
        quantum_pct: the percentile's resolution, in [0.05, 10].
    """

    low: float | None = None
    high: float | None = None
    rate_pct_per_h: float = 5.0
    reversion_h: float = 6.0
    quantum_pct: float = 0.5

    def __post_init__(self) -> None:
        for name, lo, hi in (
            ("low", 50.0, 99.0),
            ("high", 50.0, 99.0),
            ("rate_pct_per_h", 0.0, 100.0),
            ("reversion_h", 0.0, 1000.0),
            ("quantum_pct", 0.05, 10.0),
        ):
            v = getattr(self, name)
            if v is None and name in ("low", "high"):
                continue
            check_range(f"wind_drift.{name}", v, lo, hi, low_open=name == "reversion_h")
        lo, hi = self.bounds
        if lo > hi:
            raise ValueError(f"wind_drift needs low <= high, got {lo!r} > {hi!r}")

    @property
    def bounds(self) -> tuple[float, float]:
        """(low, high), the Summer I range [50, 99] where unset."""
        return (
            50.0 if self.low is None else float(self.low),
            99.0 if self.high is None else float(self.high),
        )

    def coefficients(self, dt: float) -> tuple[float, float]:
        """(a, b) of one step of ``dt`` seconds: p' = p0 + (p - p0) a + b N(0, 1), clipped."""
        a, c = ou_coefficients(dt, self.reversion_h * 3600.0)
        spread = self.rate_pct_per_h * math.sqrt(self.reversion_h / 2.0)
        return a, spread * c

    def step(self, p: np.ndarray, p0: np.ndarray, dt: float, z: np.ndarray) -> np.ndarray:
        """The continuous percentiles after ``dt`` seconds, from standard normals ``z``."""
        a, b = self.coefficients(dt)
        lo, hi = self.bounds
        return np.clip(p0 + (p - p0) * a + b * z, lo, hi)

    def quantise(self, p: np.ndarray) -> np.ndarray:
        """The percentile of the wind flown: ``p`` rounded to the quantum (within bounds)."""
        q = self.quantum_pct
        lo, hi = self.bounds
        return np.clip(np.round(np.round(np.asarray(p) / q) * q, 6), lo, hi)


# --------------------------------------------------------------------------------------
# A forecast of the drifting mean wind
# --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ForecastError:
    """The error of a forecast of the mean wind at jet level, as a function of its lead.

    The speed error at lead L hours has standard deviation
    sigma(L) = ``sigma_0_mps`` + ``growth_mps_per_h`` x L, and is correlated in valid time as
    an AR(1) (Ornstein-Uhlenbeck) process with time scale ``correlation_h`` (a forecast's
    error for 14:00 and for 15:00 are alike; the error of the forecast for one valid time
    shrinks as that time comes nearer, as a real forecast's does when it is issued again).
    The task adds it to the jet-level speed of the true future percentile and maps the sum
    back to a percentile through the wind's own jet-speed-versus-percentile curve
    (:func:`jet_speeds`); so a 2 m/s error is about 8 percentiles of Summer I near the 75th
    (0.25 m/s a percentile there).

    Sources of the defaults (read in their abstracts; the ECMWF and GFS per-lead verification
    curves at 250 hPa could not be read, so the growth is an estimate): analysis-like errors
    of 2.5-3.8 m/s in a wind component against independent balloon and radiosonde winds
    (Friedrich et al. 2017, ACP 17, Loon minus reanalyses; Cadiou et al. 2026, ACP, ERA5
    minus Strateole-2 at 18-21 km), about 4 m/s RMS vector error of 6-h RAP forecasts against
    rawinsondes (Benjamin et al. 2016, MWR, doi:10.1175/MWR-D-15-0242.1), ICAO Annex 3's
    accuracy requirement of 20 kt in 90 % of cases above FL250 (a ceiling of about 6.8 m/s
    RMS in the vector), and a forecast-error time scale of about 10 h (the Balloon Learning
    Environment's error model: 3.6 m/s, 9.6 h). A speed error of 1.8 m/s at lead 0 growing
    0.085 m/s per hour (2.3 m/s at 6 h, 3.8 m/s at 24 h) is the speed's share of those
    vector errors. Assumption: the error is Gaussian, unbiased (the slow bias of strong jets,
    -1.9 m/s at day 4 for winds over 50 m/s in the IFS, Lavers et al. 2023, is left out) and
    independent between leads.

    Attributes:
        sigma_0_mps: the speed error at lead 0, m/s, in [0, 20] (0 and growth 0: a perfect
            forecast).
        growth_mps_per_h: its growth per hour of lead, m/s/h, in [0, 5].
        correlation_h: the error's correlation time in valid time, hours, in (0, 1000].
    """

    sigma_0_mps: float = 1.8
    growth_mps_per_h: float = 0.085
    correlation_h: float = 10.0

    def __post_init__(self) -> None:
        check_range("forecast_error.sigma_0_mps", self.sigma_0_mps, 0.0, 20.0, unit="m/s")
        check_range(
            "forecast_error.growth_mps_per_h", self.growth_mps_per_h, 0.0, 5.0, unit="m/s/h"
        )
        check_range(
            "forecast_error.correlation_h",
            self.correlation_h,
            0.0,
            1000.0,
            low_open=True,
            unit="h",
        )

    def sigma(self, lead_h: ArrayLike) -> np.ndarray:
        """The speed error's standard deviation at each lead (hours), m/s."""
        return self.sigma_0_mps + self.growth_mps_per_h * np.asarray(lead_h, dtype=float)

    def ar_coefficients(self, dt: float) -> tuple[float, float]:
        """(a, b) of the unit-variance AR(1) over ``dt`` seconds of valid time:
        xi' = a xi + b N(0, 1), a = exp(-dt / tau), b = sqrt(1 - a^2)."""
        return ou_coefficients(dt, self.correlation_h * 3600.0)


def jet_speeds(profiles: Sequence[WindProfile]) -> np.ndarray:
    """The jet-level (greatest) mean speed of each profile, m/s: the quantity whose forecast
    error :class:`ForecastError` models."""
    return np.array([max(p.speeds_mps) for p in profiles], dtype=float)
