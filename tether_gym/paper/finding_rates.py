"""Findings 4 and 5, the winching rate: slow winching (the drift downrange and the winch
tension), and the intermediate rate's flat, lower dynamic pressure."""

from __future__ import annotations

from tether_gym.units import FT

from .cases import (
    EXTRA_FAST,
    FAST,
    INTERMEDIATE,
    QUICK_SWEEP_RATES,
    RATE_STUDY_WIND,
    SLOW,
    SWEEP_RATES,
    ft_per_min,
    launch,
)
from .finding_common import CONV, PAPER, both_models, model_specs, paper_tag, ratios_text
from .metrics import fmt, rounded
from .study import Model, Study, count_verdict, pick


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
            + ratios_text(t[r]["peak_tension_ratio_if_cable_held"] for r in rs)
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
    res, v = both_models(st, _slow)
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
        "numbers": {"verdict_by_model": v, "models": model_specs(), **res},
        "summary": f"{SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s, {CONV}: "
        f"{_slow_line(st.model('converged'), c)}. {paper_tag(v)}: "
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
    res, v = both_models(st, _q_flat)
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
        "numbers": {"verdict_by_model": v, "models": model_specs(), **res},
        "summary": f"q max up to 40,000 ft in psf (std/mean) by rate m/s, {CONV} - {ws} %: "
        f"{qline(c, ws)}; 75 %: {qline(c, '75')}. With the stated {SLOW:g}/{INTERMEDIATE:g}/"
        f"{FAST:g} m/s {shape(c[main_key][ws])} in the {ws} % wind; post hoc, with "
        f"{INTERMEDIATE:g}/{FAST:g}/{EXTRA_FAST:g} m/s {shape(c[post_key][ws])}. {paper_tag(v)}, "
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
