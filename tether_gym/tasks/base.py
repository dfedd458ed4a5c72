"""The options every task has: :class:`TaskConfig` (a task's own config subclasses it),
:class:`RewardWeights` and :func:`make_config`; the reset options and the info keys every
task reports. Frozen dataclasses that check their fields where they are given (SI units)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tether_gym.physics import (
    INTEGRATORS,
    GustModel,
    WindProfile,
    available_sites,
)
from tether_gym.physics.validate import (
    as_real,
    check_bool,
    check_int_range,
    check_range,
    did_you_mean,
)
from tether_gym.physics.wind import ForecastError, WindDrift, percentile_range
from tether_gym.tasks import kernel
from tether_gym.tasks.registry import get_task, task_names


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

_AT = kernel.INFO_DIAGNOSTICS.index(kernel.INFO_ARRAYS_AFTER) + 1
INFO_KEYS = (
    *kernel.INFO_DIAGNOSTICS[:_AT],
    *(c.name for c in kernel.INFO_ARRAYS),
    *kernel.INFO_DIAGNOSTICS[_AT:],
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
        cable_break: penalty when the cable breaks, or when the balloon is out of lift (down at
            the winch's level, or the cable slack); either ends the episode.
        success: bonus on success.
        cable_on_ground: budget of the cost of the steps in which the cable lies on the ground
            at the winch (it leaves the winch at or below the horizontal): a state an operator
            avoids (the cable drags and wears), not an end.
    """

    progress: float = 20.0
    tension: float = 10.0
    dynamic_pressure: float = 10.0
    helium: float = 10.0
    time: float = 10.0
    cable_break: float = 100.0
    success: float = 100.0
    cable_on_ground: float = 10.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_range(f"reward_weights.{f.name}", getattr(self, f.name), 0.0, 1e6)

    @property
    def budget(self) -> float:
        """The most the shaping and penalty terms can take from an episode's return."""
        return (
            self.progress
            + self.tension
            + self.dynamic_pressure
            + self.helium
            + self.time
            + self.cable_on_ground
        )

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
    observe_goal: bool = False
    initial_cable_length_m: float | None = None
    integrator: str = "ros34pw2"
    gamma: float = 0.99
    wind_drift: WindDrift | None = None
    observe_forecast_h: tuple[float, ...] = ()
    forecast_error: ForecastError = field(default_factory=ForecastError)

    def __post_init__(self) -> None:
        _check_choice("task", self.task, task_names())
        _check_choice("integrator", self.integrator, INTEGRATORS)
        fixed = self.wind_profile is not None and not isinstance(self.wind_profile, str)
        pcts = _wind_percentiles(self.wind_percentile)
        _check_wind_source(self, pcts, fixed)
        _check_wind_drift(self, pcts, fixed)
        _check_forecast(self, fixed)
        if not isinstance(self.gusts, (bool, np.bool_, GustModel)):
            raise TypeError(f"gusts must be a bool or a GustModel, got {self.gusts!r}")
        check_int_range("n_links", self.n_links, 1, 50)
        check_range("control_interval_s", self.control_interval_s, 0.1, 600.0, unit="s")
        low_he = get_task(self.task).initial_helium_min
        check_range("initial_helium", self.initial_helium, low_he, 2.0)
        _check_episode_length(self.max_episode_s, self.control_interval_s)
        _check_reward_weights(self)
        for name, low, high, options in _RANGES:
            check_range(name, getattr(self, name), low, high, **options)
        check_bool("observe_wind_percentile", self.observe_wind_percentile)
        check_bool("observe_goal", self.observe_goal)
        if self.initial_cable_length_m is not None:  # the range needs the drum: TetherTask
            as_real("initial_cable_length_m", self.initial_cable_length_m)
        check_range("gamma", self.gamma, 0.0, 1.0, low_open=True)

    def _resolve_drift(self, pcts: np.ndarray) -> None:
        """Fill in the drift's unset bounds with the wind's percentile range (a named site's
        own), and check that they lie in it and that every start percentile lies within them
        (a start outside would jump to the bound on the first step)."""
        drift = self.wind_drift
        site = self.wind_profile if isinstance(self.wind_profile, str) else None
        lo_w, hi_w = percentile_range(site)
        where = f"wind_profile {site!r}" if site else "Summer I"
        lo = lo_w if drift.low is None else float(drift.low)
        hi = hi_w if drift.high is None else float(drift.high)
        for name, v in (("low", lo), ("high", hi)):
            if not lo_w <= v <= hi_w:
                raise ValueError(
                    f"wind_drift.{name} must be in [{lo_w:g}, {hi_w:g}] (the percentiles "
                    f"{where} tabulates), got {v!r}"
                )
        if lo > hi:
            raise ValueError(f"wind_drift needs low <= high, got {lo!r} > {hi!r}")
        starts = list(pcts) if self.wind_percentile_range is None else []
        starts += list(self.wind_percentile_range or ())
        for p in starts:
            if not lo <= p <= hi:
                name = (
                    "wind_percentile"
                    if self.wind_percentile_range is None
                    else ("wind_percentile_range")
                )
                raise ValueError(
                    f"{name} must lie within wind_drift's bounds [{lo:g}, {hi:g}] (the start "
                    f"of the drifting percentile), got {p:g}"
                )
        object.__setattr__(self, "wind_drift", dataclasses.replace(drift, low=lo, high=hi))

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
            f"{spec.name!r} ({spec.env_id}){did_you_mean(unknown[0], names)}; its options are "
            f"{names}"
        )
    return spec.config(task=spec.name, **options)


_RANGES = (
    ("tension_threshold", 0.0, 1.0, {"high_open": True}),
    ("cost_threshold", 0.0, 1.0, {"low_open": True}),
    ("dynamic_pressure_limit_pa", 0.0, 1e4, {"low_open": True, "unit": "Pa"}),
)
"""TaskConfig's range checks after ``reward_weights``: (field, low, high, check_range's
options), in the order they are checked."""


def _wind_percentiles(value) -> np.ndarray:
    """``wind_percentile`` (a number or a flat sequence) as a 1-d array, checked in [50, 99]."""
    if isinstance(value, (list, tuple, np.ndarray)):
        pcts = as_real("wind_percentile", value)
        if pcts.ndim != 1:
            raise TypeError(
                "wind_percentile must be a number or a flat sequence of numbers in "
                f"[50, 99] (one is drawn per episode), got {value!r}"
            )
        if pcts.size == 0:
            raise ValueError("wind_percentile must hold at least one value in [50, 99]")
    else:
        pcts = as_real("wind_percentile", value).reshape(-1)
    check_range("wind_percentile", pcts if pcts.size > 1 else pcts[0], 50.0, 99.0, array=True)
    return pcts


def _check_wind_source(cfg: TaskConfig, pcts: np.ndarray, fixed: bool) -> None:
    """``wind_percentile_range`` and ``wind_profile``, and that a fixed WindProfile comes with
    no percentile draw (``fixed``: ``wind_profile`` is a WindProfile)."""
    if cfg.wind_percentile_range is not None:
        rng_ = cfg.wind_percentile_range
        if isinstance(rng_, (str, bytes)) or np.shape(rng_) != (2,):
            raise TypeError(
                f"wind_percentile_range must be None or a (low, high) pair in [50, 99], "
                f"got {rng_!r}"
            )
        lo, hi = (float(v) for v in as_real("wind_percentile_range", rng_))
        check_range("wind_percentile_range", [lo, hi], 50.0, 99.0, array=True)
        if lo > hi:
            raise ValueError(f"wind_percentile_range must be (low, high), got {(lo, hi)}")
    if cfg.wind_profile is not None and not isinstance(cfg.wind_profile, (str, WindProfile)):
        raise TypeError(
            "wind_profile must be None, a site name (tether_gym.physics.available_sites()) "
            f"or a WindProfile, got {cfg.wind_profile!r}"
        )
    if isinstance(cfg.wind_profile, str) and cfg.wind_profile not in available_sites():
        raise ValueError(
            f"wind_profile must be one of {available_sites()} (or a WindProfile), "
            f"got {cfg.wind_profile!r}"
        )
    if fixed and (pcts.size > 1 or cfg.wind_percentile_range is not None):
        raise ValueError(
            "wind_percentile (a tuple) and wind_percentile_range draw Summer I or a named "
            "site's percentile; they cannot be used with a WindProfile as wind_profile"
        )
    if fixed and cfg.observe_wind_percentile:
        raise ValueError(
            "observe_wind_percentile needs a percentile wind (Summer I or a named site); "
            "a WindProfile as wind_profile has none"
        )


def _check_wind_drift(cfg: TaskConfig, pcts: np.ndarray, fixed: bool) -> None:
    """``wind_drift``: a dict becomes a WindDrift; its bounds are resolved and checked."""
    if isinstance(cfg.wind_drift, dict):
        names = [f.name for f in dataclasses.fields(WindDrift)]
        unknown = [key for key in cfg.wind_drift if key not in names]
        if unknown:
            raise TypeError(f"wind_drift keys must be among {names}, got {unknown[0]!r}")
        object.__setattr__(cfg, "wind_drift", WindDrift(**cfg.wind_drift))
    if cfg.wind_drift is not None:
        if not isinstance(cfg.wind_drift, WindDrift):
            raise TypeError(f"wind_drift must be None or a WindDrift, got {cfg.wind_drift!r}")
        if fixed:
            raise ValueError(
                "wind_drift drifts the wind percentile: it needs a percentile wind (Summer I "
                "or a named site), not a WindProfile as wind_profile"
            )
        cfg._resolve_drift(pcts)


def _check_forecast(cfg: TaskConfig, fixed: bool) -> None:
    """``observe_forecast_h``: a tuple of distinct leads in (0, 24] h, each a whole number of
    control intervals; ``forecast_error``: a ForecastError (or a dict that becomes one)."""
    from tether_gym.tasks.forecast import MAX_LEAD_H, MAX_LEADS

    fe = cfg.forecast_error
    if isinstance(fe, dict):
        names = [f.name for f in dataclasses.fields(ForecastError)]
        unknown = [key for key in fe if key not in names]
        if unknown:
            raise TypeError(f"forecast_error keys must be among {names}, got {unknown[0]!r}")
        object.__setattr__(cfg, "forecast_error", ForecastError(**fe))
    elif not isinstance(fe, ForecastError):
        raise TypeError(f"forecast_error must be a ForecastError or a dict, got {fe!r}")
    leads = cfg.observe_forecast_h
    if isinstance(leads, (int, float, np.floating, np.integer)) and not isinstance(leads, bool):
        leads = (leads,)
    if not isinstance(leads, (tuple, list)):
        raise TypeError(f"observe_forecast_h must be a tuple of leads in hours, got {leads!r}")
    if len(leads) > MAX_LEADS:
        raise ValueError(f"observe_forecast_h takes at most {MAX_LEADS} leads, got {len(leads)}")
    out = []
    for h in leads:
        check_range("observe_forecast_h", h, 0.0, MAX_LEAD_H, low_open=True, unit="h")
        steps = float(h) * 3600.0 / cfg.control_interval_s
        if abs(steps - round(steps)) > 1e-9 * max(steps, 1.0):
            raise ValueError(
                "observe_forecast_h: each lead must be a whole number of control intervals "
                f"({cfg.control_interval_s:g} s), got {h!r} h"
            )
        out.append(float(h))
    if len(set(out)) != len(out):
        raise ValueError(f"observe_forecast_h: the leads must be distinct, got {tuple(out)}")
    object.__setattr__(cfg, "observe_forecast_h", tuple(out))
    if out and fixed:
        raise ValueError(
            "observe_forecast_h forecasts the wind percentile: it needs a percentile wind "
            "(Summer I or a named site), not a WindProfile as wind_profile"
        )


def _check_episode_length(max_episode_s, control_interval_s) -> None:
    """``max_episode_s``: None, or in [1, 1e6] s and a whole number of control intervals."""
    if max_episode_s is not None:
        check_range("max_episode_s", max_episode_s, 1.0, 1e6, unit="s")
        steps = max_episode_s / control_interval_s
        if round(steps) < 1 or abs(steps - round(steps)) > 1e-9 * max(steps, 1.0):
            raise ValueError(
                "max_episode_s must be a whole multiple of control_interval_s (an episode "
                f"is a whole number of steps), got max_episode_s={max_episode_s!r} "
                f"with control_interval_s={control_interval_s!r}"
            )


def _check_reward_weights(cfg: TaskConfig) -> None:
    """``reward_weights``: a RewardWeights, or a dict that becomes one."""
    rw = cfg.reward_weights
    if isinstance(rw, dict):
        try:
            rw = RewardWeights(**rw)
        except TypeError as err:  # an unknown key
            names = [f.name for f in dataclasses.fields(RewardWeights)]
            raise TypeError(f"reward_weights keys must be among {names}: {err}") from None
        object.__setattr__(cfg, "reward_weights", rw)
    elif not isinstance(rw, RewardWeights):
        raise TypeError(f"reward_weights must be a RewardWeights or a dict, got {rw!r}")


def _check_choice(name: str, value, choices: tuple[str, ...]) -> None:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be one of {choices} (a str), got {value!r}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
