"""The RK4 sub-step rule in plain numpy: what the compiled RK4 (``physics/integrate/rk4.py``)
chooses, written again for the tests and the numpy oracle (see the simulator's module doc).

``substep_size(sim, state)`` is the sub-step each system would take from ``state``.
"""

from __future__ import annotations

import numpy as np

from tether_gym.physics import chain
from tether_gym.physics.simulator import Simulator
from tether_gym.physics.state import SimState


def substep_size(
    sim: Simulator,
    state: SimState,
    ev: chain.ChainEval | None = None,
    *,
    winch_rate=None,
    dt: float = 10.0,
) -> np.ndarray:
    """The RK4 sub-step each system would take from ``state``, s (see the module doc).

    With ``winch_rate`` (the commanded rate, m/s) the sub-step of a ``step`` of ``dt``
    seconds under that command; without it, that of a winch holding its present rate.
    (A ramp that ends inside a sub-step adds one shorter sub-step; see the module doc.)
    ``ev``, if given, must be a full evaluation of the state (its tensions set c).
    """
    cmd = (
        state.winch_rate
        if winch_rate is None
        else sim._batch("winch_rate", winch_rate, size=state.batch_size)
    )
    w = sim.cfg.winch  # as step(): the command within the winch's rate limits
    cmd = np.minimum(np.maximum(cmd, -w.max_reel_in_rate_mps), w.max_payout_rate_mps)
    if ev is None:
        zero = np.zeros(state.batch_size)
        ev = sim._evaluate(
            state.psi,
            state.psi_dot,
            state.cable_length,
            state.winch_rate,
            zero,
            state.helium_mass,
            state.wind_index,
            state.gust,
            full=True,
        )
    return substep_from(sim, state.cable_length, ev, state.winch_rate, cmd, dt)


def braking_within_reach(sim: Simulator, length, rate, cmd, dt: float) -> np.ndarray:
    """Whether a braking curve at an end of the drum may act within dt (the
    kernel's test, written again in numpy)."""
    w = sim.cfg.winch
    a_max = w.max_acceleration_mps2
    lo = -np.sqrt(2.0 * a_max * np.maximum(length - w.min_length_m, 0.0))
    hi = np.sqrt(2.0 * a_max * np.maximum(sim.cfg.drum_capacity_m - length, 0.0))
    target = np.clip(cmd, lo, hi)
    v_out = np.maximum(np.maximum(rate, target), 0.0)
    v_in = np.maximum(np.maximum(-rate, -target), 0.0)
    reach_out = v_out * v_out / (2.0 * a_max) + v_out * dt
    reach_in = v_in * v_in / (2.0 * a_max) + v_in * dt
    return ((v_out > 0.0) & (sim.cfg.drum_capacity_m - length <= reach_out)) | (
        (v_in > 0.0) & (length - w.min_length_m <= reach_in)
    )


def substep_from(sim: Simulator, length, ev: chain.ChainEval, rate, cmd, dt: float) -> np.ndarray:
    cfg = sim.cfg
    link = length / cfg.n_links
    tv = ev.tension_vec
    ratio = np.sqrt(tv[..., 0] * tv[..., 0] + tv[..., 1] * tv[..., 1]) / (
        sim.params.cable_strength_per_area * ev.hinge_area
    )
    ratio = np.max(np.where(np.isfinite(ratio), ratio, 0.0), axis=1)
    c_wave = cfg.tether.wave_speed_bound_mps * np.sqrt(np.maximum(ratio, cfg.wave_tension_floor))
    h_wave = cfg.courant * link / c_wave
    if cfg.pitch_dof:
        # The short harness makes the top hinge a light mass on a stiff lever:
        # omega ~ c sqrt(3 / (l l_h)).
        lh = max(cfg.balloon.harness_length_m, 1e-3)
        h_wave = np.minimum(h_wave, cfg.courant * 2.0 * np.sqrt(link * lh / 3.0) / c_wave)
    h_drag = cfg.drag_step_factor / np.maximum(ev.drag_rate, 1e-12)
    h_max = np.where(
        braking_within_reach(sim, length, rate, cmd, dt),
        min(cfg.max_substep_s, cfg.max_substep_winch_s),
        cfg.max_substep_s,
    )
    return np.minimum(np.minimum(h_wave, h_drag), h_max)
