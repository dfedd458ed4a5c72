"""Finding 1: a three-link tether gives nearly the same trajectory and profiles as a five-link
one. Its verdict compares N = 3, 5 and 20 under the paper's load rule (the finding is about the
paper's choice of N); the converged model's load rule is beside it."""

from __future__ import annotations

from .cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    LAUNCH_HOLD_S,
    PAPER_LOAD_RULE,
    STANDARD_RATE,
    launch,
)
from .finding_common import CONV, PAPER
from .metrics import fmt, rounded
from .study import Study, link_check, link_comparison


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
