"""Runs the cases in batches of the simulator and records their histories."""

from __future__ import annotations

import sys
import time

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, WindProfile

from .cases import (
    CONVERGED_N,
    CONVERGED_RULE,
    LAUNCH_HOLD_S,
    LAUNCH_START_M,
    MAX_HOLD_S,
    MODELS,
    RETRIEVAL_END_M,
    SETTLE_TOL_M,
    SETTLE_WINDOW_S,
    STANDARD_RATE,
    Case,
    Trace,
    build_cases,
    check_batching_equivalence,
    in_model,
    launch,
    model_config,
    paper_config,
)
from .metrics import metrics


class Runner:
    """Runs cases that share a configuration in one batch of the simulator."""

    def __init__(self, cfg: SystemConfig, dt: float, progress: bool | str) -> None:
        """``progress``: "bar" for a tqdm bar per batch, True for a line at each batch's start
        and end (on stderr), False for silence."""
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
        t_max = 1.5 * span / rate + np.where(launch, MAX_HOLD_S, 0.0) + 2000.0
        lag = max(1, round(SETTLE_WINDOW_S / dt))  # recorded steps in the settling window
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
                        bool(diag.slack[j]),
                        bool(diag.cable_grounded[j]),
                    )
                )

        active = np.arange(len(cases))
        record(sim.diagnostics(state), active)
        bar = None
        if self.progress == "bar":
            from tqdm import tqdm

            bar = tqdm(total=int(np.ceil(dur.max() / dt)), desc=desc, unit="step", leave=True)
        elif self.progress:
            print(f"  {desc}: {len(cases)} runs ...", file=sys.stderr, flush=True)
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
            held = t - full_since[active]
            settled = np.array(
                [
                    bool(ok)
                    and len(rec[i]) > lag
                    and np.ptp([row[1][1] for row in rec[i][-lag - 1 :]]) < SETTLE_TOL_M
                    for i, ok in zip(
                        active, la & at_full & (held >= LAUNCH_HOLD_S - 1e-9), strict=True
                    )
                ]
            )
            done = np.where(
                la,
                at_full & (held >= LAUNCH_HOLD_S - 1e-9) & (settled | (held >= MAX_HOLD_S - 1e-9)),
                diag.cable_length <= RETRIEVAL_END_M + 0.5,
            )
            # Out of lift (a slack cable or the balloon down) ends the model's validity: the run
            # stops there. The cable on the ground at the winch does not end anything (v2).
            done |= diag.diverged | diag.slack | (t >= t_max[active])
            if np.any(done):
                keep = ~done
                active = active[keep]
                if active.size:
                    state = state.select(keep)
                    sim, _ = self._simulator(active.size, winds)
        if bar is not None:
            bar.close()
        self.wall_s[desc] = time.perf_counter() - t_wall
        if self.progress and bar is None:
            print(f"  {desc}: done in {self.wall_s[desc]:.0f} s", file=sys.stderr, flush=True)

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
                slack=arr[14],
                grounded=arr[15],
                helium0=float(helium0[i]),
            )
        return out


def run_study(quick: bool, progress: bool | str) -> tuple[dict[str, Trace], dict]:
    """Every case of :func:`build_cases`, one batch per chain model (load rule, N), and the
    wind-profile launches again with half the control interval."""
    dt = 20.0 if quick else 10.0
    cfg3 = paper_config(3)
    check_batching_equivalence(cfg3)
    cases = build_cases(quick)
    models: dict[tuple[str, int], list[Case]] = {}
    for c in cases:
        models.setdefault((c.load_rule, c.n_links), []).append(c)
    traces: dict[str, Trace] = {}
    wall: dict[str, float] = {}
    configs: dict[str, SystemConfig] = {}
    for (rule, n), group in models.items():
        cfg = model_config(n, rule)
        configs[f"{rule}, N = {n}"] = cfg
        for kind in ("launch", "retrieval"):
            sel = [c for c in group if c.kind == kind]
            if sel:
                runner = Runner(cfg, dt, progress)
                traces.update(runner.run(sel, f"{kind}s, {rule}, N = {n}"))
                wall.update(runner.wall_s)
    traces = {c.key: traces[c.key] for c in cases}
    # Numerical check: the wind-profile launches again with half the control interval, with
    # the converged model (the verdicts' basis) and the paper's.
    check: dict[str, Trace] = {}
    for model, (n, rule) in MODELS.items():
        half = Runner(model_config(n, rule), dt / 2, progress)
        sel = [in_model(launch(p, STANDARD_RATE), model) for p in (75.0, 90.0, 95.0)]
        check.update(half.run(sel, f"dt check, {rule}, N = {n}"))
        wall.update(half.wall_s)
    info = {
        "dt_s": dt,
        "wall_s": wall,
        "cfg3": cfg3,
        "cfg5": paper_config(5),
        "cfg_converged": model_config(CONVERGED_N, CONVERGED_RULE),
        "configs": configs,
        "dt_check": check,
    }
    return traces, info


def dt_check(traces: dict[str, Trace], check: dict[str, Trace], dt: float) -> dict:
    """Key numbers of the wind-profile launches at dt and dt/2 (the integrator's sub-steps are
    chosen automatically inside each interval; dt is the control and output interval)."""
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
