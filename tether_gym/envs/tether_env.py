"""Gymnasium environments: deploy (launch) and retrieve a 100,000 ft tethered balloon.

The environments are thin layers over :class:`tether_gym.tasks.runtime.TetherTask`, which drives the
batched physics simulator; they only turn its diagnostics into observations, rewards and flags.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec

from tether_gym.tasks import get_task
from tether_gym.tasks.info import info_table
from tether_gym.tasks.observation import observation_bounds, observation_table
from tether_gym.tasks.runtime import TetherTask, check_actions

_DOC_COMMON = """
    ## Action Space
    ``Box(-1, 1, (2,), float32)``; values outside [-1, 1] are clipped, a NaN or a wrong shape
    raises ``ValueError``, anything but real numbers (a string, a bool, a complex number)
    ``TypeError``.

    | Num | Action | Min | Max | Unit (after scaling) |
    |-----|--------|-----|-----|------|
    | 0 | winch rate: -1 reels in at the winch's largest reel-in rate (5 m/s), +1 pays out at its largest pay-out rate (15 m/s); the winch's acceleration limit (0.5 m/s^2) and drum capacity apply | -1 | 1 | m/s |
    | 1 | helium vent rate: <= 0 valve closed, 1 the valve's largest flow (1 kg/s) | -1 | 1 | kg/s |

    ## Observation Space
    ``Box(low, high, (obs_dim,), float32)`` with obs_dim = 14 + 3 N (+1 when
    ``observe_wind_percentile``, +1 when ``observe_goal``, +1 per lead of
    ``observe_forecast_h``). N is the number of links (default 3, obs_dim 23). The bounds
    (``tether_gym.tasks.observation.observation_bounds``) are finite: the quantity's own where it is
    bounded (sin and cos [-1, 1], cable length [0, 1], winch rate [-1, 1], helium left and
    time left [0, 1], lift margin <= 1, ratios and dynamic pressure >= 0), else +-1e6, the
    value every component is clipped to (a NaN reads 0).

    <observation table>

    ## Rewards
    The reward is the sum of these terms, each also in ``info`` under its name. N is the
    episode's largest step count (the time limit / ``control_interval_s``, rounded up:
    2,000 for deployment and 15,000 for retrieval at the defaults) and the weights are the
    fields of ``reward_weights`` (:class:`~tether_gym.envs.RewardWeights`):

    | Term | Per step | Bound per step | Sum over any episode |
    |------|----------|----------------|----------------------|
    | ``reward_progress`` | gamma Phi(s') - Phi(s), Phi(terminal) = 0 | [-c, c] | [-``progress``, ``progress``] |
    | ``reward_tension`` | -``tension`` x min((r - t) / (1 - t), 1)^2 / N above t | [-``tension`` / N, 0] | [-``tension``, 0] |
    | ``reward_dynamic_pressure`` | -``dynamic_pressure`` x min(q / q_limit - 1, 1) / N above q_limit | [-``dynamic_pressure`` / N, 0] | [-``dynamic_pressure``, 0] |
    | ``reward_helium`` | -``helium`` x the fraction of the starting helium vented this step | [-``helium``, 0] | [-``helium``, 0] |
    | ``reward_time`` | -``time`` / N | -``time`` / N | [-``time``, 0] |
    | ``reward_cable_on_ground`` | -``cable_on_ground`` / N in a step with the cable on the ground at the winch (``info["cable_on_ground"]``) | [-``cable_on_ground`` / N, 0] | [-``cable_on_ground``, 0] |
    | ``reward_break`` | -``cable_break`` when the cable breaks | | |
    | ``reward_ground`` | -``cable_break`` when the balloon is out of lift: down at the winch's level, or the cable slack (``info["ground_contact"]``) | | |
    | ``reward_success`` | +``success`` on success | | |

    Defaults: ``progress`` 20, ``tension`` 10, ``dynamic_pressure`` 10, ``helium`` 10,
    ``time`` 10, ``cable_on_ground`` 10, ``cable_break`` 100, ``success`` 100. r is the peak tension/strength ratio
    over the step, t ``tension_threshold`` (default 0.7), q the dynamic pressure on the
    balloon and q_limit ``dynamic_pressure_limit_pa`` (default 100 Pa, about 2.1 lb/ft^2).
    Because every penalty per step is normalised by N, its sum over an episode does not depend
    on ``control_interval_s`` or on how long the episode lasts, and a sustained overload costs
    in proportion to the share of the time limit it lasts.

    The progress term is potential-based shaping under the discount ``gamma`` (default 0.99,
    the trainers' discount): Phi(s) = c phi(s) with phi in [0, 1] the fraction of the task done
    (deploy: 1 - |altitude - goal| / goal, clipped at 0, the goal being the target altitude or
    the station altitude, see the Description; retrieve: 1 - L / the drum capacity, so paying
    out lowers it) and
    c = ``progress`` / (1 + (1 - gamma) (N - 1)), so that the term's undiscounted sum over any
    episode (-Phi(s_0) - (1 - gamma) sum of Phi over the steps in between, plus gamma Phi at a
    truncation) stays within +-``progress``. Phi is 0 in every terminal state (success, break,
    ground, divergence), which makes the shaping exact: the discounted progress sum from s is
    -Phi(s) whatever the policy does, so it changes no optimal policy of the discounted task.
    At a truncation Phi(s') is the state's (the episode could go on).

    ## Reward contract
    With the default weights (for other weights: (a) holds when ``RewardWeights.margin()`` > 0,
    (b) when ``success`` - budget > ``progress``):

    - (a) every successful episode returns more than every episode that breaks the cable or
      loses the balloon: a success returns at least ``success`` - budget = 30, a failure at
      most -``cable_break`` = -100, where budget = ``progress`` + ``tension`` +
      ``dynamic_pressure`` + ``helium`` + ``time`` + ``cable_on_ground`` = 70 is the most the
      shaping and penalty terms can take from any episode, at any time limit (150,000 s
      retrievals included). An episode cut off by the time limit returns within [-70, 20]:
      between the two.
    - (b) doing nothing (``[0, -1]``), and any constant action that does not succeed, scores
      below the best rule-based controller (``agents.rule_based``) wherever that controller
      succeeds: a success returns at least 30, an episode without one at most 20. Among
      successes the time cost and penalties rank: a faster, gentler success counts more.
    - (c) every per-step term is bounded as in the table above.
    - (d) progress is gamma Phi(s') - Phi(s) with Phi(terminal) = 0.

    Each clause is a property test over real episodes (percentiles 50-99, gusts on and off,
    rule-based controllers and constant actions): ``tests/envs/test_reward_contract.py``.

    ``info["cost"]`` is 1.0 in a step whose peak tension/strength ratio reaches
    ``cost_threshold`` (default 0.8, i.e. a safety factor below 1.25) and 0.0 otherwise: the
    overload signal for constrained RL. ``info`` also holds ``is_success``, ``diverged`` and the
    diagnostics ``altitude_m, downrange_m, cable_length_m, tension_winch_n, tension_balloon_n,
    tensions_n, strengths_n, tension_ratio_max, dynamic_pressure_pa, helium_mass_kg,
    wind_speed_mps, broken`` (SI units; hinge arrays run from the winch to the balloon), plus
    ``wind_percentile``, ``tension_ratio_peak`` (over the step), ``episode_peak_tension_ratio``,
    ``winch_rate_mps``, ``vent_rate_kgps``, ``helium_vented_kg``, ``time_s``, and
    ``cable_on_ground`` (the cable lay on the ground at the winch at a state of the step).

    ## Ground contact
    The cable lies on the ground at the winch when it leaves the winch at or below the
    horizontal: the direction of the force the winch's hinge carries, the continuous cable's
    tangent there, which does not depend on the link count (v1 asked whether a hinge was below
    the winch's level, which a long first link never is: ground contact depended on N). It is
    a state with a cost, not an end: the balloon flies on (the paper's valved retrievals lay
    the cable on the ground near the winch in the 75-percentile wind and succeed), the model
    keeps the part that would lie on the ground as free cable (its weight then loads the
    balloon: conservative), and ``reward_cable_on_ground`` charges each such step. The balloon
    itself at the winch's level, or a slack cable, is out of lift: a failure that ends the
    episode (``info["ground_contact"]``, ``reward_ground``). Per-episode results (which
    episodes break) can differ between link counts while the rates agree (see the README's
    convergence table).

    ## Episode End
    ### Termination
    - success (see Starting State / Description),
    - the cable breaks (tension >= local strength at any hinge at a state of the step before
      the balloon is out of lift; a break and ground contact never both hold),
    - the integration fails (``info["diverged"]`` is True; the observation stays finite),
    - the balloon loses its lift: the cable goes slack or the balloon comes down to the
      winch's level (``info["ground_contact"]``).
    ### Truncation
    The time limit ``max_episode_s`` (default 20,000 s for deployment, long enough for a launch
    at 2 m/s, and 150,000 s for retrieval, long enough for the paper's slowest retrieval at
    0.25 m/s) of simulated time; ``time left`` in the observation makes it observable. An
    episode is a whole number of steps and ends exactly at the limit: ``max_episode_s`` must
    be a multiple of ``control_interval_s``, and the default limits round up to one (20,010 s
    for deployment at 30 s steps). ``max_episode_steps`` (an attribute, and the spec's after
    ``gymnasium.make``, which adds no ``TimeLimit``: the environment truncates itself) is the
    step count, so ``TimeAwareObservation`` and sb3-contrib's ``TimeFeatureWrapper`` work.

    ## Arguments
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``wind_percentile`` | float or tuple of floats | 75 | Summer I wind percentile in [50, 99]; a tuple draws one per episode |
    | ``wind_percentile_range`` | (float, float) or None | None | draw the percentile uniformly from this range (0.1 steps) |
    | ``wind_profile`` | str, WindProfile or None | None | a site (``tether_gym.physics.available_sites()``), whose profile at the episode's percentile replaces Summer I's (``zonal_lat_*``: percentiles in [70, 99]), or a user WindProfile: then the episodes have no percentile (``info["wind_percentile"]`` is NaN) and a percentile tuple, range, reset option or ``observe_wind_percentile`` raises |
    | ``gusts`` | bool or GustModel | False | Ornstein-Uhlenbeck gusts on top of the mean wind |
    | ``n_links`` | int | 3 | number of cable links N, in [1, 50] |
    | ``control_interval_s`` | float | 10 | simulated seconds per step, in [0.1, 600] |
    | ``initial_helium`` | float | 1.0 | helium at the start / the nominal fill (1.5: the paper's excess-helium case); deploy [0.5, 2], retrieve and station [0.86, 2] (below 0.86 the balloon cannot hold the full cable up in the 99-percentile wind with up to 50 links) |
    | ``max_episode_s`` | float or None | None | time limit, s, in [1, 1e6] and a multiple of ``control_interval_s`` (None: the task's default) |
    | ``reward_weights`` | RewardWeights or dict | defaults | weights of the reward terms |
    | ``tension_threshold`` | float | 0.7 | tension/strength ratio where the overload penalty starts |
    | ``cost_threshold`` | float | 0.8 | tension/strength ratio that sets ``cost`` = 1 |
    | ``dynamic_pressure_limit_pa`` | float | 100 | the balloon's design dynamic pressure, Pa |
    | ``observe_wind_percentile`` | bool | False | append the percentile to the observation |
    | ``observe_goal`` | bool | False | append the altitude above the goal (``info['goal_altitude_m']``: Station's station altitude, Deploy's target or station) to the observation, after the percentile; without it the goal is not observed |
    | ``initial_cable_length_m`` | float or None | None | starting cable length (deploy 200 m; retrieve full length; station 31 km) |
    | ``gamma`` | float | 0.99 | discount of the potential-based progress term (use the trainer's) |
    | ``wind_drift`` | WindDrift, dict or None | None (Station-v2: ``WindDrift(rate_pct_per_h=10)``) | a drifting mean wind: the percentile wanders between bounds (by default the wind's own percentile range; the start percentile must lie within them), quantised (``tether_gym.envs.WindDrift``); needs a percentile wind |
    | ``observe_forecast_h`` | tuple of float | () | append a forecast of the wind percentile at each lead, hours (each in (0, 24], a whole number of control intervals, at most 8), after the goal offset: the episode's true future percentile (the drifting one of ``wind_drift``, else the episode's own) with a jet-level speed error of ``forecast_error``; an episode is the same with and without it; needs a percentile wind |
    | ``forecast_error`` | ForecastError or dict | ``ForecastError()`` | the forecast's speed error: sigma 1.8 m/s + 0.085 m/s per hour of lead, correlated over 10 h of valid time (``tether_gym.envs.ForecastError``; its docstring has the sources; ``ForecastError(0, 0)`` a perfect forecast) |
    | task options | | | the task's own, in its "Task options" table above |
    | ``render_mode`` | str or None | None | ``"rgb_array"`` or ``"human"`` |

    ``reset(options=...)`` accepts ``wind_percentile``, ``initial_helium`` and
    ``initial_cable_length_m`` for that episode (the vector environment also ``reset_mask``, a
    bool array of shape (num_envs,)); any other key raises ``ValueError``.

    Every option is checked when the environment is made (reset options at reset): a wrong
    type raises ``TypeError`` (bools must be bools: ``gusts=1`` or
    ``observe_wind_percentile="no"`` raise), a value outside the range above ``ValueError``;
    both name the parameter and what it accepts.

    ## Version History
    - v2, amended 2026-12-22 (the same ids): a step whose integration fails after the balloon
      has lost its lift (heavier than its air at the step's start, or once the step's venting
      is counted) ends out of lift (``ground_contact``, with ``reward_ground``), not
      ``diverged`` with no penalty (found by the fuzz: a 10 m cable vented empty in 600 s steps).
    - v2 (2026-12-18): episodes end where the cable's physics says, whatever the link count.
      Ground contact is the cable leaving the winch at or below the horizontal (the winch
      hinge's force), a state with a cost (``reward_cable_on_ground``, budget 10;
      ``info["cable_on_ground"]``), no longer "a hinge below the winch's level", which ended
      the episode only once a link was short enough (the paper's valved 1 m/s retrieval at
      p90 broke in every episode at N = 3 and touched down in every one at N >= 10; now it
      breaks at both). ``ground_contact`` (the end, ``reward_ground``) is the balloon down at
      the winch's level or a slack cable. A break is judged over the step's states before the
      balloon is out of lift and takes precedence, so no step reports a tension/strength
      ratio of 1 or more without ``broken``. ROS34PW2 rejects a step whose embedded error
      estimate exceeds ``step_error_limit`` (0.01): at the drum's end a lagged Jacobian had
      given a step of T/S 3.5e5 reported as ground contact. A start percentile outside
      ``wind_drift``'s bounds is refused (it used to jump to the bound on the first step), and
      the bounds default to the wind's own range (Station with a ``zonal_lat_*`` site works).
      The reward contract's budget is 70 (a success returns at least 30, a time-out within
      [-70, 20]). Observations and actions keep their layout: policies trained on v1 run.
    - v1 (2026-12-15, not yet a tagged release): the reward contract above. Success and
      failure are terminal rewards that dominate (+100 / -100; v0: +50 / -100 with uncapped penalties that could
      exceed both: a retrieval that broke its cable could return more than one that
      succeeded, since the dynamic-pressure penalty, a rate per 10 s with no cap, summed to
      about -426 over a 150,000 s p90 retrieval); the tension and dynamic-pressure penalties
      are capped and normalised by the episode's step count N (v0: per 10 s, uncapped, the
      tension one quadratic); a time cost -``time`` / N per step (new, ``reward_time``);
      progress is gamma Phi(s') - Phi(s) with Phi(terminal) = 0 (v0: Phi(s') - Phi(s),
      undiscounted, which is not potential-based under the trainers' discount); deployment
      succeeds on station at the altitude each wind allows (``info["station_altitude_m"]``),
      judged over ``station_window_s`` (v0: only within 600 m of 30,480 m, which is out of
      reach in winds above about the 80th percentile, so success was either trivial or
      impossible). Info gains ``reward_time``, ``station_altitude_m``, ``goal_altitude_m`` and
      ``station_time_s``; options ``gamma`` and ``station_window_s``. Observations, actions
      and dynamics are unchanged (policies trained on v0 run, their returns are on the new
      scale).
    - v0: initial release (tether_gym 0.1). 2026-12-15, before any tagged release: the
      retrieval time limit rose from 50,000 s to 150,000 s, and the tension and dynamic
      pressure penalties became rates per 10 s (unchanged at the default interval). Options
      are validated (see Arguments); retrieval's ``initial_helium`` starts at 0.86; the time
      limit is a whole number of steps and ``spec.max_episode_steps`` reports it; the
      observation bounds are finite; a named-site ``wind_profile`` follows the episode's
      percentile.
"""
_DOC_COMMON = _DOC_COMMON.replace(
    "    <observation table>", textwrap.indent(observation_table(), "    ")
)


def spec_with_steps(spec: EnvSpec | None, max_episode_steps: int) -> EnvSpec | None:
    """``spec`` with ``max_episode_steps`` set to the environment's own time limit (which the
    environments apply themselves), so wrappers that read the spec see the episode length."""
    if spec is not None and spec.max_episode_steps != max_episode_steps:
        spec = dataclasses.replace(spec, max_episode_steps=max_episode_steps)
    return spec


class TetherEnv(gym.Env):
    """The environment of one system of any task: ``TetherEnv(task=name, **options)`` (a
    name of ``tether_gym.tasks.task_names()``, default ``"deploy"``), the base of the
    built-in tasks' classes (which fix the task) and the entry point of a plug-in task's
    Gymnasium id. See ``DeployEnv`` for the tables."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}
    task_name: str | None = None
    _spec: EnvSpec | None = None
    max_episode_steps: int = 0

    def __init__(self, render_mode: str | None = None, **options: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, "
                f"got {render_mode!r}"
            )
        self._headless = render_mode == "human" and not _has_display()
        self.render_mode = render_mode
        self._options = dict(options)
        self.task = TetherTask(1, task=_task_of(type(self), options), **options)
        self.task_name = self.task.spec.name
        tc = self.task.config
        low, high = observation_bounds(
            self.task.n_links, tc.observe_wind_percentile, tc.observe_goal, tc.observe_forecast_h
        )
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.max_episode_steps = self.task.config.max_episode_steps
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._renderer = None
        self._started = False
        self._window = None

    @property
    def spec(self) -> EnvSpec | None:
        """The environment's spec (set by ``gymnasium.make``), its ``max_episode_steps`` the
        steps of this environment's time limit (which the environment applies itself), so
        wrappers such as ``TimeAwareObservation`` see the episode length."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._spec = spec_with_steps(value, self.max_episode_steps)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.task.reset([0], [self.np_random], options)
        self._started = True
        info = self.task.info_row(0, step=False)
        if self.render_mode == "human":
            self.render()
        return self.task.observe()[0], info

    def step(self, action):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        if isinstance(action, np.ndarray) and action.shape == (2,) and action.dtype.kind in "fiu":
            a = action.astype(np.float64)
        else:
            a = _as_action(action)
        w, v = a.tolist()
        if not (math.isfinite(w) and math.isfinite(v)):
            check_actions(a[None, :], 1)  # raises the batch path's error
        reward, terminated, truncated = self.task.step(a[None, :], [self.np_random], copy=False)
        obs = self.task.observe(0)
        if self.render_mode == "human":
            self.render()
        info = self.task.info_row(0)
        return obs, float(reward[0]), bool(terminated[0]), bool(truncated[0]), info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        if not self._started:
            raise RuntimeError("call reset() before render(): there is no state to draw yet")
        if self.render_mode == "human" and self._headless:
            return None  # no display: nothing to show, so no frame drawn and no wait a step
        if self._renderer is None:
            from tether_gym.envs.render import Renderer

            self._renderer = Renderer()
        t = self.task
        frame = self._renderer.frame(
            t.last_diag,
            0,
            t.sim.wind_profile(int(t.state.wind_index[0])),
            t.config.dynamic_pressure_limit_pa,
            float(t.helium0[0]),
            t.sim.cfg.balloon.design_radius_m,
        )
        if self.render_mode == "rgb_array":
            return frame
        self._show(frame)
        return None

    def _show(self, frame) -> None:  # pragma: no cover - needs a display
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            fig, ax = plt.subplots(figsize=(frame.shape[1] / 100, frame.shape[0] / 100))
            ax.axis("off")
            self._window = (fig, ax.imshow(frame))
        else:
            self._window[1].set_data(frame)
        self._window[0].canvas.draw_idle()
        plt.pause(1.0 / self.metadata["render_fps"])

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._window is not None:  # pragma: no cover - needs a display
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None


def _has_display() -> bool:
    """Whether matplotlib has an interactive backend here (``render_mode="human"`` draws in
    a matplotlib window; without a display it would draw nowhere and pause every step)."""
    import matplotlib

    backend = matplotlib.get_backend().lower()
    try:
        from matplotlib.backends import BackendFilter, backend_registry

        quiet = backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE)
    except ImportError:  # matplotlib < 3.9
        quiet = matplotlib.rcsetup.non_interactive_bk
    return backend not in {b.lower() for b in quiet}


def _task_doc(name: str) -> str:
    spec = get_task(name)
    info = "\n    ### Info keys\n" + textwrap.indent(info_table(spec.info), "    ") + "\n"
    return spec.doc + _DOC_COMMON.replace(
        "\n    ## Ground contact", info + "\n    ## Ground contact", 1
    )


class DeployEnv(TetherEnv):
    __doc__ = _task_doc("deploy")
    task_name = "deploy"


class RetrieveEnv(TetherEnv):
    __doc__ = _task_doc("retrieve")
    task_name = "retrieve"


def _task_of(cls, options: dict) -> str:
    """The task of an environment class: its own (then a ``task`` option is a TypeError, as
    a duplicate argument), or for the generic classes the ``task`` option (popped), default
    ``"deploy"``."""
    if cls.task_name is None:
        return options.pop("task", "deploy")
    if "task" in options:
        raise TypeError(
            f"{cls.__name__} got multiple values for 'task' (it is the {cls.task_name!r} task's "
            "environment; use TetherEnv(task=...) for another task)"
        )
    return cls.task_name


def _as_action(action) -> np.ndarray:
    """A single action as a float64 (2,) array, with the batch path's checks (TypeError for
    anything but real numbers, a complex one included; ValueError for NaN or inf) and a
    single environment's shape (2,)."""
    try:
        arr = np.asarray(action)
    except (TypeError, ValueError):  # ragged nesting
        arr = None
    if arr is None or arr.dtype.kind not in "fiu":
        check_actions(action, 1)  # raises its TypeError
    if arr.shape != (2,):
        raise ValueError(
            f"action must have shape (2,) ([winch, vent] in [-1, 1]), got shape {arr.shape}"
        )
    return check_actions(arr[None, :], 1)[0]
