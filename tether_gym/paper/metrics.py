"""Summary numbers of one run (paper units in the report: ft, lbf, lb/ft^2, s)."""

from __future__ import annotations

import numpy as np

from tether_gym.units import FT, LBF, PSF

from .cases import JET_TOP_FT, LAUNCH_HOLD_S, Q_LIMIT_FT, SETTLE_TOL_M, SETTLE_WINDOW_S, Trace


# --------------------------------------------------------------------------------------------
# Metrics (paper units in the report: ft, lbf, lb/ft^2, s)
# --------------------------------------------------------------------------------------------
def rounded(x: float, nd: int = 3) -> float | None:
    """``x`` rounded to ``nd`` decimals as a float; None for None, nan or inf."""
    return None if x is None or not np.isfinite(x) else round(float(x), nd)


def fmt(v) -> str:
    """A value for the report's text: "-" for None, yes/no, a number to 3 significant digits
    (whole, with thousands separators, from 100 up), anything else as str."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:,.0f}" if abs(v) >= 100 else f"{v:.3g}"
    return str(v)


def first_crossing(tr: Trace, z_ft: float) -> int | None:
    """Index of the first recorded step at or above altitude z_ft (ascent) or below (descent)."""
    z = tr.z / FT
    hits = np.flatnonzero(z >= z_ft) if tr.case.kind == "launch" else np.flatnonzero(z <= z_ft)
    return int(hits[0]) if hits.size else None


def at_altitudes(tr: Trace, values: np.ndarray, grid_ft) -> list[float | None]:
    """``values`` where the balloon first reaches each altitude of ``grid_ft`` (climbing in a
    launch, descending in a retrieval), interpolated between steps; None where it does not get
    there with the cable intact."""
    z = tr.z[tr.intact] / FT
    v = values[tr.intact]
    sign = 1.0 if tr.case.kind == "launch" else -1.0
    out: list[float | None] = []
    for g in grid_ft:
        hits = np.flatnonzero(sign * (z - g) >= 0.0)
        if not hits.size:
            out.append(None)
            continue
        j = int(hits[0])
        if j == 0:
            out.append(float(v[0]))
            continue
        w = (g - z[j - 1]) / (z[j] - z[j - 1]) if z[j] != z[j - 1] else 1.0
        out.append(float(v[j - 1] + w * (v[j] - v[j - 1])))
    return out


def metrics(tr: Trace) -> dict:
    """Summary numbers of one run (paper units). Peaks are over the run up to the break (the
    cable intact); keys ending in ``_if_cable_held`` cover the whole run (the model does not
    sever the cable)."""
    ratio = tr.tensions / tr.strengths
    k = len(tr.t) if tr.i_break is None else tr.i_break + 1
    i_pk = int(np.argmax(tr.ratio_peak[:k]))
    iw = int(np.argmax(ratio[:k, 0]))
    ib = int(np.argmax(ratio[:k, -1]))
    iq = int(np.argmax(tr.q[:k]))
    out: dict = {
        "peak_tension_ratio_any_hinge": rounded(tr.ratio_peak[:k].max()),
        "peak_ratio_hinge": int(np.argmax(ratio[i_pk])),
        "peak_ratio_time_s": rounded(tr.t[i_pk], 0),
        "peak_ratio_altitude_ft": rounded(tr.z[i_pk] / FT, 0),
        "peak_winch_tension_over_local_strength": rounded(ratio[iw, 0]),
        "peak_winch_tension_lbf": rounded(tr.tensions[:k, 0].max() / LBF, 0),
        "winch_strength_at_peak_ratio_lbf": rounded(tr.strengths[iw, 0] / LBF, 0),
        "peak_balloon_tension_over_strength": rounded(ratio[ib, -1]),
        "peak_balloon_tension_lbf": rounded(tr.tensions[:k, -1].max() / LBF, 0),
        "balloon_end_strength_lbf": rounded(tr.strengths[0, -1] / LBF, 0),
        "max_dynamic_pressure_psf": rounded(tr.q[iq] / PSF),
        "max_dynamic_pressure_altitude_ft": rounded(tr.z[iq] / FT, 0),
        "max_downrange_ft": rounded(tr.x[:k].max() / FT, 0),
        "max_altitude_ft": rounded(tr.z[:k].max() / FT, 0),
        "broken": tr.i_break is not None,
        "diverged": tr.diverged,
        "peak_tension_ratio_if_cable_held": rounded(tr.ratio_peak.max()),
        "max_dynamic_pressure_if_cable_held_psf": rounded(tr.q.max() / PSF),
        "max_altitude_if_cable_held_ft": rounded(tr.z.max() / FT, 0),
        "final_altitude_if_cable_held_ft": rounded(tr.z[-1] / FT, 0),
        "final_downrange_if_cable_held_ft": rounded(tr.x[-1] / FT, 0),
        "duration_s": rounded(tr.t[-1], 0),
        "helium_start_kg": rounded(tr.helium0, 1),
        "helium_vented_valve_kg": rounded(tr.vented_valve[-1], 1),
        "helium_lost_ducts_kg": rounded(tr.vented_ducts[-1], 1),
        **ground_metrics(tr),
    }
    if tr.i_break is not None:
        kb = tr.i_break
        out.update(
            time_to_break_s=rounded(tr.t[kb], 0),
            break_altitude_ft=rounded(tr.z[kb] / FT, 0),
            break_downrange_ft=rounded(tr.x[kb] / FT, 0),
            break_length_m=rounded(tr.length[kb], 0),
            break_hinge=int(np.argmax(ratio[kb])),
            break_hinge_ratios=[rounded(v) for v in ratio[kb]],
        )
    if tr.case.kind == "launch":
        full = np.flatnonzero(tr.length >= tr.length.max() - 1e-6)
        if full.size:
            out["time_to_full_length_s"] = rounded(tr.t[full[0]], 0)
            out.update(hold_metrics(tr, int(full[0])))
        for zft in (20_000.0, 30_000.0, Q_LIMIT_FT, JET_TOP_FT):
            i = first_crossing(tr, zft)
            ok = i is not None and (tr.i_break is None or i <= tr.i_break)
            out[f"time_to_{zft:.0f}_ft_s"] = rounded(tr.t[i], 0) if ok else None
            out[f"downrange_at_{zft:.0f}_ft_ft"] = rounded(tr.x[i] / FT, 0) if ok else None
            out[f"downrange_at_{zft:.0f}_ft_if_cable_held_ft"] = (
                None if i is None else rounded(tr.x[i] / FT, 0)
            )
        out["passes_jet_intact"] = bool((tr.z[:k] / FT >= JET_TOP_FT).any() and not tr.diverged)
        out["passes_jet_if_cable_held"] = bool((tr.z / FT >= JET_TOP_FT).any())
        out.update(q_profile_metrics(tr))
    return out


def ground_metrics(tr: Trace) -> dict:
    """Out of lift (the run's end, if it came) and the time the cable lay on the ground at the
    winch (``Diagnostics.cable_grounded``: the cable leaves the winch at or below the horizontal;
    a flagged state that ends nothing: the model has no ground, the cable hangs free)."""
    dt = np.diff(tr.t, prepend=tr.t[0])  # a step's flags cover the interval that ends there
    g = np.flatnonzero(tr.grounded)
    s = np.flatnonzero(tr.slack)
    out: dict = {
        "out_of_lift": bool(s.size),
        "out_of_lift_time_s": rounded(tr.t[s[0]], 0) if s.size else None,
        "cable_grounded_s": rounded(float(dt[g].sum()), 0),
    }
    if g.size:
        lowest = tr.hinges[g, 1:, 1].min()
        out.update(
            cable_grounded_from_s=rounded(tr.t[g[0]] - dt[g[0]], 0),
            cable_grounded_until_s=rounded(tr.t[g[-1]], 0),
            cable_grounded_length_range_m=[
                rounded(tr.length[g].min(), 0),
                rounded(tr.length[g].max(), 0),
            ],
            cable_grounded_at_break=None if tr.i_break is None else bool(tr.grounded[tr.i_break]),
            lowest_hinge_while_grounded_ft=rounded(lowest / FT, 0),
        )
    return out


def hold_metrics(tr: Trace, i_full: int) -> dict:
    """How long a launch was held at the full length and whether it settled there: the
    altitude moved less than SETTLE_TOL_M over the last SETTLE_WINDOW_S."""
    window = tr.t >= tr.t[-1] - SETTLE_WINDOW_S
    moved = float(np.ptp(tr.z[window]))
    held = float(tr.t[-1] - tr.t[i_full])
    after = np.flatnonzero(tr.t >= tr.t[i_full] + LAUNCH_HOLD_S - 1e-9)
    return {
        "altitude_after_least_hold_ft": rounded(tr.z[after[0]] / FT, 0) if after.size else None,
        "hold_s": rounded(held, 0),
        "settled": bool(held >= SETTLE_WINDOW_S and moved < SETTLE_TOL_M),
        "altitude_change_last_1000_s_ft": rounded(moved / FT, 0),
    }


def q_profile_metrics(tr: Trace) -> dict:
    """Dynamic pressure of a launch from 2,000 ft up to 40,000 ft (or the break): max, min and
    spread."""
    i40 = first_crossing(tr, Q_LIMIT_FT)
    end = i40 if i40 is not None else len(tr.t)
    if tr.i_break is not None:
        end = min(end, tr.i_break + 1)
    z = tr.z[:end] / FT
    q = tr.q[:end] / PSF
    sel = z >= 2000.0
    if not np.any(sel):
        return {}
    qs = q[sel]
    return {
        "q_max_to_40000_ft_psf": rounded(qs.max()),
        "q_min_2000_to_40000_ft_psf": rounded(qs.min()),
        "q_std_over_mean_2000_to_40000_ft": rounded(qs.std() / qs.mean()),
    }
