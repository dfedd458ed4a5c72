"""Static equilibria against deployed length: every branch, and the winch tension on each.

The continuous cable's equilibria are found without root finding, by parametrising them with
the altitude of the top of the cable: from the balloon's static force at that altitude the
cable equations (the RK4 reference of ``tests/physics/test_equilibrium.py``) are integrated
down the tether, and the arc length at which the cable reaches the ground is the deployed
length L(z). Where L(z) turns back, one length has several equilibria: a branch on which L
rises with the altitude is stable (more cable, higher balloon), one on which it falls is the
unstable middle branch between the two folds.

The N-link equilibria (``Simulator.equilibrium``) are started from the continuous cable's
chords on each branch at each length (``initial_psi``); a solution is kept on a branch when
its altitude is within BRANCH_TOL (10 %: the 3-link model with the paper's load rule is
6 % low on the upper branch at the full length) of that branch's continuous altitude.
"""

from __future__ import annotations

import math

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, WindProfile, statics

FULL_TOL_M = 5.0  # a branch that ends this close to the full length reaches it, m
BRANCH_TOL = 0.10  # an N-link solution belongs to a branch within 10 % of its altitude


def _point(cfg: SystemConfig, cab: statics.ContinuousCable, z_top: float) -> dict | None:
    """The continuous cable whose top is at z_top: the deployed length at which it reaches the
    ground, the winch tension and strength there, the profile (s, x, z); ``{"beyond": True}``
    where the whole tether does not reach the ground; None where the cable collapses."""
    tether = cfg.tether
    harness = cfg.balloon.harness_length_m
    tension, phi = statics.balloon_top_state(cfg, z_top, cfg.balloon.helium_mass_kg)
    if not (tension > 0.0 and 0.0 < phi < math.pi):
        return None
    arr = cab.integrate_to_ground(tension, phi, z_top)
    if arr is None:
        return None
    if isinstance(arr, str):
        return {"z_top": float(z_top), "beyond": True}
    h = cab.h
    s = h * np.arange(len(arr))
    w = arr[-2, 3] / (arr[-2, 3] - arr[-1, 3])  # interpolate to z = 0
    length = s[-2] + w * h
    t_w = arr[-2, 0] + w * (arr[-1, 0] - arr[-2, 0])
    x_w = arr[-2, 2] + w * (arr[-1, 2] - arr[-2, 2])
    return {
        "z_top": float(z_top),
        "length_m": float(length),
        "balloon_altitude_m": float(z_top + harness),
        "balloon_downrange_m": float(-x_w),
        "winch_tension_n": float(t_w),
        "winch_ratio": float(t_w / tether.strength(length)),
        "profile": (s, arr[:, 2], arr[:, 3]),
    }


def _at_length(cfg, cab, inside: dict, beyond: dict, cap: float) -> dict | None:
    """Bisect z_top between a point whose cable reaches the ground within ``cap`` and one whose
    tether does not reach it, for the equilibrium at the deployed length ``cap``."""
    a, b = inside["z_top"], beyond["z_top"]
    best = None
    for _ in range(40):
        mid = 0.5 * (a + b)
        p = _point(cfg, cab, mid)
        if p is None:
            return best
        if p.get("beyond") or p["length_m"] > cap:
            b = mid
        else:
            a, best = mid, p
        if abs(b - a) < 1e-3:
            break
    return best


def _scan_top(cfg: SystemConfig, z_tops: np.ndarray, step: float, cap: float) -> list[list[dict]]:
    """The scan in runs of consecutive equilibria with at most ``cap`` of cable; a run that
    meets a stretch needing more cable ends (or starts) with the equilibrium at ``cap``."""
    cab = statics.ContinuousCable.of(cfg, cfg.tether.length_m, step)
    seq = [p for p in (_point(cfg, cab, z) for z in z_tops) if p is not None]
    seq = [
        {"z_top": p["z_top"], "beyond": True} if not p.get("beyond") and p["length_m"] > cap else p
        for p in seq
    ]
    runs: list[list[dict]] = [[]]
    for prev, p in zip([None, *seq[:-1]], seq, strict=True):
        if p.get("beyond"):
            if prev is not None and not prev.get("beyond"):
                q = _at_length(cfg, cab, prev, p, cap)
                if q is not None:
                    runs[-1].append(q)
            if runs[-1]:
                runs.append([])
            continue
        if prev is not None and prev.get("beyond"):
            q = _at_length(cfg, cab, p, prev, cap)
            if q is not None:
                runs[-1].append(q)
        runs[-1].append(p)
    return [r for r in runs if len(r) >= 2]


def _segments(runs: list[list[dict]]) -> list[dict]:
    """Split the scan's runs into monotonic pieces of L(z): rising pieces are stable branches,
    falling ones unstable. Pieces are ordered by altitude (lowest first)."""
    segs: list[dict] = []
    for points in runs:
        start = len(segs)
        for i, p in enumerate(points):
            if i == 0:
                continue
            rising = p["length_m"] >= points[i - 1]["length_m"]
            if len(segs) == start or segs[-1]["stable"] != rising:
                segs.append({"stable": rising, "points": [points[i - 1]]})
            segs[-1]["points"].append(p)
    names = {True: "stable", False: "unstable"}
    for k, seg in enumerate(segs):
        seg["index"] = k
        seg["name"] = names[seg["stable"]]
        ls = [p["length_m"] for p in seg["points"]]
        seg["length_range_m"] = (min(ls), max(ls))
    return segs


def _extend_to_full_length(cfg: SystemConfig, segs: list[dict], cap: float) -> None:
    """The scan's last point on the top branch can fall short of the full length (the next
    altitude needs more cable than there is): add the equilibrium at the full length itself,
    root-found from the last point."""
    if not segs or not segs[-1]["stable"] or segs[-1]["length_range_m"][1] >= cap - FULL_TOL_M:
        return
    last = segs[-1]["points"][-1]
    harness = cfg.balloon.harness_length_m
    try:
        cont = statics.continuous_equilibrium(cfg, cap, last["balloon_altitude_m"] - harness)
    except ValueError:
        return
    z = float(cont.balloon[1])
    if abs(z / last["balloon_altitude_m"] - 1.0) > BRANCH_TOL:
        return
    prof = cont.profile
    segs[-1]["points"].append(
        {
            "z_top": float(cont.z_top),
            "length_m": float(cap),
            "balloon_altitude_m": z,
            "balloon_downrange_m": float(cont.balloon[0]),
            "winch_tension_n": float(prof.tension[-1]),
            "winch_ratio": float(prof.tension[-1] / cfg.tether.strength(cap)),
            "profile": (prof.s, prof.x, prof.z),
        }
    )
    segs[-1]["length_range_m"] = (segs[-1]["length_range_m"][0], float(cap))


def _chords(profile, length: float, n: int) -> np.ndarray:
    s, x, z = profile
    at = length * np.arange(n, -1, -1) / n  # from the balloon end: the winch at s = L
    xs, zs = np.interp(at, s, x), np.interp(at, s, z)
    return np.arctan2(np.diff(zs), np.diff(xs))


def _on_segment(seg: dict, lengths: np.ndarray) -> list[tuple[float, dict]]:
    """(length, nearest scanned point) for each length inside the segment's range."""
    pts = seg["points"]
    ls = np.array([p["length_m"] for p in pts])
    lo, hi = seg["length_range_m"]
    out = []
    for length in lengths:
        if lo <= length <= hi:
            out.append((float(length), pts[int(np.argmin(np.abs(ls - length)))]))
    return out


def n_link_branch(cfg: SystemConfig, wind: WindProfile, seg: dict, lengths) -> list[dict]:
    """N-link equilibria started from the continuous cable's chords on one branch."""
    pairs = _on_segment(seg, lengths)
    if not pairs:
        return []
    sim = Simulator(cfg, batch_size=1)
    idx = sim.register_wind(wind)
    k = sim.params.n_segments
    ls = np.array([p[0] for p in pairs])
    psi = np.array([_chords(p[1]["profile"], p[0], cfg.n_links) for p in pairs])
    psi = np.pad(psi, ((0, 0), (0, k - cfg.n_links)), mode="edge") if k > cfg.n_links else psi
    try:
        states = [sim.equilibrium(ls, wind_index=np.full(len(ls), idx), initial_psi=psi)]
        keep = [np.arange(len(ls))]
    except ValueError:
        states, keep = [], []
        for i in range(len(ls)):
            try:
                states.append(sim.equilibrium(ls[i : i + 1], wind_index=[idx], initial_psi=psi[i]))
                keep.append(np.array([i]))
            except ValueError:
                continue
    ref_l, ref_z = _xy(seg, "balloon_altitude_m")
    out = []
    for st, rows in zip(states, keep, strict=True):
        d = sim.diagnostics(st)
        for j, i in enumerate(rows):
            z_ref = float(np.interp(ls[i], ref_l, ref_z))
            z = float(d.altitude[j])
            out.append(
                {
                    "length_m": float(ls[i]),
                    "balloon_altitude_m": z,
                    "winch_ratio": float(d.tensions[j, 0] / d.strengths[j, 0]),
                    "on_branch": abs(z / z_ref - 1.0) <= BRANCH_TOL,
                }
            )
    return out


def equilibrium_branches(
    percentiles=(75.0, 90.0, 95.0),
    models=(("centre", 3), ("gauss", 20)),
    n_top: int = 200,
    step: float = 10.0,
    n_lengths: int = 40,
) -> dict:
    """Every branch of static equilibria against deployed length in each wind: the continuous
    cable's (all branches) and the N-link models' (started on each branch)."""
    out: dict = {}
    for pct in percentiles:
        base = SystemConfig.paper(wind_percentile=pct)
        cap = base.drum_capacity_m
        z_tops = np.linspace(50.0, min(0.999 * base.tether.length_m, 40_000.0), n_top)
        segs = _segments(_scan_top(base, z_tops, step, cap))
        _extend_to_full_length(base, segs, cap)
        lengths = np.linspace(200.0, cap, n_lengths)
        wind = WindProfile.summer_i(pct)
        nl: dict = {}
        for rule, n in models:
            cfg = SystemConfig.paper(wind_percentile=pct, n_links=n, load_rule=rule)
            nl[f"{rule}, N = {n}"] = [
                {
                    "branch": seg["index"],
                    "stable": seg["stable"],
                    "points": n_link_branch(cfg, wind, seg, lengths),
                }
                for seg in segs
            ]
        # Lengths with three equilibria: where the ranges of three branches overlap.
        multi = []
        if len(segs) >= 3:
            lo = max(s["length_range_m"][0] for s in segs[:3])
            hi = min(min(s["length_range_m"][1] for s in segs[:3]), cap)
            multi = [lo, hi] if lo < hi else []
        full = [
            {
                "branch": s["index"],
                "stable": s["stable"],
                "balloon_altitude_m": float(np.interp(cap, *_xy(s, "balloon_altitude_m"))),
                "winch_ratio": float(np.interp(cap, *_xy(s, "winch_ratio"))),
            }
            for s in segs
            if s["length_range_m"][0] <= cap <= s["length_range_m"][1] + FULL_TOL_M
        ]
        out[f"{pct:g}"] = {
            "continuous": [
                {
                    "branch": s["index"],
                    "stable": s["stable"],
                    "length_range_m": s["length_range_m"],
                    "length_m": [p["length_m"] for p in s["points"]],
                    "balloon_altitude_m": [p["balloon_altitude_m"] for p in s["points"]],
                    "winch_ratio": [p["winch_ratio"] for p in s["points"]],
                }
                for s in segs
            ],
            "n_link": nl,
            "three_equilibria_length_range_m": (min(multi), max(multi)) if multi else None,
            "at_full_length": full,
            "full_length_m": cap,
        }
    return out


def _xy(seg: dict, key: str) -> tuple[np.ndarray, np.ndarray]:
    ls = np.array([p["length_m"] for p in seg["points"]])
    v = np.array([p[key] for p in seg["points"]])
    order = np.argsort(ls)
    return ls[order], v[order]
