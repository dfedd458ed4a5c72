"""report.json and REPORT.md: the findings, the convergence table, the equilibrium branches,
every parameter of every case."""

from __future__ import annotations

import dataclasses
import json
import sys
import time
from pathlib import Path

from tether_gym.physics import SystemConfig, WindProfile
from tether_gym.units import FT, LBF

from .branches import equilibrium_branches
from .cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    EXCESS_HELIUM,
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    LAUNCH_HOLD_S,
    LAUNCH_START_M,
    MAX_HOLD_S,
    MODELS,
    PAPER_LOAD_RULE,
    RATE_STUDY_WIND,
    RETRIEVAL_END_M,
    RETRIEVAL_RATES,
    RETRIEVAL_STANDARD,
    SETTLE_TOL_M,
    SETTLE_WINDOW_S,
    SLOW,
    STANDARD_RATE,
    VENT_FRACTION,
    VERDICTS,
    Case,
    ft_per_min,
)
from .convergence import compact_table, convergence_rows, markdown_table
from .figures import (
    BRANCH_FIGURE,
    docs_for,
    fig_branches,
    fig_rate_sweep,
    fig_retrieval_rates,
    make_figures,
)
from .findings import findings
from .metrics import fmt, metrics, rounded
from .runner import dt_check, run_study
from .study import Study, branch_summary, quasi_static


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------
def system_parameters(cfg: SystemConfig) -> dict:
    b, t, w = cfg.balloon, cfg.tether, cfg.winch
    return {
        "constructor": f"SystemConfig.paper(wind_percentile=p, n_links={cfg.n_links}, "
        f"helium_ratio=h, load_rule={cfg.load_rule!r}) (documented defaults)",
        "balloon": {
            "design_volume_m3": rounded(b.design_volume_m3, 0),
            "design_volume_ft3": rounded(b.design_volume_m3 / FT**3, -3),
            "design_radius_m": rounded(b.design_radius_m, 2),
            "envelope_mass_kg": b.envelope_mass_kg,
            "payload_mass_kg": b.payload_mass_kg,
            "nominal_helium_kg": rounded(b.helium_mass_kg, 2),
            "drag_coefficient": b.drag_coefficient,
            "drag_model": b.drag_model,
            "added_mass_coefficient": b.added_mass_coefficient,
            "max_vent_rate_kg_s": b.max_vent_rate_kg_s,
            "harness_length_m": b.harness_length_m,
        },
        "tether": {
            "material": "glass-fibre/epoxy strand (the paper's 'Glastran'), " + t.name,
            "density_kg_m3": t.density_kg_m3,
            "ultimate_stress_pa": t.ultimate_stress_pa,
            "normal_drag_coefficient": t.normal_drag_coefficient,
            "tangential_drag_coefficient": t.tangential_drag_coefficient,
            "length_m": rounded(t.length_m, 1),
            "length_ft": rounded(t.length_m / FT, 0),
            "top_diameter_mm": rounded(float(t.diameter(0.0)) * 1e3, 3),
            "bottom_diameter_mm": rounded(float(t.diameter(t.length_m)) * 1e3, 3),
            "strength_top_lbf": rounded(float(t.strength(0.0)) / LBF, 0),
            "strength_bottom_lbf": rounded(float(t.strength(t.length_m)) / LBF, 0),
            "strength_top_N": rounded(float(t.strength(0.0)), 0),
            "strength_bottom_N": rounded(float(t.strength(t.length_m)), 0),
            "mass_kg": rounded(float(t.cumulative_mass(t.length_m)), 1),
            "design": "strength = 2 x static tension at equilibrium at 100,000 ft in the "
            "75-percentile Summer I wind (factor of safety 2)",
        },
        "winch": dataclasses.asdict(w) | {"drum_capacity_used_m": rounded(cfg.drum_capacity_m, 1)},
        "float_altitude_m": cfg.float_altitude_m,
        "gravity": cfg.gravity,
        "pitch_dof": cfg.pitch_dof,
        "integration": {
            "method": cfg.integrator,
            "max_substep_s": cfg.max_substep_s,
            "courant": cfg.courant,
            "drag_step_factor": cfg.drag_step_factor,
        },
    }


def wind_reconstruction() -> dict:
    from tether_gym.physics import wind as wind_mod

    w = WindProfile.summer_i(75.0)
    return {
        "method": "WindProfile.summer_i(p): the ERA5 reanalysis mid-summer percentile profile, "
        "used as tabulated, no scaling",
        "data": "ERA5 pressure-level reanalysis (u, v, geopotential; 37 levels; 0.25 deg grid), "
        "15 July and 15 August, all 24 hours, 1979-2019 (about 82 independent synoptic "
        "situations); scalar speed sqrt(u^2+v^2) percentiles p50/p75/p90/p95/p99",
        "site": "CONUS latitude row 40.0 N (site 'conus_lat_40.0'), pooled over all longitudes "
        "122 W - 71 W and all times",
        "why_this_site": "a mid-latitude site consistent with the paper's finding that the "
        "90-percentile wind defeats the balloon: the July jet near 12 km is about twice as "
        "strong at 40 N as at 32 N",
        "percentiles": "75, 90 and 95 are tabulated columns (exact); others interpolated in the "
        "normal quantile",
        "altitudes": f"{len(w.altitudes_m)} levels, {w.altitudes_m[0]:.0f} m to "
        f"{w.altitudes_m[-1]:.0f} m geometric; held constant below the lowest and above the "
        "highest level",
        "caveats": [
            "percentiles are marginal, per level: a p95 profile does not occur at all altitudes "
            "at once",
            "levels at >= 700 hPa (below about 3 km) are partly below terrain in the pooled box",
            "grid-box speeds, no gusts, no direction",
        ],
        "source": w.source,
        "data_files": "tether_gym/data/wind/era5_summer_percentiles.csv (see "
        "tether_gym/data/wind/README.md), from peterdsharpe/Wind_Analysis@773ac3f",
        "module": wind_mod.__name__,
        "speed_at_12_km_mps": {
            f"{p:g}": rounded(float(WindProfile.summer_i(p).speed(12_000.0)), 1)
            for p in (75, 90, 95)
        },
    }


def case_parameters(c: Case, cfg: SystemConfig, dt: float) -> dict:
    vent = (
        f"valve at up to {cfg.balloon.max_vent_rate_kg_s:g} kg/s from t = 0 until "
        f"{100 * c.vent_fraction:.0f} % of the helium at the start is vented, then closed"
        if c.vent_fraction > 0
        else "valve closed (ducts vent only above full volume)"
    )
    return {
        "key": c.key,
        "kind": c.kind,
        "extra": c.extra,
        "note": c.note,
        "wind": f"Summer I {c.wind:g} percentile",
        "wind_percentile": c.wind,
        "winch_rate_mps": c.rate if c.kind == "launch" else -c.rate,
        "winch_rate_ft_per_min": rounded(ft_per_min(c.rate) * (1 if c.kind == "launch" else -1), 1),
        "helium_ratio": c.helium_ratio,
        "helium_kg": rounded(c.helium_ratio * cfg.balloon.helium_mass_kg, 1),
        "vent_schedule": vent,
        "vent_fraction": c.vent_fraction,
        "n_links": c.n_links,
        "load_rule": c.load_rule,
        "dt_s": dt,
        "start": (
            f"static equilibrium at {LAUNCH_START_M:g} m of cable"
            if c.kind == "launch"
            else f"static equilibrium at the full length {cfg.drum_capacity_m:.0f} m"
        ),
        "start_length_m": LAUNCH_START_M if c.kind == "launch" else rounded(cfg.drum_capacity_m, 1),
        "end": (
            f"full length {cfg.drum_capacity_m:.0f} m, then held at least {LAUNCH_HOLD_S:g} s "
            f"and until settled (at most {MAX_HOLD_S:g} s)"
            if c.kind == "launch"
            else f"{RETRIEVAL_END_M:g} m of cable left"
        ),
    }


def _km(v) -> str:
    return "-" if v is None else f"{v / 1e3:.1f}"


def _branch_row(p: str, b: dict) -> str:
    if not b:
        return f"| {p} | - | - | - | - |"
    segs = "; ".join(
        f"{'stable' if s['stable'] else 'unstable'}: {_km(s['length_range_m'][0])}-"
        f"{_km(s['length_range_m'][1])} km, {s['altitude_range_ft'][0]:,.0f}-"
        f"{s['altitude_range_ft'][1]:,.0f} ft"
        for s in b["branches"]
    )
    three = b["three_equilibria_length_range_m"]
    three_s = "none" if three is None else f"{_km(three[0])}-{_km(three[1])}"
    return (
        f"| {p} % | {segs} | {three_s} | {_km(b['lower_end_length_m'])}, "
        f"{fmt(b['lower_altitude_at_end_ft'])}, {b['lower_max_winch_ratio']:.2f}, "
        f"{_km(b['lower_breaks_at_length_m'])} | {_km(b['upper_from_length_m'])}, "
        f"{fmt(b['upper_altitude_at_full_ft'])} |"
    )


def write_markdown(path: Path, report: dict) -> None:
    lines = [
        "# Reproduction of Doyle & Vorachek's tethered-balloon study",
        "",
        f"Mode: **{report['mode']}** (dt {report['dt_s']:g} s). Generated by "
        f"`scripts/reproduce_paper.py` in {report['runtime_s']:.0f} s.",
        "",
        f"Verdicts: the converged model ({report['verdict_model']}); finding 1, about the "
        f"number of links, compares {report['verdict_model_finding_1']}. The paper's model "
        "(N = 3, loads at the link centres) is beside the converged one in each finding's "
        "summary and numbers.",
    ]
    if report["mode"] == "quick":
        lines += [
            "",
            "> Quick mode: a reduced set of cases (2.5/5/10/15 m/s launches, retrieval at "
            "1 m/s only, dt 20 s). The verdicts below rest on that reduced set.",
        ]
    lines += [
        "",
        "## Findings",
        "",
        "| # | finding | verdict | key numbers |",
        "| --- | --- | --- | --- |",
    ]
    for f in report["findings"]:
        lines.append(f"| {f['id']} | {f['statement']} | **{f['verdict']}** | {f['summary']} |")
    lines += ["", "## Details of each finding", ""]
    for f in report["findings"]:
        lines += [
            f"### {f['id']}. {f['statement']}",
            "",
            f"Verdict: **{f['verdict']}**. Basis: {f['basis']}.",
            "",
            f"{f['comment']}",
            "",
            "```json",
            json.dumps(f["numbers"], indent=1),
            "```",
            "",
        ]
    lines += [
        "## Convergence of the N-link statics to the continuous cable",
        "",
        "Static equilibrium at the full cable"
        + ("" if report["mode"] == "quick" else " and at 20 km")
        + " in the 75 and 90 % winds: N-link (both load rules) minus the continuous cable "
        "(`tether_gym.paper.convergence`, also `scripts/convergence_table.py`). Short form, "
        "errors of the balloon's altitude / winch tension in %:",
        "",
        *compact_table(report["convergence"]),
        "",
        "Full table:",
        "",
        *markdown_table(report["convergence"]),
        "",
        "## Equilibrium branches",
        "",
        f"![equilibrium branches]({BRANCH_FIGURE})",
        "",
        "Static equilibria of the continuous cable against deployed length, found by "
        "parametrising them with the balloon's altitude (every branch), with the N-link "
        "equilibria started from the continuous cable's chords on each branch "
        "(`tether_gym.paper.branches`). Per wind:",
        "",
        "| wind | branches (stable?: length km, altitude ft) | three equilibria for L in km "
        "| lower branch: ends at km, top ft, max winch T/S, T/S = 1 at km "
        "| upper branch from km, altitude at full length ft |",
        "| --- | --- | --- | --- | --- |",
        *[_branch_row(p, b) for p, b in report["equilibrium_branches"].items()],
        "",
        "N-link solutions started from the chords of each branch (lowest branch first) that "
        "converged on it / lengths tried (the unstable branch is the middle one):",
        "",
        *[
            f"- {p} %: "
            + "; ".join(
                f"{m}: {', '.join(v)}" for m, v in b["n_link_solutions_on_each_branch"].items()
            )
            for p, b in report["equilibrium_branches"].items()
            if b
        ],
        "",
        "## Numerical check (the wind-profile launches with half the control interval)",
        "",
        "```json",
        json.dumps(report["numerical_check_half_dt"], indent=1),
        "```",
        "",
        "## Choices",
        "",
        *[f"- {k}: {v}" for k, v in report["choices"].items()],
        "",
        "## The Summer I winds (paper Fig. 7 is lost)",
        "",
        *[f"- {k}: {v}" for k, v in report["wind_reconstruction"].items()],
        "",
        "## System parameters (documented defaults, `SystemConfig.paper`)",
        "",
        "```json",
        json.dumps(report["system"], indent=1),
        "```",
        "",
        "## Cases",
        "",
        "| case | kind | extra | wind | rate m/s | ft/min | helium ratio | valving "
        "| model (rule, N) | dt s | peak T/S (if held) | broken (t s, alt ft, hinge) "
        "| max q psf (alt ft) | final alt ft | cable on the ground s |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- "
        "| --- |",
    ]
    for c in report["cases"]:
        r = c["results"]
        brk = "no"
        if r["broken"]:
            t_b, z_b, h_b = r["time_to_break_s"], r["break_altitude_ft"], r["break_hinge"]
            brk = f"yes ({t_b:,.0f} s, {z_b:,.0f}, {h_b})"
        lines.append(
            f"| {c['key']} | {c['kind']} | {fmt(c['extra'])} {c['note']} "
            f"| {c['wind_percentile']:g} | {c['winch_rate_mps']:g} "
            f"| {c['winch_rate_ft_per_min']:,.0f} | {c['helium_ratio']:g} "
            f"| {100 * c['vent_fraction']:.0f} % | {c['load_rule']}, {c['n_links']} "
            f"| {c['dt_s']:g} "
            f"| {r['peak_tension_ratio_if_cable_held']:.3f} | {brk} "
            f"| {r['max_dynamic_pressure_psf']:.2f} ({r['max_dynamic_pressure_altitude_ft']:,.0f}) "
            f"| {r['final_altitude_if_cable_held_ft']:,.0f}"
            f"{' (not settled)' if c['kind'] == 'launch' and not r.get('settled') else ''} "
            f"| {r['cable_grounded_s']:,.0f} |"
        )
    lines += [
        "",
        "Launches start from static equilibrium at "
        f"{LAUNCH_START_M:g} m of cable and pay out at a constant rate to the full length, then "
        f"hold at least {LAUNCH_HOLD_S:g} s, until settled (at most {MAX_HOLD_S:g} s). The "
        "simulator does not sever a cable that reaches its "
        "strength: the run goes on as if it held (dotted in the figures); results after a break "
        "are marked as such.",
        "",
        "## Figures",
        "",
        *[f"- `{name}`: {desc}" for name, desc in report["figures"].items()],
        "",
    ]
    path.write_text("\n".join(lines), encoding="utf-8")


def run(quick: bool = False, progress: bool | str = False) -> Study:
    """Run every case and the static computations; the findings are computed from the
    result (:func:`tether_gym.paper.findings.findings`)."""
    t0 = time.perf_counter()
    traces, info = run_study(quick, progress)
    m = {k: metrics(tr) for k, tr in traces.items()}
    qs = {"converged": quasi_static(info["cfg_converged"]), "paper": quasi_static(info["cfg3"])}
    t_static = time.perf_counter()
    branches = equilibrium_branches(
        n_top=80 if quick else 200, step=20.0 if quick else 10.0, n_lengths=16 if quick else 40
    )
    lengths = (0.0,) if quick else (0.0, 20_000.0)
    conv = convergence_rows(percentiles=(75.0, 90.0), lengths=lengths)
    info["static_wall_s"] = time.perf_counter() - t_static
    info["t0"] = t0
    return Study(traces, m, qs, quick, branches, conv, info)


def reproduce(
    out: Path, quick: bool = False, docs: Path | None = None, progress: bool | str = False
) -> dict:
    """Run the study, write report.json, REPORT.md and the figures into ``out`` (and the
    README figures into ``docs``); returns the report."""
    return write(run(quick, progress), out, docs)


def write(study: Study, out: Path, docs: Path | None = None) -> dict:
    """Compute the findings of a study and write report.json, REPORT.md and the figures."""
    out.mkdir(parents=True, exist_ok=True)
    if docs is not None:
        docs.mkdir(parents=True, exist_ok=True)
    traces, m, qs, quick = study.traces, study.m, study.qs, study.quick
    branches, conv, info = study.branches, study.convergence, study.info
    t0, static_wall = info.get("t0", time.perf_counter()), info.get("static_wall_s", 0.0)
    cfg3 = info["cfg3"]
    fnd = findings(study)
    for f in fnd:
        assert f["verdict"] in VERDICTS

    t_figs = time.perf_counter()
    figs = make_figures(out, docs, traces, quick)
    print(
        f"  figures: {len(figs)} written in {time.perf_counter() - t_figs:.0f} s", file=sys.stderr
    )
    fig_branches(out / BRANCH_FIGURE, branches, traces, docs_for(docs, BRANCH_FIGURE))
    figs[BRANCH_FIGURE] = (
        "static equilibria against deployed length, every branch (75/90/95 % winds), winch "
        "T/S along each, and the launches' paths over them"
    )
    model_of = {(rule, n): name for name, (n, rule) in MODELS.items()}
    sweep: dict[str, dict[float, dict[float, dict]]] = {}
    rrows = []
    for c in (tr.case for tr in traces.values()):
        model = model_of.get((c.load_rule, c.n_links))
        if model is None or c.note in ("link comparison", "model check"):
            continue
        if c.kind == "launch" and c.helium_ratio == 1.0 and c.wind in (75.0, 90.0):
            sweep.setdefault(model, {}).setdefault(c.wind, {})[c.rate] = m[c.key]
        elif c.kind == "retrieval":
            peak = m[c.key]["peak_tension_ratio_if_cable_held"]
            rrows.append(
                {"model": model, "wind": c.wind, "rate": c.rate, "vent_fraction": c.vent_fraction}
            )
            rrows[-1]["peak"] = peak
    fig_rate_sweep(out / "extra_rate_sweep.png", sweep)
    figs["extra_rate_sweep.png"] = (
        f"extra: peak tension/strength and max q up to 40,000 ft vs launch rate (N = "
        f"{CONVERGED_N}; N = 3, the paper's model, dashed)"
    )
    fig_retrieval_rates(out / "extra_retrieval_rates.png", rrows)
    figs["extra_retrieval_rates.png"] = (
        f"extra: retrieval peak tension/strength vs reel-in rate, valved or not (N = "
        f"{CONVERGED_N}; N = 3, the paper's model, dashed)"
    )

    choices = {
        "launch rates": f"slow {SLOW:g} m/s ({ft_per_min(SLOW):,.0f} ft/min), intermediate "
        f"{INTERMEDIATE:g} m/s ({ft_per_min(INTERMEDIATE):,.0f} ft/min), fast {FAST:g} m/s "
        f"({ft_per_min(FAST):,.0f} ft/min); extra {EXTRA_FAST:g} m/s "
        f"({ft_per_min(EXTRA_FAST):,.0f} ft/min, the winch's largest pay-out rate)",
        "standard launch rate": f"{STANDARD_RATE:g} m/s (the intermediate rate) for the "
        "wind-profile (Figs. 9-12), excess-helium (Figs. 17-20) and link (Figs. 5-6) studies: "
        "the paper implies the normal balloon breaks in the 90 % wind at that rate (Figs. 10, 18)",
        "rate-study wind": f"{RATE_STUDY_WIND:g} percentile in Figs. 13-16 (where the rate decides "
        "whether the cable holds); the same rates in the 75 % wind are in the report and in "
        "extra_rate_sweep.png",
        "retrieval rates": f"{'/'.join(f'{r:g}' for r in RETRIEVAL_RATES)} m/s "
        f"({'/'.join(f'{ft_per_min(r):.0f}' for r in RETRIEVAL_RATES)} ft/min), one order of "
        f"magnitude below the launch rates; Figs. 21-24 show {RETRIEVAL_STANDARD:g} m/s "
        "(1 m/s in quick mode)",
        "retrieval": f"from static equilibrium at the full length, valve open at up to 1 kg/s "
        f"from t = 0 until {100 * VENT_FRACTION:.0f} % of the helium at the start is gone, then "
        f"closed; reel in at a constant rate to {RETRIEVAL_END_M:g} m of cable",
        "launch": f"from static equilibrium at {LAUNCH_START_M:g} m of cable, constant pay-out to "
        f"the full length, then held (see 'holds')",
        "excess helium": f"helium ratio {EXCESS_HELIUM:g} (SystemConfig.paper(helium_ratio=1.5)); "
        "the tether is the same (designed with the nominal fill)",
        "links": f"every case runs with the converged model, N = {CONVERGED_N} with "
        f"load_rule={CONVERGED_RULE!r} (the library's default; its statics are within 0.1 % of "
        "the continuous cable, see the convergence table), and with the paper's model, N = 3 "
        f"with the loads at the link centres (load_rule={PAPER_LOAD_RULE!r}); the verdicts of "
        "findings 2-7 rest on the converged model, the paper's is reported beside it "
        "(numbers['paper'], verdict_by_model). Finding 1 is about N itself: N = 3/5/20 under both "
        "rules, its verdict under the paper's rule; N = 5 for the check of Figs. 5-6",
        "holds": f"a launch is held at the full length at least {LAUNCH_HOLD_S:g} s, then until "
        f"its altitude moved less than {SETTLE_TOL_M:g} m over the last {SETTLE_WINDOW_S:g} s "
        f"(settled), at most {MAX_HOLD_S:g} s; a final altitude of a hold that did not settle "
        "is reported as 'not settled'",
        "breaks": "a cable break is tension >= ultimate strength at any hinge during a step, "
        "tallied over the step's states before any out of lift and taking precedence over it "
        "(Diagnostics.broken, episode semantics v2); the model does not sever the cable, so a "
        "run goes on as if it held (dotted in the figures). Peaks, maxima and crossings are "
        "taken up to the break; keys ending in _if_cable_held cover the whole run including "
        "that continuation",
        "out of lift": "a run stops at the first step out of lift (Diagnostics.slack: a hinge in "
        "compression or the balloon down at the winch's level; the rigid links cannot represent "
        f"it); {sum(bool(x['out_of_lift']) for x in m.values())} of {len(m)} runs got there "
        "(out_of_lift in each case's results)",
        "cable on the ground": "the cable leaving the winch at or below the horizontal "
        "(Diagnostics.cable_grounded) is a flagged state that ends nothing: the model has no "
        "ground and goes on as if the cable hung free; cable_grounded_s in each case's results "
        "is the time it lasts (with when, the lengths and the lowest hinge meanwhile)",
        "batching": "one batch per chain model (load rule, N) and kind (launches, retrievals), "
        "with per-system winds and helium; a system leaves the batch at its own end",
    }
    report = {
        "paper": "Doyle, G. R. and Vorachek, J. J., Mathematical Model for the Ascent and "
        "Descent of a High-Altitude Tethered Balloon (Goodyear Aerospace, 1968)",
        "mode": "quick" if quick else "full",
        "dt_s": info["dt_s"],
        "runtime_s": 0.0,
        "simulation_wall_s": {k: round(v, 1) for k, v in info["wall_s"].items()},
        "units": "report numbers in ft, lbf, lb/ft^2, s unless the key says m, m/s, kg or N",
        "findings": fnd,
        "choices": choices,
        "wind_reconstruction": wind_reconstruction(),
        "system": {
            "n3": system_parameters(cfg3),
            "converged": system_parameters(info["cfg_converged"]),
            "n5_links": info["cfg5"].n_links,
        },
        "verdict_model": f"{CONVERGED_RULE}, N = {CONVERGED_N}",
        "verdict_model_finding_1": f"N = 3/5/20, {PAPER_LOAD_RULE} rule",
        "quasi_static_equilibrium": qs,
        "static_wall_s": round(static_wall, 1),
        "convergence": conv,
        "equilibrium_branches": {p: branch_summary(branches, float(p)) for p in branches},
        "numerical_check_half_dt": dt_check(traces, info["dt_check"], info["dt_s"]),
        "cases": [
            {**case_parameters(tr.case, cfg3, info["dt_s"]), "results": m[k]}
            for k, tr in traces.items()
        ],
        "figures": figs,
    }
    report["runtime_s"] = round(time.perf_counter() - t0, 1)
    (out / "report.json").write_text(json.dumps(report, indent=1), encoding="utf-8")
    write_markdown(out / "REPORT.md", report)
    return report
