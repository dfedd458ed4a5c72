"""Finding 6: 50 % excess helium ascends faster, with higher tensions and dynamic pressures at
equal altitude, and reaches the cable's strength sooner (90 % wind)."""

from __future__ import annotations

import math

from .cases import EXCESS_HELIUM, FAST, STANDARD_RATE, launch
from .finding_common import CONV, both_models, model_specs, paper_tag
from .metrics import fmt, rounded
from .study import Model, Study, count_verdict, grid_table, higher_everywhere, pick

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
    res, v = both_models(st, _helium)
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
        "numbers": {"verdict_by_model": v, "models": model_specs(), **res},
        "summary": f"{sr:g} m/s, helium 1.0 vs {EXCESS_HELIUM:g}, {CONV}: "
        f"{_helium_line(res['converged'])}. {paper_tag(v)}: {_helium_line(res['paper'])}",
        "comment": "the extra lift pulls the balloon up more steeply (less drift) and loads "
        "the cable by the extra free lift at once; the cable at the winch reaches its "
        "strength lower down, while the balloon is still below the jet.",
    }
