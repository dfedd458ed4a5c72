"""The seven findings of DESIGN.md: one function per finding, each returning its verdict, the
numbers it rests on (all computed here) and a one-line summary.

Every verdict is computed from the converged model (N = CONVERGED_N links, CONVERGED_RULE
loads); the same checks on the paper's own model (N = 3, loads at the link centres) are in
``numbers["paper"]`` and ``numbers["verdict_by_model"]``, and the summary gives them beside the
converged numbers. Finding 1 is about the number of links itself: its verdict compares N = 3, 5
and 20 under the paper's load rule, the converged model beside it."""

from __future__ import annotations

import math

from tether_gym.units import FT

from .cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    EXCESS_HELIUM,
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    JET_TOP_FT,
    LAUNCH_HOLD_S,
    MODEL_LABELS,
    MODELS,
    PAPER_LOAD_RULE,
    QUICK_SWEEP_RATES,
    RATE_STUDY_WIND,
    RETRIEVAL_END_M,
    RETRIEVAL_RATES,
    RETRIEVAL_STANDARD,
    SLOW,
    STANDARD_RATE,
    SWEEP_RATES,
    VENT_FRACTION,
    ft_per_min,
    launch,
    retrieval,
)
from .metrics import fmt, rounded
from .study import (
    Model,
    Study,
    branch_summary,
    by_model,
    count_verdict,
    final_altitude_text,
    grid_table,
    higher_everywhere,
    link_check,
    link_comparison,
    pick,
    quasi_static,
)

__all__ = ["FINDINGS", "Study", "branch_summary", "findings", "quasi_static"]

CONV, PAPER = MODEL_LABELS["converged"], MODEL_LABELS["paper"]


def _models() -> dict:
    return {name: f"{rule}, N = {n}" for name, (n, rule) in MODELS.items()}


def _tag(v: dict) -> str:
    """The paper's model's label, with its verdict where it differs from the converged one."""
    same = v["paper"] == v["converged"]
    return f"{PAPER} ({'same verdict' if same else 'verdict: ' + v['paper']})"


def _both(st: Study, fn) -> tuple[dict, dict]:
    """``fn(model)`` (a dict with a "verdict") per model, and the verdicts."""
    res = by_model(st, fn)
    return res, {k: r["verdict"] for k, r in res.items()}


def _brk(x: dict) -> str:
    return f"breaks at {x['break_altitude_ft']:,.0f} ft" if x["broken"] else "intact"


def _t(x) -> str:
    return "/".join(f"{v:.2f}" for v in x)


# --------------------------------------------------------------------------------------------
# 1. three vs five links
# --------------------------------------------------------------------------------------------
def finding_1(st: Study) -> dict:
    sr, mode = STANDARD_RATE, st.mode
    rules = (PAPER_LOAD_RULE, CONVERGED_RULE)
    checks = {f"{p:g}_{rule}": link_check(st, p, rule) for p in (75.0, 90.0) for rule in rules}
    ok = {
        rule: {p: checks[f"{p:g}_{rule}"]["nearly_the_same"] for p in (75.0, 90.0)}
        for rule in rules
    }

    def verdict(flags: dict) -> str:
        if all(flags.values()):
            return "reproduced"
        return "partly reproduced" if any(flags.values()) else "not reproduced"

    verdicts = {rule: verdict(flags) for rule, flags in ok.items()}
    # The paper's 3-link model against the converged one (not part of the verdict).
    vs_conv = {}
    for p in (75.0, 90.0):
        a, b = launch(p, sr), launch(p, sr, n_links=CONVERGED_N, rule=CONVERGED_RULE)
        lc = link_comparison(st.traces[a.key], st.traces[b.key], ())
        za = st.m[a.key]["final_altitude_if_cable_held_ft"]
        zb = st.m[b.key]["final_altitude_if_cable_held_ft"]
        vs_conv[f"{p:g}"] = {
            "max_position_difference_over_extent": lc[
                "max_position_difference_over_trajectory_extent"
            ],
            "final_altitude_ft": {"paper": za, "converged": zb},
            "final_altitude_difference_ft": rounded(za - zb, 0),
        }

    def line(c: dict) -> str:
        fz = "/".join(f"{v:,.0f}" for v in c["final_altitude_ft"].values())
        unsettled = [k for k, v in c["settled"].items() if not v]
        return (
            f"{c['wind']:g} % ({c['rule']}): positions 3 vs 5 within "
            f"{100 * c['max_position_difference_3_vs_5_over_extent']:.1f} % of the extent, "
            f"final altitude at N = 3/5/20 {fz} ft (spread {c['final_altitude_spread_ft']:,.0f}"
            f" ft{'; not settled: ' + ', '.join(unsettled) if unsettled else ''})"
        )

    def where(rule: str) -> str:
        holds = [f"{p:g} %" for p, v in ok[rule].items() if v]
        fails = [f"{p:g} %" for p, v in ok[rule].items() if not v]
        text = f"in the {' and '.join(holds)} wind" if holds else "in neither wind"
        if fails:
            c = checks[f"{fails[0].split()[0]}_{rule}"]
            text += (
                f", not in the {' and '.join(fails)} wind (final altitudes at N = 3/5/20 "
                f"spread over {c['final_altitude_spread_ft']:,.0f} ft, positions 3 vs 5 up to "
                f"{100 * c['max_position_difference_3_vs_5_over_extent']:.1f} % of the extent)"
            )
        return text

    after = {
        rule: "/".join(
            fmt(v)
            for v in checks[f"90_{rule}"][f"altitude_after_{LAUNCH_HOLD_S:g}_s_hold_ft"].values()
        )
        for rule in ok
    }
    vs = "; ".join(
        f"{p} % {v['final_altitude_ft']['paper']:,.0f} vs "
        f"{v['final_altitude_ft']['converged']:,.0f} ft (positions within "
        f"{100 * v['max_position_difference_over_extent']:.1f} % of the extent)"
        for p, v in vs_conv.items()
    )
    return {
        "id": 1,
        "statement": "A three-link tether gives nearly the same trajectory and profiles as a "
        "five-link one.",
        "verdict": verdicts[PAPER_LOAD_RULE],
        "basis": f"launches at {sr:g} m/s in the 75 and 90 % winds with N = 3, 5 and 20 under "
        f"the paper's load rule ({PAPER_LOAD_RULE!r}, the verdict: the finding is about the "
        f"paper's choice of N) and the converged model's ({CONVERGED_RULE!r}, beside it) "
        f"({mode}); 'nearly the same' = balloon positions of N = 3 and 5 at equal times, and "
        "the settled final altitudes at N = 3/5/20, within 5 % of the trajectory's extent",
        "numbers": {
            "by_wind_and_rule": checks,
            "nearly_the_same": {r: {f"{p:g}": v for p, v in f.items()} for r, f in ok.items()},
            "verdict_by_rule": verdicts,
            f"paper_model_vs_converged_{CONVERGED_RULE}_N{CONVERGED_N}": vs_conv,
        },
        "summary": "; ".join(line(c) for c in checks.values())
        + f". Verdict with {CONVERGED_RULE!r}: {verdicts[CONVERGED_RULE]}. Final altitude, "
        f"{PAPER} vs the converged model ({CONV}, {CONVERGED_RULE!r}): {vs}",
        "comment": (
            f"with the paper's load rule it holds {where(PAPER_LOAD_RULE)}; with the converged "
            f"model's it holds {where(CONVERGED_RULE)}. Final altitudes are taken once the hold "
            f"has settled; after the least hold of {LAUNCH_HOLD_S:g} s the 90 % balloons were at "
            f"{after[PAPER_LOAD_RULE]} ft ({PAPER_LOAD_RULE}) and {after[CONVERGED_RULE]} ft "
            f"({CONVERGED_RULE}) at N = 3/5/20. The settled 90 % altitudes are on the upper "
            "equilibrium branch, where the 3-link statics with the loads at the link centres are "
            "furthest from the continuous cable (convergence table)."
        ),
    }


# --------------------------------------------------------------------------------------------
# 2. ascent vs wind
# --------------------------------------------------------------------------------------------
KEYS2 = (
    "broken",
    "time_to_break_s",
    "break_altitude_ft",
    "max_altitude_ft",
    "max_altitude_if_cable_held_ft",
    "passes_jet_intact",
    "passes_jet_if_cable_held",
    "final_altitude_if_cable_held_ft",
    "final_downrange_if_cable_held_ft",
    "settled",
    "hold_s",
    "max_dynamic_pressure_altitude_ft",
    "break_length_m",
)


def _ascent(md: Model) -> dict:
    w = {p: md.L(p, STANDARD_RATE) for p in (75.0, 90.0, 95.0)}
    ok75 = (not w[75.0]["broken"]) and w[75.0]["max_altitude_ft"] >= 0.9 * 100_000
    stuck = {p: not w[p]["passes_jet_if_cable_held"] for p in (90.0, 95.0)}
    broke_in_jet = {
        p: w[p]["broken"] and w[p]["break_altitude_ft"] < JET_TOP_FT for p in (90.0, 95.0)
    }
    if ok75 and all(stuck.values()):
        v = "reproduced"
    elif ok75 and all(stuck[p] or broke_in_jet[p] for p in stuck):
        v = "partly reproduced"
    else:
        v = "not reproduced"
    other = {}
    for p, r in ((95.0, SLOW), (95.0, FAST), (90.0, SLOW), (90.0, FAST), (90.0, EXTRA_FAST)):
        if md.has(launch(p, r)):
            other[f"{p:g}_at_{r:g}_mps"] = pick(
                md.L(p, r),
                (
                    "broken",
                    "break_altitude_ft",
                    "passes_jet_intact",
                    "final_altitude_if_cable_held_ft",
                ),
            )
    return {
        "verdict": v,
        "checks": {
            "75_reaches_the_float_intact": ok75,
            "stays_below_the_jet_top_if_cable_held": {f"{p:g}": s for p, s in stuck.items()},
            "breaks_in_the_jet": {f"{p:g}": b for p, b in broke_in_jet.items()},
        },
        **{f"{p:g}": pick(w[p], KEYS2) for p in w},
        "other_rates": other,
        "static_equilibrium_at_full_length_ft": {
            p: q["equilibrium_altitude_at_full_length_ft"] for p, q in md.qs.items()
        },
    }


def _ascent_line(md: Model) -> str:
    w = {p: md.L(p, STANDARD_RATE) for p in (75.0, 90.0, 95.0)}
    return (
        f"75 % intact to {w[75.0]['max_altitude_ft']:,.0f} ft; 90 % {_brk(w[90.0])} (if it "
        f"held: final {final_altitude_text(w[90.0])}); 95 % {_brk(w[95.0])} (if it held: max "
        f"{w[95.0]['max_altitude_if_cable_held_ft']:,.0f} ft, final {final_altitude_text(w[95.0])})"
    )


def _branch_text(b: dict, x: dict, x3: dict) -> str:
    """Why the 90 % launch (x: converged, x3: the paper's model) does what it does, from the
    continuous cable's equilibrium branches b."""
    if not b:
        return ""
    sr = STANDARD_RATE
    lift = b["upper_from_length_m"] is not None
    held = b["lower_end_length_m"] >= b["full_length_m"] - 5.0
    reach = "to the full length" if held else f"to {b['lower_end_length_m'] / 1e3:.1f} km"
    text = (
        "The static equilibria (branch figure) explain it. "
        + (
            f"An equilibrium above the jet exists for every length from "
            f"{b['upper_from_length_m'] / 1e3:.1f} km of cable (the balloon has the lift: at "
            f"the full length it would float at {fmt(b['upper_altitude_at_full_ft'])} ft), "
            if lift
            else "No equilibrium above the jet exists at any length up to the full cable, "
        )
        + f"but the lowest branch, with the balloon held in the jet, goes on {reach} and tops "
        f"out at {fmt(b['lower_altitude_at_end_ft'])} ft"
        + (" (in the jet)" if b["lower_altitude_at_end_ft"] < JET_TOP_FT else "")
        + ". A launch that pays out on that branch rises only as the cable lengthens: its "
        "ceiling is set by the cable's length and the lowest branch, "
        + ("not by a lack of lift. " if lift else "and by the lift. ")
    )
    if b["lower_breaks_at_length_m"] is not None:
        text += (
            "On that branch the winch tension reaches the strength at "
            f"{b['lower_breaks_at_length_m'] / 1e3:.1f} km of cable."
        )
        if x["broken"]:
            text += (
                f" The {sr:g} m/s launch ({CONV}) breaks at {fmt(x.get('break_length_m'))} m "
                f"of cable and {fmt(x.get('break_altitude_ft'))} ft ({PAPER}: "
                f"{fmt(x3.get('break_altitude_ft'))} ft), in the jet; held intact it leaves the "
                f"lower branch and ends at {final_altitude_text(x)} ({PAPER}: "
                f"{final_altitude_text(x3)}), on the upper branch."
            )
    return text


def finding_2(st: Study) -> dict:
    sr = STANDARD_RATE
    res, v = _both(st, _ascent)
    conv, paper = st.model("converged"), st.model("paper")
    br = {p: branch_summary(st.branches, p) for p in (75.0, 90.0, 95.0)}
    c90, c95 = conv.L(90.0, sr), conv.L(95.0, sr)
    held95 = (
        "with an unbreakable cable the balloon stays on the lower branch of the static "
        "solutions, held in the jet with all the cable out"
        if not c95["passes_jet_if_cable_held"]
        else "with an unbreakable cable it would pass the jet"
    )
    return {
        "id": 2,
        "statement": "The balloon ascends in a 75-percentile wind but lacks the lift to pull "
        "through the high dynamic-pressure region of a 90- or 95-percentile wind.",
        "verdict": v["converged"],
        "basis": f"launches at the standard rate {sr:g} m/s in the 75/90/95 % winds "
        f"({st.mode}), the converged model ({CONV}, {CONVERGED_RULE!r}; the verdict) and the "
        f"paper's (N = 3, {PAPER_LOAD_RULE!r}) beside it; 'through the high-wind region' = "
        f"above {JET_TOP_FT:,.0f} ft (q peaks near 38,000 ft); the equilibrium branches of the "
        "continuous cable explain the 90 % case",
        "numbers": {
            "verdict_by_model": v,
            "models": _models(),
            **res,
            "equilibrium_branches": br,
        },
        "summary": f"{sr:g} m/s, {CONV}: {_ascent_line(conv)}. {_tag(v)}: {_ascent_line(paper)}",
        "comment": (
            f"({CONV} unless said) 75 %: the balloon climbs through the jet and reaches the "
            f"float altitude. 95 %: the cable breaks at {fmt(c95.get('break_altitude_ft'))} ft, "
            f"and {held95}. 90 %: the cable "
            + (
                f"breaks in the jet at {fmt(c90.get('break_altitude_ft'))} ft. "
                if c90["broken"]
                else "holds. "
            )
            + _branch_text(br[90.0], c90, paper.L(90.0, sr))
        ),
    }


# --------------------------------------------------------------------------------------------
# 3. tensions vs wind
# --------------------------------------------------------------------------------------------
KEYS3 = (
    "peak_tension_ratio_any_hinge",
    "peak_ratio_hinge",
    "peak_tension_ratio_if_cable_held",
    "peak_winch_tension_over_local_strength",
    "peak_winch_tension_lbf",
    "peak_balloon_tension_over_strength",
    "peak_balloon_tension_lbf",
    "balloon_end_strength_lbf",
    "broken",
    "time_to_break_s",
    "break_altitude_ft",
    "break_length_m",
    "break_hinge",
    "break_hinge_ratios",
)


def _tensions(md: Model) -> dict:
    w = {p: md.L(p, STANDARD_RATE) for p in (75.0, 90.0, 95.0)}
    w90, w75 = w[90.0], w[75.0]
    checks = {
        "breaks_at_winch_in_90": bool(w90["broken"] and w90.get("break_hinge") == 0),
        "75_not_seriously_stressed": bool(
            (not w75["broken"]) and w75["peak_tension_ratio_any_hinge"] < 0.75
        ),
        "balloon_end_within_strength_75_and_90": all(
            w[p]["peak_balloon_tension_over_strength"] < 1.0 for p in (75.0, 90.0)
        ),
    }
    return {
        "verdict": count_verdict(sum(checks.values()), 3, 2),
        "checks": checks,
        **{f"{p:g}": pick(w[p], KEYS3) for p in w},
    }


def _tensions_line(md: Model) -> str:
    w75, w90 = md.L(75.0, STANDARD_RATE), md.L(90.0, STANDARD_RATE)
    b90 = (
        f"breaks at hinge {w90.get('break_hinge')}"
        + (" (winch)" if w90.get("break_hinge") == 0 else "")
        + f" at {fmt(w90.get('time_to_break_s'))} s, {fmt(w90.get('break_altitude_ft'))} ft"
        if w90["broken"]
        else "does not break"
    )
    return (
        f"75 % peak T/S {w75['peak_tension_ratio_any_hinge']:.2f}; 90 % {b90} (T/S "
        f"{w90['peak_tension_ratio_if_cable_held']:.2f} if it held); balloon end "
        f"{w75['peak_balloon_tension_over_strength']:.2f} (75 %) and "
        f"{w90['peak_balloon_tension_over_strength']:.2f} (90 %) of its strength"
    )


def finding_3(st: Study) -> dict:
    sr = STANDARD_RATE
    res, v = _both(st, _tensions)
    return {
        "id": 3,
        "statement": "A launch in a 90-percentile wind breaks the tether at the winch; in a "
        "75-percentile wind the tether is not seriously stressed; tension at the balloon "
        "stays within strength in both.",
        "verdict": v["converged"],
        "basis": f"launches at {sr:g} m/s ({st.mode}), the converged model ({CONV}, "
        f"{CONVERGED_RULE!r}; the verdict) and the paper's (N = 3) beside it; 'not seriously "
        "stressed' = peak tension/strength < 0.75; hinge 0 is the winch, hinge N the top of the "
        "cable",
        "numbers": {"verdict_by_model": v, "models": _models(), **res},
        "summary": f"{sr:g} m/s, {CONV}: {_tensions_line(st.model('converged'))}. {_tag(v)}: "
        f"{_tensions_line(st.model('paper'))}",
        "comment": "the winch end of the tapered cable is its thinnest part once the cable is "
        "long; the tension there peaks while the balloon is in the jet.",
    }


# --------------------------------------------------------------------------------------------
# 4. slow winching
# --------------------------------------------------------------------------------------------
def _sweep_rates(md: Model) -> list[float]:
    rates = QUICK_SWEEP_RATES if md.st.quick else SWEEP_RATES
    return [r for r in rates if md.has(launch(90.0, r)) and md.has(launch(75.0, r))]


def _slow(md: Model) -> dict:
    rate_tab = {}
    for p in (75.0, 90.0):
        rate_tab[f"{p:g}"] = {}
        for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST):
            x = md.L(p, r)
            rate_tab[f"{p:g}"][f"{r:g}"] = {
                "ft_per_min": rounded(ft_per_min(r), 0),
                **pick(
                    x,
                    (
                        "downrange_at_30000_ft_ft",
                        "downrange_at_40000_ft_if_cable_held_ft",
                        "peak_tension_ratio_if_cable_held",
                        "broken",
                        "time_to_break_s",
                        "break_altitude_ft",
                        "break_hinge",
                    ),
                ),
                "max_downrange_if_cable_held_ft": rounded(md.T(launch(p, r)).x.max() / FT, 0),
            }
    t4 = rate_tab[f"{RATE_STUDY_WIND:g}"]
    three = [t4[f"{r:g}"] for r in (SLOW, INTERMEDIATE, FAST)]
    d30 = [x["downrange_at_30000_ft_ft"] for x in three]
    d40 = [x["downrange_at_40000_ft_if_cable_held_ft"] for x in three]
    drift = (
        all(v is not None for v in d30 + d40)
        and d30[0] > d30[1] > d30[2]
        and d40[0] > d40[1] > d40[2]
    )
    slow_breaks = bool(three[0]["broken"] and not three[2]["broken"])
    rates = _sweep_rates(md)
    slowest = min(rates)
    return {
        "verdict": count_verdict(sum((drift, slow_breaks)), 2, 1),
        "checks": {"slower_drifts_farther": drift, "slow_breaks_fast_does_not": slow_breaks},
        "by_wind_and_rate": rate_tab,
        "sweep_rates_mps": rates,
        "slowest_sweep_rate_without_break_mps": {
            f"{p:g}": min((r for r in rates if not md.L(p, r)["broken"]), default=None)
            for p in (75.0, 90.0)
        },
        "sweep_rates_that_break_mps": {
            f"{p:g}": [r for r in rates if md.L(p, r)["broken"]] for p in (75.0, 90.0)
        },
        "slowest_sweep_rate_mps": slowest,
        "peak_ratio_at_slowest_rate": {
            f"{p:g}": md.L(p, slowest)["peak_tension_ratio_if_cable_held"] for p in (75.0, 90.0)
        },
        "static_equilibria_max_winch_ratio_solver_branch": {
            p: q["max_winch_ratio_on_solver_branch"] for p, q in md.qs.items()
        },
    }


def _slow_line(md: Model, x: dict) -> str:
    def row(p: str) -> str:
        t = x["by_wind_and_rate"][p]
        rs = [f"{r:g}" for r in (SLOW, INTERMEDIATE, FAST)]
        return (
            "range at 40,000 ft "
            + "/".join(fmt(t[r]["downrange_at_40000_ft_if_cable_held_ft"]) for r in rs)
            + " ft, peak T/S "
            + _t(t[r]["peak_tension_ratio_if_cable_held"] for r in rs)
        )

    def brk(p: str) -> str:
        b = x["sweep_rates_that_break_mps"][p]
        if not b:
            s = x["slowest_sweep_rate_mps"]
            return f"never breaks (peak {x['peak_ratio_at_slowest_rate'][p]:.2f} at {s:g} m/s)"
        ok = x["slowest_sweep_rate_without_break_mps"][p]
        return f"breaks at {'/'.join(f'{r:g}' for r in b)} m/s (slowest without: {fmt(ok)})"

    ws = f"{RATE_STUDY_WIND:g}"
    other = "75" if ws == "90" else "90"
    return f"{ws} %: {row(ws)}, {brk(ws)}; {other} %: {row(other)}, {brk(other)}"


def finding_4(st: Study) -> dict:
    res, v = _both(st, _slow)
    c = res["converged"]
    ws = f"{RATE_STUDY_WIND:g}"
    b75, b90 = c["sweep_rates_that_break_mps"]["75"], c["sweep_rates_that_break_mps"][ws]
    slowest = c["slowest_sweep_rate_mps"]
    ok90 = c["slowest_sweep_rate_without_break_mps"][ws]
    return {
        "id": 4,
        "statement": "Slow winching holds the balloon back, so it drifts farther downrange "
        "before it leaves the high-wind region, and the winch tension can exceed the "
        "ultimate strength.",
        "verdict": v["converged"],
        "basis": f"launches at {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s (+{EXTRA_FAST:g} "
        f"extra, and a rate sweep for the slowest rate that holds) in the {RATE_STUDY_WIND:g} % "
        f"wind (Figs. 13-16) and the 75 % wind ({st.mode}), the converged model ({CONV}; the "
        "verdict) and the paper's (N = 3) beside it; drift = downrange where the balloon passes "
        "30,000 ft (before any break) and 40,000 ft (as if the cable held)",
        "numbers": {"verdict_by_model": v, "models": _models(), **res},
        "summary": f"{SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s, {CONV}: "
        f"{_slow_line(st.model('converged'), c)}. {_tag(v)}: "
        f"{_slow_line(st.model('paper'), res['paper'])}",
        "comment": (
            f"({CONV}) "
            + (
                f"the tension half holds only in the {ws} % wind: in the 75 % wind no rate down "
                f"to {slowest:g} m/s breaks the cable (peak "
                f"{c['peak_ratio_at_slowest_rate']['75']:.2f} of the strength at {slowest:g} "
                "m/s, rising slowly as the rate falls)"
                if not b75
                else f"in the 75 % wind the cable breaks at {'/'.join(f'{r:g}' for r in b75)} m/s"
            )
            + (
                f"; in the {ws} % wind every sweep rate below {fmt(ok90)} m/s breaks it, and "
                "the slower the rate the higher the overload"
                if b90 and ok90 is not None and all(r < ok90 for r in b90)
                else f"; in the {ws} % wind the rates that break it are "
                + ("/".join(f"{r:g}" for r in b90) or "none")
            )
            + ". The paper does not say which wind Figs. 13-16 used; if it was the 75 % wind, "
            "the tension half is not reproduced."
        ),
    }


# --------------------------------------------------------------------------------------------
# 5. intermediate rate and q
# --------------------------------------------------------------------------------------------
def _q_flat(md: Model) -> dict:
    q_tab = {
        f"{p:g}": {
            f"{r:g}": pick(
                md.L(p, r),
                (
                    "q_max_to_40000_ft_psf",
                    "q_min_2000_to_40000_ft_psf",
                    "q_std_over_mean_2000_to_40000_ft",
                    "broken",
                ),
            )
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        }
        for p in (75.0, 90.0)
    }

    def trend(p, triple):
        rows = [q_tab[f"{p:g}"][f"{r:g}"] for r in triple]
        qm = [r["q_max_to_40000_ft_psf"] for r in rows]
        cv = [r["q_std_over_mean_2000_to_40000_ft"] for r in rows]
        return bool(qm[1] < min(qm[0], qm[2]) and cv[1] < min(cv[0], cv[2]))

    main = {f"{p:g}": trend(p, (SLOW, INTERMEDIATE, FAST)) for p in (75.0, 90.0)}
    # The verdict rests on the stated slow/intermediate/fast rates only. The 15 m/s case was
    # added after seeing those results; its triple is reported as post hoc, never counted.
    extra = {f"{p:g}": trend(p, (INTERMEDIATE, FAST, EXTRA_FAST)) for p in (75.0, 90.0)}
    return {
        "verdict": "reproduced" if main[f"{RATE_STUDY_WIND:g}"] else "not reproduced",
        "by_wind_and_rate": q_tab,
        f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps": main,
        f"post_hoc_trend_with_{INTERMEDIATE:g}_{FAST:g}_{EXTRA_FAST:g}_mps": extra,
    }


def finding_5(st: Study) -> dict:
    res, v = _both(st, _q_flat)
    main_key = f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps"
    post_key = f"post_hoc_trend_with_{INTERMEDIATE:g}_{FAST:g}_{EXTRA_FAST:g}_mps"
    ws = f"{RATE_STUDY_WIND:g}"

    def qline(x: dict, p: str) -> str:
        t = x["by_wind_and_rate"][p]
        return ", ".join(
            f"{r:g}: {t[f'{r:g}']['q_max_to_40000_ft_psf']:.2f} "
            f"({t[f'{r:g}']['q_std_over_mean_2000_to_40000_ft']:.2f})"
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        )

    def shape(ok: bool) -> str:
        return "the middle rate is the flattest and lowest" if ok else "it is not"

    c, p3 = res["converged"], res["paper"]
    return {
        "id": 5,
        "statement": "An intermediate winching rate gives a nearly constant dynamic pressure "
        "up to about 40,000 ft, with a lower maximum than slower or faster rates.",
        "verdict": v["converged"],
        "basis": f"q from 2,000 ft to 40,000 ft (or the break) of the launches at the stated "
        f"slow/intermediate/fast rates {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s in the "
        f"{RATE_STUDY_WIND:g} % wind ({st.mode}), the converged model ({CONV}; the verdict) "
        "and the paper's (N = 3) beside it; 'nearly constant' = smallest std/mean of q over "
        f"that range. The {EXTRA_FAST:g} m/s case was added after seeing these results: its "
        "triple is shown, post hoc, and does not count towards the verdict",
        "numbers": {"verdict_by_model": v, "models": _models(), **res},
        "summary": f"q max up to 40,000 ft in psf (std/mean) by rate m/s, {CONV} - {ws} %: "
        f"{qline(c, ws)}; 75 %: {qline(c, '75')}. With the stated {SLOW:g}/{INTERMEDIATE:g}/"
        f"{FAST:g} m/s {shape(c[main_key][ws])} in the {ws} % wind; post hoc, with "
        f"{INTERMEDIATE:g}/{FAST:g}/{EXTRA_FAST:g} m/s {shape(c[post_key][ws])}. {_tag(v)}, "
        f"{ws} %: {qline(p3, ws)}",
        "comment": (
            f"with {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s the slow runs are pushed by the jet "
            "and the fast one is pulled up through it, so q max falls with the rate. The "
            f"{EXTRA_FAST:g} m/s case was added after these results were seen; with the triple "
            f"{INTERMEDIATE:g}/{FAST:g}/{EXTRA_FAST:g} m/s the middle rate is the flattest and "
            "lowest "
            + (
                " and ".join(f"at {k}" for k, x in ((CONV, c), (PAPER, p3)) if x[post_key][ws])
                or "in neither model"
            )
            + ", but choosing the rates after the results is not a reproduction, "
            "so the verdict uses the stated rates only."
        ),
    }


# --------------------------------------------------------------------------------------------
# 6. excess helium
# --------------------------------------------------------------------------------------------
GRID6 = (5_000.0, 10_000.0, 15_000.0, 20_000.0, 25_000.0, 30_000.0, 35_000.0)
KEYS6 = (
    "helium_start_kg",
    "time_to_20000_ft_s",
    "peak_tension_ratio_any_hinge",
    "peak_tension_ratio_if_cable_held",
    "peak_winch_tension_lbf",
    "peak_balloon_tension_lbf",
    "max_dynamic_pressure_psf",
    "broken",
    "time_to_break_s",
    "break_altitude_ft",
    "break_hinge",
    "helium_lost_ducts_kg",
)


def _helium(md: Model) -> dict:
    n6: dict = {}
    for r in (STANDARD_RATE, FAST):
        cases = ((1.0, launch(90.0, r)), (EXCESS_HELIUM, launch(90.0, r, EXCESS_HELIUM)))
        if not md.has(cases[1][1]):
            continue
        n6[f"{r:g}_mps"] = {
            f"helium_{h:g}": {**pick(md.M(c), KEYS6), "at_altitudes": grid_table(md.T(c), GRID6)}
            for h, c in cases
        }
    a = n6[f"{STANDARD_RATE:g}_mps"]["helium_1"]
    b = n6[f"{STANDARD_RATE:g}_mps"][f"helium_{EXCESS_HELIUM:g}"]
    ga, gb = a["at_altitudes"], b["at_altitudes"]
    tw_hi, n_common = higher_everywhere(gb, ga, "winch_tension_lbf")
    checks = {
        "ascends_faster": b["time_to_20000_ft_s"] < a["time_to_20000_ft_s"],
        "higher_winch_tension_at_equal_altitude": tw_hi,
        "higher_balloon_tension_at_equal_altitude": higher_everywhere(
            gb, ga, "balloon_tension_lbf"
        )[0],
        "higher_dynamic_pressure_at_equal_altitude": higher_everywhere(gb, ga, "q_psf")[0],
        "reaches_strength_sooner": bool(
            b["broken"] and (not a["broken"] or b["time_to_break_s"] < a["time_to_break_s"])
        ),
    }
    dq = [
        gb[g]["q_psf"] / ga[g]["q_psf"] - 1
        for g in ga
        if ga[g]["q_psf"] is not None and gb[g]["q_psf"] is not None
    ]
    return {
        "verdict": count_verdict(sum(checks.values()), len(checks), 3),
        "checks_at_standard_rate": checks,
        "altitudes_compared": n_common,
        "q_change_at_equal_altitude": [
            rounded(min(dq, default=math.nan)),
            rounded(max(dq, default=math.nan)),
        ],
        **n6,
    }


def _helium_line(x: dict) -> str:
    a = x[f"{STANDARD_RATE:g}_mps"]["helium_1"]
    b = x[f"{STANDARD_RATE:g}_mps"][f"helium_{EXCESS_HELIUM:g}"]
    lo, hi = x["q_change_at_equal_altitude"]
    q = "-" if lo is None else f"{100 * lo:+.0f} to {100 * hi:+.0f} %"
    return (
        f"20,000 ft at {fmt(a['time_to_20000_ft_s'])} vs {fmt(b['time_to_20000_ft_s'])} s; "
        f"break at {fmt(a.get('time_to_break_s'))} vs {fmt(b.get('time_to_break_s'))} s "
        f"({fmt(a.get('break_altitude_ft'))} vs {fmt(b.get('break_altitude_ft'))} ft); peak "
        f"winch tension {a['peak_winch_tension_lbf']:,.0f} vs {b['peak_winch_tension_lbf']:,.0f}"
        f" lbf, balloon {a['peak_balloon_tension_lbf']:,.0f} vs "
        f"{b['peak_balloon_tension_lbf']:,.0f} lbf; q at equal altitude {q}"
    )


def finding_6(st: Study) -> dict:
    res, v = _both(st, _helium)
    sr = STANDARD_RATE
    return {
        "id": 6,
        "statement": "50 percent excess helium ascends faster but with higher tensions and "
        "dynamic pressures, and reaches the ultimate cable strength sooner (90-percentile "
        "wind).",
        "verdict": v["converged"],
        "basis": f"90 % wind, helium ratio 1.0 vs {EXCESS_HELIUM:g}, at {sr:g} m/s (and "
        f"{FAST:g} m/s in the full run); tensions and q compared where both balloons pass "
        f"the same altitude with the cable intact ({st.mode}); the converged model ({CONV}; "
        "the verdict) and the paper's (N = 3) beside it",
        "numbers": {"verdict_by_model": v, "models": _models(), **res},
        "summary": f"{sr:g} m/s, helium 1.0 vs {EXCESS_HELIUM:g}, {CONV}: "
        f"{_helium_line(res['converged'])}. {_tag(v)}: {_helium_line(res['paper'])}",
        "comment": "the extra lift pulls the balloon up more steeply (less drift) and loads "
        "the cable by the extra free lift at once; the cable at the winch reaches its "
        "strength lower down, while the balloon is still below the jet.",
    }


# --------------------------------------------------------------------------------------------
# 7. retrieval
# --------------------------------------------------------------------------------------------
KEYS7 = (
    "peak_tension_ratio_any_hinge",
    "peak_tension_ratio_if_cable_held",
    "peak_winch_tension_lbf",
    "peak_winch_tension_over_local_strength",
    "peak_balloon_tension_lbf",
    "peak_balloon_tension_over_strength",
    "max_dynamic_pressure_psf",
    "max_dynamic_pressure_altitude_ft",
    "max_downrange_ft",
    "broken",
    "time_to_break_s",
    "break_altitude_ft",
    "break_hinge",
    "break_length_m",
    "helium_start_kg",
    "helium_vented_valve_kg",
    "duration_s",
    "out_of_lift",
    "cable_grounded_s",
    "cable_grounded_from_s",
    "cable_grounded_until_s",
    "cable_grounded_at_break",
    "lowest_hinge_while_grounded_ft",
)
GRID7 = (10_000.0, 20_000.0, 30_000.0, 35_000.0, 40_000.0, 50_000.0, 60_000.0, 80_000.0)


def _retrieval_rates(md: Model) -> tuple[list[float], list[float]]:
    """The slow retrieval rates and the launch rates at which this study has retrievals."""
    rr = [r for r in RETRIEVAL_RATES if md.has(retrieval(75.0, r))]
    return rr, [r for r in (SLOW, INTERMEDIATE) if md.has(retrieval(90.0, r))]


def _retrieval(md: Model) -> dict:
    sr = STANDARD_RATE
    rr, launch_rates = _retrieval_rates(md)
    R, L = md.R, md.L
    checks = {
        "slow_valved_retrievals_within_strength": all(
            not R(p, r)["broken"] for p in (75.0, 90.0) for r in rr
        ),
        "no_valving_gives_higher_tension": all(
            R(p, r, 0.0)["peak_tension_ratio_if_cable_held"]
            > R(p, r)["peak_tension_ratio_if_cable_held"]
            for p in (75.0, 90.0)
            for r in rr
        ),
        "no_valving_breaks_in_90": all(R(90.0, r, 0.0)["broken"] for r in rr),
        "valved_retrieval_at_every_launch_rate_breaks_in_90": all(
            R(90.0, r)["broken"] for r in launch_rates
        ),
        "dynamic_pressure_higher_than_launch": all(
            R(p, r)["max_dynamic_pressure_psf"] > L(p, sr)["max_dynamic_pressure_psf"]
            for p in (75.0, 90.0)
            for r in rr
        ),
        "peak_tension_ratio_higher_than_launch": all(
            R(p, r)["peak_tension_ratio_if_cable_held"]
            > L(p, sr)["peak_tension_ratio_if_cable_held"]
            for p in (75.0, 90.0)
            for r in rr
        ),
    }
    rshow = RETRIEVAL_STANDARD if RETRIEVAL_STANDARD in rr else rr[-1]
    return {
        "verdict": count_verdict(sum(checks.values()), len(checks), 3),
        "checks": checks,
        "retrieval": {
            f"{p:g}": {
                f"{r:g}_mps_vent_{vent:g}": pick(R(p, r, vent), KEYS7)
                for r in (*rr, *launch_rates)
                for vent in (VENT_FRACTION, 0.0)
                if md.has(retrieval(p, r, vent))
            }
            for p in (75.0, 90.0)
        },
        "launch_at_standard_rate": {f"{p:g}": pick(L(p, sr), KEYS7) for p in (75.0, 90.0)},
        "at_altitudes": {
            f"{p:g}": {
                f"retrieval_{rshow:g}_mps_vented": grid_table(md.T(retrieval(p, rshow)), GRID7),
                f"launch_{sr:g}_mps": grid_table(md.T(launch(p, sr)), GRID7),
            }
            for p in (75.0, 90.0)
        },
    }


def _retrieval_line(md: Model, p: float) -> str:
    rr, launch_rates = _retrieval_rates(md)

    def tr(x: dict) -> str:
        return f"{x['peak_tension_ratio_if_cable_held']:.2f}" + (" (breaks)" if x["broken"] else "")

    parts = [f"{r:g} m/s {tr(md.R(p, r))} valved / {tr(md.R(p, r, 0.0))} not" for r in rr]
    parts += [f"{r:g} m/s valved {tr(md.R(p, r))}" for r in launch_rates]
    lm = md.L(p, STANDARD_RATE)
    qr = max(md.R(p, r)["max_dynamic_pressure_psf"] for r in rr)
    ground = max(md.R(p, r)["cable_grounded_s"] for r in rr)
    return (
        f"{p:g} %: peak T/S "
        + ", ".join(parts)
        + f"; launch {lm['peak_tension_ratio_if_cable_held']:.2f}; q max {qr:.2f} vs launch "
        f"{lm['max_dynamic_pressure_psf']:.2f} psf"
        + (
            f"; the cable lies on the ground at the winch for up to {ground:,.0f} s"
            if ground
            else ""
        )
    )


def finding_7(st: Study) -> dict:
    res, v = _both(st, _retrieval)
    conv, paper = st.model("converged"), st.model("paper")
    rr, launch_rates = _retrieval_rates(conv)
    model_check = {}
    for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
        for n in (3, 5, 10, 20):
            key = retrieval(90.0, 1.0, n_links=n, rule=rule).key
            if key in st.m:
                model_check[f"{rule}_N{n}"] = pick(
                    st.m[key],
                    ("peak_tension_ratio_if_cable_held", "broken", "cable_grounded_s"),
                )
    c, p3 = res["converged"]["checks"], res["paper"]["checks"]

    def failed(ch: dict) -> str:
        return ", ".join(k.replace("_", " ") for k, ok in ch.items() if not ok) or "none"

    mc = "; ".join(
        f"{k.replace('_N', ' N = ')} {x['peak_tension_ratio_if_cable_held']:.2f}"
        f"{' (breaks)' if x['broken'] else ''}"
        for k, x in model_check.items()
    )
    g = conv.R(90.0, rr[-1])
    g0 = conv.R(90.0, rr[-1], 0.0)

    def at_break(x: dict) -> str:
        km = x.get("break_length_m", math.nan) / 1e3
        return (
            f"at {fmt(x.get('break_altitude_ft'))} ft with {km:.1f} km of cable out"
            if x["broken"]
            else "does not break"
        )

    def below(key: str, what: str) -> str:
        winds = [
            f"{p:g} %"
            for p in (75.0, 90.0)
            if any(conv.R(p, r)[key] <= conv.L(p, STANDARD_RATE)[key] for r in rr)
        ]
        return (
            f"The valved slow retrievals' {what} is not above the launch's in the "
            f"{' and '.join(winds)} wind ({CONV}). "
            if winds
            else ""
        )

    sinks = (
        f"At {CONV} the valved {rr[-1]:g} m/s retrieval in the 90 % wind breaks at hinge "
        f"{g.get('break_hinge')} {at_break(g)} (not valved: {at_break(g0)}): the valved balloon "
        "sinks into the jet with most of the cable still out. "
        if g["broken"]
        and (g.get("break_altitude_ft") or math.inf) < JET_TOP_FT
        and (not g0["broken"] or g0.get("break_length_m", 0) < g.get("break_length_m", 0))
        else ""
    )
    ground = (
        f"In the valved {rr[-1]:g} m/s retrieval in the 90 % wind ({CONV}) the cable lies on "
        f"the ground at the winch (Diagnostics.cable_grounded) for {g['cable_grounded_s']:,.0f} "
        f"s, from {fmt(g.get('cable_grounded_from_s'))} to "
        f"{fmt(g.get('cable_grounded_until_s'))} s, while the valved balloon sinks; the model "
        "has no ground and goes on as if the cable hung free"
        + (
            f" (its lowest hinge down to {fmt(g['lowest_hinge_while_grounded_ft'])} ft)"
            if (g.get("lowest_hinge_while_grounded_ft") or 0) < 0
            else ""
        )
        + (
            ", and the cable is off the ground again when it breaks."
            if g["broken"] and not g.get("cable_grounded_at_break")
            else "."
        )
        if g["cable_grounded_s"]
        else ""
    )
    return {
        "id": 7,
        "statement": "Retrieval needs winching an order of magnitude slower and 20 percent of "
        "the helium valved off to stay within strength, and still sees higher tensions and "
        "dynamic pressures than launch in the same winds.",
        "verdict": v["converged"],
        "basis": f"retrieval from equilibrium at full length to {RETRIEVAL_END_M:g} m at "
        f"{'/'.join(f'{r:g}' for r in rr)} m/s, valving {100 * VENT_FRACTION:.0f} % of the "
        "helium at the start (1 kg/s), vs no valving and vs reel-in at the launch rates "
        f"{'/'.join(f'{r:g}' for r in launch_rates)} m/s; compared with the launch at "
        f"{STANDARD_RATE:g} m/s in the same wind ({st.mode}). The verdict is the converged "
        f"model ({CONV}, {CONVERGED_RULE!r}); the paper's (N = 3, {PAPER_LOAD_RULE!r}) is "
        "beside it, and the valved 1 m/s retrieval in the 90 % wind under every model",
        "numbers": {
            "verdict_by_model": v,
            "models": _models(),
            **res,
            "valved_1_mps_retrieval_in_90_by_model": model_check,
        },
        "summary": f"{CONV}: {_retrieval_line(conv, 90.0)}. {_retrieval_line(conv, 75.0)}. "
        f"{_tag(v)}: {_retrieval_line(paper, 90.0)}. Valved 1 m/s in the 90 % wind by model: "
        f"{mc}",
        "comment": (
            f"parts not reproduced with the converged model: {failed(c)}; with the paper's: "
            f"{failed(p3)}. "
            + (
                ""
                if c["slow_valved_retrievals_within_strength"]
                else "With the converged chain the slow valved retrieval in the 90 % wind breaks "
                "the cable"
                + (
                    "; it holds only in the paper's 3-link model with the loads at the link "
                    "centres"
                    + (
                        f" (the valving lowers the peak tension there, raises it at {CONV}). "
                        if p3["no_valving_gives_higher_tension"]
                        and not c["no_valving_gives_higher_tension"]
                        else ". "
                    )
                    if p3["slow_valved_retrievals_within_strength"]
                    else ". "
                )
            )
            + sinks
            + (
                ""
                if c["valved_retrieval_at_every_launch_rate_breaks_in_90"]
                or not c["slow_valved_retrievals_within_strength"]
                else "An order of magnitude slower is not needed: the valved retrieval holds at "
                "a launch rate. "
            )
            + below("peak_tension_ratio_if_cable_held", "peak T/S")
            + below("max_dynamic_pressure_psf", "q max")
            + ground
        ),
    }


FINDINGS = (finding_1, finding_2, finding_3, finding_4, finding_5, finding_6, finding_7)


def findings(st: Study) -> list[dict]:
    """Every finding, in order."""
    return [f(st) for f in FINDINGS]
