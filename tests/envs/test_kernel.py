"""The compiled task logic (envs/_kernel.py) against the former numpy implementation.

``ReferenceTask`` below reproduces the task logic of ``TetherTask`` (first as it was before the
packed rewrite, commit bd68844, tether_gym/envs/core.py; since v1 with the reward contract of the
envs' docs: capped penalties normalised by the step count, a time cost, discounted potential-based
progress with Phi(terminal) = 0, station success over a time window): rewards, termination and
truncation, success, cost, info entries and the observation, computed with numpy from the
:class:`Diagnostics` of ``Simulator.step``; the station altitude from its own equilibrium. It
starts from the same states as the new ``TetherTask`` (taken right after its reset) and runs the
same actions; every step's rewards, flags, observations and info entries must agree.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tether_gym.physics import Simulator, WindProfile, diagnostics
from tether_gym.tasks import kernel as _kernel
from tether_gym.tasks.base import INFO_KEYS
from tether_gym.tasks.runtime import TetherTask

B = 3
MAX_STEPS = 150
BOOL_KEYS = ("broken", "is_success", "diverged", "ground_contact", "cable_on_ground")


class ReferenceTask:
    """The pre-rewrite numpy task logic on top of Simulator.step / Simulator.diagnostics."""

    def __init__(self, task: TetherTask) -> None:
        self.config = task.config
        self.sys_config = task.sys_config
        self.sim = Simulator(self.sys_config, batch_size=task.batch_size)
        self.batch_size = task.batch_size
        self.n_links = self.sys_config.n_links
        self.obs_dim = task.obs_dim
        self.obs_altitude_scale = self.sys_config.float_altitude_m
        tc = self.config
        target = getattr(tc, "target_altitude_m", None)  # a deployment option
        self.target_altitude = self.sys_config.float_altitude_m if target is None else target
        self.full_length = self.sys_config.drum_capacity_m
        steps = tc.episode_seconds / tc.control_interval_s
        self.max_steps = max(1, int(np.ceil(steps - 1e-9)))
        self.pot_scale = tc.reward_weights.progress / (
            1.0 + (1.0 - tc.gamma) * (self.max_steps - 1)
        )

    def start(self, task: TetherTask) -> None:
        """Begin every episode from the new task's state just after its reset."""
        st = task.state
        # The same wind profiles, registered in this simulator's own bank.
        widx = np.array(
            [self.sim.register_wind(task.sim.wind_profile(int(i))) for i in st.wind_index],
            dtype=np.intp,
        )
        self.state = dataclasses.replace(st, wind_index=widx)
        self.percentile = task.percentile.copy()
        self.helium0 = task.helium0.copy()
        self.length0 = task.length0.copy()
        self.elapsed = np.zeros(self.batch_size)
        self.peak_ratio = np.zeros(self.batch_size)
        # The station: the static equilibrium on the whole cable in each episode's mean wind.
        self.station = np.full(self.batch_size, np.nan)
        for b in range(self.batch_size):
            try:
                eq = self.sim.equilibrium(
                    np.full(1, self.full_length),
                    wind_index=widx[b : b + 1],
                    helium_mass=np.full(1, self.helium0[b]),
                )
                self.station[b] = self.sim.diagnostics(eq).altitude[0]
            except ValueError:
                pass
        band = getattr(self.config, "target_band_m", 600.0)  # retrieval: the default band
        self.station_goal = np.nan_to_num(self.station, nan=np.inf) < self.target_altitude - band
        self.goal = np.where(self.station_goal, self.station, self.target_altitude)
        self.dwell = np.zeros(self.batch_size)
        fresh = self.sim.diagnostics(self.state)
        self.last_diag = fresh
        self.potential = self._potential(fresh)

    # ---- copied from bd68844:tether_gym/envs/core.py
    def actions_to_commands(self, actions):
        a = np.minimum(np.maximum(actions, -1.0), 1.0)
        w = self.sys_config.winch
        winch = np.where(
            a[:, 0] >= 0, a[:, 0] * w.max_payout_rate_mps, a[:, 0] * w.max_reel_in_rate_mps
        )
        vent = np.maximum(a[:, 1], 0.0) * self.sys_config.balloon.max_vent_rate_kg_s
        return winch, vent

    def step(self, actions, rngs):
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
        inv_n = 1.0 / self.max_steps
        excess = np.maximum(ratio - tc.tension_threshold, 0.0) / (1.0 - tc.tension_threshold)
        r_tension = -w.tension * np.minimum(excess, 1.0) ** 2 * inv_n
        q_excess = np.clip(d.dynamic_pressure / tc.dynamic_pressure_limit_pa - 1.0, 0.0, 1.0)
        r_q = -w.dynamic_pressure * q_excess * inv_n
        vented = self.state.helium_vented_valve - vented_before
        r_helium = -w.helium * np.clip(vented / self.helium0, 0.0, 1.0)
        r_time = np.full(self.batch_size, -w.time * inv_n)
        r_cable = np.where(d.cable_grounded, -w.cable_on_ground * inv_n, 0.0)
        broken = d.broken
        diverged = d.diverged
        grounded = (d.slack | (d.altitude <= 0.0)) & ~broken
        success = self._success(d) & ~broken & ~diverged & ~grounded
        terminated = broken | diverged | success | grounded
        pot = np.where(terminated, 0.0, self._potential(d))
        r_progress = tc.gamma * pot - self.potential
        self.potential = pot
        r_break = np.where(broken, -w.cable_break, 0.0)
        r_ground = np.where(grounded, -w.cable_break, 0.0)
        r_success = np.where(success, w.success, 0.0)
        reward = r_progress + r_tension + r_q + r_helium + r_break + r_ground + r_success + r_time
        reward = reward + r_cable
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
            reward_time=r_time,
            reward_cable_on_ground=r_cable,
            cost=cost,
            is_success=success,
            diverged=diverged,
            ground_contact=grounded,
            cable_on_ground=d.cable_grounded.copy(),
            winch_rate_mps=d.winch_rate,
            vent_rate_kgps=d.vent_rate,
            tension_ratio_peak=ratio,
            episode_peak_tension_ratio=self.peak_ratio.copy(),
            helium_vented_kg=self.state.helium_vented_valve.copy(),
            time_s=self.elapsed.copy(),
            station_time_s=self.dwell.copy(),
        )
        return reward, terminated, truncated, info

    def _potential(self, d):
        if self.config.task == "deploy":
            phi = 1.0 - np.abs(d.altitude - self.goal) / self.goal
        else:
            phi = 1.0 - d.cable_length / self.full_length
        return self.pot_scale * np.clip(np.nan_to_num(phi, nan=0.0), 0.0, 1.0)

    def _success(self, d):
        tc = self.config
        if tc.task == "deploy":
            here = np.abs(d.altitude - self.goal) <= tc.target_band_m
            here &= ~self.station_goal | (d.cable_length >= self.full_length - 1.0)
            self.dwell = np.where(here, self.dwell + tc.control_interval_s, 0.0)
            speed = np.hypot(d.balloon_velocity[:, 0], d.balloon_velocity[:, 1])
            settled = (tc.station_window_s > 0.0) | (speed <= tc.settle_speed_mps)
            return here & (self.dwell >= tc.station_window_s - 1e-9) & settled
        return d.cable_length <= tc.success_cable_length_m

    def info_arrays(self, d):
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
            "station_altitude_m": self.station.copy(),
            "goal_altitude_m": self.goal.copy(),
        }

    def observe(self):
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


# ---- comparison helpers
def _assert_close(key, new, ref, rows, where):
    new, ref = np.asarray(new)[rows], np.asarray(ref)[rows]
    assert new.shape == ref.shape, f"{where}: {key} shapes {new.shape} vs {ref.shape}"
    if key in BOOL_KEYS:
        assert new.dtype == bool and ref.dtype == bool, f"{where}: {key} is not boolean"
        assert np.array_equal(new, ref), f"{where}: {key} {new} vs {ref}"
        return
    assert new.dtype == np.float64, f"{where}: {key} dtype {new.dtype}"
    ok = np.isclose(new, ref, rtol=1e-12, atol=0.0, equal_nan=True) | (new == ref)
    assert ok.all(), f"{where}: {key} {new} vs {ref} (diff {new - ref})"


def _assert_obs_close(new, ref, rows, where):
    new, ref = new[rows], ref[rows]
    assert new.dtype == np.float32 and ref.dtype == np.float32
    assert new.shape == ref.shape
    assert np.all(np.isfinite(new)), f"{where}: non-finite observation {new}"
    # At most one float32 ulp apart (libm vs numpy's vectorised sin/cos may differ by an ulp).
    ulps = np.abs(new.view(np.int32).astype(np.int64) - ref.view(np.int32).astype(np.int64))
    same_sign = np.signbit(new) == np.signbit(ref)
    bad = ~(((ulps <= 1) & same_sign) | (new == ref))
    assert not bad.any(), (
        f"{where}: observations differ at {np.argwhere(bad).tolist()}: {new[bad]} vs {ref[bad]}"
    )


def _assert_info_matches(new, ref, rows, where):
    missing = set(ref) - set(new)
    assert not missing, f"{where}: info lacks {sorted(missing)}"
    for key in ref:
        _assert_close(key, new[key], ref[key], rows, where)


FULL = ((-1.2, -1.2), (1.2, 1.2))
# name: (TetherTask options, action range (low, high) per component, an info flag the run
# must raise in some compared row, or None).
CASES = {
    "deploy-75": ({"task": "deploy", "wind_percentile": 75.0}, FULL, None),
    "deploy-90": ({"task": "deploy", "wind_percentile": 90.0}, FULL, None),
    "retrieve-75": ({"task": "retrieve", "wind_percentile": 75.0}, FULL, None),
    "retrieve-90": ({"task": "retrieve", "wind_percentile": 90.0}, FULL, None),
    "deploy-gusts-pct": (
        {
            "task": "deploy",
            "wind_percentile": (75.0, 90.0),
            "gusts": True,
            "observe_wind_percentile": True,
        },
        FULL,
        None,
    ),
    "retrieve-gusts-pct": (
        {
            "task": "retrieve",
            "wind_percentile": (75.0, 90.0),
            "gusts": True,
            "observe_wind_percentile": True,
        },
        FULL,
        None,
    ),
    "retrieve-truncated": (
        {"task": "retrieve", "wind_percentile": 90.0, "max_episode_s": 600.0},
        FULL,
        None,
    ),
    # The episode-ending branches: success of either task, a broken cable, a grounded balloon
    # and a diverged system.
    "retrieve-success": (
        {"task": "retrieve", "initial_cable_length_m": 1500.0},
        ((-1.2, -1.2), (0.3, 0.0)),
        "is_success",
    ),
    "deploy-success": (
        {
            "task": "deploy",
            "initial_cable_length_m": 5000.0,
            "target_altitude_m": 5000.0,
            "station_window_s": 0.0,
        },
        FULL,
        "is_success",
    ),
    # Success on station (the 90-percentile wind keeps the balloon from the target): the
    # whole cable out, the winch held at the drum's end, 30 steps in the band.
    "deploy-station": (
        {"task": "deploy", "wind_percentile": 90.0, "initial_cable_length_m": 32_655.5728},
        ((0.2, -1.2), (1.2, 0.0)),
        "is_success",
    ),
    "deploy-break": (
        {"task": "deploy", "wind_percentile": 99.0, "initial_helium": 1.5, "gusts": True},
        ((0.5, -1.2), (1.2, 0.0)),
        "broken",
    ),
    "deploy-ground": (
        {"task": "deploy", "wind_percentile": 90.0, "initial_helium": 0.5},
        ((-0.2, 0.8), (1.2, 1.2)),
        "ground_contact",
    ),
    "retrieve-diverged": ({"task": "retrieve", "wind_percentile": 75.0}, FULL, "diverged"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_kernel_matches_reference(case):
    options, (low, high), expect = CASES[case]
    task = TetherTask(B, **options)
    task.reset(np.arange(B), [np.random.default_rng(10 + i) for i in range(B)], None)
    if case.endswith("-diverged"):
        # A system flagged diverged (its integration failed) in the packed state: the reference
        # starts from the same flagged state through task.state.
        task._aux[1, diagnostics.A_DIVERGED] = 1.0
        assert np.array_equal(task.state.diverged, [False, True, False])
    ref = ReferenceTask(task)
    ref.start(task)

    # The episode bookkeeping the reference took over is the reset state's.
    st = task.state
    assert np.array_equal(task.helium0, st.helium_mass)
    assert np.array_equal(task.length0, st.cable_length)
    for b in range(B):
        assert task.sim.wind_profile(int(st.wind_index[b])) == WindProfile.summer_i(
            float(task.percentile[b])
        )
    assert np.all(np.isin(task.percentile, np.atleast_1d(options.get("wind_percentile", 75.0))))
    assert np.array_equal(task.elapsed, np.zeros(B))
    assert np.array_equal(task.peak_ratio, np.zeros(B))

    everyone = np.arange(B)
    _assert_obs_close(task.observe(), ref.observe(), everyone, f"{case} reset")
    reset_info = task.info_arrays(step=False)
    _assert_info_matches(reset_info, ref.info_arrays(ref.last_diag), everyone, f"{case} reset")
    assert set(reset_info) == set(INFO_KEYS) | {
        "wind_percentile",
        "station_altitude_m",
        "goal_altitude_m",
    }

    gusty = bool(options.get("gusts"))
    rngs_new = [np.random.default_rng(1000 + i) for i in range(B)]
    rngs_ref = [np.random.default_rng(1000 + i) for i in range(B)]
    actions_rng = np.random.default_rng([4242, list(CASES).index(case)])
    live = np.ones(B, dtype=bool)
    ended_by = {"terminated": 0, "truncated": 0}
    raised = set()
    for k in range(MAX_STEPS):
        actions = actions_rng.uniform(low, high, (B, 2))
        r_new, te_new, tr_new = task.step(actions.copy(), rngs_new)
        r_ref, te_ref, tr_ref, info_ref = ref.step(actions.copy(), rngs_ref if gusty else None)
        rows = np.flatnonzero(live)
        where = f"{case} step {k} rows {rows.tolist()}"
        assert te_new.dtype == bool and tr_new.dtype == bool
        assert np.array_equal(te_new[rows], te_ref[rows]), f"{where}: terminated differs"
        assert np.array_equal(tr_new[rows], tr_ref[rows]), f"{where}: truncated differs"
        _assert_close("reward", r_new, r_ref, rows, where)
        _assert_obs_close(task.observe(), ref.observe(), rows, where)
        info_new = task.info_arrays()
        assert set(info_new) == set(info_ref), f"{where}: info keys differ"
        _assert_info_matches(info_new, info_ref, rows, where)
        # The episode bookkeeping stays in step too.
        assert np.array_equal(task.elapsed[rows], ref.elapsed[rows])
        assert np.array_equal(task.peak_ratio[rows], ref.peak_ratio[rows])
        raised |= {key for key in BOOL_KEYS if np.any(info_ref[key][rows])}
        ended_by["terminated"] += int(np.sum(te_new[rows]))
        ended_by["truncated"] += int(np.sum(tr_new[rows]))
        live &= ~(te_new | tr_new)
        if not live.any():
            break
    if expect is not None:
        assert expect in raised, f"{case}: {expect} never raised (raised: {sorted(raised)})"
        assert ended_by["terminated"] > 0
    if "max_episode_s" in options:
        assert ended_by["truncated"] == B, f"{case}: truncation not exercised ({ended_by})"
        assert k + 1 == round(options["max_episode_s"] / task.config.control_interval_s)


def test_info_row_matches_info_arrays():
    task = TetherTask(B, task="deploy", wind_percentile=(75.0, 90.0), gusts=True)
    rngs = [np.random.default_rng(i) for i in range(B)]
    task.reset(np.arange(B), rngs, None)
    reset_keys = set(_kernel.INFO_RESET) | {"tensions_n", "strengths_n"}
    assert reset_keys == set(INFO_KEYS) | {
        "wind_percentile",
        "station_altitude_m",
        "goal_altitude_m",
    }
    step_keys = set(_kernel.INFO_SCALARS) | {"tensions_n", "strengths_n"}
    arrays_reset = task.info_arrays(step=False)
    for i in range(B):
        row = task.info_row(i, step=False)
        assert set(row) == reset_keys, sorted(set(row) ^ reset_keys)
        _check_row(row, arrays_reset, i)

    actions = np.random.default_rng(7)
    for _ in range(5):
        task.step(actions.uniform(-1.0, 1.0, (B, 2)), rngs)
        arrays = task.info_arrays()
        assert set(arrays) == step_keys
        for i in range(B):
            row = task.info_row(i)
            assert set(row) == step_keys, sorted(set(row) ^ step_keys)
            _check_row(row, arrays, i)
        # The hinge arrays are copies: changing them leaves the task's own alone.
        row["tensions_n"][:] = -1.0
        assert np.array_equal(task.info_arrays()["tensions_n"], arrays["tensions_n"])

    # A reset of one row: its reset info has exactly the reset keys, the others keep theirs.
    before = task.info_arrays()
    task.reset(np.array([1]), [np.random.default_rng(99)], None)
    row = task.info_row(1, step=False)
    assert set(row) == reset_keys
    _check_row(row, task.info_arrays(step=False), 1)
    after = task.info_arrays()
    for key in step_keys:
        assert np.array_equal(after[key][[0, 2]], before[key][[0, 2]]), key
        if key not in reset_keys:  # step-only terms are zero in a row just reset
            assert not np.any(after[key][1]), key


def _check_row(row, arrays, i):
    n1 = arrays["tensions_n"].shape[1]
    for key, value in row.items():
        if key in ("tensions_n", "strengths_n"):
            assert isinstance(value, np.ndarray) and value.shape == (n1,), key
            assert value.dtype == np.float64
            assert np.array_equal(value, arrays[key][i]), key
        elif key in BOOL_KEYS:  # numpy scalars of fixed dtypes, not Python numbers
            assert type(value) is np.bool_, (key, type(value))
            assert value == bool(arrays[key][i]), key
        else:
            assert type(value) is np.float64, (key, type(value))
            assert value == float(arrays[key][i]), key
