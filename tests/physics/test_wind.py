"""Tests for tether_gym.physics.wind (profiles, percentile interpolation, gusts)."""

from __future__ import annotations

import csv
import io
import math
from importlib import resources
from statistics import NormalDist

import numpy as np
import pytest

from tether_gym.physics.wind import (
    GustModel,
    WindProfile,
    available_sites,
    percentile_profile,
)

ERA5_PS = (50, 75, 90, 95, 99)


def _package_rows(filename: str) -> list[dict[str, str]]:
    """Read a package-data CSV independently of the module under test."""
    path = resources.files("tether_gym") / "data" / "wind" / filename
    return list(csv.DictReader(io.StringIO(path.read_text("utf-8"))))


def _era5_rows(site: str) -> list[dict[str, str]]:
    rows = [r for r in _package_rows("era5_summer_percentiles.csv") if r["site"] == site]
    assert rows, f"no rows for {site} in the package CSV"
    return sorted(rows, key=lambda r: float(r["altitude_m"]))


# --------------------------------------------------------------------------------------
# Summer I
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("p", [75, 90, 95])
def test_summer_i_equals_tabulated_columns(p: int) -> None:
    rows = _era5_rows("conus_lat_40.0")
    alt = [float(r["altitude_m"]) for r in rows]
    col = [float(r[f"p{p}"]) for r in rows]
    prof = WindProfile.summer_i(p)
    assert len(rows) == 37
    assert prof.altitudes_m == tuple(alt)
    assert prof.speeds_mps == tuple(col)
    np.testing.assert_array_equal(prof.speed(np.array(alt)), np.array(col))
    assert f"p{p}" in prof.name and "40.0N" in prof.name


def test_summer_i_default_is_p75_and_held_constant_outside() -> None:
    prof = WindProfile.summer_i()
    assert prof == WindProfile.summer_i(75.0)
    lowest, highest = prof.speeds_mps[0], prof.speeds_mps[-1]
    assert prof.altitudes_m[0] > 100.0  # no surface point added
    assert float(prof.speed(0.0)) == lowest
    assert float(prof.speed(-50.0)) == lowest
    assert float(prof.speed(80_000.0)) == highest


@pytest.mark.parametrize(
    ("p", "lo", "hi"), [(80, 75, 90), (85, 75, 90), (97, 95, 99), (60, 50, 75)]
)
def test_interpolated_percentile_between_brackets(p: float, lo: int, hi: int) -> None:
    mid = np.array(WindProfile.summer_i(p).speeds_mps)
    a = np.array(WindProfile.summer_i(lo).speeds_mps)
    b = np.array(WindProfile.summer_i(hi).speeds_mps)
    assert np.all(a <= mid) and np.all(mid <= b)
    assert np.all((a < mid) | (a == b)), "not strictly inside where the brackets differ"
    # Independent check of the normal-quantile weighting.
    nd = NormalDist()
    w = (nd.inv_cdf(p / 100) - nd.inv_cdf(lo / 100)) / (nd.inv_cdf(hi / 100) - nd.inv_cdf(lo / 100))
    np.testing.assert_allclose(mid, (1 - w) * a + w * b, rtol=1e-12)
    # ... which differs from plain linear-in-p interpolation.
    w_lin = (p - lo) / (hi - lo)
    assert abs(w - w_lin) > 0.02


def test_family_monotone_in_percentile() -> None:
    ps = [*range(50, 100, 5), 99]
    speeds = np.array([WindProfile.summer_i(p).speeds_mps for p in ps])
    d = np.diff(speeds, axis=0)
    assert np.all(d >= 0.0), f"decreasing in p at {np.argwhere(d < 0)}"
    assert np.all(speeds[-1] > speeds[0])


def test_jet_latitude_hint_holds_in_data() -> None:
    n40 = WindProfile.summer_i(90)
    n32 = WindProfile.named("conus_lat_32.0", 90)
    v40_12, v32_12 = float(n40.speed(12_000.0)), float(n32.speed(12_000.0))
    v40_30, v32_30 = float(n40.speed(30_000.0)), float(n32.speed(30_000.0))
    assert v40_12 > 1.3 * v32_12, f"p90 at 12 km: 40N {v40_12:.2f} vs 32N {v32_12:.2f} m/s"
    assert v40_30 < v32_30, f"p90 at 30 km: 40N {v40_30:.2f} vs 32N {v32_30:.2f} m/s"


@pytest.mark.parametrize("bad", [49, 100, 49.999, 99.001, float("nan"), float("inf")])
def test_summer_i_rejects_out_of_range_percentile(bad: float) -> None:
    with pytest.raises(ValueError, match=r"percentile.*\[50, 99\]"):
        WindProfile.summer_i(bad)


@pytest.mark.parametrize("p", [50, 99])
def test_summer_i_accepts_range_ends(p: float) -> None:
    rows = _era5_rows("conus_lat_40.0")
    assert WindProfile.summer_i(p).speeds_mps == tuple(float(r[f"p{p}"]) for r in rows)


# --------------------------------------------------------------------------------------
# percentile_profile helper
# --------------------------------------------------------------------------------------
def test_percentile_profile_helper() -> None:
    alt = [0.0, 1000.0]
    ps = [50.0, 90.0]
    spd = np.array([[1.0, 3.0], [2.0, 6.0]])
    np.testing.assert_array_equal(percentile_profile(50, alt, ps, spd), [1.0, 2.0])
    np.testing.assert_array_equal(percentile_profile(90, alt, ps, spd), [3.0, 6.0])
    nd = NormalDist()
    w = nd.inv_cdf(0.8) / nd.inv_cdf(0.9)  # inv_cdf(0.5) == 0
    np.testing.assert_allclose(percentile_profile(80, alt, ps, spd), [1 + 2 * w, 2 + 4 * w])
    with pytest.raises(ValueError, match=r"percentile.*\[50, 90\]"):
        percentile_profile(95, alt, ps, spd)
    with pytest.raises(ValueError, match="table_speeds"):
        percentile_profile(60, alt, ps, spd.T[:1])


# --------------------------------------------------------------------------------------
# WindProfile.speed
# --------------------------------------------------------------------------------------
def test_speed_piecewise_linear_and_constant_beyond_ends() -> None:
    prof = WindProfile.from_table([0.0, 1000.0, 3000.0], [2.0, 10.0, 4.0])
    assert float(prof.speed(500.0)) == pytest.approx(6.0)
    assert float(prof.speed(2000.0)) == pytest.approx(7.0)
    assert float(prof.speed(250.0)) == pytest.approx(4.0)
    assert float(prof.speed(-100.0)) == 2.0
    assert float(prof.speed(1e6)) == 4.0
    s = WindProfile.summer_i(90)
    z = np.array(s.altitudes_m)
    v = np.array(s.speeds_mps)
    np.testing.assert_allclose(s.speed(0.5 * (z[1:] + z[:-1])), 0.5 * (v[1:] + v[:-1]), rtol=1e-12)


def test_speed_shapes() -> None:
    prof = WindProfile.summer_i(75)
    out0 = prof.speed(5000.0)
    assert isinstance(out0, np.ndarray) and out0.ndim == 0
    z = np.linspace(0.0, 40_000.0, 12).reshape(3, 4)
    out = prof.speed(z)
    assert out.shape == (3, 4)
    assert out[1, 2] == prof.speed(z[1, 2])
    assert prof.speed([100.0, 200.0]).shape == (2,)


def test_calm_uniform_scaled() -> None:
    z = np.array([0.0, 1e3, 5e4])
    np.testing.assert_array_equal(WindProfile.calm().speed(z), 0.0)
    np.testing.assert_array_equal(WindProfile.uniform(7.5).speed(z), 7.5)
    base = WindProfile.summer_i(95)
    half = base.scaled(0.5)
    np.testing.assert_allclose(half.speeds_mps, np.array(base.speeds_mps) * 0.5)
    assert half.altitudes_m == base.altitudes_m
    assert "0.5" in half.name and base.name in half.name
    with pytest.raises(ValueError, match="factor"):
        base.scaled(-1.0)
    with pytest.raises(ValueError, match="speed_mps"):
        WindProfile.uniform(-1.0)


# --------------------------------------------------------------------------------------
# Validation
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("alt", "spd", "field"),
    [
        ([0.0, 1.0, 2.0], [1.0, 2.0], "equal lengths"),
        ([], [], "at least 1"),
        ([0.0, 1.0, 1.0], [1.0, 2.0, 3.0], "altitudes_m must be strictly increasing"),
        ([0.0, 2.0, 1.0], [1.0, 2.0, 3.0], "altitudes_m must be strictly increasing"),
        ([0.0, 1.0], [1.0, -0.1], "speeds_mps must be >= 0"),
        ([0.0, float("nan")], [1.0, 2.0], "altitudes_m must all be finite"),
        ([0.0, 1.0], [float("nan"), 2.0], "speeds_mps must all be finite"),
        ([0.0, 1.0], [1.0, float("inf")], "speeds_mps must all be finite"),
    ],
)
def test_from_table_validation(alt: list[float], spd: list[float], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        WindProfile.from_table(alt, spd)


def test_from_table_single_point_and_coercion() -> None:
    prof = WindProfile.from_table(np.array([100]), np.array([3]))
    assert prof.altitudes_m == (100.0,) and isinstance(prof.altitudes_m[0], float)
    assert float(prof.speed(-1e4)) == 3.0 and float(prof.speed(1e5)) == 3.0
    assert prof.source == "user table"


# --------------------------------------------------------------------------------------
# from_csv
# --------------------------------------------------------------------------------------
def test_from_csv_metres_round_trip(tmp_path) -> None:
    path = tmp_path / "winds.csv"
    path.write_text("altitude_m,speed_mps,note\n0,2.5,a\n1000,10,b\n\n5000,4.25,c\n")
    prof = WindProfile.from_csv(path)
    assert prof.altitudes_m == (0.0, 1000.0, 5000.0)
    assert prof.speeds_mps == (2.5, 10.0, 4.25)
    assert prof.name == "winds"


def test_from_csv_feet(tmp_path) -> None:
    path = tmp_path / "winds_ft.csv"
    path.write_text("altitude_ft,speed_fps\n0,10\n1000,20\n")
    prof = WindProfile.from_csv(path)
    np.testing.assert_allclose(prof.altitudes_m, [0.0, 304.8])
    np.testing.assert_allclose(prof.speeds_mps, [3.048, 6.096])
    mixed = tmp_path / "mixed.csv"
    mixed.write_text("altitude_ft,speed_mps\n0,1\n10000,5\n")
    prof2 = WindProfile.from_csv(mixed)
    np.testing.assert_allclose(prof2.altitudes_m, [0.0, 3048.0])
    assert prof2.speeds_mps == (1.0, 5.0)


def test_from_csv_custom_columns_and_errors(tmp_path) -> None:
    path = tmp_path / "custom.csv"
    path.write_text("h,u\n0,1\n500,3\n")
    prof = WindProfile.from_csv(path, altitude_column="h", speed_column="u")
    assert prof.speeds_mps == (1.0, 3.0)
    with pytest.raises(ValueError, match="altitude_m"):
        WindProfile.from_csv(path)
    only_alt = tmp_path / "only_alt.csv"
    only_alt.write_text("altitude_m,wind\n0,1\n")
    with pytest.raises(ValueError, match="speed_mps"):
        WindProfile.from_csv(only_alt)
    bad = tmp_path / "bad.csv"
    bad.write_text("altitude_m,speed_mps\n0,1\n10,fast\n")
    with pytest.raises(ValueError, match="non-numeric"):
        WindProfile.from_csv(bad)


# --------------------------------------------------------------------------------------
# Named profiles
# --------------------------------------------------------------------------------------
def test_named_zonal_matches_gplibrary() -> None:
    rows = [
        r
        for r in _package_rows("gplibrary_percentiles.csv")
        if r["month"] == "jul" and r["latitude_deg"] == "40"
    ]
    rows.sort(key=lambda r: float(r["altitude_m"]))
    assert len(rows) == 22
    prof = WindProfile.named("zonal_lat_40", 90, "jul")
    assert prof.altitudes_m == tuple(float(r["altitude_m"]) for r in rows)
    assert prof.speeds_mps == tuple(float(r["p90"]) for r in rows)
    jan = WindProfile.named("zonal_lat_40", 90, "jan")
    assert jan.speeds_mps != prof.speeds_mps
    with pytest.raises(ValueError, match=r"percentile.*\[70, 99\]"):
        WindProfile.named("zonal_lat_40", 60, "jul")
    with pytest.raises(ValueError, match="month"):
        WindProfile.named("zonal_lat_40", 90, "july")


def test_named_spaceport_drops_below_terrain_fill() -> None:
    rows = _era5_rows("spaceport_america")
    kept = [r for r in rows if r["below_terrain"] != "2"]
    assert len(rows) - len(kept) == 6
    prof = WindProfile.named("spaceport_america", 95)
    assert prof.altitudes_m == tuple(float(r["altitude_m"]) for r in kept)
    assert prof.speeds_mps == tuple(float(r["p95"]) for r in kept)
    dropped = {float(r["altitude_m"]) for r in rows if r["below_terrain"] == "2"}
    assert dropped.isdisjoint(prof.altitudes_m)
    assert min(prof.altitudes_m) > 1500.0


def test_named_conus_rows_and_month_rule() -> None:
    p = WindProfile.named("conus_lat_32.0", 95)
    rows = _era5_rows("conus_lat_32.0")
    assert p.speeds_mps == tuple(float(r["p95"]) for r in rows)
    assert WindProfile.named("conus_lat_32", 95) == p  # "32" and "32.0" name the same row
    assert WindProfile.named("conus_lat_32.0", 95, "aug") == p
    with pytest.raises(ValueError, match="jul"):
        WindProfile.named("conus_lat_32.0", 95, "jan")


@pytest.mark.parametrize(
    "site", ["mars", "conus_lat_60.0", "conus_lat_40.1", "zonal_lat_19", "zonal_lat_51", ""]
)
def test_named_unknown_site(site: str) -> None:
    with pytest.raises(ValueError, match="unknown wind site") as exc:
        WindProfile.named(site)
    msg = str(exc.value)
    assert "spaceport_america" in msg and "conus_lat_" in msg and "zonal_lat_" in msg


def test_available_sites_all_load() -> None:
    sites = available_sites()
    assert sites[0] == "spaceport_america"
    assert "conus_lat_40.0" in sites and "conus_lat_26.0" in sites and "conus_lat_49.0" in sites
    assert [s for s in sites if s.startswith("zonal_lat_")] == [
        f"zonal_lat_{n}" for n in range(20, 51)
    ]
    assert len(sites) == 1 + 93 + 31
    for site in sites:
        prof = WindProfile.named(site, 90)
        assert len(prof.altitudes_m) >= 20
        assert all(math.isfinite(v) and v >= 0 for v in prof.speeds_mps)


# --------------------------------------------------------------------------------------
# Gusts
# --------------------------------------------------------------------------------------
def _ou_series(model: GustModel, dt: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xi = rng.standard_normal()
    out = np.empty(n)
    for i in range(n):
        xi = model.step(xi, dt, rng)
        out[i] = xi
    return out


def test_gust_same_seed_same_sequence() -> None:
    g = GustModel(0.2, 30.0)
    a = _ou_series(g, 1.0, 200, seed=7)
    b = _ou_series(g, 1.0, 200, seed=7)
    c = _ou_series(g, 1.0, 200, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_gust_stationary_statistics() -> None:
    tau, dt = 2.0, 1.0
    x = _ou_series(GustModel(0.1, tau), dt, 20_000, seed=12345)
    std = float(x.std())
    rho = float(np.corrcoef(x[:-1], x[1:])[0, 1])
    expected = math.exp(-dt / tau)
    assert abs(std - 1.0) < 0.05, f"stationary std {std:.4f}, expected 1"
    assert abs(rho - expected) < 0.05 * expected, (
        f"lag-1 autocorr {rho:.4f}, expected {expected:.4f}"
    )
    assert abs(float(x.mean())) < 0.1


def test_gust_step_shape_and_limits() -> None:
    g = GustModel(0.1, 60.0)
    rng = np.random.default_rng(0)
    xi = np.zeros((3, 5))
    assert g.step(xi, 0.5, rng).shape == (3, 5)
    assert np.ndim(g.step(0.0, 0.5, rng)) == 0
    xi = np.linspace(-2.0, 2.0, 7)
    np.testing.assert_array_equal(g.step(xi, 0.0, rng), xi)  # dt = 0: no change
    with pytest.raises(ValueError, match="dt"):
        g.step(xi, -1.0, rng)


def test_gust_apply() -> None:
    mean = np.array([0.0, 5.0, 20.0])
    xi = np.array([1.5, -2.0, 0.7])
    np.testing.assert_array_equal(GustModel(0.0).apply(mean, xi), mean)
    np.testing.assert_allclose(GustModel(0.2).apply(mean, xi), mean * (1 + 0.2 * xi))
    out = GustModel(1.0).apply(mean, np.array([0.0, -3.0, 0.0]))
    np.testing.assert_array_equal(out, [0.0, 0.0, 20.0])  # clipped at zero


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"intensity": -0.1}, "intensity"),
        ({"intensity": 1.5}, "intensity"),
        ({"intensity": float("nan")}, "intensity"),
        ({"time_scale_s": 0.0}, "time_scale_s"),
        ({"time_scale_s": -5.0}, "time_scale_s"),
        ({"time_scale_s": float("inf")}, "time_scale_s"),
    ],
)
def test_gust_validation(kwargs: dict[str, float], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        GustModel(**kwargs)
