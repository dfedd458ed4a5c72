"""The batched task shared by every environment face (single, vector, SB3 adapter).

One :class:`TetherTask` holds B systems in one batched :class:`~tether_gym.physics.Simulator`
and implements reset, observation, reward and termination for all of them at once. The
single-agent ``gymnasium.Env`` is the B = 1 case, the native vector environment and the
stable-baselines3 adapter use B = num_envs, so an episode is the same whichever face runs it.
Each system draws its random numbers (wind percentile, gusts) from its own generator. No
Gymnasium import here.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

import numpy as np

from tether_gym._numba_cache import compile_notice
from tether_gym.physics import (
    GustModel,
    SimState,
    Simulator,
    SystemConfig,
    WindProfile,
    kernels,
)
from tether_gym.physics.validate import check_range, did_you_mean
from tether_gym.physics.wind import percentile_range
from tether_gym.tasks import kernel as _kernel
from tether_gym.tasks.base import RESET_OPTIONS, TaskConfig, make_config
from tether_gym.tasks.forecast import Forecaster
from tether_gym.tasks.observation import observation_dim
from tether_gym.tasks.registry import TaskSpec, get_task

COMPILE_TIME = "about half a minute to a minute on 2 cores"
"""What the compile notice says a first reset or step takes on an empty cache (measured
2026-12-22: 60 s before the first Deploy-v2 step on this project's 2-core machine, make and
reset 14 s, the first step 46 s; 9 s more for another task)."""

ROW_STATE = (
    "_y",
    "_aux",
    "_gust",
    "_diag",
    "_carry",
    "_ep",
    "_info",
    "_obs",
    "_cmd",
    "_vent",
    "_drift_p",
    "_drift_p0",
    "_fc_path",
    "_fc_err",
)
"""The per-row arrays a step reads and writes: the packed physics (state y, aux row, gust,
diagnostic row, the integrator's carry), the episode's bookkeeping (``ep``: percentile, start,
goals, peak, dwell), the last step's outputs (info, observation, the clipped command and vent)
the drifting mean wind's percentile and its mean, and the forecast's true path and errors
(empty without ``observe_forecast_h``). A row's wind-bank index is not in it: a
row restored from a snapshot keeps its own wind (reset it in the snapshot's percentile), and
in a drifting wind is moved to this task's bank row of the percentile it had drifted to."""


@dataclasses.dataclass(frozen=True)
class RowSnapshot:
    """One row's :data:`ROW_STATE` arrays, copied (``arrays`` by name without the underscore),
    and the row's wind percentile: what :meth:`TetherTask.restore` puts back."""

    arrays: dict[str, np.ndarray]
    percentile: float


def _percentile_choices(tc: TaskConfig) -> list[float]:
    """The percentiles a task's episodes can draw without reset options (its range's ends)."""
    if isinstance(tc.wind_profile, WindProfile):
        return []
    if tc.wind_percentile_range is not None:
        return [float(v) for v in tc.wind_percentile_range]
    return [float(v) for v in np.atleast_1d(np.asarray(tc.wind_percentile, dtype=float))]


def _config_for(tc: TaskConfig) -> SystemConfig:
    base = SystemConfig.paper(
        wind_percentile=float(np.atleast_1d(tc.wind_percentile)[0]),
        n_links=tc.n_links,
        helium_ratio=tc.initial_helium,
        integrator=tc.integrator,
    )
    gusts = tc.gusts
    if not isinstance(gusts, GustModel):  # a bool (TaskConfig checks)
        gusts = GustModel() if gusts else None
    return dataclasses.replace(base, gusts=gusts)


def _default_goal(task: TetherTask, b: int, wind_index: int, station: float) -> tuple[float, bool]:
    """The target altitude, or the station altitude where the full cable cannot bring the
    balloon within ``target_band_m`` (600 m for a task without it) of the target in this
    wind."""
    band = getattr(task.config, "target_band_m", 600.0)
    out_of_reach = not math.isnan(station) and station < task.target_altitude - band
    return (station if out_of_reach else task.target_altitude), out_of_reach


class TetherTask:
    """B episodes of one task stepped together (the environments' engine).

    The systems' state lives in packed arrays (see :meth:`Simulator.step_packed`) and the
    rewards, flags, observations and info rows come from :mod:`tether_gym.tasks.kernel`: a
    step is one compiled call whatever B is. ``state``
    and ``last_diag`` rebuild the full :class:`SimState` and :class:`Diagnostics` on demand
    (rendering, analysis).

    Args:
        batch_size: number of systems B.
        backend: the simulator's backend ("auto" or "numba": the compiled physics; see
            :class:`~tether_gym.physics.simulator.Simulator`).
        **options: ``task`` (a name of ``tether_gym.tasks.task_names()``, default
            ``"deploy"``) and the fields of its config (:func:`make_config`).
    """

    def __init__(self, batch_size: int = 1, backend: str = "auto", **options: Any) -> None:
        task = options.pop("task", "deploy")
        self.spec: TaskSpec = get_task(task)
        self.config = make_config(self.spec.name, **options)
        self._k = self.spec.kernels
        self.sys_config = _config_for(self.config)
        self.sim = Simulator(self.sys_config, batch_size=batch_size, backend=backend)
        self.batch_size = batch_size
        cfg = self.sys_config
        tc = self.config
        # A WindProfile as wind_profile: one bank row for every episode, no percentile (NaN
        # in info). Otherwise the percentile picks a Summer I (or the named site's) profile.
        self._fixed_row: int | None = None
        if isinstance(tc.wind_profile, WindProfile):
            self._fixed_row = self.sim.register_wind(tc.wind_profile)
        drift = tc.wind_drift
        extra = [] if drift is None else [drift.low, drift.high]
        for p in _percentile_choices(tc) + extra:  # the named site's table covers them
            self._profile_for(p)
        # Bounded wind bank: percentile -> bank row, least recently used first.
        self._wind_rows: OrderedDict[float, int] = OrderedDict()
        self._wind_bank_size = max(self._WIND_BANK_SIZE, 2 * batch_size)
        self._start_cache: dict[tuple[float, int, float], tuple] = {}
        self._station_cache: dict[tuple[int, float], float] = {}
        self.n_links = cfg.n_links
        self.obs_dim = observation_dim(
            cfg.n_links, tc.observe_wind_percentile, tc.observe_goal, tc.observe_forecast_h
        )
        self.obs_altitude_scale = cfg.float_altitude_m
        target = getattr(tc, "target_altitude_m", None)
        self.target_altitude = cfg.float_altitude_m if target is None else target
        self.full_length = cfg.drum_capacity_m
        self.start_length = (
            float(self.spec.start_length(tc, self.full_length))
            if tc.initial_cable_length_m is None
            else tc.initial_cable_length_m
        )
        """Cable deployed at the start of an episode, m (``initial_cable_length_m`` or the
        task's start)."""
        if tc.initial_cable_length_m is not None:
            self._check_start_length(tc.initial_cable_length_m)
        self._tp = self._task_params()
        self._parallel = batch_size >= kernels.PARALLEL_MIN_BATCH  # as the physics kernel
        # Packed state and per-step buffers (filled by the first reset).
        b = batch_size
        k = self.sim.params.n_segments
        self._started = False
        self._stepped = False  # the first step may compile (see compile_notice)
        self._y = np.zeros((b, 2 * k + 3))
        self._aux = np.zeros((b, 4))
        self._widx = np.zeros(b, dtype=np.int64)
        self._gust = np.zeros(b)
        self._diag = np.zeros((b, self.sim.diag_size()))
        self._carry = np.zeros((b, self.sim.carry_size()))  # see Simulator.step_packed
        self._drift_p = np.zeros(b)  # the drifting percentile (continuous) and its mean
        self._drift_p0 = np.zeros(b)
        self._ep = np.zeros((b, self.spec.episode.end))
        self._info = np.zeros((b, self.spec.info.end))
        # Info keys and the columns of the flags (np.bool_ in info), step and reset.
        self._info_keys = _kernel.INFO_SCALARS + self.spec.info.names
        self._info_keys_reset = _kernel.INFO_RESET
        cols = (*_kernel.INFO.fields, *self.spec.info.fields)
        self._bool_columns = tuple((c.name, j) for j, c in enumerate(cols) if c.kind == "bool")
        self._bool_columns_reset = tuple(
            (key, j) for key, j in self._bool_columns if key in _kernel.INFO_RESET
        )
        self._obs = np.zeros((b, self.obs_dim), dtype=np.float32)
        self._forecast = self._make_forecaster()
        f = self._forecast
        self._fc_path = np.zeros((b, 0)) if f is None else f.path  # the same arrays
        self._fc_err = np.zeros((b, 0, 0)) if f is None else f.err
        self._fc_start = self.obs_dim - len(tc.observe_forecast_h)
        self._cmd = np.zeros(b)
        self._vent = np.zeros(b)
        self._reward = np.zeros(b)
        self._terminated = np.zeros(b, dtype=bool)
        self._truncated = np.zeros(b, dtype=bool)
        self._gustf = np.ones(b)
        self._tables_of = None  # the simulator parameters self._tables was built from
        # The same arrays as the one structure the compiled step takes (see StepState).
        self._state = _kernel.StepState(
            y=self._y,
            aux=self._aux,
            widx=self._widx,
            gustf=self._gustf,
            carry=self._carry,
            diag=self._diag,
            ep=self._ep,
            info=self._info,
            obs=self._obs,
            cmd=self._cmd,
            vent=self._vent,
            reward=self._reward,
            terminated=self._terminated,
            truncated=self._truncated,
        )

    def _make_forecaster(self) -> Forecaster | None:
        """The forecast of ``observe_forecast_h`` (None without it)."""
        tc = self.config
        if not tc.observe_forecast_h:
            return None
        if tc.wind_drift is not None:
            bounds = tc.wind_drift.bounds
        else:
            bounds = percentile_range(tc.wind_profile)  # a site name or None (Summer I)
        return Forecaster(
            tc.observe_forecast_h,
            tc.forecast_error,
            tc.wind_drift,
            bounds,
            self._profile_for,
            tc.control_interval_s,
            tc.max_steps,
            self.batch_size,
        )

    @property
    def forecaster(self) -> Forecaster | None:
        """The forecast the observation carries (``observe_forecast_h``), else None."""
        return self._forecast

    def __getstate__(self) -> dict:
        # The task by name (its spec holds compiled functions and lambdas): an unpickling
        # process finds it in its own registry (a plug-in task's module must be imported).
        state = self.__dict__.copy()
        state["spec"] = self.spec.name
        del state["_k"]
        return state

    def __setstate__(self, state: dict) -> None:
        state = dict(state)
        state["spec"] = get_task(state["spec"])
        state["_k"] = state["spec"].kernels
        self.__dict__.update(state)

    def _task_params(self) -> np.ndarray:
        tc, cfg, w = self.config, self.sys_config, self.config.reward_weights
        k = _kernel
        tp = np.zeros(self.spec.params.end)
        tp[k.T_TARGET] = self.target_altitude
        tp[k.T_W_PROGRESS] = w.progress
        tp[k.T_W_TENSION] = w.tension
        tp[k.T_W_Q] = w.dynamic_pressure
        tp[k.T_W_HELIUM] = w.helium
        tp[k.T_W_BREAK] = w.cable_break
        tp[k.T_W_SUCCESS] = w.success
        tp[k.T_TENSION_THR] = tc.tension_threshold
        tp[k.T_COST_THR] = tc.cost_threshold
        tp[k.T_QLIM] = tc.dynamic_pressure_limit_pa
        tp[k.T_EPISODE_S] = tc.episode_seconds
        tp[k.T_DT] = tc.control_interval_s
        tp[k.T_ZT] = self.obs_altitude_scale
        tp[k.T_FULL_L] = self.full_length
        tp[k.T_RATE_OUT] = cfg.winch.max_payout_rate_mps
        tp[k.T_RATE_IN] = cfg.winch.max_reel_in_rate_mps
        tp[k.T_VENT_MAX] = cfg.balloon.max_vent_rate_kg_s
        tp[k.T_OBS_PCT] = 1.0 if tc.observe_wind_percentile else 0.0
        tp[k.T_OBS_GOAL] = 1.0 if tc.observe_goal else 0.0
        tp[k.T_G] = cfg.gravity
        tp[k.T_N] = cfg.n_links
        tp[k.T_K] = self.sim.params.n_segments
        n_max = tc.max_steps
        tp[k.T_GAMMA] = tc.gamma
        tp[k.T_W_TIME] = w.time
        tp[k.T_W_GROUND] = w.cable_on_ground
        tp[k.T_INV_N] = 1.0 / n_max
        # The progress term's sum over any episode stays within +-progress: the leak
        # (1 - gamma) Phi of each of up to N - 1 steps plus Phi at the start.
        tp[k.T_POT_SCALE] = w.progress / (1.0 + (1.0 - tc.gamma) * (n_max - 1))
        block = self.spec.params
        if block.size():
            values = [float(v) for v in self.spec.param_values(self)]
            if len(values) != block.size():
                raise ValueError(
                    f"task {self.spec.name!r}: param_values gave {len(values)} values for the "
                    f"{block.size()} columns {list(block.names)}"
                )
            tp[block.start : block.end] = values
        return tp

    def _check_start_length(self, length) -> None:
        check_range(
            "initial_cable_length_m",
            length,
            self.sys_config.winch.min_length_m,
            self.full_length,
            unit="m",
        )

    # ------------------------------------------------------------------ episode bookkeeping
    @property
    def started(self) -> bool:
        """Whether the systems have been reset (there is a state to step, observe or draw)."""
        return self._started

    @property
    def wind_index(self) -> np.ndarray:
        """Each system's row of the simulator's wind bank (``sim.wind_profile(i)``), int."""
        return self._widx

    @property
    def percentile(self) -> np.ndarray:
        """Each system's wind percentile this episode."""
        return self._ep[:, _kernel.E_PCT]

    @property
    def helium0(self) -> np.ndarray:
        """Each system's helium at the start of its episode, kg."""
        return self._ep[:, _kernel.E_HE0]

    @property
    def length0(self) -> np.ndarray:
        """Each system's deployed length at the start of its episode, m."""
        return self._ep[:, _kernel.E_L0]

    @property
    def elapsed(self) -> np.ndarray:
        """Simulated time of each system's episode so far, s."""
        return self._ep[:, _kernel.E_ELAPSED]

    @property
    def peak_ratio(self) -> np.ndarray:
        """Each episode's peak tension/strength ratio so far."""
        return self._ep[:, _kernel.E_PEAK]

    @property
    def station_goal(self) -> np.ndarray:
        """Whether each episode's goal is the station altitude (bool per row)."""
        return self._ep[:, _kernel.E_STATION_GOAL] > 0.5

    def snapshot(self, row: int) -> RowSnapshot:
        """Copies of row ``row``'s state (see :data:`ROW_STATE`) and its wind percentile."""
        arrays = {name[1:]: getattr(self, name)[row].copy() for name in ROW_STATE}
        return RowSnapshot(arrays, float(self.percentile[row]))

    def restore(self, snap: RowSnapshot) -> None:
        """Put a snapshot into every row (each already reset in the snapshot's wind): the
        rows then step exactly as the snapshot's row would have."""
        if not isinstance(snap, RowSnapshot):
            raise TypeError(f"snap must be a RowSnapshot (TetherTask.snapshot), got {snap!r}")
        for name in ROW_STATE:
            row = getattr(self, name)[0]
            if snap.arrays[name[1:]].shape != row.shape:
                raise ValueError(
                    f"snap: its {name[1:]} row has shape {snap.arrays[name[1:]].shape}, this "
                    f"task's {row.shape} (a snapshot of another task, link count or options)"
                )
        for name in ROW_STATE:
            getattr(self, name)[:] = snap.arrays[name[1:]]
        if self.config.wind_drift is not None:
            # The snapshot's wind has drifted from the percentile the rows were reset in, and
            # its bank index is another task's: every row flies the percentile it drifted to.
            self._widx[:] = self._wind_index(float(snap.arrays["ep"][_kernel.E_PCT]), set())

    @property
    def state(self) -> SimState | None:
        """The systems' state (rebuilt from the packed arrays; None before the first reset)."""
        if not self._started:
            return None
        return self.sim.unpack(self._y, self._aux, self._widx, self._gust)

    @property
    def last_diag(self):
        """Diagnostics of the last step or reset (rebuilt from the packed arrays)."""
        if not self._started:
            return None
        return self.sim.diagnostics_packed(self._y, self._aux, self._widx, self._gust, self._diag)

    # ------------------------------------------------------------------ reset
    def _draw_percentile(self, rng: np.random.Generator, options: dict | None) -> float:
        tc = self.config
        if self._fixed_row is not None:
            return math.nan
        if options and "wind_percentile" in options:
            return float(options["wind_percentile"])  # checked by _check_reset_options
        if tc.wind_percentile_range is not None:
            lo, hi = tc.wind_percentile_range
            return round(float(rng.uniform(lo, hi)), 1)
        choices = np.atleast_1d(np.asarray(tc.wind_percentile, dtype=float))
        if choices.size == 1:
            return float(choices[0])
        return float(choices[rng.integers(choices.size)])

    _WIND_BANK_SIZE = 64
    """Wind-bank rows a task keeps (at least; 2 x batch_size for large batches): beyond them a
    new percentile reuses the least recently used row that no system flies in."""

    def _profile_for(self, percentile: float) -> WindProfile:
        site = self.config.wind_profile
        if site is None:
            return WindProfile.summer_i(percentile)
        try:
            return WindProfile.named(site, percentile)
        except ValueError as err:
            raise ValueError(
                f"wind_percentile {percentile!r} for wind_profile {site!r}: {err}"
            ) from None

    def _wind_index(self, percentile: float, busy: set[int]) -> int:
        """The bank row of this percentile's profile (registered or reusing a free row);
        ``busy`` holds the rows live systems use and gets the returned row."""
        if self._fixed_row is not None:
            return self._fixed_row
        rows = self._wind_rows
        row = rows.get(percentile)
        if row is not None:
            rows.move_to_end(percentile)
            busy.add(row)
            return row
        profile = self._profile_for(percentile)
        if len(rows) >= self._wind_bank_size:
            for old, old_row in rows.items():  # least recently used first
                if old_row not in busy and old_row != 0:  # row 0: the simulator's own wind
                    del rows[old]
                    self.sim.replace_wind(old_row, profile)
                    # The station altitudes solved in the row's former wind are stale.
                    for key in [key for key in self._station_cache if key[0] == old_row]:
                        del self._station_cache[key]
                    row = old_row
                    break
        if row is None:
            row = self.sim.register_wind(profile)
        rows[percentile] = row
        busy.add(row)
        return row

    def _check_reset_options(self, options) -> None:
        if options is None:
            return
        if not isinstance(options, dict):
            raise TypeError(f"options must be a dict or None, got {options!r}")
        unknown = [key for key in options if key not in RESET_OPTIONS]
        if unknown:
            raise ValueError(
                f"unknown reset option {unknown[0]!r}{did_you_mean(unknown[0], RESET_OPTIONS)}: "
                f"options accepts {list(RESET_OPTIONS)}"
            )
        if "wind_percentile" in options:
            p = options["wind_percentile"]
            if self._fixed_row is not None:
                raise ValueError(
                    "wind_percentile cannot be set at reset with a WindProfile as wind_profile "
                    "(the profile has no percentile)"
                )
            check_range("wind_percentile", p, 50.0, 99.0)
            self._profile_for(float(p))  # a named site's own percentile range
            drift = self.config.wind_drift
            if drift is not None and not drift.low <= float(p) <= drift.high:
                raise ValueError(
                    f"wind_percentile must lie within wind_drift's bounds [{drift.low:g}, "
                    f"{drift.high:g}] (the start of the drifting percentile), got {p!r}"
                )
        if "initial_helium" in options:
            low = self.spec.initial_helium_min
            check_range("initial_helium", options["initial_helium"], low, 2.0)
        if "initial_cable_length_m" in options:
            self._check_start_length(options["initial_cable_length_m"])

    def reset(
        self, index: Sequence[int], rngs: Sequence[np.random.Generator], options: dict | None
    ) -> None:
        """Start new episodes for the systems at ``index`` (each with its own generator)."""
        with compile_notice(f"the physics kernels for {self.spec.env_id}", COMPILE_TIME):
            self._reset(index, rngs, options)

    def _reset(
        self, index: Sequence[int], rngs: Sequence[np.random.Generator], options: dict | None
    ) -> None:
        self._check_reset_options(options)
        index = np.asarray(index, dtype=np.intp)
        if index.size == 0:  # e.g. an all-False reset_mask: nothing to start
            return
        tc = self.config
        pcts = np.array([self._draw_percentile(r, options) for r in rngs])
        busy: set[int] = set()
        if self._started:  # rows of the systems not reset now stay in use
            keep = np.ones(self.batch_size, dtype=bool)
            keep[index] = False
            busy.update(int(w) for w in np.unique(self._widx[keep]))
        widx = np.array([self._wind_index(p, busy) for p in pcts], dtype=np.intp)
        helium = self.sys_config.balloon.helium_mass_kg
        if options and "initial_helium" in options:
            ratio = float(options["initial_helium"])
            helium = helium / tc.initial_helium * ratio
        start = self.start_length
        if options and "initial_cable_length_m" in options:
            start = float(options["initial_cable_length_m"])
        y, aux, gust, rows = self._initial_rows(start, widx, pcts, helium)
        self.sim.check_packed(y, aux, widx, gust)  # the fused step itself checks nothing
        k = self.sim.params.n_segments
        if not self._started:  # every row gets a valid state before the first step
            self._y[:], self._aux[:], self._gust[:], self._diag[:] = y[0], aux[0], gust[0], rows[0]
            self._widx[:] = widx[0]
            self._ep[:, _kernel.E_PCT] = pcts[0]
            self._ep[:, _kernel.E_HE0] = y[0, 2 * k + 2]
            self._ep[:, _kernel.E_L0] = y[0, 2 * k]
            self._set_goals(np.arange(self.batch_size), np.full(self.batch_size, widx[0]), helium)
            self._started = True
            self._k.reset_rows(self.tables(), self._state, np.arange(self.batch_size))
        self._y[index], self._aux[index], self._gust[index] = y, aux, gust
        self._carry[index] = 0.0
        self._widx[index] = widx
        self._diag[index] = rows
        self._ep[index, _kernel.E_PCT] = pcts
        if tc.wind_drift is not None:
            p0 = np.clip(pcts, tc.wind_drift.low, tc.wind_drift.high)
            self._drift_p[index] = p0
            self._drift_p0[index] = p0
        self._ep[index, _kernel.E_HE0] = y[:, 2 * k + 2]
        self._ep[index, _kernel.E_L0] = y[:, 2 * k]
        self._ep[index, _kernel.E_ELAPSED] = 0.0
        self._ep[index, _kernel.E_STEPS] = 0.0
        self._ep[index, _kernel.E_PEAK] = 0.0
        self._ep[index, _kernel.N_EPISODE :] = 0.0
        self._set_goals(index, widx, helium)
        if self.spec.on_reset is not None:
            self.spec.on_reset(self, index)
        self._k.reset_rows(self.tables(), self._state, index)
        if self._forecast is not None:  # from copies of the generators: theirs untouched
            p0 = pcts if tc.wind_drift is None else self._drift_p0[index]
            self._forecast.reset_rows(index, rngs, p0, self.sys_config.gusts is not None)
            self._forecast.write(self._obs, self._fc_start, np.zeros(index.size), index)

    def station_altitude(
        self, wind_index: int, helium: float, length_m: float | None = None
    ) -> float:
        """The static equilibrium altitude on ``length_m`` of cable (default the full cable,
        the drum capacity) in a wind-bank row's mean wind with ``helium`` kg, m (NaN where the
        balloon cannot hold that cable up); cached per (wind, helium, length)."""
        length = self.full_length if length_m is None else float(length_m)
        key = (
            (int(wind_index), float(helium))
            if length_m is None
            else (
                int(wind_index),
                float(helium),
                length,
            )
        )
        if key not in self._station_cache:
            try:
                st = self.sim.equilibrium(
                    np.full(1, length),
                    wind_index=np.array([key[0]], dtype=np.intp),
                    helium_mass=np.full(1, key[1]),
                )
                z = float(self.sim.diagnostics(st).altitude[0])
            except ValueError:
                z = math.nan
            self._station_cache[key] = z if math.isfinite(z) and z > 0.0 else math.nan
        return self._station_cache[key]

    def _set_goals(self, index: np.ndarray, widx: np.ndarray, helium: float) -> None:
        """Each episode's station altitude and goal (``TaskSpec.goal``; by default the target
        altitude, or where the full cable cannot bring the balloon within the band of it in
        this wind, the station)."""
        rule = self.spec.goal or _default_goal
        for b, w in zip(index, widx, strict=True):
            station = self.station_altitude(int(w), helium)
            goal, station_goal = rule(self, int(b), int(w), station)
            self._ep[b, _kernel.E_STATION] = station
            self._ep[b, _kernel.E_GOAL] = goal
            self._ep[b, _kernel.E_STATION_GOAL] = 1.0 if station_goal else 0.0
            self._ep[b, _kernel.E_DWELL] = 0.0

    _START_CACHE_SIZE = 4096

    def _initial_rows(self, start: float, widx: np.ndarray, pcts: np.ndarray, helium: float):
        """Packed equilibrium states and their diagnostic rows at the start length.

        The equilibrium depends only on (length, wind, helium), so it is solved once per
        distinct triple and cached: resets are then copies, bit for bit the same state. The
        wind is keyed by its percentile (-1 for a fixed WindProfile), not its bank row, which
        the bounded bank may reuse for another percentile.
        """
        wkeys = [-1.0 if math.isnan(p) else float(p) for p in pcts]
        keys = [(start, wk, helium) for wk in wkeys]
        row_of = dict(zip(wkeys, (int(w) for w in widx), strict=True))
        missing = sorted({key for key in keys if key not in self._start_cache})
        if missing:
            if len(self._start_cache) + len(missing) > self._START_CACHE_SIZE:
                self._start_cache.clear()
            m = len(missing)
            try:
                new = self.sim.equilibrium(
                    np.full(m, start),
                    wind_index=np.array([row_of[key[1]] for key in missing], dtype=np.intp),
                    helium_mass=np.full(m, helium),
                )
            except ValueError as err:
                ratio = helium / self.sys_config.balloon.helium_mass_kg * self.config.initial_helium
                raise ValueError(
                    f"no starting state for initial_cable_length_m={start:g} with "
                    f"initial_helium={ratio:.4g} (the balloon cannot hold the cable up; use more "
                    f"helium or a shorter cable): {err}"
                ) from None
            y, aux = self.sim.pack(new)
            rows = np.zeros((m, self._diag.shape[1]))
            self.sim.diagnose_packed(
                y, new.wind_index.astype(np.int64), new.gust, np.zeros(m), rows
            )
            for i, key in enumerate(missing):
                self._start_cache[key] = (y[i], aux[i], float(new.gust[i]), rows[i])
        got = [self._start_cache[key] for key in keys]
        return (
            np.array([g[0] for g in got]),
            np.array([g[1] for g in got]),
            np.array([g[2] for g in got]),
            np.array([g[3] for g in got]),
        )

    # ------------------------------------------------------------------ step
    def step(self, actions: np.ndarray, rngs: Sequence[np.random.Generator], copy: bool = True):
        """Step every system; returns (reward, terminated, truncated) arrays (copies, or with
        ``copy=False`` the task's buffers, valid until the next step).

        :meth:`info_arrays` and :meth:`info_row` then hold the step's info, :meth:`observe`
        its observations.
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        dt = self.config.control_interval_s
        if self.sys_config.gusts is not None:
            self._gust = self.sim.advance_gusts(self._gust, dt, rngs)
        if self.config.wind_drift is not None:
            self._drift(dt, rngs)
        if self.sys_config.gusts is not None:  # else the factor stays 1
            self.sim.gust_factor(self._gust, out=self._gustf)
        args = (self.tables(), self._state, actions)
        if self._stepped:
            self._run_step(args)
        else:  # the first step may compile (an empty cache): say so if it takes a while
            with compile_notice(f"{self.spec.env_id}'s step", COMPILE_TIME):
                self._run_step(args)
            self._stepped = True
        if self._forecast is not None:
            self._forecast.write(self._obs, self._fc_start, self._ep[:, _kernel.E_STEPS])
        return self._outputs(copy)

    def tables(self) -> _kernel.StepTables:
        """What the compiled step reads and never writes: the task parameters, the physics'
        packed parameters and cable tables, and the wind bank as it is now (built again only
        when the simulator's parameters change: a new wind grows the bank)."""
        if self._tables_of is not self.sim.params:
            self._tables = _kernel.StepTables(self._tp, *self.sim.kernel_tables())
            self._tables_of = self.sim.params
        return self._tables

    def _run_step(self, args: tuple) -> None:
        if self._parallel:
            with kernels.PARALLEL_LOCK:  # one parallel region at a time in a process
                self._k.step_parallel(*args)
        else:
            self._k.step_serial(*args)

    def _drift(self, dt: float, rngs: Sequence[np.random.Generator]) -> None:
        """Advance each system's drifting percentile (one normal draw from its generator) and
        move the systems whose quantised percentile changed to its wind-bank row.

        The integrator carries its last evaluation into the next step and checks the carry
        only against the state, the gust factor and the winch acceleration: a system whose
        wind row changes gets a fresh carry, or its first stage would use the old wind.
        """
        drift = self.config.wind_drift
        z = np.array([r.standard_normal() for r in rngs])
        self.set_drift(drift.step(self._drift_p, self._drift_p0, dt, z))

    def set_drift(self, p: np.ndarray) -> None:
        """Set each system's drifting percentile (continuous, within the drift's bounds) and
        move the systems whose quantised percentile changed to its wind-bank row (what a step
        of the drift does after its draw; a planner scripting the drift calls it)."""
        drift = self.config.wind_drift
        self._drift_p = np.asarray(p, dtype=float)
        q = drift.quantise(self._drift_p)
        moved = np.flatnonzero(q != self._ep[:, _kernel.E_PCT])
        if moved.size == 0:
            return
        for b in moved:
            keep = np.ones(self.batch_size, dtype=bool)
            keep[b] = False
            busy = {int(w) for w in np.unique(self._widx[keep])}
            w = self._wind_index(float(q[b]), busy)
            self._widx[b] = w
            # Invalidate the kept evaluation (of the old wind); the Jacobian blocks may stay
            # (ROS34PW2 is a W-method: an approximate Jacobian keeps its order).
            self._carry[b, kernels.C_VALID] = 0.0
            self._ep[b, _kernel.E_PCT] = q[b]
            station = self.station_altitude(w, float(self._ep[b, _kernel.E_HE0]))
            self._ep[b, _kernel.E_STATION] = station
            if self.spec.goal_follows_drift:
                goal, station_goal = (self.spec.goal or _default_goal)(self, int(b), w, station)
                self._ep[b, _kernel.E_GOAL] = goal
                self._ep[b, _kernel.E_STATION_GOAL] = 1.0 if station_goal else 0.0

    def _outputs(self, copy: bool):
        if not copy:
            return self._reward, self._terminated, self._truncated
        return self._reward.copy(), self._terminated.copy(), self._truncated.copy()

    # ------------------------------------------------------------------ info and observation
    def _hinge(self, i=slice(None)) -> tuple[np.ndarray, np.ndarray]:
        n1 = self.n_links + 1
        h = kernels.D_HINGE
        return self._diag[i, h : h + n1].copy(), self._diag[i, h + n1 : h + 2 * n1].copy()

    def info_arrays(self, step: bool = True) -> dict[str, np.ndarray]:
        """The info of every system as arrays: the :data:`INFO_KEYS` diagnostics and the wind
        percentile, and with ``step`` also the step's terms (zero in rows just reset)."""
        keys = self._info_keys if step else self._info_keys_reset
        flags = {key for key, _ in self._bool_columns}
        info: dict[str, np.ndarray] = {}
        for j, key in enumerate(keys):
            col = self._info[:, j]
            info[key] = col > 0.5 if key in flags else col.copy()
        info["tensions_n"], info["strengths_n"] = self._hinge()
        return info

    def info_row(self, i: int, step: bool = True) -> dict[str, Any]:
        """System ``i``'s info: numpy scalars of fixed dtypes (``np.float64``, ``np.bool_``
        for the flags) and the two hinge arrays."""
        vals = self._info[i]
        info = dict(zip(self._info_keys if step else self._info_keys_reset, vals, strict=False))
        for key, j in self._bool_columns if step else self._bool_columns_reset:
            info[key] = vals[j] > 0.5
        h, n1 = kernels.D_HINGE, self.n_links + 1
        hinge = self._diag[i, h : h + 2 * n1].copy()
        info["tensions_n"], info["strengths_n"] = hinge[:n1], hinge[n1:]
        return info

    def observe(self, row: int | None = None) -> np.ndarray:
        """Observations of every system, float32 (B, obs_dim), or of system ``row`` (obs_dim,);
        copies (see the environments' table)."""
        return self._obs.copy() if row is None else self._obs[row].copy()


def check_actions(actions, batch_size: int) -> np.ndarray:
    """Validate a batch of actions: real numbers of shape (B, 2), finite. Raises TypeError for
    anything but real numbers (a string, None, a bool, a complex number: its imaginary part
    would be dropped silently) and ValueError for a wrong shape or a NaN/inf, saying what."""
    kind = "?"
    try:
        kind = np.asarray(actions).dtype.kind
    except (TypeError, ValueError):  # ragged nesting
        pass
    if kind not in "fiu":
        raise TypeError(
            "action must hold real numbers: [winch, vent] in [-1, 1] per environment, "
            f"got {actions!r}"
        )
    a = np.ascontiguousarray(actions, dtype=np.float64)  # one compiled layout for the kernel
    if a.shape != (batch_size, 2):
        raise ValueError(
            f"action must have shape ({2},) per environment (batch shape ({batch_size}, 2)), "
            f"got shape {np.shape(actions)}"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(
            "action must be finite: [winch, vent] in [-1, 1] (values outside are clipped), "
            f"got {actions!r}"
        )
    return a
