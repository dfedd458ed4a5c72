"""The seven findings of DESIGN.md: one function per finding, each returning its verdict, the
numbers it rests on (all computed here) and a one-line summary."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, WindProfile
from tether_gym.units import FT, LBF, PSF

from .cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    EXCESS_HELIUM,
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    JET_TOP_FT,
    LAUNCH_HOLD_S,
    LAUNCH_START_M,
    LINK_COUNTS,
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
    Case,
    Trace,
    converged,
    ft_per_min,
    launch,
    retrieval,
)
from .metrics import _fmt, _r, at_altitudes


def quasi_static(cfg: SystemConfig, winds=(75.0, 90.0, 95.0), n: int = 60) -> dict:
    """Static equilibria along the launch, as ``Simulator.equilibrium`` finds them from a
    vertical cable: the largest tension/strength at the winch and where, and the altitude at
    the full length. Where two equilibria exist (balloon held in the jet, or above it) the
    solver may pick either, so this is not the lower branch that a slow launch follows."""
    sim = Simulator(cfg, batch_size=1)
    lengths = np.linspace(LAUNCH_START_M, cfg.drum_capacity_m, n)
    out = {}
    for p in winds:
        idx = sim.register_wind(WindProfile.summer_i(p))
        st = sim.equilibrium(lengths, wind_index=np.full(n, idx))
        d = sim.diagnostics(st)
        ratio = d.tensions[:, 0] / d.strengths[:, 0]
        i = int(np.argmax(ratio))
        out[f"{p:g}"] = {
            "max_winch_ratio_on_solver_branch": _r(ratio[i]),
            "at_length_m": _r(lengths[i], 0),
            "balloon_altitude_ft": _r(d.altitude[i] / FT, 0),
            "equilibrium_altitude_at_full_length_ft": _r(d.altitude[-1] / FT, 0),
            "equilibrium_downrange_at_full_length_ft": _r(d.downrange[-1] / FT, 0),
            "static_winch_ratio_at_full_length": _r(ratio[-1]),
        }
    return out


def link_comparison(tr3: Trace, tr5: Trace, times) -> dict:
    """Differences between the 3- and 5-link launches at equal times."""
    n = min(len(tr3.t), len(tr5.t))
    dz = np.abs(tr3.z[:n] - tr5.z[:n]) / FT
    dx = np.abs(tr3.x[:n] - tr5.x[:n]) / FT
    dist = np.hypot(dz, dx)
    rng = max(tr3.z.max(), tr3.x.max()) / FT
    prof = {}
    for t_s in times:
        i3 = int(np.argmin(np.abs(tr3.t - t_s)))
        i5 = int(np.argmin(np.abs(tr5.t - t_s)))
        # Distance of each 3-link hinge from the 5-link polyline.
        h3 = tr3.hinges[i3] / FT
        h5 = tr5.hinges[i5] / FT
        dmax = 0.0
        for pnt in h3:
            best = np.inf
            for a, b in itertools.pairwise(h5):
                ab = b - a
                u = np.clip(np.dot(pnt - a, ab) / np.dot(ab, ab), 0.0, 1.0)
                best = min(best, float(np.linalg.norm(pnt - (a + u * ab))))
            dmax = max(dmax, best)
        prof[f"{t_s:g}_s"] = {
            "balloon_3_links_ft": [_r(tr3.x[i3] / FT, 0), _r(tr3.z[i3] / FT, 0)],
            "balloon_5_links_ft": [_r(tr5.x[i5] / FT, 0), _r(tr5.z[i5] / FT, 0)],
            "max_hinge_offset_from_5_link_profile_ft": _r(dmax, 0),
            "cable_length_m": _r(tr3.length[i3], 0),
        }
    return {
        "max_position_difference_ft": _r(dist.max(), 0),
        "max_altitude_difference_ft": _r(dz.max(), 0),
        "max_range_difference_ft": _r(dx.max(), 0),
        "max_position_difference_over_trajectory_extent": _r(dist.max() / rng, 4),
        "peak_tension_ratio_3_links": _r(tr3.ratio_peak.max()),
        "peak_tension_ratio_5_links": _r(tr5.ratio_peak.max()),
        "profiles": prof,
    }


# --------------------------------------------------------------------------------------------
# Findings
# --------------------------------------------------------------------------------------------
def _pick(d: dict, keys) -> dict:
    return {k: d.get(k) for k in keys}


def _grid_table(tr: Trace, grid_ft) -> dict:
    """Winch tension, balloon tension (lbf) and q (psf) where the balloon passes each altitude."""
    tw = at_altitudes(tr, tr.tensions[:, 0] / LBF, grid_ft)
    tb = at_altitudes(tr, tr.tensions[:, -1] / LBF, grid_ft)
    q = at_altitudes(tr, tr.q / PSF, grid_ft)
    return {
        f"{g:.0f}_ft": {
            "winch_tension_lbf": _r(a, 0),
            "balloon_tension_lbf": _r(b, 0),
            "q_psf": _r(c),
        }
        for g, a, b, c in zip(grid_ft, tw, tb, q, strict=True)
    }


def _higher_everywhere(hi: dict, lo: dict, key: str) -> tuple[bool, int]:
    """Whether hi[key] > lo[key] at every altitude both reach (and how many they share)."""
    pairs = [
        (hi[g][key], lo[g][key]) for g in hi if hi[g][key] is not None and lo[g][key] is not None
    ]
    return bool(pairs) and all(a > b for a, b in pairs), len(pairs)


def _verdict(n_ok: int, n_all: int, partly_from: int) -> str:
    if n_ok == n_all:
        return "reproduced"
    return "partly reproduced" if n_ok >= partly_from else "not reproduced"


@dataclass
class Study:
    """What the findings are computed from."""

    traces: dict
    m: dict
    qs: dict
    quick: bool
    branches: dict = field(default_factory=dict)
    convergence: list = field(default_factory=list)
    info: dict = field(default_factory=dict)

    @property
    def mode(self) -> str:
        return "quick mode: reduced set, dt 20 s" if self.quick else "full run, dt 10 s"

    def L(self, p, r, he=1.0, n=3, rule=PAPER_LOAD_RULE):
        return self.m[launch(p, r, he, n, rule=rule).key]

    def R(self, p, r, vent=VENT_FRACTION, n=3, rule=PAPER_LOAD_RULE):
        return self.m[retrieval(p, r, vent, n_links=n, rule=rule).key]

    def C(self, case: Case) -> dict:
        """Metrics of the case with the converged model."""
        return self.m[converged(case).key]

    def unpack(self):
        return self.L, self.R, self.m, self.traces, self.qs, STANDARD_RATE, self.mode, self.quick


def _final(x: dict) -> str:
    """Final altitude of a launch held at full length: the number, or "not settled"."""
    z = x.get("final_altitude_if_cable_held_ft")
    if x.get("settled"):
        return f"{z:,.0f} ft"
    return f"not settled ({z:,.0f} ft after a {x.get('hold_s', 0):,.0f} s hold)"


def link_check(st: Study, p: float, rule: str) -> dict:
    """N = 3 against N = 5 (positions at equal times) and the final altitudes at N = 3/5/20."""
    sr = STANDARD_RATE
    tr = {n: st.traces[launch(p, sr, n_links=n, rule=rule).key] for n in LINK_COUNTS}
    lc = link_comparison(tr[3], tr[5], (500, 1000, 1500))
    fin = {n: st.m[launch(p, sr, n_links=n, rule=rule).key] for n in LINK_COUNTS}
    z = [fin[n]["final_altitude_if_cable_held_ft"] for n in LINK_COUNTS]
    extent = max(float(t.z.max()) for t in tr.values()) / FT
    spread = max(z) - min(z)
    rel = lc["max_position_difference_over_trajectory_extent"]
    return {
        "wind": p,
        "rule": rule,
        "max_position_difference_3_vs_5_ft": lc["max_position_difference_ft"],
        "max_position_difference_3_vs_5_over_extent": rel,
        "final_altitude_ft": {f"N={n}": fin[n]["final_altitude_if_cable_held_ft"] for n in fin},
        f"altitude_after_{LAUNCH_HOLD_S:g}_s_hold_ft": {
            f"N={n}": fin[n].get("altitude_after_least_hold_ft") for n in fin
        },
        "hold_s": {f"N={n}": fin[n].get("hold_s") for n in fin},
        "settled": {f"N={n}": fin[n].get("settled") for n in fin},
        "final_altitude_spread_ft": _r(spread, 0),
        "final_altitude_spread_over_extent": _r(spread / extent, 4),
        "peak_tension_ratio": {f"N={n}": fin[n]["peak_tension_ratio_if_cable_held"] for n in fin},
        "nearly_the_same": bool(rel < 0.05 and spread / extent < 0.05),
        "profiles_3_vs_5": lc["profiles"],
    }


def finding_1(st: Study) -> dict:
    sr, mode = STANDARD_RATE, st.mode
    # 1. three vs five links ----------------------------------------------------------------
    checks = {
        f"{p:g}_{rule}": link_check(st, p, rule)
        for p in (75.0, 90.0)
        for rule in (PAPER_LOAD_RULE, CONVERGED_RULE)
    }
    ok = {
        rule: {p: checks[f"{p:g}_{rule}"]["nearly_the_same"] for p in (75.0, 90.0)}
        for rule in (PAPER_LOAD_RULE, CONVERGED_RULE)
    }

    def verdict(flags: dict) -> str:
        if all(flags.values()):
            return "reproduced"
        return "partly reproduced" if any(flags.values()) else "not reproduced"

    verdicts = {rule: verdict(flags) for rule, flags in ok.items()}
    v1 = verdicts[PAPER_LOAD_RULE]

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
            _fmt(v)
            for v in checks[f"90_{rule}"][f"altitude_after_{LAUNCH_HOLD_S:g}_s_hold_ft"].values()
        )
        for rule in ok
    }
    return {
        "id": 1,
        "statement": "A three-link tether gives nearly the same trajectory and profiles as a "
        "five-link one.",
        "verdict": v1,
        "basis": f"launches at {sr:g} m/s in the 75 and 90 % winds with N = 3, 5 and 20 under "
        f"the paper's load rule ({PAPER_LOAD_RULE!r}, the verdict) and the current default "
        f"({CONVERGED_RULE!r}, beside it) ({mode}); 'nearly the same' = balloon positions of "
        "N = 3 and 5 at equal times, and the settled final altitudes at N = 3/5/20, within 5 % "
        "of the trajectory's extent",
        "numbers": {
            "by_wind_and_rule": checks,
            "nearly_the_same": {r: {f"{p:g}": v for p, v in f.items()} for r, f in ok.items()},
            "verdict_by_rule": verdicts,
        },
        "summary": "; ".join(line(c) for c in checks.values())
        + f". Verdict with {CONVERGED_RULE!r}: {verdicts[CONVERGED_RULE]}",
        "comment": (
            f"with the paper's model it holds {where(PAPER_LOAD_RULE)}; with the current "
            f"defaults it holds {where(CONVERGED_RULE)}. Final altitudes are taken once the hold "
            f"has settled; after the least hold of {LAUNCH_HOLD_S:g} s the 90 % balloons were at "
            f"{after[PAPER_LOAD_RULE]} ft ({PAPER_LOAD_RULE}) and {after[CONVERGED_RULE]} ft "
            f"({CONVERGED_RULE}) at N = 3/5/20. The settled 90 % altitudes are on the upper "
            "equilibrium branch, where the 3-link statics with the loads at the link centres are "
            "furthest from the continuous cable (convergence table)."
        ),
    }


def finding_2(st: Study) -> dict:
    L, _R, m, _traces, qs, sr, mode, _quick = st.unpack()
    # 2. ascent vs wind ---------------------------------------------------------------------
    w = {p: L(p, sr) for p in (75.0, 90.0, 95.0)}
    ok75 = (not w[75.0]["broken"]) and w[75.0]["max_altitude_ft"] >= 0.9 * 100_000
    stuck = {p: not w[p]["passes_jet_if_cable_held"] for p in (90.0, 95.0)}
    broke_in_jet = {
        p: w[p]["broken"] and w[p]["break_altitude_ft"] < JET_TOP_FT for p in (90.0, 95.0)
    }
    if ok75 and all(stuck.values()):
        v2 = "reproduced"
    elif ok75 and all(stuck[p] or broke_in_jet[p] for p in stuck):
        v2 = "partly reproduced"
    else:
        v2 = "not reproduced"
    keys2 = (
        "broken",
        "time_to_break_s",
        "break_altitude_ft",
        "max_altitude_ft",
        "passes_jet_intact",
        "passes_jet_if_cable_held",
        "final_altitude_if_cable_held_ft",
        "final_downrange_if_cable_held_ft",
        "max_dynamic_pressure_altitude_ft",
        "break_length_m",
    )
    nums2: dict = {f"{p:g}": _pick(w[p], keys2) for p in w}
    other = {}
    for p, r in ((95.0, SLOW), (95.0, FAST), (90.0, SLOW), (90.0, FAST), (90.0, EXTRA_FAST)):
        key = launch(p, r).key
        if key in m:
            other[f"{p:g}_at_{r:g}_mps"] = _pick(
                m[key],
                (
                    "broken",
                    "break_altitude_ft",
                    "passes_jet_intact",
                    "final_altitude_if_cable_held_ft",
                ),
            )
    nums2["other_rates"] = other
    nums2["static_equilibrium_at_full_length_ft"] = {
        p: qs[p]["equilibrium_altitude_at_full_length_ft"] for p in qs
    }
    conv = {f"{p:g}": _pick(st.C(launch(p, sr)), (*keys2, "settled", "hold_s")) for p in w}
    nums2[f"converged_{CONVERGED_RULE}_N{CONVERGED_N}"] = conv
    br = {p: branch_summary(st.branches, p) for p in (75.0, 90.0, 95.0)}
    nums2["equilibrium_branches"] = br
    b90 = w[90.0].get("break_altitude_ft")
    b95 = w[95.0].get("break_altitude_ft")

    def brk(x):
        return f"breaks at {x['break_altitude_ft']:,.0f} ft" if x["broken"] else "intact"

    b = br[90.0]
    if b:
        lift = b["upper_from_length_m"] is not None
        lower_in_jet = b["lower_altitude_at_end_ft"] < JET_TOP_FT
        held = b["lower_end_length_m"] >= b["full_length_m"] - 5.0
        reach = "to the full length" if held else f"to {b['lower_end_length_m'] / 1e3:.1f} km"
        explain = (
            "90 %: the static equilibria (branch figure) explain it. "
            + (
                f"An equilibrium above the jet exists for every length from "
                f"{b['upper_from_length_m'] / 1e3:.1f} km of cable (the balloon has the lift: at "
                f"the full length it would float at {_fmt(b['upper_altitude_at_full_ft'])} ft), "
                if lift
                else "No equilibrium above the jet exists at any length up to the full cable, "
            )
            + (
                f"but the lowest branch, with the balloon held in the jet, goes on {reach}"
                f" and tops out at {_fmt(b['lower_altitude_at_end_ft'])} ft"
                + (" (in the jet)" if lower_in_jet else "")
                + ". A launch that pays out on that branch rises only as the cable lengthens: "
                "its ceiling is set by the cable's length and the lowest branch, "
                + ("not by a lack of lift. " if lift else "and by the lift. ")
            )
            + (
                f"On that branch the winch tension reaches the strength at "
                f"{b['lower_breaks_at_length_m'] / 1e3:.1f} km of cable."
                if b["lower_breaks_at_length_m"] is not None
                else ""
            )
        )
        x = w[90.0]
        if x["broken"] and b["lower_breaks_at_length_m"] is not None:
            explain += (
                f" The {sr:g} m/s launch (N = 3) breaks at {_fmt(x.get('break_length_m'))} m of "
                f"cable and {_fmt(x.get('break_altitude_ft'))} ft, in the jet; held intact it "
                f"leaves the lower branch and ends at {_final(x)} (N = {CONVERGED_N}: "
                f"{_final(conv['90'])}), on the upper branch."
            )
    else:
        explain = ""
    c90, c95 = conv["90"], conv["95"]
    return {
        "id": 2,
        "statement": "The balloon ascends in a 75-percentile wind but lacks the lift to pull "
        "through the high dynamic-pressure region of a 90- or 95-percentile wind.",
        "verdict": v2,
        "basis": f"launches at the standard rate {sr:g} m/s in the 75/90/95 % winds ({mode}), "
        f"paper's model (N = 3, {PAPER_LOAD_RULE!r}), converged model (N = {CONVERGED_N}, "
        f"{CONVERGED_RULE!r}) beside; 'through the high-wind region' = above "
        f"{JET_TOP_FT:,.0f} ft (q peaks near 38,000 ft); the equilibrium branches of the "
        "continuous cable explain the 90 % case",
        "numbers": nums2,
        "summary": f"{sr:g} m/s, N = 3: 75 % intact to {w[75.0]['max_altitude_ft']:,.0f} ft; 90 % "
        f"{brk(w[90.0])} (if it held: final {_final(w[90.0])}); 95 % {brk(w[95.0])} "
        f"(if it held: max {w[95.0]['max_altitude_if_cable_held_ft']:,.0f} ft, final "
        f"{_final(w[95.0])}). N = {CONVERGED_N}: 90 % {brk(c90)}, final {_final(c90)}; 95 % "
        f"{brk(c95)}, final {_final(c95)}",
        "comment": (
            "75 %: the balloon climbs through the jet and reaches the float altitude. 95 %: "
            f"the cable breaks at {_fmt(b95)} ft, and with an unbreakable cable the balloon "
            "stays on the lower branch of the static solutions, held in the jet with all the "
            "cable out. 90 %: the cable breaks in the jet "
            f"at {_fmt(b90)} ft. " + explain
        ),
    }


def branch_summary(branches: dict, p: float) -> dict:
    """The numbers of the continuous cable's equilibrium branches in one wind (paper units)."""
    b = branches.get(f"{p:g}")
    if not b:
        return {}
    segs = b["continuous"]
    full = b["full_length_m"]
    lower = segs[0]
    upper = segs[-1] if len(segs) > 1 and segs[-1]["stable"] else None
    ratio = np.array(lower["winch_ratio"])
    ls = np.array(lower["length_m"])
    over = np.flatnonzero(ratio >= 1.0)
    at_full = {
        ("stable" if f["stable"] else "unstable") + f"_{f['branch']}": {
            "altitude_ft": _r(f["balloon_altitude_m"] / FT, 0),
            "winch_ratio": _r(f["winch_ratio"]),
        }
        for f in b["at_full_length"]
    }
    three = b["three_equilibria_length_range_m"]
    return {
        "branches": [
            {
                "stable": s["stable"],
                "length_range_m": [_r(v, 0) for v in s["length_range_m"]],
                "altitude_range_ft": [
                    _r(min(s["balloon_altitude_m"]) / FT, 0),
                    _r(max(s["balloon_altitude_m"]) / FT, 0),
                ],
            }
            for s in segs
        ],
        "three_equilibria_length_range_m": None if three is None else [_r(v, 0) for v in three],
        "full_length_m": _r(full, 0),
        "lower_end_length_m": _r(lower["length_range_m"][1], 0),
        "lower_altitude_at_end_ft": _r(max(lower["balloon_altitude_m"]) / FT, 0),
        "lower_max_winch_ratio": _r(ratio.max()),
        "lower_breaks_at_length_m": _r(float(ls[over[0]]), 0) if over.size else None,
        "upper_from_length_m": None if upper is None else _r(upper["length_range_m"][0], 0),
        "upper_altitude_at_full_ft": None
        if upper is None or upper["length_range_m"][1] < full - 5.0
        else _r(float(np.interp(full, upper["length_m"], upper["balloon_altitude_m"])) / FT, 0),
        "at_full_length": at_full,
        "n_link_solutions_on_each_branch": {
            model: [
                f"{sum(q['on_branch'] for q in seg['points'])}/{len(seg['points'])}"
                for seg in segs_nl
            ]
            for model, segs_nl in b["n_link"].items()
        },
    }


def finding_3(st: Study) -> dict:
    L, _R, _m, _traces, _qs, sr, mode, _quick = st.unpack()
    w = {p: L(p, sr) for p in (75.0, 90.0, 95.0)}
    # 3. tensions vs wind -------------------------------------------------------------------
    w90, w75 = w[90.0], w[75.0]
    at_winch = w90["broken"] and w90.get("break_hinge") == 0
    not_serious = (not w75["broken"]) and w75["peak_tension_ratio_any_hinge"] < 0.75
    top_ok = all(w[p]["peak_balloon_tension_over_strength"] < 1.0 for p in (75.0, 90.0))
    v3 = _verdict(sum((at_winch, not_serious, top_ok)), 3, 2)
    keys3 = (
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
    c75, c90 = st.C(launch(75.0, sr)), st.C(launch(90.0, sr))
    conv3 = {f"{p:g}": _pick(st.C(launch(p, sr)), keys3) for p in (75.0, 90.0, 95.0)}
    conv_line = (
        f"; N = {CONVERGED_N} ({CONVERGED_RULE}): 75 % peak T/S "
        f"{c75['peak_tension_ratio_any_hinge']:.2f}; 90 % "
        + (
            f"breaks at hinge {c90.get('break_hinge')} at {_fmt(c90.get('break_altitude_ft'))} ft"
            if c90["broken"]
            else "does not break"
        )
        + f"; balloon end {c75['peak_balloon_tension_over_strength']:.2f} / "
        f"{c90['peak_balloon_tension_over_strength']:.2f}"
    )
    return {
        "id": 3,
        "statement": "A launch in a 90-percentile wind breaks the tether at the winch; in a "
        "75-percentile wind the tether is not seriously stressed; tension at the balloon "
        "stays within strength in both.",
        "verdict": v3,
        "basis": f"launches at {sr:g} m/s ({mode}); 'not seriously stressed' = peak "
        "tension/strength < 0.75; hinge 0 is the winch, hinge N the top of the cable",
        "numbers": {
            "checks": {
                "breaks_at_winch_in_90": at_winch,
                "75_not_seriously_stressed": not_serious,
                "balloon_end_within_strength_75_and_90": top_ok,
            },
            **{f"{p:g}": _pick(w[p], keys3) for p in (75.0, 90.0, 95.0)},
            f"converged_{CONVERGED_RULE}_N{CONVERGED_N}": conv3,
        },
        "summary": f"N = 3, {sr:g} m/s: 75 % peak T/S {w75['peak_tension_ratio_any_hinge']:.2f}; "
        f"90 % breaks at hinge {w90.get('break_hinge')} (winch) at "
        f"{_fmt(w90.get('time_to_break_s'))} s, {_fmt(w90.get('break_altitude_ft'))} ft "
        f"(T/S {w90['peak_tension_ratio_if_cable_held']:.2f} if it held); balloon end "
        f"{w75['peak_balloon_tension_over_strength']:.2f} (75 %) and "
        f"{w90['peak_balloon_tension_over_strength']:.2f} (90 %) of its strength" + conv_line,
        "comment": "the winch end of the tapered cable is its thinnest part once the cable is "
        "long; the tension there peaks while the balloon is in the jet.",
    }


def finding_4(st: Study) -> dict:
    L, _R, _m, traces, qs, _sr, mode, quick = st.unpack()
    # 4. slow winching ----------------------------------------------------------------------
    rate_tab = {}
    for p in (75.0, 90.0):
        rate_tab[f"{p:g}"] = {}
        for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST):
            x = L(p, r)
            rate_tab[f"{p:g}"][f"{r:g}"] = {
                "ft_per_min": _r(ft_per_min(r), 0),
                "downrange_at_30000_ft_ft": x["downrange_at_30000_ft_ft"],
                "downrange_at_40000_ft_if_cable_held_ft": x[
                    "downrange_at_40000_ft_if_cable_held_ft"
                ],
                "max_downrange_if_cable_held_ft": _r(traces[launch(p, r).key].x.max() / FT, 0),
                "peak_tension_ratio_if_cable_held": x["peak_tension_ratio_if_cable_held"],
                "broken": x["broken"],
                "time_to_break_s": x.get("time_to_break_s"),
                "break_altitude_ft": x.get("break_altitude_ft"),
                "break_hinge": x.get("break_hinge"),
            }
    ws = f"{RATE_STUDY_WIND:g}"
    t4 = rate_tab[ws]
    d30 = [t4[f"{r:g}"]["downrange_at_30000_ft_ft"] for r in (SLOW, INTERMEDIATE, FAST)]
    d40 = [
        t4[f"{r:g}"]["downrange_at_40000_ft_if_cable_held_ft"] for r in (SLOW, INTERMEDIATE, FAST)
    ]
    drift = (
        all(v is not None for v in d30 + d40)
        and d30[0] > d30[1] > d30[2]
        and d40[0] > d40[1] > d40[2]
    )
    slow_breaks = t4[f"{SLOW:g}"]["broken"] and not t4[f"{FAST:g}"]["broken"]
    v4 = _verdict(sum((drift, slow_breaks)), 2, 1)
    sweep_rates = QUICK_SWEEP_RATES if quick else SWEEP_RATES
    slowest = min(sweep_rates)
    lowest_ok_90 = min((r for r in sweep_rates if not L(90.0, r)["broken"]), default=None)
    conv4 = {
        f"{p:g}": {
            f"{r:g}": _pick(
                st.C(launch(p, r)),
                (
                    "downrange_at_40000_ft_if_cable_held_ft",
                    "peak_tension_ratio_if_cable_held",
                    "broken",
                ),
            )
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        }
        for p in (75.0, 90.0)
    }
    c4 = conv4[ws]
    conv_line = (
        f". N = {CONVERGED_N} ({CONVERGED_RULE}), {ws} %: range at 40,000 ft "
        + "/".join(
            _fmt(c4[f"{r:g}"]["downrange_at_40000_ft_if_cable_held_ft"])
            for r in (SLOW, INTERMEDIATE, FAST)
        )
        + " ft, peak T/S "
        + "/".join(
            f"{c4[f'{r:g}']['peak_tension_ratio_if_cable_held']:.2f}"
            for r in (SLOW, INTERMEDIATE, FAST)
        )
    )
    return {
        "id": 4,
        "statement": "Slow winching holds the balloon back, so it drifts farther downrange "
        "before it leaves the high-wind region, and the winch tension can exceed the "
        "ultimate strength.",
        "verdict": v4,
        "basis": f"launches at {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s (+{EXTRA_FAST:g} "
        f"extra) in the {RATE_STUDY_WIND:g} % wind (Figs. 13-16) and the 75 % wind "
        f"({mode}); drift = downrange where the balloon passes 30,000 ft (before any "
        "break) and 40,000 ft (as if the cable held)",
        "numbers": {
            "by_wind_and_rate": rate_tab,
            "slowest_sweep_rate_without_break_in_90_mps": lowest_ok_90,
            "slowest_sweep_rate_mps": slowest,
            "peak_ratio_at_slowest_rate": {
                f"{p:g}": L(p, slowest)["peak_tension_ratio_if_cable_held"] for p in (75.0, 90.0)
            },
            f"converged_{CONVERGED_RULE}_N{CONVERGED_N}": conv4,
            "static_equilibria_max_winch_ratio_solver_branch": {
                p: qs[p]["max_winch_ratio_on_solver_branch"] for p in qs
            },
        },
        "summary": f"N = 3, {ws} % wind, {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s: range at "
        "40,000 ft "
        + "/".join(_fmt(v) for v in d40)
        + " ft, peak T/S "
        + "/".join(
            f"{t4[f'{r:g}']['peak_tension_ratio_if_cable_held']:.2f}"
            for r in (SLOW, INTERMEDIATE, FAST)
        )
        + f" (breaks below {_fmt(lowest_ok_90)} m/s); 75 %: range at 40,000 ft "
        + "/".join(
            _fmt(rate_tab["75"][f"{r:g}"]["downrange_at_40000_ft_if_cable_held_ft"])
            for r in (SLOW, INTERMEDIATE, FAST)
        )
        + " ft, peak T/S "
        + "/".join(
            f"{rate_tab['75'][f'{r:g}']['peak_tension_ratio_if_cable_held']:.2f}"
            for r in (SLOW, INTERMEDIATE, FAST)
        )
        + f", never breaks (peak {L(75.0, slowest)['peak_tension_ratio_if_cable_held']:.2f}"
        f" at {slowest:g} m/s)" + conv_line,
        "comment": (
            "the tension half holds only in the 90 % wind: in the 75 % wind no rate down to "
            f"{slowest:g} m/s breaks the cable (peak "
            f"{L(75.0, slowest)['peak_tension_ratio_if_cable_held']:.2f} of the strength at "
            f"{slowest:g} m/s, rising slowly as the rate falls); in the 90 % wind every rate "
            f"below {_fmt(lowest_ok_90)} m/s breaks it at the winch, and the slower the "
            "rate the higher the overload. The paper does not say which wind Figs. 13-16 "
            "used; if it was the 75 % wind, the tension half is not reproduced."
        ),
    }


def finding_5(st: Study) -> dict:
    L, _R, _m, _traces, _qs, _sr, mode, _quick = st.unpack()
    # 5. intermediate rate and q ------------------------------------------------------------
    q_tab = {
        f"{p:g}": {
            f"{r:g}": _pick(
                L(p, r),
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

    main_ok = {p: trend(p, (SLOW, INTERMEDIATE, FAST)) for p in (75.0, 90.0)}
    shifted = (INTERMEDIATE, FAST, EXTRA_FAST)
    extra_ok = {p: trend(p, shifted) for p in (75.0, 90.0)}
    # The verdict rests on the stated slow/intermediate/fast rates only. The 15 m/s case was
    # added after seeing those results; its triple is reported as post hoc, never counted.
    v5 = "reproduced" if main_ok[RATE_STUDY_WIND] else "not reproduced"
    conv_tab = {
        f"{p:g}": {
            f"{r:g}": _pick(
                st.C(launch(p, r)),
                ("q_max_to_40000_ft_psf", "q_std_over_mean_2000_to_40000_ft", "broken"),
            )
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        }
        for p in (75.0, 90.0)
    }

    def trend_c(p, triple):
        rows = [conv_tab[f"{p:g}"][f"{r:g}"] for r in triple]
        qm = [r["q_max_to_40000_ft_psf"] for r in rows]
        cv = [r["q_std_over_mean_2000_to_40000_ft"] for r in rows]
        return bool(qm[1] < min(qm[0], qm[2]) and cv[1] < min(cv[0], cv[2]))

    main_c = {p: trend_c(p, (SLOW, INTERMEDIATE, FAST)) for p in (75.0, 90.0)}

    def qline(p):
        t = q_tab[f"{p:g}"]
        return ", ".join(
            f"{r:g}: {t[f'{r:g}']['q_max_to_40000_ft_psf']:.2f} "
            f"({t[f'{r:g}']['q_std_over_mean_2000_to_40000_ft']:.2f})"
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        )

    def shape(ok: bool) -> str:
        return "the middle rate is the flattest and lowest" if ok else "it is not"

    return {
        "id": 5,
        "statement": "An intermediate winching rate gives a nearly constant dynamic pressure "
        "up to about 40,000 ft, with a lower maximum than slower or faster rates.",
        "verdict": v5,
        "basis": f"q from 2,000 ft to 40,000 ft (or the break) of the launches at the stated "
        f"slow/intermediate/fast rates {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s in the "
        f"{RATE_STUDY_WIND:g} % wind ({mode}); 'nearly constant' = smallest std/mean of q over "
        f"that range. The {EXTRA_FAST:g} m/s case was added after seeing these results: its "
        "triple is shown, post hoc, and does not count towards the verdict",
        "numbers": {
            "by_wind_and_rate": q_tab,
            f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps": {
                f"{p:g}": main_ok[p] for p in main_ok
            },
            f"post_hoc_trend_with_{shifted[0]:g}_{shifted[1]:g}_{shifted[2]:g}_mps": {
                f"{p:g}": extra_ok[p] for p in extra_ok
            },
            f"converged_{CONVERGED_RULE}_N{CONVERGED_N}": {
                "by_wind_and_rate": conv_tab,
                f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps": {
                    f"{p:g}": main_c[p] for p in main_c
                },
            },
        },
        "summary": "N = 3, q max up to 40,000 ft in psf (std/mean) by rate m/s - 90 %: "
        f"{qline(90.0)}; 75 %: {qline(75.0)}. With the stated {SLOW:g}/{INTERMEDIATE:g}/"
        f"{FAST:g} m/s {shape(main_ok[RATE_STUDY_WIND])} in the {RATE_STUDY_WIND:g} % wind "
        f"(N = {CONVERGED_N}: {shape(main_c[RATE_STUDY_WIND])}); post hoc, with "
        f"{shifted[0]:g}/{shifted[1]:g}/{shifted[2]:g} m/s {shape(extra_ok[RATE_STUDY_WIND])}",
        "comment": (
            f"with {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s the slow runs are pushed by the jet "
            "and the fast one is pulled up through it, so q max falls with the rate. The "
            f"{EXTRA_FAST:g} m/s case was added after these results were seen; with the triple "
            f"{shifted[0]:g}/{shifted[1]:g}/{shifted[2]:g} m/s the middle rate "
            + ("is" if extra_ok[RATE_STUDY_WIND] else "is not")
            + " the flattest and lowest, but choosing the rates after the results is not a "
            "reproduction, so the verdict uses the stated rates only."
        ),
    }


def finding_6(st: Study) -> dict:
    _L, _R, m, traces, _qs, sr, mode, _quick = st.unpack()
    # 6. excess helium ----------------------------------------------------------------------
    grid6 = (5_000.0, 10_000.0, 15_000.0, 20_000.0, 25_000.0, 30_000.0, 35_000.0)
    n6: dict = {}
    for r in (STANDARD_RATE, FAST):
        k1, k15 = launch(90.0, r).key, launch(90.0, r, EXCESS_HELIUM).key
        if k15 not in m:
            continue
        n6[f"{r:g}_mps"] = {
            f"helium_{h:g}": {
                **_pick(
                    m[k],
                    (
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
                    ),
                ),
                "at_altitudes": _grid_table(traces[k], grid6),
            }
            for h, k in ((1.0, k1), (EXCESS_HELIUM, k15))
        }
    a = n6[f"{sr:g}_mps"]["helium_1"]
    b = n6[f"{sr:g}_mps"][f"helium_{EXCESS_HELIUM:g}"]
    tw_hi, n_common = _higher_everywhere(b["at_altitudes"], a["at_altitudes"], "winch_tension_lbf")
    tb_hi, _ = _higher_everywhere(b["at_altitudes"], a["at_altitudes"], "balloon_tension_lbf")
    q_hi, _ = _higher_everywhere(b["at_altitudes"], a["at_altitudes"], "q_psf")
    checks6 = {
        "ascends_faster": b["time_to_20000_ft_s"] < a["time_to_20000_ft_s"],
        "higher_winch_tension_at_equal_altitude": tw_hi,
        "higher_balloon_tension_at_equal_altitude": tb_hi,
        "higher_dynamic_pressure_at_equal_altitude": q_hi,
        "reaches_strength_sooner": bool(
            b["broken"] and (not a["broken"] or b["time_to_break_s"] < a["time_to_break_s"])
        ),
    }
    n6["checks_at_standard_rate"] = checks6
    n6["altitudes_compared"] = n_common
    v6 = _verdict(sum(checks6.values()), len(checks6), 3)
    qa = [a["at_altitudes"][g]["q_psf"] for g in a["at_altitudes"]]
    qb = [b["at_altitudes"][g]["q_psf"] for g in b["at_altitudes"]]
    dq = [y / x - 1 for x, y in zip(qa, qb, strict=True) if x is not None and y is not None]
    ca, cb = st.C(launch(90.0, sr)), st.C(launch(90.0, sr, EXCESS_HELIUM))
    n6[f"converged_{CONVERGED_RULE}_N{CONVERGED_N}"] = {
        f"helium_{h:g}": _pick(
            x,
            (
                "time_to_20000_ft_s",
                "peak_winch_tension_lbf",
                "broken",
                "time_to_break_s",
                "break_altitude_ft",
                "max_dynamic_pressure_psf",
            ),
        )
        for h, x in ((1.0, ca), (EXCESS_HELIUM, cb))
    }
    conv_line = (
        f". N = {CONVERGED_N} ({CONVERGED_RULE}): 20,000 ft at {_fmt(ca['time_to_20000_ft_s'])} vs "
        f"{_fmt(cb['time_to_20000_ft_s'])} s, break at {_fmt(ca.get('time_to_break_s'))} vs "
        f"{_fmt(cb.get('time_to_break_s'))} s, peak winch tension "
        f"{ca['peak_winch_tension_lbf']:,.0f} vs {cb['peak_winch_tension_lbf']:,.0f} lbf"
    )
    return {
        "id": 6,
        "statement": "50 percent excess helium ascends faster but with higher tensions and "
        "dynamic pressures, and reaches the ultimate cable strength sooner (90-percentile "
        "wind).",
        "verdict": v6,
        "basis": f"90 % wind, helium ratio 1.0 vs {EXCESS_HELIUM:g}, at {sr:g} m/s (and "
        f"{FAST:g} m/s in the full run); tensions and q compared where both balloons pass "
        f"the same altitude with the cable intact ({mode})",
        "numbers": n6,
        "summary": f"N = 3, {sr:g} m/s, 1.0 vs {EXCESS_HELIUM:g}: 20,000 ft at "
        f"{_fmt(a['time_to_20000_ft_s'])} vs {_fmt(b['time_to_20000_ft_s'])} s; break at "
        f"{_fmt(a.get('time_to_break_s'))} vs {_fmt(b.get('time_to_break_s'))} s "
        f"({_fmt(a.get('break_altitude_ft'))} vs {_fmt(b.get('break_altitude_ft'))} ft); "
        f"peak winch tension {a['peak_winch_tension_lbf']:,.0f} vs "
        f"{b['peak_winch_tension_lbf']:,.0f} lbf, balloon {a['peak_balloon_tension_lbf']:,.0f}"
        f" vs {b['peak_balloon_tension_lbf']:,.0f} lbf; q at equal altitude "
        f"{100 * min(dq, default=math.nan):+.0f} to {100 * max(dq, default=math.nan):+.0f} %"
        + conv_line,
        "comment": "the extra lift pulls the balloon up more steeply (less drift) and loads "
        "the cable by the extra free lift at once; the cable at the winch reaches its "
        "strength lower down, while the balloon is still below the jet.",
    }


def finding_7(st: Study) -> dict:
    L, R, m, traces, _qs, sr, mode, _quick = st.unpack()
    # 7. retrieval --------------------------------------------------------------------------
    rr = [r for r in RETRIEVAL_RATES if retrieval(75.0, r).key in m]
    grid7 = (10_000.0, 20_000.0, 30_000.0, 35_000.0, 40_000.0, 50_000.0, 60_000.0, 80_000.0)
    keys7 = (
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
        "helium_start_kg",
        "helium_vented_valve_kg",
        "duration_s",
    )
    n7: dict = {"retrieval": {}, "launch_at_standard_rate": {}, "at_altitudes": {}}
    for p in (75.0, 90.0):
        n7["retrieval"][f"{p:g}"] = {}
        for r in (*rr, SLOW, INTERMEDIATE):
            for vent in (VENT_FRACTION, 0.0):
                key = retrieval(p, r, vent).key
                if key in m:
                    n7["retrieval"][f"{p:g}"][f"{r:g}_mps_vent_{vent:g}"] = _pick(m[key], keys7)
        n7["launch_at_standard_rate"][f"{p:g}"] = _pick(L(p, sr), keys7)
        rshow = RETRIEVAL_STANDARD if RETRIEVAL_STANDARD in rr else rr[-1]
        n7["at_altitudes"][f"{p:g}"] = {
            f"retrieval_{rshow:g}_mps_vented": _grid_table(traces[retrieval(p, rshow).key], grid7),
            f"launch_{sr:g}_mps": _grid_table(traces[launch(p, sr).key], grid7),
        }
    launch_rates = [r for r in (SLOW, INTERMEDIATE) if retrieval(90.0, r).key in m]
    models = {
        "paper": (3, PAPER_LOAD_RULE),
        "converged": (CONVERGED_N, CONVERGED_RULE),
    }

    def checks_for(n: int, rule: str) -> dict:
        def Rm(p, r, vent=VENT_FRACTION):
            return R(p, r, vent, n=n, rule=rule)

        def Lm(p):
            return L(p, sr) if (n, rule) == (3, PAPER_LOAD_RULE) else st.C(launch(p, sr))

        return {
            "slow_valved_retrievals_within_strength": all(
                not Rm(p, r)["broken"] for p in (75.0, 90.0) for r in rr
            ),
            "no_valving_gives_higher_tension": all(
                Rm(p, r, 0.0)["peak_tension_ratio_if_cable_held"]
                > Rm(p, r)["peak_tension_ratio_if_cable_held"]
                for p in (75.0, 90.0)
                for r in rr
            ),
            "no_valving_breaks_in_90": all(Rm(90.0, r, 0.0)["broken"] for r in rr),
            "valved_retrieval_at_every_launch_rate_breaks_in_90": all(
                Rm(90.0, r)["broken"] for r in launch_rates
            ),
            "dynamic_pressure_higher_than_launch": all(
                Rm(p, r)["max_dynamic_pressure_psf"] > Lm(p)["max_dynamic_pressure_psf"]
                for p in (75.0, 90.0)
                for r in rr
            ),
            "peak_tension_ratio_higher_than_launch": all(
                Rm(p, r)["peak_tension_ratio_if_cable_held"]
                > Lm(p)["peak_tension_ratio_if_cable_held"]
                for p in (75.0, 90.0)
                for r in rr
            ),
        }

    checks = {k: checks_for(*v) for k, v in models.items()}
    verdicts = {k: _verdict(sum(c.values()), len(c), 3) for k, c in checks.items()}
    n7["checks"] = checks
    n7["verdict_by_model"] = verdicts
    n7[f"converged_{CONVERGED_RULE}_N{CONVERGED_N}"] = {
        f"{p:g}": {
            f"{r:g}_mps_vent_{vent:g}": _pick(
                R(p, r, vent, n=CONVERGED_N, rule=CONVERGED_RULE), keys7
            )
            for r in (*rr, *launch_rates)
            for vent in (VENT_FRACTION, 0.0)
            if retrieval(p, r, vent, n_links=CONVERGED_N, rule=CONVERGED_RULE).key in m
        }
        for p in (75.0, 90.0)
    }
    model_check = {}
    for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
        for n in (3, 5, 10, 20):
            key = retrieval(90.0, 1.0, n_links=n, rule=rule).key
            if key in m:
                model_check[f"{rule}_N{n}"] = {
                    "peak_tension_ratio_if_cable_held": m[key]["peak_tension_ratio_if_cable_held"],
                    "broken": m[key]["broken"],
                }
    n7["valved_1_mps_retrieval_in_90_by_model"] = model_check
    v7 = verdicts["paper"]

    def rline(p, n=3, rule=PAPER_LOAD_RULE):
        parts = []
        for r in rr:
            a, b = R(p, r, n=n, rule=rule), R(p, r, 0.0, n=n, rule=rule)
            parts.append(
                f"{r:g} m/s {a['peak_tension_ratio_if_cable_held']:.2f}"
                f"{' (breaks)' if a['broken'] else ''} valved / "
                f"{b['peak_tension_ratio_if_cable_held']:.2f}{' (breaks)' if b['broken'] else ''}"
                " not"
            )
        for r in launch_rates:
            x = R(p, r, n=n, rule=rule)
            parts.append(
                f"{r:g} m/s valved {x['peak_tension_ratio_if_cable_held']:.2f}"
                f"{' (breaks)' if x['broken'] else ''}"
            )
        lm = L(p, sr) if n == 3 else st.C(launch(p, sr))
        qr = max(R(p, r, n=n, rule=rule)["max_dynamic_pressure_psf"] for r in rr)
        return (
            f"{p:g} %: peak T/S "
            + ", ".join(parts)
            + f"; launch {lm['peak_tension_ratio_if_cable_held']:.2f}; q max "
            f"{qr:.2f} vs launch {lm['max_dynamic_pressure_psf']:.2f} psf"
        )

    def failed(c: dict) -> str:
        return ", ".join(k.replace("_", " ") for k, v in c.items() if not v) or "none"

    mc = "; ".join(
        f"{k.replace('_N', ' N = ')} {v['peak_tension_ratio_if_cable_held']:.2f}"
        f"{' (breaks)' if v['broken'] else ''}"
        for k, v in model_check.items()
    )
    return {
        "id": 7,
        "statement": "Retrieval needs winching an order of magnitude slower and 20 percent of "
        "the helium valved off to stay within strength, and still sees higher tensions and "
        "dynamic pressures than launch in the same winds.",
        "verdict": v7,
        "basis": f"retrieval from equilibrium at full length to {RETRIEVAL_END_M:g} m at "
        f"{'/'.join(f'{r:g}' for r in rr)} m/s, valving {100 * VENT_FRACTION:.0f} % of the "
        "helium at the start (1 kg/s), vs no valving and vs reel-in at the launch rates "
        f"{'/'.join(f'{r:g}' for r in launch_rates)} m/s; compared with the launch at {sr:g} m/s "
        f"in the same wind ({mode}). The verdict is the paper's model (N = 3, "
        f"{PAPER_LOAD_RULE!r}); the converged model (N = {CONVERGED_N}, {CONVERGED_RULE!r}) is "
        "beside it",
        "numbers": n7,
        "summary": f"paper's model (N = 3): {rline(90.0)}. {rline(75.0)}. Converged "
        f"(N = {CONVERGED_N}, {verdicts['converged']}): "
        f"{rline(90.0, CONVERGED_N, CONVERGED_RULE)}. Valved 1 m/s in the 90 % wind by model: "
        f"{mc}",
        "comment": (
            f"parts not reproduced with the paper's model: {failed(checks['paper'])}; with the "
            f"converged model: {failed(checks['converged'])}. "
            + (
                ""
                if checks["paper"]["valved_retrieval_at_every_launch_rate_breaks_in_90"]
                else "An order of magnitude slower is not needed: the valved retrieval holds at "
                "a launch rate. "
            )
            + (
                ""
                if checks["paper"]["peak_tension_ratio_higher_than_launch"]
                else "The tensions of the valved retrieval are lower than the launch's: the "
                "20 % valving removes more load than the retrieval adds. "
            )
            + (
                ""
                if checks["converged"]["slow_valved_retrievals_within_strength"]
                else "With the converged chain the slow valved retrieval in the 90 % wind breaks "
                "the cable: the part that needs valving holds only for the paper's 3-link "
                "model with the loads at the link centres."
            )
        ),
    }


FINDINGS = (finding_1, finding_2, finding_3, finding_4, finding_5, finding_6, finding_7)


def findings(st: Study) -> list[dict]:
    """Every finding, in order."""
    return [f(st) for f in FINDINGS]
