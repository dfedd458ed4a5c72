"""The paper reproduction (``tether_gym.paper``, ``scripts/reproduce_paper.py``) and the
mechanisms behind the findings it reports.

* the quick study (``tether_gym.paper.report.run(quick=True)``, written as by
  ``scripts/reproduce_paper.py --quick``) gives report.json with all seven findings (verdict in
  the allowed set, numbers present), REPORT.md with the findings, the convergence table and the
  equilibrium branches, and every figure as a real PNG;
* findings 2-7 take their verdicts from the converged model (N = 20, "gauss") and report the
  paper's (N = 3, "centre") beside it: forcing the converged model's numbers forces the verdict
  and leaves the paper's verdict alone, and the other way round; finding 1 (about N itself)
  takes its verdict from N = 3/5/20 under the paper's load rule;
* the runner follows episode semantics v2: a run stops at the first step out of lift (a slack
  cable), while the cable lying on the ground at the winch is recorded (cable_grounded_s) and
  ends nothing;
* the package imports no matplotlib, the command line runs;
* the mechanisms, computed directly with the simulator in short batched runs (dt 20 s):
  excess helium loads the cable more and breaks it sooner in the 90 % wind; a slower winch drifts
  farther downrange before 40,000 ft; the 90 % launch at 5 m/s breaks at the winch while the
  75 % one stays well below strength, and the balloon end holds in both; the 95 % wind holds the
  balloon lower at full length; valving 20 % of the helium keeps a slow 90 % retrieval within
  strength where the unvalved one breaks in the paper's 3-link model, and does not at N = 20
  (the valved retrieval peaks higher than the unvalved one); at 10 m/s the dynamic pressure up
  to 40,000 ft is flatter and lower than at 5 or 15 m/s. The launch mechanisms are checked with
  both models.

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
    EXCESS_HELIUM,
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    MODELS,
    PAPER_LOAD_RULE,
    RATE_STUDY_WIND,
    RETRIEVAL_END_M,
    RETRIEVAL_RATES,
    SLOW,
    STANDARD_RATE,
    in_model,
    launch,
    paper_config,
    retrieval,
)
from tether_gym.paper.figures import BRANCH_FIGURE
from tether_gym.paper.metrics import metrics
from tether_gym.paper.report import run, write
from tether_gym.paper.runner import Runner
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
        if f["id"] == 1:
            continue
        # The converged model's verdict, the paper's beside it (numbers and summary).
        n = f["numbers"]
        assert n["models"] == {"converged": "gauss, N = 20", "paper": "centre, N = 3"}, n["models"]
        assert f["verdict"] == n["verdict_by_model"]["converged"], f["id"]
        assert n["verdict_by_model"]["paper"] in VERDICTS, f["id"]
        assert {"converged", "paper"} <= set(n), f["id"]
        assert f"N = {CONVERGED_N}" in f["summary"] and "N = 3, paper's model" in f["summary"]
        assert f"N = {CONVERGED_N}" in f["basis"], f["id"]
    assert report["verdict_model"] == f"{CONVERGED_RULE}, N = {CONVERGED_N}"
    assert report["system"]["converged"]["balloon"] == report["system"]["n3"]["balloon"]
    for c in report["cases"]:
        r = c["results"]
        assert r["out_of_lift"] is False, c["key"]  # no case of the study runs out of lift
        assert r["cable_grounded_s"] >= 0.0, c["key"]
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
    assert f"Verdicts: the converged model ({CONVERGED_RULE}, N = {CONVERGED_N});" in md
    assert "| cable on the ground s |" in md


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
    # Finding 1 is about the paper's choice of N: its verdict is the paper's load rule's.
    assert f["verdict"] == f["numbers"]["verdict_by_rule"][PAPER_LOAD_RULE]
    vs = f["numbers"][f"paper_model_vs_converged_{CONVERGED_RULE}_N{CONVERGED_N}"]
    for p in ("75", "90"):
        z = vs[p]["final_altitude_ft"]
        assert vs[p]["final_altitude_difference_ft"] == pytest.approx(
            z["paper"] - z["converged"], abs=1.0
        )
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


def _rates(study) -> tuple[list[float], list[float]]:
    """The slow retrieval rates and the launch rates of the study's retrievals."""
    slow = [r for r in RETRIEVAL_RATES if retrieval(90.0, r).key in study.m]
    return slow, [r for r in (SLOW, INTERMEDIATE) if retrieval(90.0, r).key in study.m]


def _forcing(study, fid: int, ok: bool) -> list[tuple]:
    """(case, metric values) that make every check of finding ``fid`` pass (ok) or fail: the
    verdict is then "reproduced" or "not reproduced" (finding 6: only its two checks that rest on
    metrics, not on the traces, are forced)."""
    sr = STANDARD_RATE
    if fid == 2:
        if not ok:
            return [(launch(75.0, sr), {"broken": True})]
        hold = {"passes_jet_if_cable_held": False}
        return [
            (launch(75.0, sr), {"broken": False, "max_altitude_ft": 100_000.0}),
            (launch(90.0, sr), hold),
            (launch(95.0, sr), hold),
        ]
    if fid == 3:
        top = {"peak_balloon_tension_over_strength": 0.5 if ok else 1.5}
        return [
            (launch(90.0, sr), {"broken": ok, "break_hinge": 0, **top}),
            (launch(75.0, sr), {"broken": not ok, "peak_tension_ratio_any_hinge": 0.5, **top}),
        ]
    if fid == 4:
        x = {SLOW: 3e4, INTERMEDIATE: 2e4, FAST: 1e4}
        return [
            (
                launch(RATE_STUDY_WIND, r),
                {
                    "downrange_at_30000_ft_ft": x[r] if ok else 1e4,
                    "downrange_at_40000_ft_if_cable_held_ft": x[r] if ok else 1e4,
                    "broken": ok and r == SLOW,
                },
            )
            for r in x
        ]
    if fid == 5:
        flat = {"q_max_to_40000_ft_psf": 0.1, "q_std_over_mean_2000_to_40000_ft": 0.001}
        steep = {"q_max_to_40000_ft_psf": 99.0, "q_std_over_mean_2000_to_40000_ft": 9.0}
        return [(launch(RATE_STUDY_WIND, INTERMEDIATE), flat if ok else steep)]
    if fid == 6:
        a = {"time_to_20000_ft_s": 2000.0, "broken": True, "time_to_break_s": 4000.0}
        b = {"time_to_20000_ft_s": 1000.0 if ok else 3000.0, "broken": ok, "time_to_break_s": 2000}
        return [(launch(90.0, sr), a), (launch(90.0, sr, EXCESS_HELIUM), b)]
    assert fid == 7
    slow, fast = _rates(study)
    out = []
    for p in (75.0, 90.0):
        q, t = (0.1, 0.1) if ok else (999.0, 9.0)
        out.append(
            (launch(p, sr), {"max_dynamic_pressure_psf": q, "peak_tension_ratio_if_cable_held": t})
        )
        for r in slow:
            valved = {
                "broken": not ok,
                "peak_tension_ratio_if_cable_held": 0.5,
                "max_dynamic_pressure_psf": 9.0,
            }
            out.append((retrieval(p, r), valved))
            out.append(
                (
                    retrieval(p, r, 0.0),
                    {"broken": ok, "peak_tension_ratio_if_cable_held": 2.0 if ok else 0.1},
                )
            )
    out += [(retrieval(90.0, r), {"broken": ok}) for r in fast]
    return out


def _forced(study, fid: int, model: str, ok: bool) -> dict:
    edits = {in_model(c, model).key: vals for c, vals in _forcing(study, fid, ok)}
    return _verdict(_with(study, edits), fid)


@pytest.mark.parametrize("fid", [2, 3, 4, 5, 6, 7])
def test_verdicts_rest_on_the_converged_model(quick_study, fid):
    """Forcing the converged model's numbers forces the verdict and leaves the paper's model's
    verdict alone; forcing the paper's changes only the paper's verdict beside it."""
    f = _verdict(quick_study, fid)
    v = f["numbers"]["verdict_by_model"]
    assert f["verdict"] == v["converged"], (fid, v)
    forced = {True: "reproduced", False: "not reproduced"}
    for ok in (True, False):
        expect = forced[ok]
        if fid == 6 and not ok:  # three checks on the traces are left as they are
            checks = f["numbers"]["converged"]["checks_at_standard_rate"]
            n = sum(checks.values()) - checks["ascends_faster"] - checks["reaches_strength_sooner"]
            expect = "partly reproduced" if n >= 3 else "not reproduced"
        g = _forced(quick_study, fid, "converged", ok)
        assert g["verdict"] == expect, (fid, ok, g["numbers"]["verdict_by_model"])
        assert g["numbers"]["verdict_by_model"]["paper"] == v["paper"], (fid, ok)
        h = _forced(quick_study, fid, "paper", ok)
        assert h["verdict"] == f["verdict"], (fid, ok)
        if fid != 6 or ok:
            assert h["numbers"]["verdict_by_model"]["paper"] == forced[ok], (fid, ok)


def test_finding_5_verdict_uses_the_stated_rates_only(quick_study):
    f = _verdict(quick_study, 5)
    trend = f["numbers"]["converged"][f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps"]
    assert f["verdict"] == ("reproduced" if trend[f"{RATE_STUDY_WIND:g}"] else "not reproduced")
    assert "post hoc" in f["basis"] and f"{EXTRA_FAST:g} m/s" in f["basis"]
    # The post-hoc triple never makes it reproduced by itself: make 5/10/15 m/s show the shape
    # at N = 20 (10 m/s flattest and lowest) and keep 2.5/5/10 m/s without it.
    key = in_model(launch(RATE_STUDY_WIND, FAST), "converged").key
    slow = in_model(launch(RATE_STUDY_WIND, SLOW), "converged").key
    flat = {"q_max_to_40000_ft_psf": 0.1, "q_std_over_mean_2000_to_40000_ft": 0.001}
    low = {"q_max_to_40000_ft_psf": 0.01, "q_std_over_mean_2000_to_40000_ft": 0.0001}
    g = _verdict(_with(quick_study, {key: flat, slow: low}), 5)
    post = g["numbers"]["converged"][
        f"post_hoc_trend_with_{INTERMEDIATE:g}_{FAST:g}_{EXTRA_FAST:g}_mps"
    ]
    assert post[f"{RATE_STUDY_WIND:g}"] is True
    assert g["verdict"] == "not reproduced"


def test_finding_7_verdicts_follow_their_checks(quick_study):
    f = _verdict(quick_study, 7)
    n = f["numbers"]
    for model in MODELS:
        checks = n[model]["checks"]
        k = sum(checks.values())
        expect = (
            "reproduced"
            if k == len(checks)
            else ("partly reproduced" if k >= 3 else "not reproduced")
        )
        assert n["verdict_by_model"][model] == expect, (model, checks)
    assert f["verdict"] == n["verdict_by_model"]["converged"]
    by_model = n["valved_1_mps_retrieval_in_90_by_model"]
    assert {f"{PAPER_LOAD_RULE}_N3", f"{CONVERGED_RULE}_N{CONVERGED_N}"} <= set(by_model)
    # The time the cable lies on the ground at the winch is reported for the retrievals.
    row = n["converged"]["retrieval"]["90"]["1_mps_vent_0.2"]
    key = in_model(retrieval(90.0, 1.0), "converged").key
    assert row["cable_grounded_s"] == quick_study.m[key]["cable_grounded_s"]


def test_final_altitudes_say_not_settled(quick_study):
    """An unsettled hold is reported as such, in the part of the summary of its model."""
    assert "not settled" not in _verdict(quick_study, 2)["summary"]
    for i, model in enumerate(MODELS):  # the converged model first, the paper's beside it
        key = in_model(launch(90.0, STANDARD_RATE), model).key
        summary = _verdict(_with(quick_study, {key: {"settled": False}}), 2)["summary"]
        parts = summary.split("N = 3, paper's model")
        assert len(parts) == 2, summary
        assert "not settled" in parts[i] and "not settled" not in parts[1 - i], (model, summary)


# ------------------------------------------------------------------------------ the runner
def test_runs_record_the_cable_on_the_ground_and_it_ends_nothing(quick_study):
    """v2: the cable on the ground at the winch is a flagged state (cable_grounded_s counts
    it); the runs it happens in go on to their own end."""
    grounded = 0
    for key, tr in quick_study.traces.items():
        assert tr.grounded.shape == tr.t.shape == tr.slack.shape, key
        assert not tr.slack.any(), key
        dt = np.diff(tr.t, prepend=tr.t[0])
        assert quick_study.m[key]["cable_grounded_s"] == pytest.approx(
            float(dt[tr.grounded].sum()), abs=0.5
        )
        if tr.grounded.any():
            grounded += 1
            if tr.case.kind == "retrieval":
                assert tr.length[-1] <= RETRIEVAL_END_M + 0.5, key  # not stopped on the ground
    assert grounded > 0  # the valved retrievals lay the cable on the ground


def test_a_run_stops_where_the_balloon_runs_out_of_lift():
    """Valving most of the helium brings the balloon down: the run stops at the first step out
    of lift (a slack cable), long before the retrieval's end."""
    case = retrieval(75.0, 1.0, vent=0.9)
    tr = Runner(paper_config(3), DT, progress=False).run([case], "out of lift")[case.key]
    assert tr.slack[-1] and not tr.slack[:-1].any(), np.flatnonzero(tr.slack)
    assert tr.length[-1] > 10 * RETRIEVAL_END_M, tr.length[-1]
    m = metrics(tr)
    assert m["out_of_lift"] is True and m["out_of_lift_time_s"] == pytest.approx(tr.t[-1])
    assert m["cable_grounded_s"] > 0.0  # on the ground first, which did not stop it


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
    model: str = "paper",
) -> list[Diagnostics]:
    """A batch of launches (from equilibrium at 200 m, paying out) or retrievals (from
    equilibrium at full length, reeling in, valving ``vent_fraction`` of the helium at 1 kg/s).
    Stops at ``t_end``, when every balloon has reached ``z_stop_ft``, or when every retrieval
    is down to ``end_length_m``. ``model`` is one of MODELS: "paper" (N = 3, loads at the link
    centres) or "converged" (N = 20, Gauss-quadrature loads)."""
    n, rule = MODELS[model]
    cfg = SystemConfig.paper(75.0, n_links=n, load_rule=rule)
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


BOTH = pytest.mark.parametrize("model", list(MODELS))


@BOTH
def test_excess_helium_loads_the_cable_more_and_breaks_it_sooner(model):
    diags = simulate(
        "launch", [90.0, 90.0], [5.0, 5.0], helium_ratio=[1.0, 1.5], t_end=4400.0, model=model
    )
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


@BOTH
def test_slower_winch_drifts_farther_before_40000_ft(model):
    rates = [2.5, 5.0, 10.0]
    diags = simulate("launch", [75.0] * 3, rates, z_stop_ft=40_000.0, model=model)
    x = series(diags, "downrange") / FT
    x40 = [value_at_altitude(diags, x, i, 40_000.0) for i in range(3)]
    assert x40[0] > x40[1] > x40[2], f"downrange at 40,000 ft for {rates} m/s: {x40} ft"
    assert x40[0] > 1.4 * x40[2], x40


@BOTH
def test_90_percentile_launch_breaks_at_the_winch_75_does_not(model):
    diags = simulate("launch", [75.0, 90.0], [5.0, 5.0], t_end=6000.0, model=model)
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


@BOTH
def test_95_percentile_wind_holds_the_balloon_lower_at_full_length(model):
    n, rule = MODELS[model]
    cfg = SystemConfig.paper(75.0, n_links=n, load_rule=rule)
    sim = Simulator(cfg)
    idx = np.array([sim.register_wind(WindProfile.summer_i(p)) for p in (75.0, 95.0)])
    state = sim.equilibrium(np.full(2, cfg.drum_capacity_m), wind_index=idx)
    z = sim.diagnostics(state).altitude / FT
    assert z[0] > 98_000.0, f"75 %: {z[0]:.0f} ft at full length"
    assert z[1] < z[0] - 10_000.0, f"95 % {z[1]:.0f} ft vs 75 % {z[0]:.0f} ft"
    # Launched at 5 m/s the 95 % balloon never gets above the jet, even with all cable out.
    diags = simulate("launch", [95.0], [5.0], t_end=8000.0, model=model)
    z_dyn = series(diags, "altitude")[:, 0] / FT
    assert diags[-1].cable_length[0] >= cfg.drum_capacity_m - 1e-6
    assert z_dyn.max() < 45_000.0, f"95 % at 5 m/s: up to {z_dyn.max():.0f} ft"


def test_valving_keeps_a_slow_90_percentile_retrieval_within_strength_only_at_n3():
    """Valving 20 % of the helium: in the paper's model the slow 90 % retrieval stays within
    strength where the unvalved one breaks; at N = 20 both break and the valved one peaks
    higher (the valved balloon sinks into the jet with most of the cable out)."""
    peaks = {}
    for model in MODELS:
        diags = simulate(
            "retrieval", [90.0, 90.0], [1.0, 1.0], vent_fraction=[0.2, 0.0], model=model
        )
        peaks[model] = series(diags, "tension_ratio_peak").max(axis=0)
        vented = series(diags, "helium_vented_valve")[-1]
        he0 = diags[0].helium_mass
        assert vented[0] == pytest.approx(0.2 * he0[0], rel=1e-9), (vented, he0)
        if model == "paper":
            q_ret = series(diags, "dynamic_pressure")[:, 0].max() / PSF
            assert q_ret > 4.0, f"retrieval q max {q_ret:.2f} psf"
    p3, p20 = peaks["paper"], peaks["converged"]
    assert p3[0] < 1.0 <= p3[1], f"N = 3: peak T/S valved {p3[0]:.3f}, not valved {p3[1]:.3f}"
    assert 1.0 <= p20[1] < p20[0], f"N = 20: peak T/S valved {p20[0]:.3f}, not {p20[1]:.3f}"


@BOTH
def test_ten_mps_gives_the_flattest_and_lowest_q_up_to_40000_ft(model):
    rates = [5.0, 10.0, 15.0]
    diags = simulate("launch", [90.0] * 3, rates, z_stop_ft=40_000.0, model=model)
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


def test_each_batch_of_runs_says_when_it_starts_and_ends(capsys):
    """No silent wait: without a terminal (no bar) each batch prints a line as it starts and
    one with its wall time as it ends."""
    from tether_gym.paper.cases import build_cases, paper_config
    from tether_gym.paper.runner import Runner

    case = next(c for c in build_cases(True) if c.kind == "launch" and c.n_links == 3)
    Runner(paper_config(3), 20.0, True).run([case], "test batch")
    err = capsys.readouterr().err
    assert "  test batch: 1 runs ..." in err and "  test batch: done in " in err
