"""Findings 2 and 3, launches at the standard rate in the 75/90/95 % winds: the ascent (and the
continuous cable's equilibrium branches that explain the 90 % case), and the tensions at the
winch and at the balloon."""

from __future__ import annotations

from .cases import (
    CONVERGED_RULE,
    EXTRA_FAST,
    FAST,
    JET_TOP_FT,
    PAPER_LOAD_RULE,
    SLOW,
    STANDARD_RATE,
    launch,
)
from .finding_common import CONV, PAPER, both_models, break_text, model_specs, paper_tag
from .metrics import fmt
from .study import Model, Study, branch_summary, count_verdict, final_altitude_text, pick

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
        f"75 % intact to {w[75.0]['max_altitude_ft']:,.0f} ft; 90 % {break_text(w[90.0])} (if it "
        f"held: final {final_altitude_text(w[90.0])}); 95 % {break_text(w[95.0])} (if it held: max "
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
    res, v = both_models(st, _ascent)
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
            "models": model_specs(),
            **res,
            "equilibrium_branches": br,
        },
        "summary": f"{sr:g} m/s, {CONV}: {_ascent_line(conv)}. {paper_tag(v)}: "
        f"{_ascent_line(paper)}",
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
    res, v = both_models(st, _tensions)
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
        "numbers": {"verdict_by_model": v, "models": model_specs(), **res},
        "summary": f"{sr:g} m/s, {CONV}: {_tensions_line(st.model('converged'))}. {paper_tag(v)}: "
        f"{_tensions_line(st.model('paper'))}",
        "comment": "the winch end of the tapered cable is its thinnest part once the cable is "
        "long; the tension there peaks while the balloon is in the jet.",
    }
