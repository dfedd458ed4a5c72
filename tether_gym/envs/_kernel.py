"""Compiled task logic: actions to commands, rewards, flags, observations and info rows.

One implementation for every environment face, run over the batch on packed arrays (see
:meth:`tether_gym.physics.Simulator.step_packed`), so a single environment costs a few numba
calls per step instead of some hundred small numpy operations. The formulas are documented in
the environments' docstrings; :mod:`tether_gym.envs.core` builds the parameter vector.
No Gymnasium import here.
"""

from __future__ import annotations

import math

import numpy as np

from tether_gym.physics import kernels as pc
from tether_gym.physics.kernels import njit, prange

# Task parameter vector (floats), built by TetherTask.
(
    T_DEPLOY,
    T_TARGET,
    T_BAND,
    T_SETTLE,
    T_SUCCESS_L,
    T_W_PROGRESS,
    T_W_TENSION,
    T_W_Q,
    T_W_HELIUM,
    T_W_BREAK,
    T_W_SUCCESS,
    T_TENSION_THR,
    T_COST_THR,
    T_QLIM,
    T_EPISODE_S,
    T_DT,
    T_ZT,
    T_FULL_L,
    T_RATE_OUT,
    T_RATE_IN,
    T_VENT_MAX,
    T_OBS_PCT,
    T_G,
    T_N,
    T_K,
    T_GAMMA,
    T_WINDOW,
    T_W_TIME,
    T_INV_N,
    T_POT_SCALE,
) = range(30)
N_TASK_PARAMS = 30
# T_INV_N: 1 / the episode's largest step count N; T_POT_SCALE: the potential's scale
# progress / (1 + (1 - gamma) (N - 1)) (see TetherTask._task_params and the envs' docs).

# Episode bookkeeping (B, 12): wind percentile, initial helium (kg), initial length (m),
# potential, elapsed time (s, = steps x dt: no drift from summing dt), episode peak tension
# ratio, valve total before the step (kg), steps taken; deployment: station altitude (m, the
# static equilibrium on the full cable in the episode's mean wind, NaN if none), goal altitude
# (m), 1 when the goal is the station (the target is out of reach), time on station so far (s).
(
    E_PCT,
    E_HE0,
    E_L0,
    E_POT,
    E_ELAPSED,
    E_PEAK,
    E_VALVE0,
    E_STEPS,
    E_STATION,
    E_GOAL,
    E_STATION_GOAL,
    E_DWELL,
) = range(12)
N_EPISODE = 12

INFO_RESET = (
    "altitude_m",
    "downrange_m",
    "cable_length_m",
    "tension_winch_n",
    "tension_balloon_n",
    "tension_ratio_max",
    "dynamic_pressure_pa",
    "helium_mass_kg",
    "wind_speed_mps",
    "broken",
    "wind_percentile",
    "station_altitude_m",
    "goal_altitude_m",
)
"""Scalar info entries after a reset (plus the arrays tensions_n and strengths_n)."""

INFO_STEP_ONLY = (
    "reward_progress",
    "reward_tension",
    "reward_dynamic_pressure",
    "reward_helium",
    "reward_break",
    "reward_ground",
    "reward_success",
    "reward_time",
    "cost",
    "is_success",
    "diverged",
    "ground_contact",
    "winch_rate_mps",
    "vent_rate_kgps",
    "tension_ratio_peak",
    "episode_peak_tension_ratio",
    "helium_vented_kg",
    "time_s",
    "station_time_s",
)
"""Scalar info entries that only a step reports."""

INFO_SCALARS = INFO_RESET + INFO_STEP_ONLY
INFO_BOOL = frozenset(("broken", "is_success", "diverged", "ground_contact"))
_I = {key: i for i, key in enumerate(INFO_SCALARS)}
I_REWARD0 = _I["reward_progress"]
I_COST, I_SUCCESS, I_DIVERGED, I_GROUND = (
    _I["cost"],
    _I["is_success"],
    _I["diverged"],
    _I["ground_contact"],
)
I_WINCH, I_VENT, I_PEAK_STEP = _I["winch_rate_mps"], _I["vent_rate_kgps"], _I["tension_ratio_peak"]
I_PEAK_EP, I_VENTED, I_TIME = _I["episode_peak_tension_ratio"], _I["helium_vented_kg"], _I["time_s"]
I_DWELL = _I["station_time_s"]
N_INFO = len(INFO_SCALARS)


@njit(cache=True, inline="always")
def _command_row(tp, actions, aux, e, cmd, vent, b):
    a0 = min(max(actions[b, 0], -1.0), 1.0)
    a1 = min(max(actions[b, 1], -1.0), 1.0)
    cmd[b] = a0 * tp[T_RATE_OUT] if a0 >= 0.0 else a0 * tp[T_RATE_IN]
    vent[b] = max(a1, 0.0) * tp[T_VENT_MAX]
    e[E_VALVE0] = aux[pc.A_VALVE]


@njit(cache=True)
def commands(tp, actions, aux, ep, cmd, vent):
    """Actions in [-1, 1]^2 (clipped) to winch rate (m/s) and vent rate (kg/s); remembers the
    valve's total before the step (for the helium term)."""
    for b in range(actions.shape[0]):
        _command_row(tp, actions, aux[b], ep[b], cmd, vent, b)


@njit(cache=True, inline="always")
def _potential(tp, drow, y, k, e):
    """Phi(s) = scale x phi(s), phi in [0, 1] the fraction of the task done (deploy: 1 -
    |altitude - goal| / goal; retrieve: 1 - L / drum capacity), clipped. Phi(terminal) = 0 is
    the caller's."""
    if tp[T_DEPLOY] > 0.5:
        goal = e[E_GOAL]
        phi = 1.0 - abs(drow[pc.D_Z] - goal) / goal
    else:
        phi = 1.0 - y[2 * k] / tp[T_FULL_L]
    if not phi >= 0.0:  # also a NaN altitude
        phi = 0.0
    return tp[T_POT_SCALE] * min(phi, 1.0)


@njit(cache=True)
def _diag_info(tp, drow, y, k, n, pct, station, goal, info):
    info[0] = drow[pc.D_Z]
    info[1] = drow[pc.D_X]
    info[2] = y[2 * k]
    info[3] = drow[pc.D_HINGE]
    info[4] = drow[pc.D_HINGE + n]
    info[5] = drow[pc.D_RATIO_MAX]
    info[6] = drow[pc.D_Q]
    info[7] = y[2 * k + 2]
    info[8] = drow[pc.D_WIND]
    info[9] = drow[pc.D_BROKEN]
    info[10] = pct
    info[11] = station
    info[12] = goal


@njit(cache=True)
def _observe(tp, drow, y, aux, ep, obs):
    n = int(tp[T_N])
    k = int(tp[T_K])
    zt = tp[T_ZT]
    o = np.empty(obs.size)
    o[0] = drow[pc.D_Z] / zt
    o[1] = drow[pc.D_X] / zt
    o[2] = drow[pc.D_VX] / 20.0
    o[3] = drow[pc.D_VZ] / 20.0
    for j in range(n):
        o[4 + j] = math.sin(y[j])
        o[4 + n + j] = math.cos(y[j])
        o[4 + 2 * n + j] = y[k + j] / 0.01
    i = 4 + 3 * n
    net = drow[pc.D_NET_LIFT]
    o[i] = y[2 * k] / tp[T_FULL_L]
    o[i + 1] = y[2 * k + 1] / tp[T_RATE_OUT]
    o[i + 2] = drow[pc.D_HINGE] / drow[pc.D_HINGE + n + 1]
    o[i + 3] = drow[pc.D_RATIO_MAX]
    o[i + 4] = drow[pc.D_Q] / tp[T_QLIM]
    o[i + 5] = y[2 * k + 2] / ep[E_HE0]
    o[i + 6] = (net - drow[pc.D_CABLE_MASS] * tp[T_G]) / max(abs(net), 1.0)
    o[i + 7] = drow[pc.D_WIND] / 50.0
    o[i + 8] = 1.0 - ep[E_ELAPSED] / tp[T_EPISODE_S]
    o[i + 9] = n / 10.0
    if tp[T_OBS_PCT] > 0.5:
        o[i + 10] = (ep[E_PCT] - 50.0) / 49.0
    for j in range(o.size):  # never hand a NaN to the agent; stay in the space's bounds
        v = o[j]
        if math.isnan(v):
            v = 0.0
        elif v > 1e6:
            v = 1e6
        elif v < -1e6:
            v = -1e6
        obs[j] = v


@njit(cache=True)
def reset_rows(tp, index, diag, ys, aux, ep, info, obs):
    """After a reset of the systems at ``index``: potential, info (step-only entries zero) and
    observation rows."""
    n = int(tp[T_N])
    k = int(tp[T_K])
    for b in index:
        ep[b, E_POT] = _potential(tp, diag[b], ys[b], k, ep[b])
        ep[b, E_DWELL] = 0.0
        for j in range(info.shape[1]):
            info[b, j] = 0.0
        _diag_info(tp, diag[b], ys[b], k, n, ep[b, E_PCT], ep[b, E_STATION], ep[b, E_GOAL], info[b])
        _observe(tp, diag[b], ys[b], aux[b], ep[b], obs[b])


@njit(cache=True)
def _update_row(tp, d, y, auxb, e, row, obsb, reward, terminated, truncated, b):
    """One system's reward, flags, info row and observation after its physics step.

    The reward contract (see the envs' docs): every per-step penalty is at most its weight / N
    (N the episode's largest step count), so its sum over any episode is at most its weight;
    progress is gamma Phi(s') - Phi(s) with Phi(terminal) = 0.
    """
    n = int(tp[T_N])
    k = int(tp[T_K])
    dt = tp[T_DT]
    thr = tp[T_TENSION_THR]
    inv_n = tp[T_INV_N]
    e[E_STEPS] += 1.0
    e[E_ELAPSED] = e[E_STEPS] * dt
    ratio = d[pc.D_PEAK]
    e[E_PEAK] = max(e[E_PEAK], ratio)
    excess = min(max(ratio - thr, 0.0) / (1.0 - thr), 1.0)
    r_tension = -tp[T_W_TENSION] * excess**2 * inv_n
    q_excess = d[pc.D_Q] / tp[T_QLIM] - 1.0
    q_excess = min(q_excess, 1.0) if q_excess > 0.0 else 0.0
    r_q = -tp[T_W_Q] * q_excess * inv_n
    r_helium = -tp[T_W_HELIUM] * min(max((auxb[pc.A_VALVE] - e[E_VALVE0]) / e[E_HE0], 0.0), 1.0)
    r_time = -tp[T_W_TIME] * inv_n
    broken = d[pc.D_BROKEN] > 0.5
    diverged = auxb[pc.A_DIVERGED] > 0.5
    # A balloon that has lost its lift comes down: a slack cable (which the rigid-link
    # model cannot represent) or the balloon at the ground ends the episode.
    grounded = (d[pc.D_SLACK] > 0.5 or d[pc.D_Z] <= 0.0) and not broken
    if tp[T_DEPLOY] > 0.5:
        # On station: within the band of the goal altitude (the target, or where the target
        # is out of reach the station altitude, then with the whole cable out), for
        # T_WINDOW seconds in a row; with no window (0 s), settled at that step instead (the
        # speed of a balloon in gusts is seldom below the settle speed for long).
        here = abs(d[pc.D_Z] - e[E_GOAL]) <= tp[T_BAND]
        if e[E_STATION_GOAL] > 0.5:
            here = here and y[2 * k] >= tp[T_FULL_L] - 1.0
        e[E_DWELL] = e[E_DWELL] + dt if here else 0.0
        goal = (
            here
            and e[E_DWELL] >= tp[T_WINDOW] - 1e-9
            and (tp[T_WINDOW] > 0.0 or math.hypot(d[pc.D_VX], d[pc.D_VZ]) <= tp[T_SETTLE])
        )
    else:
        goal = y[2 * k] <= tp[T_SUCCESS_L]
    success = goal and not broken and not diverged and not grounded
    term = broken or diverged or success or grounded
    pot = 0.0 if term else _potential(tp, d, y, k, e)
    r_progress = tp[T_GAMMA] * pot - e[E_POT]
    e[E_POT] = pot
    r_break = -tp[T_W_BREAK] if broken else 0.0
    r_ground = -tp[T_W_BREAK] if grounded else 0.0
    r_success = tp[T_W_SUCCESS] if success else 0.0
    reward[b] = r_progress + r_tension + r_q + r_helium + r_break + r_ground + r_success + r_time
    terminated[b] = term
    truncated[b] = (not term) and e[E_ELAPSED] >= tp[T_EPISODE_S] - 1e-9
    _diag_info(tp, d, y, k, n, e[E_PCT], e[E_STATION], e[E_GOAL], row)
    row[I_REWARD0] = r_progress
    row[I_REWARD0 + 1] = r_tension
    row[I_REWARD0 + 2] = r_q
    row[I_REWARD0 + 3] = r_helium
    row[I_REWARD0 + 4] = r_break
    row[I_REWARD0 + 5] = r_ground
    row[I_REWARD0 + 6] = r_success
    row[I_REWARD0 + 7] = r_time
    row[I_COST] = 1.0 if ratio >= tp[T_COST_THR] else 0.0
    row[I_SUCCESS] = 1.0 if success else 0.0
    row[I_DIVERGED] = 1.0 if diverged else 0.0
    row[I_GROUND] = 1.0 if grounded else 0.0
    row[I_WINCH] = y[2 * k + 1]
    row[I_VENT] = d[pc.D_VENT_RATE]
    row[I_PEAK_STEP] = ratio
    row[I_PEAK_EP] = e[E_PEAK]
    row[I_VENTED] = auxb[pc.A_VALVE]
    row[I_TIME] = e[E_ELAPSED]
    row[I_DWELL] = e[E_DWELL]
    _observe(tp, d, y, auxb, e, obsb)


@njit(cache=True)
def update(tp, diag, ys, aux, ep, info, obs, reward, terminated, truncated):
    """Rewards, flags, info and observations after the physics step (see the envs' docs)."""
    for b in range(ys.shape[0]):
        _update_row(
            tp, diag[b], ys[b], aux[b], ep[b], info[b], obs[b], reward, terminated, truncated, b
        )


# The whole step in one call (numba backend): commands, physics, task logic, row by row.
@njit(cache=True)
def _step_serial(
    tp,
    prm,
    nodes,
    area,
    cum,
    wtables,
    widx,
    gustf,
    actions,
    ys,
    aux,
    ep,
    diag,
    info,
    obs,
    cmd,
    vent,
    reward,
    terminated,
    truncated,
    carry,
):
    dt = tp[T_DT]
    for b in range(ys.shape[0]):
        _command_row(tp, actions, aux[b], ep[b], cmd, vent, b)
        pc.advance_one(
            prm,
            nodes,
            area,
            cum,
            wtables[widx[b]],
            gustf[b],
            ys[b],
            aux[b],
            cmd[b],
            vent[b],
            dt,
            diag[b],
            carry[b],
        )
        _update_row(
            tp, diag[b], ys[b], aux[b], ep[b], info[b], obs[b], reward, terminated, truncated, b
        )


@njit(cache=True, parallel=True)
def _step_parallel(
    tp,
    prm,
    nodes,
    area,
    cum,
    wtables,
    widx,
    gustf,
    actions,
    ys,
    aux,
    ep,
    diag,
    info,
    obs,
    cmd,
    vent,
    reward,
    terminated,
    truncated,
    carry,
):
    dt = tp[T_DT]
    for b in prange(ys.shape[0]):
        _command_row(tp, actions, aux[b], ep[b], cmd, vent, b)
        pc.advance_one(
            prm,
            nodes,
            area,
            cum,
            wtables[widx[b]],
            gustf[b],
            ys[b],
            aux[b],
            cmd[b],
            vent[b],
            dt,
            diag[b],
            carry[b],
        )
        _update_row(
            tp, diag[b], ys[b], aux[b], ep[b], info[b], obs[b], reward, terminated, truncated, b
        )
