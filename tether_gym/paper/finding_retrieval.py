"""Finding 7: retrieval needs slow winching and valved helium to stay within strength, and still
sees higher tensions and dynamic pressures than the launch in the same winds."""

from __future__ import annotations

import math

from .cases import (
    CONVERGED_RULE,
    INTERMEDIATE,
    JET_TOP_FT,
    PAPER_LOAD_RULE,
    RETRIEVAL_END_M,
    RETRIEVAL_RATES,
    RETRIEVAL_STANDARD,
    SLOW,
    STANDARD_RATE,
    VENT_FRACTION,
    launch,
    retrieval,
)
from .finding_common import CONV, both_models, model_specs, paper_tag
from .metrics import fmt
from .study import Model, Study, count_verdict, grid_table, pick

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
    res, v = both_models(st, _retrieval)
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
            "models": model_specs(),
            **res,
            "valved_1_mps_retrieval_in_90_by_model": model_check,
        },
        "summary": f"{CONV}: {_retrieval_line(conv, 90.0)}. {_retrieval_line(conv, 75.0)}. "
        f"{paper_tag(v)}: {_retrieval_line(paper, 90.0)}. Valved 1 m/s in the 90 % wind by model: "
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
