"""The paper reproduction (``tether_gym.paper``, ``scripts/reproduce_paper.py``) and the
mechanisms behind the findings it reports.

* the quick study (``tether_gym.paper.report.run(quick=True)``, written as by
  ``scripts/reproduce_paper.py --quick``) gives report.json with all seven findings (verdict in
  the allowed set, numbers present), REPORT.md with the findings, the convergence table and the
  equilibrium branches, and every figure as a real PNG;
* each verdict is computed from the numbers: changing a number it rests on changes it;
* the package imports no matplotlib, the command line runs;
* the mechanisms, computed directly with the simulator in short batched runs (dt 20 s):
  excess helium loads the cable more and breaks it sooner in the 90 % wind; a slower winch drifts
  farther downrange before 40,000 ft; the 90 % launch at 5 m/s breaks at the winch while the
  75 % one stays well below strength, and the balloon end holds in both; the 95 % wind holds the
  balloon lower at full length; valving 20 % of the helium keeps a slow 90 % retrieval within
  strength where the unvalved one breaks (the paper's 3-link model); at 10 m/s the dynamic
  pressure up to 40,000 ft is flatter and lower than at 5 or 15 m/s.

The full reproduction (``scripts/reproduce_paper.py --out DIR``) is not run here (see README).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tether_gym.paper import findings as fmod
from tether_gym.paper.cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    PAPER_LOAD_RULE,
    RATE_STUDY_WIND,
    SLOW,
    STANDARD_RATE,
    launch,
)
from tether_gym.paper.figures import BRANCH_FIGURE
from tether_gym.paper.report import run, write
from tether_gym.physics import Diagnostics, Simulator, SystemConfig, WindProfile
from tether_gym.units import FT, LBF, PSF

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "reproduce_paper.py"
VERDICTS = {"reproduced", "partly reproduced", "not reproduced"}
FIGURES = [
    "fig05_links_trajectory.png",
    "fig06_links_profiles.png",
    "fig07_summer_i_winds.png",
    "fig09_wind_trajectory.png",
    "fig10_wind_winch_tension.png",
    "fig11_wind_balloon_tension.png",
    "fig12_wind_dynamic_pressure.png",
    "fig13_rate_trajectory.png",
    "fig14_rate_winch_tension.png",
    "fig15_rate_balloon_tension.png",
    "fig16_rate_dynamic_pressure.png",
    "fig17_helium_trajectory.png",
    "fig18_helium_winch_tension.png",
    "fig19_helium_balloon_tension.png",
    "fig20_helium_dynamic_pressure.png",
    "fig21_retrieval_trajectory.png",
    "fig22_retrieval_winch_tension.png",
    "fig23_retrieval_balloon_tension.png",
    "fig24_retrieval_dynamic_pressure.png",
    BRANCH_FIGURE,
]
DOCS = ["fig09_wind_trajectory.png", "fig10_winch_tension.png", "fig14_rate_winch_tension.png"]
DT = 20.0  # control interval of the mechanism runs, s


# ------------------------------------------------------------------------------ the study
@pytest.fixture(scope="module")
def quick_study():
    return run(quick=True)


@pytest.fixture(scope="module")
def quick_run(quick_study, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    docs = tmp_path_factory.mktemp("docs")
    write(quick_study, out, docs)
    return out, docs


def png_size(path: Path) -> tuple[int, int]:
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR", f"{path.name}: no IHDR chunk first"
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def test_report_has_all_seven_findings(quick_run):
    out, _docs = quick_run
    report = json.loads((out / "report.json").read_text())
    assert report["mode"] == "quick"
    ids = [f["id"] for f in report["findings"]]
    assert ids == [1, 2, 3, 4, 5, 6, 7], ids
    for f in report["findings"]:
        assert f["verdict"] in VERDICTS, (f["id"], f["verdict"])
        assert f["statement"] and f["summary"], f["id"]
        assert isinstance(f["numbers"], dict) and f["numbers"], f"finding {f['id']}: no numbers"
    for c in report["cases"]:
        for key in ("wind_percentile", "winch_rate_mps", "winch_rate_ft_per_min", "helium_ratio"):
            assert key in c, (c["key"], key)
        assert c["load_rule"] in ("centre", "gauss"), c["key"]
        assert c["results"]["peak_tension_ratio_if_cable_held"] > 0.0, c["key"]
        if c["kind"] == "launch":
            assert isinstance(c["results"]["settled"], bool), c["key"]
    system = report["system"]["n3"]
    for key in ("envelope_mass_kg", "payload_mass_kg", "drag_coefficient", "design_volume_m3"):
        assert key in system["balloon"], key
    for key in ("length_m", "top_diameter_mm", "strength_top_lbf", "strength_bottom_lbf"):
        assert key in system["tether"], key
    assert "40.0 N" in report["wind_reconstruction"]["site"]
    md = (out / "REPORT.md").read_text()
    assert "Quick mode" in md and "## Findings" in md


def test_report_has_the_convergence_table_and_the_branches(quick_run):
    out, _docs = quick_run
    report = json.loads((out / "report.json").read_text())
    md = (out / "REPORT.md").read_text()
    assert "## Convergence of the N-link statics to the continuous cable" in md
    assert "## Equilibrium branches" in md and f"]({BRANCH_FIGURE})" in md
    rows = {
        (r["wind"], r["rule"], r["n_links"])
        for r in report["convergence"]
        if r["errors"] is not None and r["note"] != "other branch"
    }
    for p in (75.0, 90.0):
        for rule in ("centre", "gauss"):
            for n in (3, 5, 10, 20):
                assert (p, rule, n) in rows, (p, rule, n)
                assert f"| p{p:g} | 32.66 | {rule} | {n} |" in md, (p, rule, n)
    # Converged: N = 20 within 0.1 % of the continuous cable's altitude.
    for r in report["convergence"]:
        if r["n_links"] == 20:
            assert abs(r["errors"]["z"]) < 0.1, r
    b90 = report["equilibrium_branches"]["90"]
    stable = [b["stable"] for b in b90["branches"]]
    assert stable == [True, False, True], stable
    lo, hi = b90["three_equilibria_length_range_m"]
    assert 15_000.0 < lo < 22_000.0 < 27_000.0 < hi, (lo, hi)
    assert b90["upper_altitude_at_full_ft"] > 85_000.0, b90
    assert b90["lower_altitude_at_end_ft"] < 50_000.0, b90


def test_every_figure_is_a_real_png(quick_run):
    out, docs = quick_run
    for name in FIGURES:
        path = out / name
        assert path.is_file(), f"missing {name}"
        width, height = png_size(path)
        size = path.stat().st_size
        assert width > 100 and height > 100, f"{name}: {width}x{height} px"
        assert size > 5_000, f"{name}: only {size} bytes"
    for name in DOCS:
        path = docs / name
        width, height = png_size(path)
        assert (width, height) == (800, 500), f"docs/{name}: {width}x{height} px"
        assert 5_000 < path.stat().st_size < 150_000, f"docs/{name}: {path.stat().st_size} bytes"
    assert 5_000 < (docs / BRANCH_FIGURE).stat().st_size < 200_000


# ------------------------------------------------------------------------------ the verdicts
def _verdict(study, fid: int) -> dict:
    return fmod.FINDINGS[fid - 1](study)


def _with(study, edits: dict[str, dict]):
    """A copy of the study whose metrics have the given values changed."""
    m = copy.deepcopy(study.m)
    for key, vals in edits.items():
        m[key].update(vals)
    return dataclasses.replace(study, m=m)


def test_finding_1_verdict_follows_the_final_altitudes(quick_study):
    f = _verdict(quick_study, 1)
    for rule, ok in f["numbers"]["nearly_the_same"].items():
        expect = {2: "reproduced", 1: "partly reproduced", 0: "not reproduced"}[sum(ok.values())]
        assert f["numbers"]["verdict_by_rule"][rule] == expect, (rule, ok)
    assert f["verdict"] == f["numbers"]["verdict_by_rule"][PAPER_LOAD_RULE]
    # Move the 90 % N = 20 balloons 10 km up: the 90 % launch no longer agrees.
    edits = {}
    for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
        key = launch(90.0, STANDARD_RATE, n_links=20, rule=rule).key
        z = quick_study.m[key]["final_altitude_if_cable_held_ft"]
        edits[key] = {"final_altitude_if_cable_held_ft": z + 33_000.0}
    g = _verdict(_with(quick_study, edits), 1)
    for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
        assert g["numbers"]["nearly_the_same"][rule]["90"] is False
    assert g["verdict"] != "reproduced"


def test_finding_5_verdict_uses_the_stated_rates_only(quick_study):
    f = _verdict(quick_study, 5)
    trend = f["numbers"][f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps"]
    assert f["verdict"] == ("reproduced" if trend[f"{RATE_STUDY_WIND:g}"] else "not reproduced")
    assert "post hoc" in f["basis"] and f"{EXTRA_FAST:g} m/s" in f["basis"]
    # Make the intermediate rate the flattest and lowest: the verdict turns.
    key = launch(RATE_STUDY_WIND, INTERMEDIATE).key
    flat = {"q_max_to_40000_ft_psf": 0.1, "q_std_over_mean_2000_to_40000_ft": 0.001}
    assert _verdict(_with(quick_study, {key: flat}), 5)["verdict"] == "reproduced"
    # The post-hoc triple never makes it reproduced by itself.
    steep = {"q_max_to_40000_ft_psf": 99.0, "q_std_over_mean_2000_to_40000_ft": 9.0}
    assert _verdict(_with(quick_study, {key: steep}), 5)["verdict"] == "not reproduced"


def test_finding_7_verdicts_follow_their_checks(quick_study):
    f = _verdict(quick_study, 7)
    n = f["numbers"]
    for model, checks in n["checks"].items():
        k = sum(checks.values())
        expect = (
            "reproduced"
            if k == len(checks)
            else ("partly reproduced" if k >= 3 else "not reproduced")
        )
        assert n["verdict_by_model"][model] == expect, (model, checks)
    assert f["verdict"] == n["verdict_by_model"]["paper"]
    by_model = n["valved_1_mps_retrieval_in_90_by_model"]
    assert {f"{PAPER_LOAD_RULE}_N3", f"{CONVERGED_RULE}_N{CONVERGED_N}"} <= set(by_model)


def test_final_altitudes_say_not_settled(quick_study):
    key = launch(90.0, STANDARD_RATE).key
    st = _with(quick_study, {key: {"settled": False}})
    assert "not settled" in _verdict(st, 2)["summary"]


def test_package_does_not_import_matplotlib_and_the_cli_runs():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = (
        "import sys, tether_gym, tether_gym.paper.report, tether_gym.paper.figures; "
        "assert 'matplotlib' not in sys.modules, 'matplotlib imported'"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--help"], cwd=ROOT, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0 and "--quick" in proc.stdout, proc.stderr[-2000:]


# ------------------------------------------------------------------------------ mechanisms
def simulate(
    kind: str,
    winds,
    rates,
    *,
    helium_ratio=None,
    vent_fraction=None,
    t_end: float = 1e9,
    z_stop_ft: float | None = None,
    end_length_m: float = 1000.0,
) -> list[Diagnostics]:
    """A batch of launches (from equilibrium at 200 m, paying out) or retrievals (from
    equilibrium at full length, reeling in, valving ``vent_fraction`` of the helium at 1 kg/s).
    Stops at ``t_end``, when every balloon has reached ``z_stop_ft``, or when every retrieval
    is down to ``end_length_m``. The paper's model: loads at the link centres (finding 7 holds
    only for it, see tether_gym.paper.cases.PAPER_LOAD_RULE)."""
    cfg = SystemConfig.paper(75.0, load_rule="centre")
    size = len(winds)
    sim = Simulator(cfg, batch_size=size)
    idx = np.array([sim.register_wind(WindProfile.summer_i(p)) for p in winds])
    ratio = np.ones(size) if helium_ratio is None else np.asarray(helium_ratio, dtype=float)
    start = 200.0 if kind == "launch" else cfg.drum_capacity_m
    state = sim.equilibrium(
        np.full(size, start), wind_index=idx, helium_mass=ratio * cfg.balloon.helium_mass_kg
    )
    vent = np.zeros(size) if vent_fraction is None else np.asarray(vent_fraction, dtype=float)
    target = vent * state.helium_mass
    cmd = np.asarray(rates, dtype=float) * (1.0 if kind == "launch" else -1.0)
    diags = [sim.diagnostics(state)]
    z_max = diags[0].altitude.copy()
    while diags[-1].time[0] < t_end:
        valve = np.clip((target - state.helium_vented_valve) / DT, 0.0, 1.0)
        state, diag = sim.step(state, cmd, valve, DT)
        diags.append(diag)
        z_max = np.maximum(z_max, diag.altitude)
        if z_stop_ft is not None and np.all(z_max >= z_stop_ft * FT):
            break
        if kind == "retrieval" and np.all(diag.cable_length <= end_length_m):
            break
    return diags


def series(diags: list[Diagnostics], name: str) -> np.ndarray:
    return np.stack([np.asarray(getattr(d, name)) for d in diags])


def first_break(diags: list[Diagnostics], i: int) -> int | None:
    broken = series(diags, "broken")[:, i]
    return int(np.argmax(broken)) if broken.any() else None


def value_at_altitude(diags, values: np.ndarray, i: int, z_ft: float) -> float:
    """``values[:, i]`` at the first step where balloon i reaches z_ft (climbing)."""
    z = series(diags, "altitude")[:, i] / FT
    return float(values[int(np.argmax(z >= z_ft)), i])


def test_excess_helium_loads_the_cable_more_and_breaks_it_sooner():
    diags = simulate("launch", [90.0, 90.0], [5.0, 5.0], helium_ratio=[1.0, 1.5], t_end=4400.0)
    tw = series(diags, "tensions")[:, :, 0] / LBF
    t = series(diags, "time")[:, 0]
    k_norm, k_excess = first_break(diags, 0), first_break(diags, 1)
    assert k_norm is not None and k_excess is not None, (k_norm, k_excess)
    assert t[k_excess] < t[k_norm], (
        f"excess helium should reach the strength sooner: {t[k_excess]:.0f} s vs {t[k_norm]:.0f} s"
    )
    for z_ft in (5_000.0, 10_000.0, 20_000.0, 25_000.0):
        a = value_at_altitude(diags, tw, 0, z_ft)
        b = value_at_altitude(diags, tw, 1, z_ft)
        assert b > a + 5_000.0, f"winch tension at {z_ft:.0f} ft: {b:.0f} (1.5) vs {a:.0f} lbf"
    peak = series(diags, "tension_ratio_peak").max(axis=0)
    assert peak[1] > peak[0], f"peak T/S 1.5 helium {peak[1]:.3f} vs normal {peak[0]:.3f}"


def test_slower_winch_drifts_farther_before_40000_ft():
    rates = [2.5, 5.0, 10.0]
    diags = simulate("launch", [75.0] * 3, rates, z_stop_ft=40_000.0)
    x = series(diags, "downrange") / FT
    x40 = [value_at_altitude(diags, x, i, 40_000.0) for i in range(3)]
    assert x40[0] > x40[1] > x40[2], f"downrange at 40,000 ft for {rates} m/s: {x40} ft"
    assert x40[0] > 1.4 * x40[2], x40


def test_90_percentile_launch_breaks_at_the_winch_75_does_not():
    diags = simulate("launch", [75.0, 90.0], [5.0, 5.0], t_end=6000.0)
    ratio = series(diags, "tensions") / series(diags, "strengths")
    peak = series(diags, "tension_ratio_peak").max(axis=0)
    assert first_break(diags, 0) is None and peak[0] < 0.75, f"75 %: peak T/S {peak[0]:.3f}"
    k = first_break(diags, 1)
    assert k is not None, f"90 %: no break, peak T/S {peak[1]:.3f}"
    at_break = ratio[k, 1]
    assert int(np.argmax(at_break)) == 0, f"90 %: hinge ratios at the break {at_break}"
    z_break = diags[k].altitude[1] / FT
    assert 30_000.0 < z_break < 45_000.0, f"90 %: breaks at {z_break:.0f} ft (not in the jet)"
    top = ratio[: k + 1, :, -1].max(axis=0)
    assert np.all(top < 0.8), f"tension / strength at the balloon end: {top}"


def test_95_percentile_wind_holds_the_balloon_lower_at_full_length():
    cfg = SystemConfig.paper(75.0, load_rule="centre")
    sim = Simulator(cfg)
    idx = np.array([sim.register_wind(WindProfile.summer_i(p)) for p in (75.0, 95.0)])
    state = sim.equilibrium(np.full(2, cfg.drum_capacity_m), wind_index=idx)
    z = sim.diagnostics(state).altitude / FT
    assert z[0] > 98_000.0, f"75 %: {z[0]:.0f} ft at full length"
    assert z[1] < z[0] - 10_000.0, f"95 % {z[1]:.0f} ft vs 75 % {z[0]:.0f} ft"
    # Launched at 5 m/s the 95 % balloon never gets above the jet, even with all cable out.
    diags = simulate("launch", [95.0], [5.0], t_end=8000.0)
    z_dyn = series(diags, "altitude")[:, 0] / FT
    assert diags[-1].cable_length[0] >= cfg.drum_capacity_m - 1e-6
    assert z_dyn.max() < 45_000.0, f"95 % at 5 m/s: up to {z_dyn.max():.0f} ft"


def test_valving_keeps_a_slow_90_percentile_retrieval_within_strength():
    diags = simulate("retrieval", [90.0, 90.0], [1.0, 1.0], vent_fraction=[0.2, 0.0])
    peak = series(diags, "tension_ratio_peak").max(axis=0)
    vented = series(diags, "helium_vented_valve")[-1]
    he0 = diags[0].helium_mass
    assert vented[0] == pytest.approx(0.2 * he0[0], rel=1e-9), (vented, he0)
    assert peak[0] < 1.0 <= peak[1], f"peak T/S valved {peak[0]:.3f}, not valved {peak[1]:.3f}"
    q_ret = series(diags, "dynamic_pressure")[:, 0].max() / PSF
    assert q_ret > 4.0, f"retrieval q max {q_ret:.2f} psf"


def test_ten_mps_gives_the_flattest_and_lowest_q_up_to_40000_ft():
    rates = [5.0, 10.0, 15.0]
    diags = simulate("launch", [90.0] * 3, rates, z_stop_ft=40_000.0)
    z = series(diags, "altitude") / FT
    q = series(diags, "dynamic_pressure") / PSF
    q_max, spread = [], []
    for i in range(3):
        end = int(np.argmax(z[:, i] >= 40_000.0))
        k = first_break(diags, i)
        end = end if k is None else min(end, k)
        sel = z[: end + 1, i] >= 2000.0
        qs = q[: end + 1, i][sel]
        q_max.append(qs.max())
        spread.append(qs.std() / qs.mean())
    msg = f"rates {rates} m/s: q max {np.round(q_max, 2)} psf, std/mean {np.round(spread, 3)}"
    assert q_max[1] < min(q_max[0], q_max[2]), msg
    assert spread[1] < min(spread[0], spread[2]), msg
