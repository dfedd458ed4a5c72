"""Reproduce the results of Doyle & Vorachek's tethered-balloon study on the tether_gym physics.

Runs the paper's cases (3 vs 5 links; the effect of the wind profile, of the winching rate and of
excess helium on the launch; retrieval in the 75- and 90-percentile winds) on the physics core
with the documented defaults (``SystemConfig.paper``), writes one PNG per result figure of the
paper (Figs. 5-7 and 9-24, paper units), ``report.json`` and ``REPORT.md`` with a verdict and the
numbers for each of the seven findings listed in DESIGN.md, and every parameter of every case.

    python scripts/reproduce_paper.py --out out/paper            # full set (about 20 s)
    python scripts/reproduce_paper.py --out out/quick --quick    # reduced set (about 6 s)
    python scripts/reproduce_paper.py --out out/paper --docs docs  # also the README figures

Nothing is tuned: the system is ``SystemConfig.paper(...)`` as documented, with the paper's own
load rule (every load at the link centres, ``load_rule="centre"``; the library's default
integrates the loads along each link, see ``PAPER_LOAD_RULE``). Where a finding is not
reproduced with the chosen cases, an extra case with a stated change (a different winching rate)
is run, labelled "extra" in the figures and the report.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, WindProfile
from tether_gym.units import FT, LBF, PSF

# --------------------------------------------------------------------------------------------
# The choices (stated in the report)
# --------------------------------------------------------------------------------------------
LAUNCH_START_M = 200.0  # cable deployed at the start of a launch (static equilibrium), m
LAUNCH_HOLD_S = 3000.0  # time held at the full length after a launch (the balloon settles), s
RETRIEVAL_END_M = 250.0  # a retrieval stops at this deployed length, m
# The paper's model puts every load at the link centres. SystemConfig's default ("gauss")
# integrates them along each link and converges faster with N; with it (or with N >= 5 under
# either rule) the valved 1 m/s retrieval in the 90 % wind of finding 7 breaks the cable (peak
# T/S 1.16 at N = 3, 1.27 at N = 10), so that finding holds only for the paper's N = 3 model.
PAPER_LOAD_RULE = "centre"
VENT_FRACTION = 0.20  # helium valved off during a retrieval (the paper's 20 percent)
SLOW, INTERMEDIATE, FAST = 2.5, 5.0, 10.0  # launch winching rates, m/s
EXTRA_FAST = 15.0  # extra case: the winch's largest pay-out rate, m/s
STANDARD_RATE = INTERMEDIATE  # rate of the wind-profile and excess-helium studies, m/s
RETRIEVAL_RATES = (0.25, 0.5, 1.0)  # one order of magnitude below the launch rates, m/s
RETRIEVAL_STANDARD = 0.5  # the retrieval shown in Figs. 21-24, m/s
RATE_STUDY_WIND = 90.0  # wind of Figs. 13-16 (the 75-percentile runs are in the report too)
EXCESS_HELIUM = 1.5  # helium at launch / nominal fill in the excess-buoyancy case
JET_TOP_FT = 50_000.0  # above this altitude the balloon has left the high-wind region, ft
Q_LIMIT_FT = 40_000.0  # the paper's "up to an altitude of 40,000 ft", ft
SWEEP_RATES = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.5, 10.0, 12.5, 15.0)  # m/s
QUICK_SWEEP_RATES = (2.5, 5.0, 10.0, 15.0)

VERDICTS = ("reproduced", "partly reproduced", "not reproduced")
STRENGTH_LS = (0, (6, 3))  # dashed: the cable's ultimate strength
COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def ft_per_min(mps: float) -> float:
    """Winch rate in ft/min."""
    return mps / FT * 60.0


# --------------------------------------------------------------------------------------------
# Cases and their simulation
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One launch or retrieval of the paper's system (SI units)."""

    key: str
    kind: str  # "launch" or "retrieval"
    wind: float  # Summer I percentile
    rate: float  # winch rate magnitude, m/s
    helium_ratio: float = 1.0
    vent_fraction: float = 0.0
    n_links: int = 3
    extra: bool = False
    note: str = ""


@dataclass
class Trace:
    """The recorded history of one case (arrays over the recorded steps, SI units)."""

    case: Case
    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    length: np.ndarray
    tensions: np.ndarray  # (n, N+1)
    strengths: np.ndarray  # (n, N+1)
    ratio_peak: np.ndarray  # largest tension/strength within each step
    q: np.ndarray
    helium: np.ndarray
    vented_valve: np.ndarray
    vented_ducts: np.ndarray
    hinges: np.ndarray  # (n, N+1, 2)
    broken: np.ndarray
    diverged: bool
    helium0: float = 0.0
    i_break: int | None = field(default=None)

    def __post_init__(self) -> None:
        hits = np.flatnonzero(self.broken)
        self.i_break = int(hits[0]) if hits.size else None

    @property
    def intact(self) -> slice:
        """The recorded steps up to and including the break (all when it never breaks)."""
        return slice(0, None if self.i_break is None else self.i_break + 1)


def paper_config(n_links: int = 3) -> SystemConfig:
    """The documented defaults: ``SystemConfig.paper`` with the 75-percentile wind at index 0."""
    return SystemConfig.paper(wind_percentile=75.0, n_links=n_links, load_rule=PAPER_LOAD_RULE)


def check_batching_equivalence(cfg: SystemConfig) -> None:
    """The batched runs share one configuration with per-system winds and helium; make sure
    that is the same as ``SystemConfig.paper(wind_percentile=p, helium_ratio=h)``."""
    for p, h in ((90.0, 1.0), (95.0, 1.0), (75.0, EXCESS_HELIUM)):
        other = SystemConfig.paper(
            wind_percentile=p, n_links=cfg.n_links, helium_ratio=h, load_rule=cfg.load_rule
        )
        same = dataclasses.replace(
            other,
            wind=cfg.wind,
            balloon=dataclasses.replace(other.balloon, helium_mass_kg=cfg.balloon.helium_mass_kg),
        )
        if same != cfg or not math.isclose(
            other.balloon.helium_mass_kg, h * cfg.balloon.helium_mass_kg, rel_tol=1e-12
        ):
            raise RuntimeError(f"SystemConfig.paper({p}, helium_ratio={h}) differs unexpectedly")


class Runner:
    """Runs cases that share a configuration in one batch of the simulator."""

    def __init__(self, cfg: SystemConfig, dt: float, progress: bool) -> None:
        self.cfg = cfg
        self.dt = dt
        self.progress = progress
        self.wall_s: dict[str, float] = {}

    def _simulator(self, size: int, winds: list[float]) -> tuple[Simulator, dict[float, int]]:
        sim = Simulator(self.cfg, batch_size=size)
        return sim, {p: sim.register_wind(WindProfile.summer_i(p)) for p in winds}

    def run(self, cases: list[Case], desc: str) -> dict[str, Trace]:
        """Run every case to its own end; finished systems leave the batch (the simulator is
        stateless, so a system's result does not depend on the rest of the batch)."""
        cfg, dt = self.cfg, self.dt
        t_wall = time.perf_counter()
        winds = sorted({c.wind for c in cases})
        sim, widx = self._simulator(len(cases), winds)
        cap = cfg.drum_capacity_m
        launch = np.array([c.kind == "launch" for c in cases])
        rate = np.array([c.rate for c in cases])
        start = np.where(launch, LAUNCH_START_M, cap)
        he = np.array([c.helium_ratio for c in cases]) * cfg.balloon.helium_mass_kg
        state = sim.equilibrium(
            start, wind_index=np.array([widx[c.wind] for c in cases]), helium_mass=he
        )
        helium0 = state.helium_mass.copy()
        vent_target = np.array([c.vent_fraction for c in cases]) * helium0
        # Duration estimate (for the progress bar and as a guard against a run that never ends).
        span = np.where(launch, cap - LAUNCH_START_M, cap - RETRIEVAL_END_M)
        dur = span / rate + np.where(launch, LAUNCH_HOLD_S, 0.0)
        t_max = 1.5 * dur + 2000.0
        full_since = np.full(len(cases), np.nan)
        rec: list[list] = [[] for _ in cases]

        def record(diag, rows):
            for j, i in enumerate(rows):
                rec[i].append(
                    (
                        diag.time[j],
                        diag.balloon_position[j].copy(),
                        diag.balloon_velocity[j].copy(),
                        diag.cable_length[j],
                        diag.tensions[j].copy(),
                        diag.strengths[j].copy(),
                        diag.tension_ratio_peak[j],
                        diag.dynamic_pressure[j],
                        diag.helium_mass[j],
                        diag.helium_vented_valve[j],
                        diag.helium_vented_ducts[j],
                        diag.hinge_positions[j].copy(),
                        bool(diag.broken[j]),
                        bool(diag.diverged[j]),
                    )
                )

        active = np.arange(len(cases))
        record(sim.diagnostics(state), active)
        bar = None
        if self.progress:
            from tqdm import tqdm

            bar = tqdm(total=int(np.ceil(dur.max() / dt)), desc=desc, unit="step", leave=True)
        while active.size:
            la = launch[active]
            length = state.cable_length
            remaining = np.maximum(length - RETRIEVAL_END_M, 0.0)
            cmd = np.where(la, rate[active], -np.minimum(rate[active], remaining / dt))
            vent = np.clip(
                (vent_target[active] - state.helium_vented_valve) / dt,
                0.0,
                cfg.balloon.max_vent_rate_kg_s,
            )
            state, diag = sim.step(state, cmd, vent, dt)
            record(diag, active)
            if bar is not None:
                bar.update(1)
            t = diag.time
            at_full = la & (diag.cable_length >= cap - 1e-6)
            first = at_full & np.isnan(full_since[active])
            full_since[active[first]] = t[first]
            done = np.where(
                la,
                at_full & (t >= full_since[active] + LAUNCH_HOLD_S - 1e-9),
                diag.cable_length <= RETRIEVAL_END_M + 0.5,
            )
            done |= diag.diverged | (t >= t_max[active])
            if np.any(done):
                keep = ~done
                active = active[keep]
                if active.size:
                    state = state.select(keep)
                    sim, _ = self._simulator(active.size, winds)
        if bar is not None:
            bar.close()
        self.wall_s[desc] = time.perf_counter() - t_wall

        out = {}
        for i, c in enumerate(cases):
            cols = list(zip(*rec[i], strict=True))
            arr = [np.array(v) for v in cols]
            out[c.key] = Trace(
                case=c,
                t=arr[0],
                x=arr[1][:, 0],
                z=arr[1][:, 1],
                vx=arr[2][:, 0],
                vz=arr[2][:, 1],
                length=arr[3],
                tensions=arr[4],
                strengths=arr[5],
                ratio_peak=arr[6],
                q=arr[7],
                helium=arr[8],
                vented_valve=arr[9],
                vented_ducts=arr[10],
                hinges=arr[11],
                broken=arr[12],
                diverged=bool(arr[13].any()),
                helium0=float(helium0[i]),
            )
        return out


# --------------------------------------------------------------------------------------------
# Metrics (paper units in the report: ft, lbf, lb/ft^2, s)
# --------------------------------------------------------------------------------------------
def _r(x: float, nd: int = 3) -> float | None:
    return None if x is None or not np.isfinite(x) else round(float(x), nd)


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
        "peak_tension_ratio_any_hinge": _r(tr.ratio_peak[:k].max()),
        "peak_ratio_hinge": int(np.argmax(ratio[i_pk])),
        "peak_ratio_time_s": _r(tr.t[i_pk], 0),
        "peak_ratio_altitude_ft": _r(tr.z[i_pk] / FT, 0),
        "peak_winch_tension_over_local_strength": _r(ratio[iw, 0]),
        "peak_winch_tension_lbf": _r(tr.tensions[:k, 0].max() / LBF, 0),
        "winch_strength_at_peak_ratio_lbf": _r(tr.strengths[iw, 0] / LBF, 0),
        "peak_balloon_tension_over_strength": _r(ratio[ib, -1]),
        "peak_balloon_tension_lbf": _r(tr.tensions[:k, -1].max() / LBF, 0),
        "balloon_end_strength_lbf": _r(tr.strengths[0, -1] / LBF, 0),
        "max_dynamic_pressure_psf": _r(tr.q[iq] / PSF),
        "max_dynamic_pressure_altitude_ft": _r(tr.z[iq] / FT, 0),
        "max_downrange_ft": _r(tr.x[:k].max() / FT, 0),
        "max_altitude_ft": _r(tr.z[:k].max() / FT, 0),
        "broken": tr.i_break is not None,
        "diverged": tr.diverged,
        "peak_tension_ratio_if_cable_held": _r(tr.ratio_peak.max()),
        "max_dynamic_pressure_if_cable_held_psf": _r(tr.q.max() / PSF),
        "max_altitude_if_cable_held_ft": _r(tr.z.max() / FT, 0),
        "final_altitude_if_cable_held_ft": _r(tr.z[-1] / FT, 0),
        "final_downrange_if_cable_held_ft": _r(tr.x[-1] / FT, 0),
        "duration_s": _r(tr.t[-1], 0),
        "helium_start_kg": _r(tr.helium0, 1),
        "helium_vented_valve_kg": _r(tr.vented_valve[-1], 1),
        "helium_lost_ducts_kg": _r(tr.vented_ducts[-1], 1),
    }
    if tr.i_break is not None:
        kb = tr.i_break
        out.update(
            time_to_break_s=_r(tr.t[kb], 0),
            break_altitude_ft=_r(tr.z[kb] / FT, 0),
            break_downrange_ft=_r(tr.x[kb] / FT, 0),
            break_length_m=_r(tr.length[kb], 0),
            break_hinge=int(np.argmax(ratio[kb])),
            break_hinge_ratios=[_r(v) for v in ratio[kb]],
        )
    if tr.case.kind == "launch":
        full = np.flatnonzero(tr.length >= tr.length.max() - 1e-6)
        if full.size:
            out["time_to_full_length_s"] = _r(tr.t[full[0]], 0)
        for zft in (20_000.0, 30_000.0, Q_LIMIT_FT, JET_TOP_FT):
            i = first_crossing(tr, zft)
            ok = i is not None and (tr.i_break is None or i <= tr.i_break)
            out[f"time_to_{zft:.0f}_ft_s"] = _r(tr.t[i], 0) if ok else None
            out[f"downrange_at_{zft:.0f}_ft_ft"] = _r(tr.x[i] / FT, 0) if ok else None
            out[f"downrange_at_{zft:.0f}_ft_if_cable_held_ft"] = (
                None if i is None else _r(tr.x[i] / FT, 0)
            )
        out["passes_jet_intact"] = bool((tr.z[:k] / FT >= JET_TOP_FT).any() and not tr.diverged)
        out["passes_jet_if_cable_held"] = bool((tr.z / FT >= JET_TOP_FT).any())
        out.update(q_profile_metrics(tr))
    return out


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
        "q_max_to_40000_ft_psf": _r(qs.max()),
        "q_min_2000_to_40000_ft_psf": _r(qs.min()),
        "q_std_over_mean_2000_to_40000_ft": _r(qs.std() / qs.mean()),
    }


# --------------------------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------------------------
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update(
        {
            "font.size": 9,
            "axes.titlesize": 10,
            "legend.fontsize": 7.5,
            "axes.grid": True,
            "grid.alpha": 0.35,
            "grid.linestyle": "-",
            "axes.formatter.useoffset": False,
        }
    )
    return plt


def _thousands(ax, y: bool = True) -> None:
    """Tick labels with thousands separators (x axis, and y unless ``y`` is False)."""
    from matplotlib.ticker import FuncFormatter

    fmt = FuncFormatter(lambda v, _p: f"{v:,.0f}")
    ax.xaxis.set_major_formatter(fmt)
    if y:
        ax.yaxis.set_major_formatter(fmt)


@dataclass
class Series:
    """One curve of a figure: a run, its label, colour and line style."""

    tr: Trace
    label: str
    color: str
    style: str = "-"


def _split_plot(ax, s: Series, xv: np.ndarray, yv: np.ndarray) -> None:
    """Solid up to the break (marked x), dotted after it (the model keeps the cable intact)."""
    k = s.tr.i_break
    if k is None:
        ax.plot(xv, yv, s.style, color=s.color, lw=1.6, label=s.label)
        return
    ax.plot(xv[: k + 1], yv[: k + 1], s.style, color=s.color, lw=1.6, label=s.label)
    ax.plot(xv[k:], yv[k:], ":", color=s.color, lw=1.0, alpha=0.8)
    ax.plot(xv[k], yv[k], "x", color=s.color, ms=9, mew=2.2)


def _break_legend(ax, series: list[Series]) -> None:
    from matplotlib.lines import Line2D

    handles, labels = ax.get_legend_handles_labels()
    if any(s.tr.i_break is not None for s in series):
        handles += [
            Line2D([], [], color="k", ls="none", marker="x", ms=8, mew=2),
            Line2D([], [], color="k", ls=":", lw=1.0),
        ]
        labels += ["cable breaks (tension = strength)", "after the break (as if it held)"]
    ax.legend(handles, labels, loc="best", framealpha=0.9)


def _finish(fig, path: Path, docs: list[Path]) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    for d in docs:
        fig.savefig(d, dpi=100)
    import matplotlib.pyplot as plt

    plt.close(fig)


def fig_trajectory(path, title, series, docs=(), note=""):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for s in series:
        _split_plot(ax, s, s.tr.x / FT, s.tr.z / FT)
    ax.set_xlabel("balloon range, downwind of the winch (ft)")
    ax.set_ylabel("balloon altitude (ft)")
    ax.set_title(title)
    _thousands(ax)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    _break_legend(ax, series)
    if note:
        ax.text(0.99, 0.01, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
    _finish(fig, path, list(docs))


def fig_tension(path, title, series, end: str, docs=(), note=""):
    """Tension at the winch (end='winch') or at the balloon (end='balloon') vs altitude, with the
    cable's local ultimate strength at that end as a dashed line."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    col = 0 if end == "winch" else -1
    for s in series:
        _split_plot(ax, s, s.tr.z / FT, s.tr.tensions[:, col] / LBF)
    if end == "winch":
        for s in series:
            k = len(s.tr.t) if s.tr.i_break is None else s.tr.i_break + 1
            ax.plot(
                s.tr.z[:k] / FT,
                s.tr.strengths[:k, 0] / LBF,
                ls=STRENGTH_LS,
                color=s.color,
                lw=0.9,
                alpha=0.8,
            )
        from matplotlib.lines import Line2D

        extra_h = [Line2D([], [], color="grey", ls=STRENGTH_LS, lw=0.9)]
        extra_l = ["ultimate strength at the winch (local, same colour)"]
    else:
        strength = series[0].tr.strengths[0, -1] / LBF
        ax.axhline(strength, color="k", ls=STRENGTH_LS, lw=1.2)
        extra_h, extra_l = [], []
        ax.text(
            0.01,
            strength,
            f" ultimate strength at the balloon end: {strength:,.0f} lbf",
            transform=ax.get_yaxis_transform(),
            va="bottom",
            fontsize=7.5,
        )
    ax.set_xlabel("balloon altitude (ft)")
    ax.set_ylabel(f"cable tension at the {end} (lbf)")
    ax.set_title(title)
    _thousands(ax)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    _break_legend(ax, series)
    if extra_h:
        leg = ax.get_legend()
        handles = [*leg.legend_handles, *extra_h]
        labels = [t.get_text() for t in leg.get_texts()] + extra_l
        ax.legend(handles, labels, loc="best", framealpha=0.9)
    if note:
        ax.text(0.99, 0.01, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
    _finish(fig, path, list(docs))


def fig_q(path, title, series, docs=(), note=""):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for s in series:
        _split_plot(ax, s, s.tr.z / FT, s.tr.q / PSF)
    ax.set_xlabel("balloon altitude (ft)")
    ax.set_ylabel("dynamic pressure on the balloon (lb/ft$^2$)")
    ax.set_title(title)
    _thousands(ax, y=False)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    _break_legend(ax, series)
    if note:
        ax.text(0.99, 0.01, note, transform=ax.transAxes, ha="right", va="bottom", fontsize=7)
    _finish(fig, path, list(docs))


def fig_winds(path, percentiles):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for p, c in zip(percentiles, COLORS, strict=False):
        w = WindProfile.summer_i(p)
        z = np.array(w.altitudes_m)
        v = np.array(w.speeds_mps)
        sel = z <= 40_000.0
        ax.plot(v[sel] / FT, z[sel] / FT, "-o", color=c, ms=3, lw=1.6, label=f"{p:g} percentile")
    ax.axhline(100_000, color="k", ls="--", lw=0.8)
    ax.text(2, 100_000, " float altitude 100,000 ft", va="bottom", fontsize=7.5)
    ax.set_xlabel("wind speed (ft/s)")
    ax.set_ylabel("altitude (ft)")
    ax.set_title(
        "Fig. 7 Summer I wind profiles (reconstructed from ERA5: 15 Jul + 15 Aug 1979-2019,\n"
        "CONUS latitude row 40 N, 122-71 W pooled; tabulated percentiles, not scaled)"
    )
    _thousands(ax)
    ax.set_xlim(left=0)
    ax.set_ylim(0, 130_000)
    ax.legend(loc="upper right")
    _finish(fig, path, [])


def fig_links_trajectory(path, tr3: Trace, tr5: Trace, times):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for tr, ls, lab in ((tr3, "-", "3 links"), (tr5, "--", "5 links")):
        ax.plot(tr.x / FT, tr.z / FT, ls, color="k" if ls == "-" else "tab:red", lw=1.6, label=lab)
    for t_s, c in zip(times, COLORS, strict=False):
        for tr, m in ((tr3, "o"), (tr5, "s")):
            i = int(np.argmin(np.abs(tr.t - t_s)))
            ax.plot(tr.x[i] / FT, tr.z[i] / FT, m, color=c, mfc="none", ms=8, mew=1.5)
        ax.plot([], [], "o", color=c, mfc="none", label=f"t = {t_s:g} s (o: 3 links, s: 5 links)")
    c = tr3.case
    ax.set_title(
        f"Fig. 5 Altitude vs balloon range for three- and five-link tethers\n"
        f"(launch in the {c.wind:g}-percentile wind at {c.rate:g} m/s)"
    )
    ax.set_xlabel("balloon range, downwind of the winch (ft)")
    ax.set_ylabel("balloon altitude (ft)")
    _thousands(ax)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="lower right")
    _finish(fig, path, [])


def fig_links_profiles(path, tr3: Trace, tr5: Trace, times):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    for t_s, c in zip(times, COLORS, strict=False):
        for tr, ls, m, lab in ((tr3, "-", "o", "3 links"), (tr5, "--", "s", "5 links")):
            i = int(np.argmin(np.abs(tr.t - t_s)))
            h = tr.hinges[i] / FT
            ax.plot(
                h[:, 0], h[:, 1], ls, marker=m, color=c, ms=4, lw=1.4, label=f"{lab}, {t_s:g} s"
            )
            ax.plot(tr.x[i] / FT, tr.z[i] / FT, "*", color=c, ms=9)
    ax.plot([], [], "*", color="k", label="balloon centre")
    c = tr3.case
    ax.set_title(
        "Fig. 6 Three- and five-link tether profiles at 500, 1000 and 1500 s after launch\n"
        f"(launch in the {c.wind:g}-percentile wind at {c.rate:g} m/s from {LAUNCH_START_M:g} m)"
    )
    ax.set_xlabel("range, downwind of the winch (ft)")
    ax.set_ylabel("altitude (ft)")
    _thousands(ax)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(loc="upper left", ncol=2)
    _finish(fig, path, [])


def fig_rate_sweep(path, sweep: dict[float, dict[float, dict]]):
    plt = _plt()
    fig, axs = plt.subplots(1, 2, figsize=(10, 4.2))
    for (p, rows), c in zip(sweep.items(), COLORS, strict=False):
        rates = sorted(rows)
        axs[0].plot(
            rates,
            [rows[r]["peak_tension_ratio_if_cable_held"] for r in rates],
            "-o",
            color=c,
            ms=4,
            label=f"{p:g} % wind",
        )
        axs[1].plot(
            rates,
            [rows[r]["q_max_to_40000_ft_psf"] for r in rates],
            "-o",
            color=c,
            ms=4,
            label=f"{p:g} % wind",
        )
    axs[0].axhline(1.0, color="k", ls="--", lw=1.0, label="ultimate strength")
    axs[0].set_ylabel("peak tension / local strength\n(any hinge, as if the cable held)")
    axs[1].set_ylabel("max dynamic pressure (lb/ft$^2$)\nup to 40,000 ft or the break")
    for a in axs:
        a.set_xlabel("launch winching rate (m/s)")
        sec = a.secondary_xaxis("top", functions=(ft_per_min, lambda v: v * FT / 60.0))
        sec.set_xlabel("(ft/min)", fontsize=8)
        a.legend(loc="best")
        for r, lab in ((SLOW, "slow"), (INTERMEDIATE, "int."), (FAST, "fast")):
            a.axvline(r, color="grey", lw=0.7, ls=":")
            a.text(r, a.get_ylim()[1], lab, fontsize=7, ha="center", va="top")
    fig.suptitle("Extra: effect of the launch winching rate (rate sweep, standard helium)")
    _finish(fig, path, [])


def fig_retrieval_rates(path, rows: list[dict]):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 5))
    groups: dict[tuple, list] = {}
    for r in rows:
        groups.setdefault((r["wind"], r["vent_fraction"]), []).append(r)
    for (p, vf), rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r["rate"])
        c = COLORS[[75.0, 90.0, 95.0].index(p)]
        ls = "-o" if vf > 0 else "-.s"
        lab = (
            f"{p:g} % wind, {vf * 100:.0f} % helium valved"
            if vf > 0
            else f"{p:g} % wind, no valving"
        )
        ax.plot([r["rate"] for r in rs], [r["peak"] for r in rs], ls, color=c, ms=5, label=lab)
    ax.axhline(1.0, color="k", ls="--", lw=1.0, label="ultimate strength")
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.set_xticks([0.25, 0.5, 1, 2.5, 5])
    ax.set_xticklabels(["0.25", "0.5", "1", "2.5", "5"])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("retrieval (reel-in) rate (m/s)")
    ax.set_ylabel("peak tension / local strength (any hinge, as if the cable held)")
    ax.set_title(
        "Extra: retrieval from full length - peak tension vs reel-in rate, with and without valving"
    )
    ax.legend(loc="best")
    _finish(fig, path, [])


# --------------------------------------------------------------------------------------------
# The study
# --------------------------------------------------------------------------------------------
def launch(wind, rate, helium=1.0, n_links=3, extra=False, note="") -> Case:
    key = f"launch_p{wind:g}_r{rate:g}_he{helium:g}_n{n_links}"
    return Case(key, "launch", wind, rate, helium, 0.0, n_links, extra, note)


def retrieval(wind, rate, vent=VENT_FRACTION, extra=False, note="") -> Case:
    key = f"retrieval_p{wind:g}_r{rate:g}_vent{vent:g}"
    return Case(key, "retrieval", wind, rate, 1.0, vent, 3, extra, note)


def build_cases(quick: bool) -> tuple[list[Case], list[Case], list[Case]]:
    """(launches with 3 links, launches with 5 links, retrievals)."""
    rates = QUICK_SWEEP_RATES if quick else SWEEP_RATES
    l3: dict[str, Case] = {}

    def add(c: Case) -> None:
        l3.setdefault(c.key, c)

    for p in (75.0, 90.0):
        for r in rates:
            extra = r not in (SLOW, INTERMEDIATE, FAST)
            add(launch(p, r, extra=extra, note="rate sweep" if extra else ""))
    for r in (SLOW, INTERMEDIATE, FAST) if not quick else (INTERMEDIATE,):
        add(launch(95.0, r))
    for r in (STANDARD_RATE, FAST) if not quick else (STANDARD_RATE,):
        add(launch(90.0, r, helium=EXCESS_HELIUM))
    l5 = [launch(75.0, STANDARD_RATE, n_links=5)]
    ret: list[Case] = []
    r_rates = (1.0,) if quick else RETRIEVAL_RATES
    for p in (75.0, 90.0):
        for r in r_rates:
            ret.append(retrieval(p, r))
            ret.append(retrieval(p, r, vent=0.0, extra=True, note="no valving"))
        for r in (INTERMEDIATE,) if quick else (SLOW, INTERMEDIATE):
            ret.append(retrieval(p, r, extra=True, note="launch-rate retrieval"))
    return list(l3.values()), l5, ret


def run_study(quick: bool, progress: bool) -> tuple[dict[str, Trace], dict]:
    dt = 20.0 if quick else 10.0
    cfg3 = paper_config(3)
    check_batching_equivalence(cfg3)
    cfg5 = paper_config(5)
    l3, l5, ret = build_cases(quick)
    r3 = Runner(cfg3, dt, progress)
    r5 = Runner(cfg5, dt, progress)
    traces = {}
    traces.update(r3.run(l3, "launches, N = 3"))
    traces.update(r5.run(l5, "launch, N = 5"))
    traces.update(r3.run(ret, "retrievals, N = 3"))
    # Numerical check: the wind-profile launches again with half the control interval.
    half = Runner(cfg3, dt / 2, progress)
    check = half.run([launch(p, STANDARD_RATE) for p in (75.0, 90.0, 95.0)], "dt check")
    info = {
        "dt_s": dt,
        "wall_s": {**r3.wall_s, **r5.wall_s, **half.wall_s},
        "cfg3": cfg3,
        "cfg5": cfg5,
        "dt_check": check,
    }
    return traces, info


def dt_check(traces: dict[str, Trace], check: dict[str, Trace], dt: float) -> dict:
    """Key numbers of the wind-profile launches at dt and dt/2 (the RK4 sub-steps are chosen
    automatically inside each interval; dt is the control and output interval)."""
    keys = (
        "peak_tension_ratio_if_cable_held",
        "time_to_break_s",
        "break_altitude_ft",
        "max_dynamic_pressure_psf",
        "final_altitude_if_cable_held_ft",
    )
    out = {}
    for key, tr in check.items():
        a, b = metrics(traces[key]), metrics(tr)
        out[key] = {k: {f"dt_{dt:g}": a.get(k), f"dt_{dt / 2:g}": b.get(k)} for k in keys}
    return out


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


def findings(traces: dict[str, Trace], m: dict[str, dict], qs: dict, quick: bool) -> list[dict]:
    """The seven findings of DESIGN.md: verdict, the numbers behind it, a one-line summary."""

    def L(p, r, he=1.0, n=3):
        return m[launch(p, r, he, n).key]

    def R(p, r, vent=VENT_FRACTION):
        return m[retrieval(p, r, vent).key]

    sr = STANDARD_RATE
    mode = "quick mode: reduced set, dt 20 s" if quick else "full run, dt 10 s"
    out = []

    # 1. three vs five links ----------------------------------------------------------------
    lc = link_comparison(
        traces[launch(75.0, sr).key], traces[launch(75.0, sr, n_links=5).key], (500, 1000, 1500)
    )
    rel = lc["max_position_difference_over_trajectory_extent"]
    prof_max = max(v["max_hinge_offset_from_5_link_profile_ft"] for v in lc["profiles"].values())
    v1 = "reproduced" if rel < 0.05 else ("partly reproduced" if rel < 0.15 else "not reproduced")
    out.append(
        {
            "id": 1,
            "statement": "A three-link tether gives nearly the same trajectory and profiles as a "
            "five-link one.",
            "verdict": v1,
            "basis": f"launch in the 75 % wind at {sr:g} m/s, N = 3 vs N = 5 ({mode}); "
            "'nearly the same' = balloon positions at equal times within 5 % of the "
            "trajectory's extent",
            "numbers": lc,
            "summary": f"75 %, {sr:g} m/s: balloon positions at equal times differ by at most "
            f"{lc['max_position_difference_ft']:,.0f} ft ({100 * rel:.1f} % of the trajectory's "
            f"extent, near float); hinges at 500/1000/1500 s within {prof_max:,.0f} ft of the "
            f"5-link profile; peak T/S {lc['peak_tension_ratio_3_links']:.3f} vs "
            f"{lc['peak_tension_ratio_5_links']:.3f}",
            "comment": "the profiles at 500, 1000 and 1500 s lie on each other (Fig. 6); the "
            "trajectories part only near the float altitude, where the 3-link balloon overshoots "
            "a little further (Fig. 5).",
        }
    )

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
    b90 = w[90.0].get("break_altitude_ft")
    b95 = w[95.0].get("break_altitude_ft")

    def brk(x):
        return f"breaks at {x['break_altitude_ft']:,.0f} ft" if x["broken"] else "intact"

    out.append(
        {
            "id": 2,
            "statement": "The balloon ascends in a 75-percentile wind but lacks the lift to pull "
            "through the high dynamic-pressure region of a 90- or 95-percentile wind.",
            "verdict": v2,
            "basis": f"launches at the standard rate {sr:g} m/s in the 75/90/95 % winds ({mode}); "
            f"'through the high-wind region' = above {JET_TOP_FT:,.0f} ft (q peaks near "
            "38,000 ft)",
            "numbers": nums2,
            "summary": f"{sr:g} m/s: 75 % intact to {w[75.0]['max_altitude_ft']:,.0f} ft; 90 % "
            f"{brk(w[90.0])} (if it held, it would get through and settle at "
            f"{w[90.0]['final_altitude_if_cable_held_ft']:,.0f} ft); 95 % {brk(w[95.0])} and "
            f"even if it held stays in the jet at {w[95.0]['final_altitude_if_cable_held_ft']:,.0f}"
            f" ft with all cable out (a static equilibrium at "
            f"{qs['95']['equilibrium_altitude_at_full_length_ft']:,.0f} ft exists but is not "
            "reached)",
            "comment": (
                "75 %: the balloon climbs through the jet and reaches the float altitude. 95 %: "
                f"the cable breaks at {_fmt(b95)} ft, and with an unbreakable cable the balloon "
                "stays on the lower branch of the static solutions, held in the jet with all the "
                "cable out: it lacks the lift to pull through. 90 %: the cable breaks in the jet "
                f"at {_fmt(b90)} ft; the balloon itself would get through (and at "
                f"{FAST:g} m/s it does, intact), held below the float altitude at full length. "
                "In the model the 90 % wind defeats the cable rather than the lift."
            ),
        }
    )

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
    out.append(
        {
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
            },
            "summary": f"{sr:g} m/s: 75 % peak T/S {w75['peak_tension_ratio_any_hinge']:.2f}; "
            f"90 % breaks at hinge {w90.get('break_hinge')} (winch) at "
            f"{_fmt(w90.get('time_to_break_s'))} s, {_fmt(w90.get('break_altitude_ft'))} ft "
            f"(T/S {w90['peak_tension_ratio_if_cable_held']:.2f} if it held); balloon end "
            f"{w75['peak_balloon_tension_over_strength']:.2f} (75 %) and "
            f"{w90['peak_balloon_tension_over_strength']:.2f} (90 %) of its strength",
            "comment": "the winch end of the tapered cable is its thinnest part once the cable is "
            "long; the tension there peaks while the balloon is in the jet.",
        }
    )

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
    out.append(
        {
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
                    f"{p:g}": L(p, slowest)["peak_tension_ratio_if_cable_held"]
                    for p in (75.0, 90.0)
                },
                "static_equilibria_max_winch_ratio_solver_branch": {
                    p: qs[p]["max_winch_ratio_on_solver_branch"] for p in qs
                },
            },
            "summary": f"{ws} % wind, {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s: range at 40,000 ft "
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
            f" at {slowest:g} m/s)",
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
    )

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
    if main_ok[RATE_STUDY_WIND]:
        v5 = "reproduced"
    elif any(extra_ok.values()):
        v5 = "partly reproduced"
    else:
        v5 = "not reproduced"

    def qline(p):
        t = q_tab[f"{p:g}"]
        return ", ".join(
            f"{r:g}: {t[f'{r:g}']['q_max_to_40000_ft_psf']:.2f} "
            f"({t[f'{r:g}']['q_std_over_mean_2000_to_40000_ft']:.2f})"
            for r in (SLOW, INTERMEDIATE, FAST, EXTRA_FAST)
        )

    out.append(
        {
            "id": 5,
            "statement": "An intermediate winching rate gives a nearly constant dynamic pressure "
            "up to about 40,000 ft, with a lower maximum than slower or faster rates.",
            "verdict": v5,
            "basis": f"q from 2,000 ft to 40,000 ft (or the break) of the launches at "
            f"{SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s and the extra case {EXTRA_FAST:g} m/s "
            f"({mode}); 'nearly constant' = smallest std/mean of q over that range",
            "numbers": {
                "by_wind_and_rate": q_tab,
                f"trend_with_{SLOW:g}_{INTERMEDIATE:g}_{FAST:g}_mps": {
                    f"{p:g}": main_ok[p] for p in main_ok
                },
                f"trend_with_extra_triple_{shifted[0]:g}_{shifted[1]:g}_{shifted[2]:g}_mps": {
                    f"{p:g}": extra_ok[p] for p in extra_ok
                },
            },
            "summary": "q max up to 40,000 ft in psf (std/mean) by rate m/s - 90 %: "
            f"{qline(90.0)}; 75 %: {qline(75.0)}. With {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} the "
            f"maximum falls monotonically; with the extra triple {shifted[0]:g}/{shifted[1]:g}/"
            f"{shifted[2]:g} m/s the middle rate is the flattest and lowest",
            "comment": (
                f"with {SLOW:g}/{INTERMEDIATE:g}/{FAST:g} m/s the slow runs are pushed by the jet "
                "and the fast one is pulled up through it, so q max falls with the rate. Above "
                f"about {FAST:g} m/s the ascent speed itself raises q at low altitude, so the "
                f"paper's trend appears with the extra triple {shifted[0]:g}/{shifted[1]:g}/"
                f"{shifted[2]:g} m/s ({shifted[1]:g} m/s nearly constant). That intermediate "
                "rate is one at which the 90 % launch does not break, unlike the rate "
                f"({STANDARD_RATE:g} m/s) that reproduces findings 3 and 6: no single set of "
                "rates reproduces findings 3, 5 and 6 together in the model."
            ),
        }
    )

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
    out.append(
        {
            "id": 6,
            "statement": "50 percent excess helium ascends faster but with higher tensions and "
            "dynamic pressures, and reaches the ultimate cable strength sooner (90-percentile "
            "wind).",
            "verdict": v6,
            "basis": f"90 % wind, helium ratio 1.0 vs {EXCESS_HELIUM:g}, at {sr:g} m/s (and "
            f"{FAST:g} m/s in the full run); tensions and q compared where both balloons pass "
            f"the same altitude with the cable intact ({mode})",
            "numbers": n6,
            "summary": f"{sr:g} m/s, 1.0 vs {EXCESS_HELIUM:g}: 20,000 ft at "
            f"{_fmt(a['time_to_20000_ft_s'])} vs {_fmt(b['time_to_20000_ft_s'])} s; break at "
            f"{_fmt(a.get('time_to_break_s'))} vs {_fmt(b.get('time_to_break_s'))} s "
            f"({_fmt(a.get('break_altitude_ft'))} vs {_fmt(b.get('break_altitude_ft'))} ft); "
            f"peak winch tension {a['peak_winch_tension_lbf']:,.0f} vs "
            f"{b['peak_winch_tension_lbf']:,.0f} lbf, balloon {a['peak_balloon_tension_lbf']:,.0f}"
            f" vs {b['peak_balloon_tension_lbf']:,.0f} lbf; q at equal altitude "
            f"{100 * min(dq, default=math.nan):+.0f} to {100 * max(dq, default=math.nan):+.0f} %",
            "comment": "the extra lift pulls the balloon up more steeply (less drift) and loads "
            "the cable by the extra free lift at once; the cable at the winch reaches its "
            "strength lower down, while the balloon is still below the jet.",
        }
    )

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
    vented_ok = all(not R(p, r)["broken"] for p in (75.0, 90.0) for r in rr)
    unvented_worse = all(
        R(p, r, 0.0)["peak_tension_ratio_if_cable_held"]
        > R(p, r)["peak_tension_ratio_if_cable_held"]
        for p in (75.0, 90.0)
        for r in rr
    )
    unvented_breaks_90 = all(R(90.0, r, 0.0)["broken"] for r in rr)
    launch_rate_breaks_90 = R(90.0, INTERMEDIATE)["broken"]
    q_higher = all(
        R(p, r)["max_dynamic_pressure_psf"] > L(p, sr)["max_dynamic_pressure_psf"]
        for p in (75.0, 90.0)
        for r in rr
    )
    t_higher = all(
        R(p, r)["peak_tension_ratio_if_cable_held"] > L(p, sr)["peak_tension_ratio_if_cable_held"]
        for p in (75.0, 90.0)
        for r in rr
    )
    checks7 = {
        "slow_valved_retrievals_within_strength": vented_ok,
        "no_valving_gives_higher_tension": unvented_worse,
        "no_valving_breaks_in_90": unvented_breaks_90,
        f"valved_retrieval_at_launch_rate_{INTERMEDIATE:g}_breaks_in_90": launch_rate_breaks_90,
        "dynamic_pressure_higher_than_launch": q_higher,
        "peak_tension_ratio_higher_than_launch": t_higher,
    }
    n7["checks"] = checks7
    v7 = _verdict(sum(checks7.values()), len(checks7), 3)

    def rline(p):
        parts = []
        for r in rr:
            a, b = R(p, r), R(p, r, 0.0)
            parts.append(
                f"{r:g} m/s {a['peak_tension_ratio_if_cable_held']:.2f}"
                f"{' (breaks)' if a['broken'] else ''} valved / "
                f"{b['peak_tension_ratio_if_cable_held']:.2f}{' (breaks)' if b['broken'] else ''}"
                " not"
            )
        x = R(p, INTERMEDIATE)
        parts.append(
            f"{INTERMEDIATE:g} m/s valved {x['peak_tension_ratio_if_cable_held']:.2f}"
            f"{' (breaks)' if x['broken'] else ''}"
        )
        qr = max(R(p, r)["max_dynamic_pressure_psf"] for r in rr)
        return (
            f"{p:g} %: peak T/S "
            + ", ".join(parts)
            + f"; launch {L(p, sr)['peak_tension_ratio_if_cable_held']:.2f}; q max "
            f"{qr:.2f} vs launch {L(p, sr)['max_dynamic_pressure_psf']:.2f} psf"
        )

    out.append(
        {
            "id": 7,
            "statement": "Retrieval needs winching an order of magnitude slower and 20 percent of "
            "the helium valved off to stay within strength, and still sees higher tensions and "
            "dynamic pressures than launch in the same winds.",
            "verdict": v7,
            "basis": f"retrieval from equilibrium at full length to {RETRIEVAL_END_M:g} m at "
            f"{'/'.join(f'{r:g}' for r in rr)} m/s, valving {100 * VENT_FRACTION:.0f} % of the "
            "helium at the start (1 kg/s), vs no valving and vs reel-in at launch rates; "
            f"compared with the launch at {sr:g} m/s in the same wind ({mode})",
            "numbers": n7,
            "summary": f"{rline(90.0)}. {rline(75.0)}",
            "comment": (
                "valving is what keeps the 90 % retrieval within strength: without it every slow "
                "retrieval breaks at the winch in the jet; with it the peak is about 0.95. The "
                "reel-in rate matters less than the paper implies: the valved retrieval breaks "
                f"at {INTERMEDIATE:g} m/s but holds at {SLOW:g} m/s in the full run. Dynamic "
                "pressure is higher than in the launch (the balloon descends through the jet "
                "far downrange, slowly, and the reel-in adds to the relative wind), but the "
                "tensions of the valved retrieval are lower than the launch's: the 20 % valving "
                "removes more load than the retrieval adds. Without valving they are higher."
            ),
        }
    )
    return out


# --------------------------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------------------------
def system_parameters(cfg: SystemConfig) -> dict:
    b, t, w = cfg.balloon, cfg.tether, cfg.winch
    return {
        "constructor": "SystemConfig.paper(wind_percentile=p, n_links=N, helium_ratio=h, "
        f"load_rule={cfg.load_rule!r}) (documented defaults, the paper's load rule)",
        "balloon": {
            "design_volume_m3": _r(b.design_volume_m3, 0),
            "design_volume_ft3": _r(b.design_volume_m3 / FT**3, -3),
            "design_radius_m": _r(b.design_radius_m, 2),
            "envelope_mass_kg": b.envelope_mass_kg,
            "payload_mass_kg": b.payload_mass_kg,
            "nominal_helium_kg": _r(b.helium_mass_kg, 2),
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
            "length_m": _r(t.length_m, 1),
            "length_ft": _r(t.length_m / FT, 0),
            "top_diameter_mm": _r(float(t.diameter(0.0)) * 1e3, 3),
            "bottom_diameter_mm": _r(float(t.diameter(t.length_m)) * 1e3, 3),
            "strength_top_lbf": _r(float(t.strength(0.0)) / LBF, 0),
            "strength_bottom_lbf": _r(float(t.strength(t.length_m)) / LBF, 0),
            "strength_top_N": _r(float(t.strength(0.0)), 0),
            "strength_bottom_N": _r(float(t.strength(t.length_m)), 0),
            "mass_kg": _r(float(t.cumulative_mass(t.length_m)), 1),
            "design": "strength = 2 x static tension at equilibrium at 100,000 ft in the "
            "75-percentile Summer I wind (factor of safety 2)",
        },
        "winch": dataclasses.asdict(w) | {"drum_capacity_used_m": _r(cfg.drum_capacity_m, 1)},
        "float_altitude_m": cfg.float_altitude_m,
        "gravity": cfg.gravity,
        "pitch_dof": cfg.pitch_dof,
        "integration": {
            "method": "RK4 with automatic sub-steps",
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
            f"{p:g}": _r(float(WindProfile.summer_i(p).speed(12_000.0)), 1) for p in (75, 90, 95)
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
        "winch_rate_ft_per_min": _r(ft_per_min(c.rate) * (1 if c.kind == "launch" else -1), 1),
        "helium_ratio": c.helium_ratio,
        "helium_kg": _r(c.helium_ratio * cfg.balloon.helium_mass_kg, 1),
        "vent_schedule": vent,
        "vent_fraction": c.vent_fraction,
        "n_links": c.n_links,
        "dt_s": dt,
        "start": (
            f"static equilibrium at {LAUNCH_START_M:g} m of cable"
            if c.kind == "launch"
            else f"static equilibrium at the full length {cfg.drum_capacity_m:.0f} m"
        ),
        "start_length_m": LAUNCH_START_M if c.kind == "launch" else _r(cfg.drum_capacity_m, 1),
        "end": (
            f"full length {cfg.drum_capacity_m:.0f} m, then held {LAUNCH_HOLD_S:g} s"
            if c.kind == "launch"
            else f"{RETRIEVAL_END_M:g} m of cable left"
        ),
    }


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        return f"{v:,.0f}" if abs(v) >= 100 else f"{v:.3g}"
    return str(v)


def write_markdown(path: Path, report: dict) -> None:
    lines = [
        "# Reproduction of Doyle & Vorachek's tethered-balloon study",
        "",
        f"Mode: **{report['mode']}** (dt {report['dt_s']:g} s). Generated by "
        f"`scripts/reproduce_paper.py` in {report['runtime_s']:.0f} s.",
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
        "| case | kind | extra | wind | rate m/s | ft/min | helium ratio | valving | N | dt s "
        "| peak T/S (if held) | broken (t s, alt ft, hinge) | max q psf (alt ft) | final alt ft |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c in report["cases"]:
        r = c["results"]
        brk = "no"
        if r["broken"]:
            t_b, z_b, h_b = r["time_to_break_s"], r["break_altitude_ft"], r["break_hinge"]
            brk = f"yes ({t_b:,.0f} s, {z_b:,.0f}, {h_b})"
        lines.append(
            f"| {c['key']} | {c['kind']} | {_fmt(c['extra'])} {c['note']} "
            f"| {c['wind_percentile']:g} | {c['winch_rate_mps']:g} "
            f"| {c['winch_rate_ft_per_min']:,.0f} | {c['helium_ratio']:g} "
            f"| {100 * c['vent_fraction']:.0f} % | {c['n_links']} | {c['dt_s']:g} "
            f"| {r['peak_tension_ratio_if_cable_held']:.3f} | {brk} "
            f"| {r['max_dynamic_pressure_psf']:.2f} ({r['max_dynamic_pressure_altitude_ft']:,.0f}) "
            f"| {r['final_altitude_if_cable_held_ft']:,.0f} |"
        )
    lines += [
        "",
        "Launches start from static equilibrium at "
        f"{LAUNCH_START_M:g} m of cable and pay out at a constant rate to the full length, then "
        f"hold {LAUNCH_HOLD_S:g} s. The simulator does not sever a cable that reaches its "
        "strength: the run goes on as if it held (dotted in the figures); results after a break "
        "are marked as such.",
        "",
        "## Figures",
        "",
        *[f"- `{name}`: {desc}" for name, desc in report["figures"].items()],
        "",
    ]
    path.write_text("\n".join(lines), encoding="utf-8")


def make_figures(out: Path, docs: Path | None, traces: dict[str, Trace], quick: bool) -> dict:
    figs: dict[str, str] = {}
    sr = STANDARD_RATE

    def T(key: Case) -> Trace:
        return traces[key.key]

    def docs_for(name: str) -> list[Path]:
        return [docs / name] if docs is not None else []

    def reg(name, desc):
        figs[name] = desc
        return out / name

    times = (500, 1000, 1500)
    fig_links_trajectory(
        reg("fig05_links_trajectory.png", "altitude vs range, 3 vs 5 links"),
        T(launch(75.0, sr)),
        T(launch(75.0, sr, n_links=5)),
        times,
    )
    fig_links_profiles(
        reg("fig06_links_profiles.png", "tether profiles at 500/1000/1500 s, 3 vs 5 links"),
        T(launch(75.0, sr)),
        T(launch(75.0, sr, n_links=5)),
        times,
    )
    fig_winds(
        reg("fig07_summer_i_winds.png", "reconstructed Summer I 75/90/95 profiles"), (75, 90, 95)
    )

    # 9-12: wind profile at the standard rate
    ws = [
        Series(T(launch(p, sr)), f"Summer I {p:g} percentile", c)
        for p, c in zip((75.0, 90.0, 95.0), COLORS, strict=False)
    ]
    sub = f"(launch at {sr:g} m/s = {ft_per_min(sr):,.0f} ft/min, N = 3)"
    fig_trajectory(
        reg("fig09_wind_trajectory.png", "effect of wind profile on the launch trajectory"),
        f"Fig. 9 Effect of wind profile on balloon launch trajectory\n{sub}",
        ws,
        docs_for("fig09_wind_trajectory.png"),
    )
    fig_tension(
        reg("fig10_wind_winch_tension.png", "effect of wind profile on tension at the winch"),
        f"Fig. 10 Effect of wind profile on cable tension at winch\n{sub}",
        ws,
        "winch",
        docs_for("fig10_winch_tension.png"),
    )
    fig_tension(
        reg("fig11_wind_balloon_tension.png", "effect of wind profile on tension at the balloon"),
        f"Fig. 11 Effect of wind profile on cable tension at balloon\n{sub}",
        ws,
        "balloon",
    )
    fig_q(
        reg("fig12_wind_dynamic_pressure.png", "effect of wind profile on dynamic pressure"),
        f"Fig. 12 Effect of wind profile on dynamic pressure acting on balloon\n{sub}",
        ws,
    )

    # 13-16: winching rate in the rate-study wind (+ the extra fast case)
    p = RATE_STUDY_WIND
    names = {SLOW: "slow", INTERMEDIATE: "intermediate", FAST: "fast"}
    rs = [
        Series(T(launch(p, r)), f"{names[r]}: {r:g} m/s ({ft_per_min(r):,.0f} ft/min)", c)
        for r, c in zip((SLOW, INTERMEDIATE, FAST), COLORS, strict=False)
    ]
    rs.append(
        Series(
            T(launch(p, EXTRA_FAST)),
            f"extra: {EXTRA_FAST:g} m/s ({ft_per_min(EXTRA_FAST):,.0f} ft/min, winch max)",
            "tab:orange",
            "-.",
        )
    )
    sub = f"(Summer I {p:g}-percentile wind, N = 3)"
    fig_trajectory(
        reg("fig13_rate_trajectory.png", "effect of winching rate on the launch trajectory"),
        f"Fig. 13 Effect of winching rate on balloon launch trajectory\n{sub}",
        rs,
    )
    fig_tension(
        reg("fig14_rate_winch_tension.png", "effect of winching rate on tension at the winch"),
        f"Fig. 14 Effect of winching rate on cable tension at winch\n{sub}",
        rs,
        "winch",
        docs_for("fig14_rate_winch_tension.png"),
    )
    fig_tension(
        reg("fig15_rate_balloon_tension.png", "effect of winching rate on tension at the balloon"),
        f"Fig. 15 Effect of winching rate on cable tension at balloon\n{sub}",
        rs,
        "balloon",
    )
    fig_q(
        reg("fig16_rate_dynamic_pressure.png", "effect of winching rate on dynamic pressure"),
        f"Fig. 16 Effect of winching rate on dynamic pressure acting on balloon\n{sub}",
        rs,
    )

    # 17-20: excess helium
    hs = [
        Series(T(launch(90.0, sr)), "normal helium (ratio 1.0)", COLORS[0]),
        Series(
            T(launch(90.0, sr, EXCESS_HELIUM)),
            f"50 % excess helium (ratio {EXCESS_HELIUM:g})",
            COLORS[1],
        ),
    ]
    sub = f"(Summer I 90-percentile wind, launch at {sr:g} m/s, N = 3)"
    fig_trajectory(
        reg("fig17_helium_trajectory.png", "effect of excess buoyancy on the launch trajectory"),
        f"Fig. 17 Effect of excess buoyancy on balloon launch trajectory\n{sub}",
        hs,
    )
    fig_tension(
        reg("fig18_helium_winch_tension.png", "effect of excess buoyancy on tension at the winch"),
        f"Fig. 18 Effect of excess buoyancy on cable tension at winch\n{sub}",
        hs,
        "winch",
    )
    fig_tension(
        reg(
            "fig19_helium_balloon_tension.png",
            "effect of excess buoyancy on tension at the balloon",
        ),
        f"Fig. 19 Effect of excess buoyancy on cable tension at balloon\n{sub}",
        hs,
        "balloon",
    )
    fig_q(
        reg("fig20_helium_dynamic_pressure.png", "effect of excess buoyancy on dynamic pressure"),
        f"Fig. 20 Effect of excess buoyancy on dynamic pressure acting on balloon\n{sub}",
        hs,
    )

    # 21-24: retrieval
    rr = 1.0 if quick else RETRIEVAL_STANDARD
    ret = []
    for p, c in zip((75.0, 90.0), COLORS, strict=False):
        ret.append(
            Series(
                T(retrieval(p, rr)),
                f"Summer I {p:g} %, {100 * VENT_FRACTION:.0f} % helium valved",
                c,
            )
        )
    for p, c in zip((75.0, 90.0), COLORS, strict=False):
        ret.append(Series(T(retrieval(p, rr, 0.0)), f"extra: {p:g} %, no valving", c, "-."))
    sub = (
        f"(reel-in at {rr:g} m/s = {ft_per_min(rr):,.0f} ft/min from full length to "
        f"{RETRIEVAL_END_M:g} m, N = 3)"
    )
    fig_trajectory(
        reg("fig21_retrieval_trajectory.png", "effect of wind profile on the retrieval trajectory"),
        f"Fig. 21 Effect of wind profile on balloon retrieval trajectory\n{sub}",
        ret,
    )
    fig_tension(
        reg("fig22_retrieval_winch_tension.png", "retrieval: tension at the winch"),
        f"Fig. 22 Effect of wind profile on cable tension at winch (retrieval)\n{sub}",
        ret,
        "winch",
    )
    fig_tension(
        reg("fig23_retrieval_balloon_tension.png", "retrieval: tension at the balloon"),
        f"Fig. 23 Effect of wind profile on cable tension at balloon (retrieval)\n{sub}",
        ret,
        "balloon",
    )
    fig_q(
        reg("fig24_retrieval_dynamic_pressure.png", "retrieval: dynamic pressure"),
        f"Fig. 24 Effect of wind profile on dynamic pressure acting on balloon (retrieval)\n{sub}",
        ret,
    )
    return figs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="reduced set, dt 20 s (< 2 min)")
    ap.add_argument("--docs", type=Path, default=None, help="also write README figures here")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    if args.docs is not None:
        args.docs.mkdir(parents=True, exist_ok=True)
    progress = (not args.quick) and sys.stderr.isatty()

    traces, info = run_study(args.quick, progress)
    cfg3 = info["cfg3"]
    m = {k: metrics(tr) for k, tr in traces.items()}
    qs = quasi_static(cfg3)
    fnd = findings(traces, m, qs, args.quick)
    for f in fnd:
        assert f["verdict"] in VERDICTS

    figs = make_figures(args.out, args.docs, traces, args.quick)
    sweep: dict[float, dict[float, dict]] = {}
    for c in (tr.case for tr in traces.values()):
        if (
            c.kind == "launch"
            and c.n_links == 3
            and c.helium_ratio == 1.0
            and c.wind in (75.0, 90.0)
        ):
            sweep.setdefault(c.wind, {})[c.rate] = m[c.key]
    fig_rate_sweep(args.out / "extra_rate_sweep.png", sweep)
    figs["extra_rate_sweep.png"] = (
        "extra: peak tension/strength and max q up to 40,000 ft vs launch rate"
    )
    rrows = [
        {
            "wind": c.wind,
            "rate": c.rate,
            "vent_fraction": c.vent_fraction,
            "peak": m[c.key]["peak_tension_ratio_if_cable_held"],
        }
        for c in (tr.case for tr in traces.values())
        if c.kind == "retrieval"
    ]
    fig_retrieval_rates(args.out / "extra_retrieval_rates.png", rrows)
    figs["extra_retrieval_rates.png"] = (
        "extra: retrieval peak tension/strength vs reel-in rate, valved or not"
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
        f"the full length, then held {LAUNCH_HOLD_S:g} s",
        "excess helium": f"helium ratio {EXCESS_HELIUM:g} (SystemConfig.paper(helium_ratio=1.5)); "
        "the tether is the same (designed with the nominal fill)",
        "links": "N = 3 everywhere, N = 5 for the check of Figs. 5-6",
        "breaks": "a cable break is tension >= ultimate strength at any hinge during a step "
        "(Diagnostics.broken); the model does not sever the cable, so a run goes on as if it "
        "held (dotted in the figures). Peaks, maxima and crossings are taken up to the break; "
        "keys ending in _if_cable_held cover the whole run including that continuation",
        "batching": "all 3-link launches in one batch (per-system winds and helium), the "
        "retrievals in another; a system leaves the batch at its own end",
    }
    report = {
        "paper": "Doyle, G. R. and Vorachek, J. J., Mathematical Model for the Ascent and "
        "Descent of a High-Altitude Tethered Balloon (Goodyear Aerospace, 1968)",
        "mode": "quick" if args.quick else "full",
        "dt_s": info["dt_s"],
        "runtime_s": 0.0,
        "simulation_wall_s": {k: round(v, 1) for k, v in info["wall_s"].items()},
        "units": "report numbers in ft, lbf, lb/ft^2, s unless the key says m, m/s, kg or N",
        "findings": fnd,
        "choices": choices,
        "wind_reconstruction": wind_reconstruction(),
        "system": {"n3": system_parameters(cfg3), "n5_links": info["cfg5"].n_links},
        "quasi_static_equilibrium": qs,
        "numerical_check_half_dt": dt_check(traces, info["dt_check"], info["dt_s"]),
        "cases": [
            {**case_parameters(tr.case, cfg3, info["dt_s"]), "results": m[k]}
            for k, tr in traces.items()
        ],
        "figures": figs,
    }
    report["runtime_s"] = round(time.perf_counter() - t0, 1)
    (args.out / "report.json").write_text(json.dumps(report, indent=1), encoding="utf-8")
    write_markdown(args.out / "REPORT.md", report)
    print(f"{'mode':>8}: {report['mode']}, {len(traces)} runs, {report['runtime_s']:.0f} s")
    for f in fnd:
        print(f"finding {f['id']}: {f['verdict']:<18} {f['summary'][:150]}")
    print(f"wrote {args.out / 'report.json'}, {args.out / 'REPORT.md'} and {len(figs)} figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
