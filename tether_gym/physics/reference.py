"""A reference integration of the same equations: SciPy's DOP853 at a tight tolerance.

For validating the default integrator (tests and ``scripts/benchmark.py``), not for use in a
loop: the angles and their rates are integrated by ``scipy.integrate.solve_ivp`` (DOP853, an
explicit 8th-order method with its own error control, rtol 1e-10 by default) over each
constant-acceleration segment of the winch law (:func:`tether_gym.physics.winch.segments`),
with the deployed length, the winch rate and the helium mass the exact functions of time that
the simulator uses too. Only the time integration differs from :class:`Simulator.step`; the
equations of motion are the compiled ones. Needs SciPy (the ``dev`` extra). No gusts.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from tether_gym._numba import njit
from tether_gym.physics import equations, params, winch
from tether_gym.physics.simulator import Simulator
from tether_gym.physics.state import Diagnostics, SimState


@njit(cache=True)
def _psi_ddot(prm, nodes, area, cum, wrow, psi, psid, length, rate, accel, helium):
    n = int(prm[params.P_N])
    k = n + (1 if prm[params.P_PITCH] > 0.5 else 0)
    out = np.empty(equations.full_size(n, k))
    equations.evaluate_one(
        prm,
        nodes,
        area,
        cum,
        wrow,
        1.0,
        psi,
        psid,
        length,
        rate,
        accel,
        helium,
        False,
        out,
        equations.workspace(k),
    )
    return out[:k].copy()


def run(
    sim: Simulator,
    state: SimState,
    winch_rates: Sequence[float],
    vent_rates: Sequence[float] | float = 0.0,
    dt: float = 10.0,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    dense: int = 0,
) -> tuple[list[SimState], list[Diagnostics], int]:
    """Integrate one system (batch size 1) through the commanded steps with DOP853.

    Returns the state and diagnostics after every step (the winch acceleration of the step's
    last segment, as :meth:`Simulator.step` reports), and the number of evaluations. With
    ``dense`` > 0 each diagnostics' ``tension_ratio_peak`` is the largest hinge tension ratio
    over the step, sampled from DOP853's dense output at ``dense`` points per segment and at
    every segment's ends (else the ratio at the step's end).
    """
    from scipy.integrate import solve_ivp

    if state.batch_size != 1:
        raise ValueError(f"reference.run integrates one system, got batch size {state.batch_size}")
    if sim.cfg.gusts is not None:
        raise ValueError("reference.run has no gust model: use a configuration without gusts")
    cfg = sim.cfg
    w = cfg.winch
    prm, nodes, area, cum, wtables = sim.kernel_tables()
    wrow = np.ascontiguousarray(wtables[int(state.wind_index[0])])
    k = sim.params.n_segments
    vents = np.broadcast_to(np.asarray(vent_rates, dtype=float), (len(winch_rates),))
    psi = state.psi[0].copy()
    psid = state.psi_dot[0].copy()
    length = float(state.cable_length[0])
    rate = float(state.winch_rate[0])
    helium = float(state.helium_mass[0])
    time = float(state.time[0])
    valve = float(state.helium_vented_valve[0])
    ducts = float(state.helium_vented_ducts[0])
    seg = np.empty((winch.MAX_SEGMENTS, winch.N_SEG_COLS))
    states, diags, nfev = [], [], 0
    for cmd, vent in zip(winch_rates, vents, strict=True):
        cmd = winch.clip_command(float(cmd), w.max_reel_in_rate_mps, w.max_payout_rate_mps)
        vent = min(max(float(vent), 0.0), cfg.balloon.max_vent_rate_kg_s)
        va = min(vent, helium / dt)
        count = winch.segments(
            length, rate, cmd, dt, w.max_acceleration_mps2, w.min_length_m, cfg.drum_capacity_m, seg
        )
        t0 = 0.0
        acc = 0.0
        step_peak = 0.0
        for i in range(count):
            dur, acc = seg[i, winch.S_T], seg[i, winch.S_A]
            if dur > 1e-9 * dt:
                l0, v0, ts = seg[i, winch.S_L0], seg[i, winch.S_V0], t0

                def f(tau, y, l0=l0, v0=v0, acc=acc, ts=ts, he0=helium, va=va):
                    ln = l0 + v0 * tau + 0.5 * acc * tau * tau
                    he = max(he0 - va * (ts + tau), 0.0)
                    dd = _psi_ddot(
                        prm, nodes, area, cum, wrow, y[:k], y[k:], ln, v0 + acc * tau, acc, he
                    )
                    return np.concatenate((y[k:], dd))

                sol = solve_ivp(
                    f,
                    (0.0, dur),
                    np.concatenate((psi, psid)),
                    "DOP853",
                    rtol=rtol,
                    atol=atol,
                    dense_output=dense > 0,
                )
                if not sol.success:
                    raise RuntimeError(f"DOP853 failed: {sol.message}")
                nfev += sol.nfev
                for tau in np.linspace(0.0, dur, dense + 2) if dense else ():
                    yy = sol.sol(tau)
                    probe = dataclasses.replace(
                        state,
                        psi=yy[None, :k],
                        psi_dot=yy[None, k:],
                        cable_length=np.array([l0 + v0 * tau + 0.5 * acc * tau * tau]),
                        winch_rate=np.array([v0 + acc * tau]),
                        helium_mass=np.array([max(helium - va * (ts + tau), 0.0)]),
                        solver=None,
                    )
                    pd = sim.diagnostics(probe, accel=np.array([acc]))
                    step_peak = max(step_peak, float(pd.tension_ratio_max[0]))
                psi, psid = sol.y[:k, -1].copy(), sol.y[k:, -1].copy()
            t0 += dur
            length, rate = seg[i, winch.S_L1], seg[i, winch.S_V1]
        helium = max(helium - va * dt, 0.0)
        valve += va * dt
        time += dt
        new = dataclasses.replace(
            state,
            psi=psi[None, :].copy(),
            psi_dot=psid[None, :].copy(),
            cable_length=np.array([length]),
            winch_rate=np.array([rate]),
            helium_mass=np.array([helium]),
            time=np.array([time]),
            helium_vented_valve=np.array([valve]),
            helium_vented_ducts=np.array([ducts]),
            solver=None,
        )
        d = sim.diagnostics(new, accel=np.array([acc]))
        excess = max(helium - float(sim.helium_held(new)[0]), 0.0)
        if excess > 0.0:  # duct venting at full volume, as the simulator does
            helium -= excess
            ducts += excess
            new = dataclasses.replace(
                new, helium_mass=np.array([helium]), helium_vented_ducts=np.array([ducts])
            )
            d = sim.diagnostics(new, accel=np.array([acc]))
        if dense:
            d = dataclasses.replace(
                d, tension_ratio_peak=np.array([max(step_peak, d.tension_ratio_max[0])])
            )
        states.append(new)
        diags.append(d)
    return states, diags, nfev
