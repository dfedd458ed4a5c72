"""Compiled task logic shared by every task: actions to commands, rewards, flags, observations
and info rows, and the factory that fuses a task's own compiled functions into the step.

One implementation for every environment face, run over the batch on packed arrays (see
:meth:`tether_gym.physics.Simulator.step_packed`), so a single environment costs a few numba
calls per step instead of some hundred small numpy operations. What differs between tasks (the
potential of the progress term, the goal, a task's own reward terms) comes from the task's
module (:mod:`tether_gym.tasks`) as compiled functions, which :func:`make_kernels` closes the
generic step over: numba compiles one step per task, with the task's functions inlined as if
written there. No Gymnasium import here.

The rows the kernels read and write are declared once below (:class:`~tether_gym.layout.
Layout`): the common task parameters ``T_*``, episode rows ``E_*`` and info columns; a task's
own blocks follow them (see :class:`tether_gym.tasks.TaskSpec`).
"""

from __future__ import annotations

import hashlib
import inspect
import math
import pickle
from typing import NamedTuple

import numpy as np

from tether_gym.layout import Layout, col
from tether_gym.physics import kernels as pc
from tether_gym.physics.kernels import njit, prange
from tether_gym.tasks.info import (  # noqa: F401  (re-exported: kernel.INFO ...)
    I_ALTITUDE_M,
    I_BROKEN,
    I_CABLE_LENGTH_M,
    I_CABLE_ON_GROUND,
    I_COST,
    I_DIVERGED,
    I_DOWNRANGE_M,
    I_DYNAMIC_PRESSURE_PA,
    I_EPISODE_PEAK_TENSION_RATIO,
    I_GOAL_ALTITUDE_M,
    I_GROUND_CONTACT,
    I_HELIUM_MASS_KG,
    I_HELIUM_VENTED_KG,
    I_IS_SUCCESS,
    I_REWARD_BREAK,
    I_REWARD_CABLE_ON_GROUND,
    I_REWARD_DYNAMIC_PRESSURE,
    I_REWARD_GROUND,
    I_REWARD_HELIUM,
    I_REWARD_PROGRESS,
    I_REWARD_SUCCESS,
    I_REWARD_TENSION,
    I_REWARD_TIME,
    I_STATION_ALTITUDE_M,
    I_STATION_TIME_S,
    I_TENSION_BALLOON_N,
    I_TENSION_RATIO_MAX,
    I_TENSION_RATIO_PEAK,
    I_TENSION_WINCH_N,
    I_TIME_S,
    I_VENT_RATE_KGPS,
    I_WINCH_RATE_MPS,
    I_WIND_PERCENTILE,
    I_WIND_SPEED_MPS,
    INFO,
    INFO_ARRAYS,
    INFO_ARRAYS_AFTER,
    INFO_BOOL,
    INFO_DIAGNOSTICS,
    INFO_RESET,
    INFO_SCALARS,
    INFO_STEP_ONLY,
    N_INFO,
    info_table,
)

PARAMS = Layout(
    "common task parameters",
    "T_",
    (
        col("w_progress", "", "reward_weights.progress"),
        col("w_tension", "", "reward_weights.tension"),
        col("w_q", "", "reward_weights.dynamic_pressure"),
        col("w_helium", "", "reward_weights.helium"),
        col("w_break", "", "reward_weights.cable_break"),
        col("w_success", "", "reward_weights.success"),
        col("tension_thr", "", "tension/strength ratio where the overload penalty starts"),
        col("cost_thr", "", "tension/strength ratio that sets info['cost']"),
        col("qlim", "Pa", "dynamic pressure limit"),
        col("episode_s", "s", "time limit"),
        col("dt", "s", "control interval"),
        col("zt", "m", "altitude scale of the observation"),
        col("full_l", "m", "drum capacity"),
        col("rate_out", "m/s", "largest pay-out rate"),
        col("rate_in", "m/s", "largest reel-in rate"),
        col("vent_max", "kg/s", "largest valve flow"),
        col("obs_pct", "", "1: the observation ends with the wind percentile"),
        col("g", "m/s^2", "gravity"),
        col("n", "", "number of links N"),
        col("k", "", "number of segments (the state's angle count)"),
        col("gamma", "", "discount of the potential-based progress term"),
        col("w_time", "", "reward_weights.time"),
        col("inv_n", "", "1 / the episode's largest step count N"),
        col("pot_scale", "", "the potential's scale progress / (1 + (1 - gamma) (N - 1))"),
        col("target", "m", "target altitude (the goal where the wind allows it)"),
        col("w_ground", "", "reward_weights.cable_on_ground"),
        col("obs_goal", "", "1: the observation ends with the goal offset"),
    ),
)
"""The common task parameter vector (floats), built by TetherTask; a task's own follow."""
(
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
    T_W_TIME,
    T_INV_N,
    T_POT_SCALE,
    T_TARGET,
    T_W_GROUND,
    T_OBS_GOAL,
) = PARAMS.indices(*PARAMS.names)
N_TASK_PARAMS = PARAMS.size()

EPISODE = Layout(
    "common episode rows",
    "E_",
    (
        col("pct", "", "wind percentile (NaN for a user WindProfile)"),
        col("he0", "kg", "helium at the start"),
        col("l0", "m", "deployed length at the start"),
        col("pot", "", "potential Phi of the last state"),
        col("elapsed", "s", "simulated time of the episode (steps x dt: no drift)"),
        col("peak", "", "episode peak tension ratio"),
        col("valve0", "kg", "valve total before the step"),
        col("steps", "", "steps taken"),
        col("station", "m", "static equilibrium altitude on the full cable, mean wind (NaN: none)"),
        col("goal", "m", "goal altitude"),
        col("station_goal", "", "1 when the goal is the station (the target is out of reach)"),
        col("dwell", "s", "time on station so far"),
    ),
)
"""Episode bookkeeping (B, rows), common part; a task's own rows follow."""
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
) = EPISODE.indices(*EPISODE.names)
N_EPISODE = EPISODE.size()


class StepTables(NamedTuple):
    """What a task's step reads and never writes (one per :class:`~tether_gym.tasks.runtime.
    TetherTask`; the wind bank is swapped for a grown one when a new wind is registered)."""

    tp: np.ndarray
    """The task parameters (``PARAMS`` and the task's own block)."""
    prm: np.ndarray
    """The physics' packed parameters (``tether_gym.physics.params``)."""
    nodes: np.ndarray
    """The cable's arc-length nodes, m."""
    area: np.ndarray
    """The cable's cross-section at each node, m^2."""
    cum: np.ndarray
    """The cable's cumulative mass from the balloon end at each node, kg."""
    wtables: np.ndarray
    """The wind bank: one packed wind profile a row."""


class StepState(NamedTuple):
    """The arrays a task's step reads and writes, one row per system (as gymnax's
    ``EnvState``): the physics (``y``, ``aux``, ``carry``, ``diag``), the wind's bank row and
    gust factor this step, the episode's bookkeeping (``ep``), and the step's outputs. What
    :meth:`~tether_gym.tasks.runtime.TetherTask.snapshot` copies and ``restore`` puts back
    (with the Python-side gust and drift states, :data:`~tether_gym.tasks.runtime.ROW_STATE`).
    """

    y: np.ndarray
    """Packed physics state (B, 2K + 3): angles, rates, cable length and rate, helium."""
    aux: np.ndarray
    """The physics' aux rows (B, 4): valve total, divergence flag..."""
    widx: np.ndarray
    """Each system's wind-bank row (B,), int64."""
    gustf: np.ndarray
    """Each system's gust factor this step (B,): wind = mean wind x gustf."""
    carry: np.ndarray
    """The integrator's carry between steps (B, carry size)."""
    diag: np.ndarray
    """The last step's diagnostic rows (B, diag size; ``physics.diagnostics.D_*``)."""
    ep: np.ndarray
    """Episode bookkeeping (B, ``EPISODE`` and the task's rows)."""
    info: np.ndarray
    """The last step's info rows (B, ``INFO`` and the task's columns)."""
    obs: np.ndarray
    """The last observations (B, observation size), float32."""
    cmd: np.ndarray
    """The winch command of the last step (B,), m/s."""
    vent: np.ndarray
    """The valve command of the last step (B,), kg/s."""
    reward: np.ndarray
    """The last step's rewards (B,)."""
    terminated: np.ndarray
    """The last step's terminated flags (B,), bool."""
    truncated: np.ndarray
    """The last step's truncated flags (B,), bool."""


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
def balloon_lost(d):
    """Whether the balloon is lost this step (diagnostic row ``d``): the cable broken, slack or
    the balloon at the winch's level. The step ends such an episode; a task's judge forfeits
    what the episode earned with it (Station's time on station, Mission's science)."""
    return d[pc.D_BROKEN] > 0.5 or d[pc.D_SLACK] > 0.5 or d[pc.D_Z] <= 0.0


@njit(cache=True, inline="always")
def scaled_potential(tp, phi):
    """Phi(s) = scale x phi, phi in [0, 1] the fraction of the task done (the task's
    ``potential``), clipped (a NaN reads 0). Phi(terminal) = 0 is the caller's."""
    if not phi >= 0.0:  # also a NaN altitude
        phi = 0.0
    return tp[T_POT_SCALE] * min(phi, 1.0)


@njit(cache=True, borrows=True)
def _diag_info(tp, drow, y, k, n, pct, station, goal, info):
    info[I_ALTITUDE_M] = drow[pc.D_Z]
    info[I_DOWNRANGE_M] = drow[pc.D_X]
    info[I_CABLE_LENGTH_M] = y[2 * k]
    info[I_TENSION_WINCH_N] = drow[pc.D_HINGE]
    info[I_TENSION_BALLOON_N] = drow[pc.D_HINGE + n]
    info[I_TENSION_RATIO_MAX] = drow[pc.D_RATIO_MAX]
    info[I_DYNAMIC_PRESSURE_PA] = drow[pc.D_Q]
    info[I_HELIUM_MASS_KG] = y[2 * k + 2]
    info[I_WIND_SPEED_MPS] = drow[pc.D_WIND]
    info[I_BROKEN] = drow[pc.D_BROKEN]
    info[I_WIND_PERCENTILE] = pct
    info[I_STATION_ALTITUDE_M] = station
    info[I_GOAL_ALTITUDE_M] = goal


@njit(cache=True, borrows=True)
def _observe(tp, drow, y, aux, ep, obs):
    n = int(tp[T_N])
    k = int(tp[T_K])
    zt = tp[T_ZT]
    o = obs  # written in place, then cleaned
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
    extra = i + 10
    if tp[T_OBS_PCT] > 0.5:
        o[extra] = (ep[E_PCT] - 50.0) / 49.0
        extra += 1
    if tp[T_OBS_GOAL] > 0.5:
        o[extra] = (drow[pc.D_Z] - ep[E_GOAL]) / zt
    for j in range(o.size):  # never hand a NaN to the agent; stay in the space's bounds
        v = o[j]
        if math.isnan(v):
            v = 0.0
        elif v > 1e6:
            v = 1e6
        elif v < -1e6:
            v = -1e6
        o[j] = v


# ---------------------------------------------------------------------- the per-task step


def _fingerprint(*parts) -> str:
    """A digest of what a task's kernels are compiled from, stable across processes: each
    compiled function by its module, name and the source file it is defined in (so that
    editing a task's file, even one outside the package, recompiles its kernels), other
    values by pickle."""
    h = hashlib.sha256()
    for p in parts:
        py = getattr(p, "py_func", None)
        if py is not None:
            h.update(f"{py.__module__}:{py.__qualname__}".encode())
            try:
                with open(inspect.getfile(py), "rb") as fh:
                    h.update(fh.read())
            except (OSError, TypeError):  # no source file: its bytecode
                h.update(py.__code__.co_code)
        else:
            h.update(pickle.dumps(p))
    return h.hexdigest()


def _cell(func, name: str):
    """The value of closure variable ``name`` of ``func``."""
    cells = func.__closure__ or ()
    return dict(zip(func.__code__.co_freevars, (c.cell_contents for c in cells), strict=True))[name]


def _task_njit(**options):
    """``numba.njit`` for the closures :func:`make_kernels` builds, with a disk cache keyed by
    the task's fingerprint.

    numba keys a closure's cache entry on a pickle of its cells, and a pickled dispatcher holds
    a per-process id, so numba's own key would miss in every new process (each would compile
    the task's step anew). The key here replaces the cells' pickle by the fingerprint (the
    closure's last cell), otherwise it is the package's :class:`~tether_gym._numba_cache.
    KernelCache` (stamped with the kernel files, never an error).
    """
    import numba

    from tether_gym import _numba_cache

    def wrap(func):
        # A name of the task's own: numba links compiled functions by a symbol made of the
        # qualified name and a per-process counter, so two tasks' closures of the same name
        # compiled in two processes can carry one symbol; loaded from the cache into a third
        # process, the second library's calls then bind to the first's code (seen: Retrieve's
        # step judging success by Deploy's rule after a Deploy run in the same process).
        tag = _cell(func, "fingerprint")[:16]
        func.__qualname__, func.__name__ = f"{func.__qualname__}_{tag}", f"{func.__name__}_{tag}"
        dispatcher = numba.njit(**_numba_cache.numba_options(options))(func)
        base = _numba_cache.KernelCache
        if base is None or not hasattr(dispatcher, "enable_caching"):  # pragma: no cover
            return dispatcher

        class _TaskKernelCache(base):
            def _index_key(self, sig, codegen):
                key = super()._index_key(sig, codegen)
                return (key[0], key[1], (key[2][0], _cell(self._py_func, "fingerprint")))

        _numba_cache._combined_stamp(dispatcher.py_func.__code__.co_filename)  # frozen now
        try:
            dispatcher._cache = _TaskKernelCache(dispatcher.py_func)
        except Exception:  # no usable cache location: the package's cache warns and compiles
            _numba_cache.enable_cache(dispatcher)
        return dispatcher

    return wrap


class Kernels:
    """A task's compiled step: ``reset_rows(tables, state, index)``, ``update(tables, state)``,
    ``step_serial(tables, state, actions)`` and ``step_parallel`` (the same, threaded over
    blocks of rows), on a :class:`StepTables` and a :class:`StepState` (see
    :func:`make_kernels`); ``commands`` is the common one."""

    def __init__(self, reset_rows, update, step_serial, step_parallel, fingerprint):
        self.commands = commands
        self.reset_rows = reset_rows
        self.update = update
        self.step_serial = step_serial
        self.step_parallel = step_parallel
        self.fingerprint = fingerprint


def _reward_link(term, column: int, rest):
    """``rest`` after one task reward term: the term's value into its info column, added to
    the running total (left to right, so the sum's rounding is that of writing it out)."""

    @njit(inline="always")
    def link(tp, d, y, k, e, row, total):
        r = term(tp, d, y, k, e)
        row[column] = r
        return rest(tp, d, y, k, e, row, total + r)

    return link


@njit(inline="always")
def _no_more_terms(tp, d, y, k, e, row, total):
    return total


def _task_rewards(rewards):
    """One compiled call that adds a task's ``(column, term)`` reward terms in order."""
    chained = _no_more_terms
    for column, term in reversed(rewards):
        chained = _reward_link(term, column, chained)
    return chained


def make_kernels(potential, judge, rewards=()) -> Kernels:
    """The task's kernels, the generic step closed over its two compiled functions.

    Args:
        potential: ``potential(tp, d, y, k, e) -> phi``, the fraction of the task done in
            [0, 1] (clipped here; a NaN reads 0) of the state (diagnostic row d, packed state
            y with k segments, episode row e).
        judge: ``judge(tp, d, y, k, e, row) -> (goal, r_task)``, after the step: whether the
            goal is reached (success unless the cable broke, the integration diverged or the
            balloon came down), and the task's own reward term (0.0 for none), which it may
            report in its info columns of ``row``; it may update its episode rows of ``e``.
        rewards: the task's own reward terms as ``(info column, term)`` pairs, compiled
            ``term(tp, d, y, k, e) -> float``, added after the common terms in order (see
            :class:`~tether_gym.tasks.TaskSpec`).
    """
    task_rewards = _task_rewards(tuple(rewards))
    fingerprint = _fingerprint(
        potential, judge, *(term for _, term in rewards), tuple(c for c, _ in rewards), "v2"
    )

    @_task_njit()
    def reset_rows(tables, state, index):
        """After a reset of the systems at ``index``: potential, info (step-only entries zero)
        and observation rows."""
        tp = tables.tp
        diag, ys, aux, ep, info, obs = (
            state.diag,
            state.y,
            state.aux,
            state.ep,
            state.info,
            state.obs,
        )
        n = int(tp[T_N])
        k = int(tp[T_K])
        for b in index:
            ep[b, E_POT] = scaled_potential(tp, potential(tp, diag[b], ys[b], k, ep[b]))
            ep[b, E_DWELL] = 0.0
            for j in range(info.shape[1]):
                info[b, j] = 0.0
            _diag_info(
                tp, diag[b], ys[b], k, n, ep[b, E_PCT], ep[b, E_STATION], ep[b, E_GOAL], info[b]
            )
            _observe(tp, diag[b], ys[b], aux[b], ep[b], obs[b])
        return len(fingerprint)

    @_task_njit(borrows=True)
    def update_row(tp, d, y, auxb, e, row, obsb, reward, terminated, truncated, b):
        """One system's reward, flags, info row and observation after its physics step.

        The reward contract (see the envs' docs): every per-step penalty is at most its
        weight / N (N the episode's largest step count), so its sum over any episode is at
        most its weight; progress is gamma Phi(s') - Phi(s) with Phi(terminal) = 0.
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
        on_ground = d[pc.D_GROUNDED] > 0.5
        r_cable = -tp[T_W_GROUND] * inv_n if on_ground else 0.0
        broken = d[pc.D_BROKEN] > 0.5
        diverged = auxb[pc.A_DIVERGED] > 0.5
        # A balloon that has lost its lift comes down: the balloon at the winch's level or a
        # slack cable (which the rigid-link model cannot represent) ends the episode as a
        # failure (physics' _out_of_lift; never with a break, which comes first). The cable on
        # the ground at the winch is a state with a cost, not an end.
        grounded = d[pc.D_SLACK] > 0.5 and not broken
        goal, r_task = judge(tp, d, y, k, e, row)
        success = goal and not broken and not diverged and not grounded
        term = broken or diverged or success or grounded
        pot = 0.0 if term else scaled_potential(tp, potential(tp, d, y, k, e))
        r_progress = tp[T_GAMMA] * pot - e[E_POT]
        e[E_POT] = pot
        r_break = -tp[T_W_BREAK] if broken else 0.0
        r_ground = -tp[T_W_BREAK] if grounded else 0.0
        r_success = tp[T_W_SUCCESS] if success else 0.0
        reward[b] = task_rewards(
            tp,
            d,
            y,
            k,
            e,
            row,
            (r_progress + r_tension + r_q + r_helium + r_break + r_ground + r_success + r_time)
            + r_cable
            + r_task,
        )
        terminated[b] = term
        truncated[b] = (not term) and e[E_ELAPSED] >= tp[T_EPISODE_S] - 1e-9
        _diag_info(tp, d, y, k, n, e[E_PCT], e[E_STATION], e[E_GOAL], row)
        row[I_REWARD_PROGRESS] = r_progress
        row[I_REWARD_TENSION] = r_tension
        row[I_REWARD_DYNAMIC_PRESSURE] = r_q
        row[I_REWARD_HELIUM] = r_helium
        row[I_REWARD_BREAK] = r_break
        row[I_REWARD_GROUND] = r_ground
        row[I_REWARD_SUCCESS] = r_success
        row[I_REWARD_TIME] = r_time
        row[I_REWARD_CABLE_ON_GROUND] = r_cable
        row[I_COST] = 1.0 if ratio >= tp[T_COST_THR] else 0.0
        row[I_IS_SUCCESS] = 1.0 if success else 0.0
        row[I_DIVERGED] = 1.0 if diverged else 0.0
        row[I_GROUND_CONTACT] = 1.0 if grounded else 0.0
        row[I_CABLE_ON_GROUND] = 1.0 if on_ground else 0.0
        row[I_WINCH_RATE_MPS] = y[2 * k + 1]
        row[I_VENT_RATE_KGPS] = d[pc.D_VENT_RATE]
        row[I_TENSION_RATIO_PEAK] = ratio
        row[I_EPISODE_PEAK_TENSION_RATIO] = e[E_PEAK]
        row[I_HELIUM_VENTED_KG] = auxb[pc.A_VALVE]
        row[I_TIME_S] = e[E_ELAPSED]
        row[I_STATION_TIME_S] = e[E_DWELL]
        _observe(tp, d, y, auxb, e, obsb)
        return len(fingerprint)

    @_task_njit()
    def update(tables, state):
        """Rewards, flags, info and observations after the physics step (see the envs' docs)."""
        tp, s = tables.tp, state
        for b in range(s.y.shape[0]):
            update_row(
                tp, s.diag[b], s.y[b], s.aux[b], s.ep[b], s.info[b], s.obs[b], s.reward,
                s.terminated, s.truncated, b,
            )  # fmt: skip
        return len(fingerprint)

    @_task_njit(borrows=True)
    def step_row(tables, s, actions, b, scratch):
        """System b's whole step: commands, physics, task logic (its rows sliced here, where
        slicing counts no references)."""
        tp = tables.tp
        _command_row(tp, actions, s.aux[b], s.ep[b], s.cmd, s.vent, b)
        pc.advance_into(
            tables.prm, tables.nodes, tables.area, tables.cum, tables.wtables[s.widx[b]],
            s.gustf[b], s.y[b], s.aux[b], s.cmd[b], s.vent[b], tp[T_DT], s.diag[b], s.carry[b],
            0.0, scratch,
        )  # fmt: skip
        update_row(
            tp, s.diag[b], s.y[b], s.aux[b], s.ep[b], s.info[b], s.obs[b], s.reward,
            s.terminated, s.truncated, b,
        )  # fmt: skip
        return len(fingerprint)

    # The whole step in one call (numba backend): commands, physics, task logic, row by row.
    @_task_njit()
    def step_serial(tables, state, actions):
        tp = tables.tp
        scratch = np.empty(pc.advance_scratch_size(int(tp[T_N]), int(tp[T_K])))
        for b in range(state.y.shape[0]):
            step_row(tables, state, actions, b, scratch)
        return len(fingerprint)

    @_task_njit(parallel=True)
    def step_parallel(tables, state, actions):
        # Blocks of pc.BLOCK systems, each with one work row.
        tp = tables.tp
        nb = state.y.shape[0]
        size = pc.advance_scratch_size(int(tp[T_N]), int(tp[T_K]))
        for c in prange((nb + pc.BLOCK - 1) // pc.BLOCK):
            scratch = np.empty(size)
            for b in range(c * pc.BLOCK, min((c + 1) * pc.BLOCK, nb)):
                step_row(tables, state, actions, b, scratch)
        return len(fingerprint)

    return Kernels(reset_rows, update, step_serial, step_parallel, fingerprint)
