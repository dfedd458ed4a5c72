"""The batched task shared by every environment face (single, vector, SB3 adapter).

One :class:`TetherTask` holds B systems in one batched :class:`~tether_gym.physics.Simulator`
and implements reset, observation, reward and termination for all of them at once. The
single-agent ``gymnasium.Env`` is the B = 1 case, the native vector environment and the
stable-baselines3 adapter use B = num_envs, so an episode is the same whichever face runs it.
Each system draws its random numbers (wind percentile, gusts) from its own generator.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tether_gym.envs import _kernel
from tether_gym.physics import (
    INTEGRATORS,
    GustModel,
    SimState,
    Simulator,
    SystemConfig,
    WindProfile,
    available_sites,
    kernels,
)
from tether_gym.physics._validate import as_real, check_bool, check_int_range, check_range
from tether_gym.physics.wind import WindDrift
from tether_gym.tasks import TaskSpec, get_task, task_names


class _HeliumMinimum(Mapping):
    """Task name -> its smallest ``initial_helium`` (``TaskSpec.initial_helium_min``)."""

    def __getitem__(self, name: str) -> float:
        return get_task(name).initial_helium_min

    def __iter__(self):
        return iter(task_names())

    def __len__(self) -> int:
        return len(task_names())


INITIAL_HELIUM_MIN: Mapping[str, float] = _HeliumMinimum()
"""Smallest ``initial_helium`` of each task (the range's top is 2): 0.5 for deployment's 200 m
start, 0.86 for retrieval from the full cable (see :mod:`tether_gym.tasks.retrieve`). A longer
``initial_cable_length_m`` may need more helium."""


def __getattr__(name: str):
    if name == "TASKS":  # the known task names (registered tasks included)
        return task_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


RESET_OPTIONS = ("wind_percentile", "initial_helium", "initial_cable_length_m")
"""Keys ``reset(options=...)`` accepts (the vector environment also ``reset_mask``)."""

INFO_KEYS = (
    "altitude_m",
    "downrange_m",
    "cable_length_m",
    "tension_winch_n",
    "tension_balloon_n",
    "tensions_n",
    "strengths_n",
    "tension_ratio_max",
    "dynamic_pressure_pa",
    "helium_mass_kg",
    "wind_speed_mps",
    "broken",
)
"""Diagnostics every step's ``info`` carries, under these stable names (SI units)."""


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the environments' docstrings, "Reward contract").

    Every shaping and penalty weight is a budget: that term's sum over any episode lies within
    [-weight, +weight] whatever the episode's length (each penalty per step is at most
    weight / N, N the episode's largest step count). ``success`` and ``cable_break`` are the
    terminal rewards; the contract (a) (every success returns more than every failure) holds
    when :meth:`margin` > 0.

    Attributes:
        progress: scale of the potential-based progress term gamma Phi(s') - Phi(s): its sum
            over an episode lies in [-progress, +progress].
        tension: budget of the overload penalty min((ratio - threshold) / (1 - threshold), 1)^2.
        dynamic_pressure: budget of the penalty min(q / q_limit - 1, 1) above the limit.
        helium: cost of venting the whole starting helium (per fraction vented).
        time: budget of the time cost (the same cost every step), so a faster success counts more.
        cable_break: penalty when the cable breaks, or when the balloon comes down to the ground
            (either ends the episode).
        success: bonus on success.
    """

    progress: float = 20.0
    tension: float = 10.0
    dynamic_pressure: float = 10.0
    helium: float = 10.0
    time: float = 10.0
    cable_break: float = 100.0
    success: float = 100.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_range(f"reward_weights.{f.name}", getattr(self, f.name), 0.0, 1e6)

    @property
    def budget(self) -> float:
        """The most the shaping and penalty terms can take from an episode's return."""
        return self.progress + self.tension + self.dynamic_pressure + self.helium + self.time

    def margin(self) -> float:
        """success + cable_break - budget: > 0 means every successful episode returns more
        than every episode that breaks the cable or loses the balloon (contract (a)); with
        success - budget > progress also more than every episode cut off by the time limit."""
        return self.success + self.cable_break - self.budget


@dataclass(frozen=True)
class TaskConfig:
    """The options every task has (SI units; see the environments' tables).

    A task's own config dataclass subclasses it (``DeployConfig``, ``RetrieveConfig``...:
    ``tether_gym.tasks.get_task(name).config``) with its own options; :func:`make_config`
    builds the task's from keyword options.
    """

    task: str = "deploy"
    wind_percentile: float | tuple[float, ...] = 75.0
    wind_percentile_range: tuple[float, float] | None = None
    wind_profile: str | WindProfile | None = None
    gusts: bool | GustModel = False
    n_links: int = 3
    control_interval_s: float = 10.0
    initial_helium: float = 1.0
    max_episode_s: float | None = None
    reward_weights: RewardWeights = field(default_factory=RewardWeights)
    tension_threshold: float = 0.7
    cost_threshold: float = 0.8
    dynamic_pressure_limit_pa: float = 100.0
    observe_wind_percentile: bool = False
    initial_cable_length_m: float | None = None
    integrator: str = "ros34pw2"
    gamma: float = 0.99
    wind_drift: WindDrift | None = None

    def __post_init__(self) -> None:
        _check_choice("task", self.task, task_names())
        _check_choice("integrator", self.integrator, INTEGRATORS)
        fixed = self.wind_profile is not None and not isinstance(self.wind_profile, str)
        if isinstance(self.wind_percentile, (list, tuple, np.ndarray)):
            pcts = as_real("wind_percentile", self.wind_percentile).reshape(-1)
            if pcts.size == 0:
                raise ValueError("wind_percentile must hold at least one value in [50, 99]")
        else:
            pcts = as_real("wind_percentile", self.wind_percentile).reshape(-1)
        check_range("wind_percentile", pcts if pcts.size > 1 else pcts[0], 50.0, 99.0)
        if self.wind_percentile_range is not None:
            rng_ = self.wind_percentile_range
            if isinstance(rng_, (str, bytes)) or np.shape(rng_) != (2,):
                raise TypeError(
                    f"wind_percentile_range must be None or a (low, high) pair in [50, 99], "
                    f"got {rng_!r}"
                )
            lo, hi = (float(v) for v in as_real("wind_percentile_range", rng_))
            check_range("wind_percentile_range", [lo, hi], 50.0, 99.0)
            if lo > hi:
                raise ValueError(f"wind_percentile_range must be (low, high), got {(lo, hi)}")
        if self.wind_profile is not None and not isinstance(self.wind_profile, (str, WindProfile)):
            raise TypeError(
                "wind_profile must be None, a site name (tether_gym.physics.available_sites()) "
                f"or a WindProfile, got {self.wind_profile!r}"
            )
        if isinstance(self.wind_profile, str) and self.wind_profile not in available_sites():
            raise ValueError(
                f"wind_profile must be one of {available_sites()} (or a WindProfile), "
                f"got {self.wind_profile!r}"
            )
        if fixed and (pcts.size > 1 or self.wind_percentile_range is not None):
            raise ValueError(
                "wind_percentile (a tuple) and wind_percentile_range draw Summer I or a named "
                "site's percentile; they cannot be used with a WindProfile as wind_profile"
            )
        if fixed and self.observe_wind_percentile:
            raise ValueError(
                "observe_wind_percentile needs a percentile wind (Summer I or a named site); "
                "a WindProfile as wind_profile has none"
            )
        if isinstance(self.wind_drift, dict):
            try:
                object.__setattr__(self, "wind_drift", WindDrift(**self.wind_drift))
            except TypeError as err:  # an unknown key
                names = [f.name for f in dataclasses.fields(WindDrift)]
                raise TypeError(f"wind_drift keys must be among {names}: {err}") from None
        if self.wind_drift is not None:
            if not isinstance(self.wind_drift, WindDrift):
                raise TypeError(f"wind_drift must be None or a WindDrift, got {self.wind_drift!r}")
            if fixed:
                raise ValueError(
                    "wind_drift drifts the wind percentile: it needs a percentile wind (Summer I "
                    "or a named site), not a WindProfile as wind_profile"
                )
        if not isinstance(self.gusts, (bool, np.bool_, GustModel)):
            raise TypeError(f"gusts must be a bool or a GustModel, got {self.gusts!r}")
        check_int_range("n_links", self.n_links, 1, 50)
        check_range("control_interval_s", self.control_interval_s, 0.1, 600.0, unit="s")
        low_he = get_task(self.task).initial_helium_min
        check_range("initial_helium", self.initial_helium, low_he, 2.0)
        if self.max_episode_s is not None:
            check_range("max_episode_s", self.max_episode_s, 1.0, 1e6, unit="s")
            steps = self.max_episode_s / self.control_interval_s
            if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * max(steps, 1.0):
                raise ValueError(
                    "max_episode_s must be a whole multiple of control_interval_s (an episode "
                    f"is a whole number of steps), got max_episode_s={self.max_episode_s!r} "
                    f"with control_interval_s={self.control_interval_s!r}"
                )
        rw = self.reward_weights
        if isinstance(rw, dict):
            try:
                rw = RewardWeights(**rw)
            except TypeError as err:  # an unknown key
                names = [f.name for f in dataclasses.fields(RewardWeights)]
                raise TypeError(f"reward_weights keys must be among {names}: {err}") from None
            object.__setattr__(self, "reward_weights", rw)
        elif not isinstance(rw, RewardWeights):
            raise TypeError(f"reward_weights must be a RewardWeights or a dict, got {rw!r}")
        check_range("tension_threshold", self.tension_threshold, 0.0, 1.0, high_open=True)
        check_range("cost_threshold", self.cost_threshold, 0.0, 1.0, low_open=True)
        check_range(
            "dynamic_pressure_limit_pa",
            self.dynamic_pressure_limit_pa,
            0.0,
            1e4,
            low_open=True,
            unit="Pa",
        )
        check_bool("observe_wind_percentile", self.observe_wind_percentile)
        if self.initial_cable_length_m is not None:  # the range needs the drum: TetherTask
            as_real("initial_cable_length_m", self.initial_cable_length_m)
        check_range("gamma", self.gamma, 0.0, 1.0, low_open=True)

    @property
    def max_steps(self) -> int:
        """N, the largest number of steps of an episode (the time limit / the interval,
        rounded up): the per-step penalties are normalised by it."""
        return max(1, math.ceil(self.episode_seconds / self.control_interval_s - 1e-9))

    @property
    def episode_seconds(self) -> float:
        """The time limit, s: ``max_episode_s`` (a whole number of steps), or by default the
        task's (``TaskSpec.default_episode_s``: 20,000 s for deployment, long enough for a
        launch at 2 m/s, and 150,000 s for retrieval, long enough for the paper's slowest
        retrieval at 0.25 m/s from the full 32.7 km), rounded up to a whole number of control
        intervals."""
        return self.max_episode_steps * self.control_interval_s

    @property
    def max_episode_steps(self) -> int:
        """Steps in an episode that reaches the time limit."""
        dt = self.control_interval_s
        if self.max_episode_s is not None:
            return round(self.max_episode_s / dt)
        default = get_task(self.task).default_episode_s
        return math.ceil(default / dt - 1e-9)


def make_config(task: str = "deploy", **options: Any) -> TaskConfig:
    """The task's config dataclass (``get_task(task).config``) from keyword options; an
    option the task does not have raises TypeError naming it and the accepted ones."""
    spec = get_task(task)
    names = [f.name for f in dataclasses.fields(spec.config) if f.name != "task"]
    unknown = [key for key in options if key not in names]
    if unknown:
        # Python's own wording first: wrappers such as TorchRL's GymEnv retry without an
        # argument the constructor reports as "unexpected keyword argument '...'".
        raise TypeError(
            f"got an unexpected keyword argument {unknown[0]!r}: it is not an option of task "
            f"{spec.name!r} ({spec.env_id}); its options are {names}"
        )
    return spec.config(task=spec.name, **options)


def _check_choice(name: str, value, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {choices} (a str), got {value!r}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")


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
    rewards, flags, observations and info rows come from :mod:`tether_gym.envs._kernel`: a
    step is one compiled call whatever B is. ``state``
    and ``last_diag`` rebuild the full :class:`SimState` and :class:`Diagnostics` on demand
    (rendering, analysis).

    Args:
        batch_size: number of systems B.
        backend: the simulator's backend ("auto" or "numba": the compiled physics; see
            :class:`~tether_gym.physics.system.Simulator`).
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
        self.obs_dim = observation_dim(cfg.n_links, tc.observe_wind_percentile)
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
        cols = (*_kernel.INFO.columns, *self.spec.info.columns)
        self._bool_columns = tuple((c.name, j) for j, c in enumerate(cols) if c.kind == "bool")
        self._bool_columns_reset = tuple(
            (key, j) for key, j in self._bool_columns if key in _kernel.INFO_RESET
        )
        self._obs = np.zeros((b, self.obs_dim), dtype=np.float32)
        self._cmd = np.zeros(b)
        self._vent = np.zeros(b)
        self._reward = np.zeros(b)
        self._terminated = np.zeros(b, dtype=bool)
        self._truncated = np.zeros(b, dtype=bool)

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
        tp[k.T_G] = cfg.gravity
        tp[k.T_N] = cfg.n_links
        tp[k.T_K] = self.sim.params.n_segments
        n_max = tc.max_steps
        tp[k.T_GAMMA] = tc.gamma
        tp[k.T_W_TIME] = w.time
        tp[k.T_INV_N] = 1.0 / n_max
        # The progress term's sum over any episode stays within +-progress: the leak
        # (1 - gamma) Phi of each of up to N - 1 steps plus Phi at the start.
        tp[k.T_POT_SCALE] = w.progress / (1.0 + (1.0 - tc.gamma) * (n_max - 1))
        block = self.spec.params
        if block.size:
            values = [float(v) for v in self.spec.param_values(self)]
            if len(values) != block.size:
                raise ValueError(
                    f"task {self.spec.name!r}: param_values gave {len(values)} values for the "
                    f"{block.size} columns {list(block.names)}"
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
                f"unknown reset option {unknown[0]!r}: options accepts {list(RESET_OPTIONS)}"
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
        if "initial_helium" in options:
            low = self.spec.initial_helium_min
            check_range("initial_helium", options["initial_helium"], low, 2.0)
        if "initial_cable_length_m" in options:
            self._check_start_length(options["initial_cable_length_m"])

    def reset(
        self, index: Sequence[int], rngs: Sequence[np.random.Generator], options: dict | None
    ) -> None:
        """Start new episodes for the systems at ``index`` (each with its own generator)."""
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
            self._k.reset_rows(
                self._tp,
                np.arange(self.batch_size),
                self._diag,
                self._y,
                self._aux,
                self._ep,
                self._info,
                self._obs,
            )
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
        self._k.reset_rows(
            self._tp, index, self._diag, self._y, self._aux, self._ep, self._info, self._obs
        )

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
        sim = self.sim
        args = (
            self._tp,
            *sim.kernel_tables(),
            self._widx,
            sim._gust_factor(self._gust),
            actions,
            self._y,
            self._aux,
            self._ep,
            self._diag,
            self._info,
            self._obs,
            self._cmd,
            self._vent,
            self._reward,
            self._terminated,
            self._truncated,
            self._carry,
        )
        if self._parallel:
            with kernels.PARALLEL_LOCK:  # one parallel region at a time in a process
                self._k.step_parallel(*args)
        else:
            self._k.step_serial(*args)
        return self._outputs(copy)

    def _drift(self, dt: float, rngs: Sequence[np.random.Generator]) -> None:
        """Advance each system's drifting percentile (one normal draw from its generator) and
        move the systems whose quantised percentile changed to its wind-bank row.

        The integrator carries its last evaluation into the next step and checks the carry
        only against the state, the gust factor and the winch acceleration: a system whose
        wind row changes gets a fresh carry, or its first stage would use the old wind.
        """
        drift = self.config.wind_drift
        z = np.array([r.standard_normal() for r in rngs])
        self._drift_p = drift.step(self._drift_p, self._drift_p0, dt, z)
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

    def observe(self) -> np.ndarray:
        """Observations of every system, float32 (B, obs_dim); see the environments' table."""
        return self._obs.copy()


OBS_CLIP = 1e6
"""The observation's components are clipped to [-OBS_CLIP, OBS_CLIP] (NaN reads 0)."""


@dataclass(frozen=True)
class ObsField:
    """A run of the observation's components: ``name`` (``name_1`` .. ``name_N`` for a
    per-link run), its width (1 or "N"), its bounds after scaling (the clip where the quantity
    has none), its unit and scale (value = quantity / scale)."""

    name: str
    low: float
    high: float
    unit: str = "-"
    scale: str = "1"
    per_link: bool = False


OBSERVATION = (
    ObsField("altitude", -OBS_CLIP, OBS_CLIP, "m", "30,480 (the target float altitude)"),
    ObsField("downrange", -OBS_CLIP, OBS_CLIP, "m", "30,480"),
    ObsField("velocity_x", -OBS_CLIP, OBS_CLIP, "m/s", "20"),
    ObsField("velocity_z", -OBS_CLIP, OBS_CLIP, "m/s", "20"),
    ObsField("sin_phi", -1.0, 1.0, per_link=True),
    ObsField("cos_phi", -1.0, 1.0, per_link=True),
    ObsField("phi_rate", -OBS_CLIP, OBS_CLIP, "rad/s", "0.01", per_link=True),
    ObsField("cable_length", 0.0, 1.0, "m", "drum capacity (32.7 km)"),
    ObsField("winch_rate", -1.0, 1.0, "m/s", "15"),
    ObsField("tension_ratio_winch", 0.0, OBS_CLIP),
    ObsField("tension_ratio_worst", 0.0, OBS_CLIP),
    ObsField("dynamic_pressure", 0.0, OBS_CLIP, "Pa", "dynamic_pressure_limit_pa"),
    ObsField("helium_left", 0.0, 1.0),  # the valve only vents
    ObsField("lift_margin", -OBS_CLIP, 1.0),
    ObsField("wind_speed", -OBS_CLIP, OBS_CLIP, "m/s", "50"),
    ObsField("time_left", 0.0, 1.0),
    ObsField("n_links", 0.0, 5.0, "-", "10"),
)
"""The observation's layout, declared once (every task shares it; the compiled
``_kernel._observe`` writes it): names, bounds and ``obs_dim`` derive from it."""
OBS_WIND_PERCENTILE = ObsField("wind_percentile", 0.0, 1.0, "-", "(p - 50) / 49")
"""The optional last component (``observe_wind_percentile``)."""


def _obs_fields(observe_wind_percentile: bool) -> tuple[ObsField, ...]:
    return OBSERVATION + ((OBS_WIND_PERCENTILE,) if observe_wind_percentile else ())


def observation_names(n_links: int = 3, observe_wind_percentile: bool = False) -> list[str]:
    """Names of the observation's components, in order (see the environments' table)."""
    names: list[str] = []
    for f in _obs_fields(observe_wind_percentile):
        names += [f"{f.name}_{i + 1}" for i in range(n_links)] if f.per_link else [f.name]
    return names


def observation_dim(n_links: int = 3, observe_wind_percentile: bool = False) -> int:
    """The observation's length: 14 + 3 N (+1 with the percentile)."""
    return len(observation_names(n_links, observe_wind_percentile))


def observation_bounds(
    n_links: int = 3, observe_wind_percentile: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) float32 bounds of the observation (see the environments' table): the
    quantity's own bounds where it has them, else the clip +-OBS_CLIP."""
    bounds: list[tuple[float, float]] = []
    for f in _obs_fields(observe_wind_percentile):
        bounds += [(f.low, f.high)] * (n_links if f.per_link else 1)
    lo, hi = np.array(bounds, dtype=np.float32).T
    return lo.copy(), hi.copy()


def check_actions(actions, batch_size: int) -> np.ndarray:
    """Validate a batch of actions: shape (B, 2), finite. Raises ValueError saying what's wrong."""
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
