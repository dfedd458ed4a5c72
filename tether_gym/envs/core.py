"""The batched task shared by every environment face (single, vector, SB3 adapter).

One :class:`TetherTask` holds B systems in one batched :class:`~tether_gym.physics.Simulator`
and implements reset, observation, reward and termination for all of them at once. The
single-agent ``gymnasium.Env`` is the B = 1 case, the native vector environment and the
stable-baselines3 adapter use B = num_envs, so an episode is the same whichever face runs it.
Each system draws its random numbers (wind percentile, gusts) from its own generator.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from tether_gym.physics import (
    GustModel,
    SimState,
    Simulator,
    SystemConfig,
    WindProfile,
)
from tether_gym.physics._validate import check_int_range, check_range

TASKS = ("deploy", "retrieve")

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
    """Weights of the reward terms (see the environments' docstrings).

    Attributes:
        progress: weight of the potential-based progress term (a whole task is worth this much).
        tension: weight of the overload penalty ((ratio - threshold) / (1 - threshold))^2 per step.
        dynamic_pressure: weight of the penalty (q / q_limit - 1) per step above the limit.
        helium: cost per fraction of the initial helium vented.
        cable_break: penalty when the cable breaks, or when the balloon comes down to the ground
            (either ends the episode).
        success: bonus on success.
    """

    progress: float = 100.0
    tension: float = 1.0
    dynamic_pressure: float = 1.0
    helium: float = 20.0
    cable_break: float = 100.0
    success: float = 50.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_range(f"reward_weights.{f.name}", getattr(self, f.name), 0.0, 1e6)


@dataclass(frozen=True)
class TaskConfig:
    """Options of a deployment or retrieval task (SI units; see the environments' tables)."""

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
    target_altitude_m: float | None = None
    target_band_m: float = 600.0
    settle_speed_mps: float = 1.0
    success_cable_length_m: float = 250.0

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {TASKS}, got {self.task!r}")
        pcts = np.atleast_1d(np.asarray(self.wind_percentile, dtype=float))
        if pcts.size == 0:
            raise ValueError("wind_percentile must hold at least one value in [50, 99]")
        check_range("wind_percentile", pcts, 50.0, 99.0)
        if self.wind_percentile_range is not None:
            lo, hi = self.wind_percentile_range
            check_range("wind_percentile_range", [lo, hi], 50.0, 99.0)
            if lo > hi:
                raise ValueError(f"wind_percentile_range must be (low, high), got {(lo, hi)}")
        check_int_range("n_links", self.n_links, 1, 50)
        check_range("control_interval_s", self.control_interval_s, 0.1, 600.0, unit="s")
        check_range("initial_helium", self.initial_helium, 0.5, 2.0)
        if self.max_episode_s is not None:
            check_range("max_episode_s", self.max_episode_s, 1.0, 1e6, unit="s")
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
        if self.target_altitude_m is not None:
            check_range("target_altitude_m", self.target_altitude_m, 1000.0, 40000.0, unit="m")
        check_range("target_band_m", self.target_band_m, 0.0, 1e4, low_open=True, unit="m")
        check_range("settle_speed_mps", self.settle_speed_mps, 0.0, 100.0, low_open=True)
        check_range("success_cable_length_m", self.success_cable_length_m, 10.0, 1e4, unit="m")

    @property
    def episode_seconds(self) -> float:
        """The time limit, s (default 20,000 s for deployment, long enough for a launch at
        2 m/s, and 50,000 s for retrieval)."""
        if self.max_episode_s is not None:
            return self.max_episode_s
        return 20_000.0 if self.task == "deploy" else 50_000.0


def _config_for(tc: TaskConfig) -> SystemConfig:
    base = SystemConfig.paper(
        wind_percentile=float(np.atleast_1d(tc.wind_percentile)[0]),
        n_links=tc.n_links,
        helium_ratio=tc.initial_helium,
    )
    gusts = tc.gusts
    if gusts is True:
        gusts = GustModel()
    elif gusts is False:
        gusts = None
    return dataclasses.replace(base, gusts=gusts)


class TetherTask:
    """B deployment or retrieval episodes stepped together (the environments' engine).

    Args:
        batch_size: number of systems B.
        **options: fields of :class:`TaskConfig` (``task="deploy"`` or ``"retrieve"``).
    """

    def __init__(self, batch_size: int = 1, **options: Any) -> None:
        if "reward_weights" in options and isinstance(options["reward_weights"], dict):
            options["reward_weights"] = RewardWeights(**options["reward_weights"])
        self.config = TaskConfig(**options)
        self.sys_config = _config_for(self.config)
        self.sim = Simulator(self.sys_config, batch_size=batch_size)
        self.batch_size = batch_size
        cfg = self.sys_config
        self._fixed_profile: WindProfile | None = None
        tc = self.config
        if isinstance(tc.wind_profile, WindProfile):
            self._fixed_profile = tc.wind_profile
        elif isinstance(tc.wind_profile, str):
            self._fixed_profile = WindProfile.named(
                tc.wind_profile, float(np.atleast_1d(tc.wind_percentile)[0])
            )
        self._wind_cache: dict[float, int] = {}
        # Episode bookkeeping.
        b = batch_size
        self.state: SimState | None = None
        self.percentile = np.full(b, float(np.atleast_1d(tc.wind_percentile)[0]))
        self.helium0 = np.full(b, cfg.balloon.helium_mass_kg)
        self.length0 = np.zeros(b)
        self.potential = np.zeros(b)
        self.elapsed = np.zeros(b)
        self.peak_ratio = np.zeros(b)
        self.last_diag = None
        self.n_links = cfg.n_links
        self.obs_dim = 4 + 3 * cfg.n_links + 10 + (1 if tc.observe_wind_percentile else 0)
        self.obs_altitude_scale = cfg.float_altitude_m
        self.target_altitude = (
            cfg.float_altitude_m if tc.target_altitude_m is None else tc.target_altitude_m
        )
        self.full_length = cfg.drum_capacity_m
        self.deploy_start = (
            200.0 if tc.initial_cable_length_m is None else tc.initial_cable_length_m
        )
        self.retrieve_start = (
            self.full_length if tc.initial_cable_length_m is None else tc.initial_cable_length_m
        )
        if tc.initial_cable_length_m is not None:
            self._check_start_length(tc.initial_cable_length_m)

    def _check_start_length(self, length: float) -> None:
        check_range(
            "initial_cable_length_m",
            length,
            self.sys_config.winch.min_length_m,
            self.full_length,
            unit="m",
        )

    # ------------------------------------------------------------------ reset
    def _draw_percentile(self, rng: np.random.Generator, options: dict | None) -> float:
        tc = self.config
        if options and "wind_percentile" in options:
            p = float(options["wind_percentile"])
            check_range("wind_percentile", p, 50.0, 99.0)
            return p
        if tc.wind_percentile_range is not None:
            lo, hi = tc.wind_percentile_range
            return round(float(rng.uniform(lo, hi)), 1)
        choices = np.atleast_1d(np.asarray(tc.wind_percentile, dtype=float))
        if choices.size == 1:
            return float(choices[0])
        return float(choices[rng.integers(choices.size)])

    def _wind_index(self, percentile: float) -> int:
        if self._fixed_profile is not None:
            return self.sim.register_wind(self._fixed_profile)
        if percentile not in self._wind_cache:
            self._wind_cache[percentile] = self.sim.register_wind(WindProfile.summer_i(percentile))
        return self._wind_cache[percentile]

    def reset(
        self, index: Sequence[int], rngs: Sequence[np.random.Generator], options: dict | None
    ) -> None:
        """Start new episodes for the systems at ``index`` (each with its own generator)."""
        index = np.asarray(index, dtype=np.intp)
        tc = self.config
        pcts = np.array([self._draw_percentile(r, options) for r in rngs])
        widx = np.array([self._wind_index(p) for p in pcts], dtype=np.intp)
        helium = self.sys_config.balloon.helium_mass_kg
        if options and "initial_helium" in options:
            ratio = float(options["initial_helium"])
            check_range("initial_helium", ratio, 0.5, 2.0)
            helium = helium / tc.initial_helium * ratio
        start = self.deploy_start if tc.task == "deploy" else self.retrieve_start
        if options and "initial_cable_length_m" in options:
            start = float(options["initial_cable_length_m"])
            self._check_start_length(start)
        new = self.sim.equilibrium(
            np.full(index.size, start), wind_index=widx, helium_mass=np.full(index.size, helium)
        )
        if self.state is None:
            self.state = new.select(np.zeros(self.batch_size, dtype=np.intp))
        self.state = self.state.merge(index, new)
        self.percentile[index] = pcts
        self.helium0[index] = new.helium_mass
        self.length0[index] = new.cable_length
        self.elapsed[index] = 0.0
        self.peak_ratio[index] = 0.0
        # Only the reset rows change: the others keep the diagnostics of their last step.
        fresh = self.sim.diagnostics(new)
        if self.last_diag is None:
            self.last_diag = fresh.select(np.zeros(self.batch_size, dtype=np.intp))
        self.last_diag = self.last_diag.merge(index, fresh)
        self.potential[index] = self._potential(fresh, index)

    # ------------------------------------------------------------------ step
    def actions_to_commands(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Map actions in [-1, 1]^2 (clipped) to (winch rate m/s, vent rate kg/s)."""
        a = np.minimum(np.maximum(actions, -1.0), 1.0)
        w = self.sys_config.winch
        winch = np.where(
            a[:, 0] >= 0, a[:, 0] * w.max_payout_rate_mps, a[:, 0] * w.max_reel_in_rate_mps
        )
        vent = np.maximum(a[:, 1], 0.0) * self.sys_config.balloon.max_vent_rate_kg_s
        return winch, vent

    def step(self, actions: np.ndarray, rngs: Sequence[np.random.Generator]):
        """Step every system; returns (reward, terminated, truncated, info dict of arrays)."""
        tc = self.config
        winch, vent = self.actions_to_commands(actions)
        vented_before = self.state.helium_vented_valve + 0.0
        self.state, d = self.sim.step(
            self.state,
            winch,
            vent,
            tc.control_interval_s,
            rng=list(rngs) if self.sys_config.gusts is not None else None,
        )
        self.last_diag = d
        self.elapsed += tc.control_interval_s
        ratio = d.tension_ratio_peak
        self.peak_ratio = np.maximum(self.peak_ratio, ratio)
        w = tc.reward_weights
        pot = self._potential(d)
        r_progress = w.progress * (pot - self.potential)
        self.potential = pot
        excess = np.maximum(ratio - tc.tension_threshold, 0.0) / (1.0 - tc.tension_threshold)
        r_tension = -w.tension * excess**2
        r_q = -w.dynamic_pressure * np.maximum(
            d.dynamic_pressure / tc.dynamic_pressure_limit_pa - 1.0, 0.0
        )
        vented = self.state.helium_vented_valve - vented_before
        r_helium = -w.helium * vented / self.helium0
        broken = d.broken
        diverged = d.diverged
        # A balloon that has lost its lift comes down: a slack cable (which the rigid-link
        # model cannot represent) or the balloon at the ground ends the episode.
        grounded = (d.slack | (d.altitude <= 0.0)) & ~broken
        success = self._success(d) & ~broken & ~diverged & ~grounded
        r_break = np.where(broken, -w.cable_break, 0.0)
        r_ground = np.where(grounded, -w.cable_break, 0.0)
        r_success = np.where(success, w.success, 0.0)
        reward = r_progress + r_tension + r_q + r_helium + r_break + r_ground + r_success
        terminated = broken | diverged | success | grounded
        truncated = ~terminated & (self.elapsed >= tc.episode_seconds - 1e-9)
        cost = (ratio >= tc.cost_threshold).astype(float)
        info = self.info_arrays(d)
        info.update(
            reward_progress=r_progress,
            reward_tension=r_tension,
            reward_dynamic_pressure=r_q,
            reward_helium=r_helium,
            reward_break=r_break,
            reward_ground=r_ground,
            reward_success=r_success,
            cost=cost,
            is_success=success,
            diverged=diverged,
            ground_contact=grounded,
            winch_rate_mps=d.winch_rate,
            vent_rate_kgps=d.vent_rate,
            tension_ratio_peak=ratio,
            episode_peak_tension_ratio=self.peak_ratio.copy(),
            helium_vented_kg=self.state.helium_vented_valve.copy(),
            time_s=self.elapsed.copy(),
        )
        return reward, terminated, truncated, info

    # ------------------------------------------------------------------ helpers
    def _potential(self, d, index=slice(None)) -> np.ndarray:
        """The task's potential for diagnostics ``d`` of the systems at ``index``."""
        if self.config.task == "deploy":
            return 1.0 - np.abs(d.altitude - self.target_altitude) / self.target_altitude
        return 1.0 - d.cable_length / np.maximum(self.length0[index], 1.0)

    def _success(self, d) -> np.ndarray:
        tc = self.config
        if tc.task == "deploy":
            return (np.abs(d.altitude - self.target_altitude) <= tc.target_band_m) & (
                np.hypot(d.balloon_velocity[:, 0], d.balloon_velocity[:, 1]) <= tc.settle_speed_mps
            )
        return d.cable_length <= tc.success_cable_length_m

    def info_arrays(self, d) -> dict[str, np.ndarray]:
        """The stable diagnostics of :data:`INFO_KEYS` plus the episode's wind percentile."""
        return {
            "altitude_m": d.altitude.copy(),
            "downrange_m": d.downrange.copy(),
            "cable_length_m": d.cable_length.copy(),
            "tension_winch_n": d.tension_winch.copy(),
            "tension_balloon_n": d.tension_balloon.copy(),
            "tensions_n": d.tensions.copy(),
            "strengths_n": d.strengths.copy(),
            "tension_ratio_max": d.tension_ratio_max.copy(),
            "dynamic_pressure_pa": d.dynamic_pressure.copy(),
            "helium_mass_kg": d.helium_mass.copy(),
            "wind_speed_mps": d.wind_speed.copy(),
            "broken": d.broken.copy(),
            "wind_percentile": self.percentile.copy(),
        }

    def observe(self) -> np.ndarray:
        """Observations of every system, float32 (B, obs_dim); see the environments' table."""
        d = self.last_diag
        tc = self.config
        cfg = self.sys_config
        zt = self.obs_altitude_scale
        n = self.n_links
        ratios = d.tensions / d.strengths
        obs = np.empty((self.batch_size, self.obs_dim))
        obs[:, 0] = d.altitude / zt
        obs[:, 1] = d.downrange / zt
        obs[:, 2:4] = d.balloon_velocity / 20.0
        obs[:, 4 : 4 + n] = np.sin(d.link_angles)
        obs[:, 4 + n : 4 + 2 * n] = np.cos(d.link_angles)
        obs[:, 4 + 2 * n : 4 + 3 * n] = d.link_rates / 0.01
        i = 4 + 3 * n
        obs[:, i] = d.cable_length / self.full_length
        obs[:, i + 1] = d.winch_rate / cfg.winch.max_payout_rate_mps
        obs[:, i + 2] = ratios[:, 0]
        obs[:, i + 3] = ratios.max(axis=1)
        obs[:, i + 4] = d.dynamic_pressure / tc.dynamic_pressure_limit_pa
        obs[:, i + 5] = d.helium_mass / self.helium0
        obs[:, i + 6] = (d.net_lift - d.cable_mass_deployed * cfg.gravity) / np.maximum(
            np.abs(d.net_lift), 1.0
        )
        obs[:, i + 7] = d.wind_speed / 50.0
        obs[:, i + 8] = 1.0 - self.elapsed / tc.episode_seconds
        obs[:, i + 9] = n / 10.0
        if tc.observe_wind_percentile:
            obs[:, i + 10] = (self.percentile - 50.0) / 49.0
        if not np.isfinite(obs).all():  # never hand a NaN to the agent
            obs = np.nan_to_num(obs, nan=0.0, posinf=1e6, neginf=-1e6)
        return obs.astype(np.float32)


def observation_names(n_links: int = 3, observe_wind_percentile: bool = False) -> list[str]:
    """Names of the observation's components, in order (see the environments' table)."""
    names = ["altitude", "downrange", "velocity_x", "velocity_z"]
    names += [f"sin_phi_{i + 1}" for i in range(n_links)]
    names += [f"cos_phi_{i + 1}" for i in range(n_links)]
    names += [f"phi_rate_{i + 1}" for i in range(n_links)]
    names += [
        "cable_length",
        "winch_rate",
        "tension_ratio_winch",
        "tension_ratio_worst",
        "dynamic_pressure",
        "helium_left",
        "lift_margin",
        "wind_speed",
        "time_left",
        "n_links",
    ]
    if observe_wind_percentile:
        names.append("wind_percentile")
    return names


def check_actions(actions, batch_size: int) -> np.ndarray:
    """Validate a batch of actions: shape (B, 2), finite. Raises ValueError saying what's wrong."""
    a = np.asarray(actions, dtype=np.float64)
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
