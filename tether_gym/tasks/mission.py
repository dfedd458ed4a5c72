"""``tether_gym/Mission-v2``: a science mission in a weather window.

Launch, hold the balloon at science altitude as long as it is useful, and have it back at the
winch before the window closes or the forecast wind makes the flight dangerous. One file of
:mod:`tether_gym.tasks`: options (:class:`MissionConfig`), parameters, info columns, the
compiled potential and judge, the docstring and the :class:`~tether_gym.tasks.TaskSpec`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from tether_gym.physics import GustModel
from tether_gym.physics import kernels as pc
from tether_gym.physics.kernels import njit
from tether_gym.physics.validate import check_range
from tether_gym.physics.wind import WindDrift
from tether_gym.tasks import TaskSpec, col, register_task
from tether_gym.tasks import kernel as K
from tether_gym.tasks.base import RewardWeights, TaskConfig

DEFAULT_START_M = 200.0
"""Cable deployed at the start, m (as Deploy-v2's launch)."""

DEFAULT_EPISODE_S = 12 * 3600.0
"""The weather window: twelve hours of simulated time."""

INITIAL_HELIUM_MIN = 0.86
"""As retrieval's: the balloon must hold up about the whole cable in a 99-percentile wind."""

GUSTS = GustModel(intensity=0.2, time_scale_s=120.0)
"""The mission's gusts: Station-v2's (20 % of the mean wind, 2 min correlation time)."""

DRIFT = WindDrift(rate_pct_per_h=10.0, reversion_h=6.0)
"""The mission's drifting mean wind: Station-v2's (10 percentiles per sqrt(hour), 6 h)."""

FORECAST_H = (1.0, 3.0, 6.0)
"""The forecast the mission observes by default: the percentile 1, 3 and 6 h ahead."""


def _mission_weights() -> RewardWeights:
    # No progress shaping (the science reward paces the task) and no time cost.
    return RewardWeights(progress=0.0, time=0.0)


@dataclass(frozen=True)
class MissionConfig(TaskConfig):
    """The mission's options: :class:`~tether_gym.envs.TaskConfig`'s (with gusts, a drifting
    wind and a forecast by default) and the mission's (SI)."""

    task: str = "mission"
    gusts: bool | GustModel = GUSTS
    wind_drift: WindDrift | None = DRIFT
    observe_forecast_h: tuple[float, ...] = FORECAST_H
    reward_weights: RewardWeights = field(default_factory=_mission_weights)
    science_altitude_m: float = 25_000.0
    science_reward: float = 100.0
    success_cable_length_m: float = 250.0
    late_penalty: float = 50.0

    def __post_init__(self) -> None:
        if self.gusts is True:  # gusts on: the mission's (the evaluator passes True)
            object.__setattr__(self, "gusts", GUSTS)
        super().__post_init__()
        check_range("science_altitude_m", self.science_altitude_m, 1000.0, 40_000.0, unit="m")
        check_range("science_reward", self.science_reward, 0.0, 1e6)
        check_range("success_cable_length_m", self.success_cable_length_m, 10.0, 1e4, unit="m")
        check_range("late_penalty", self.late_penalty, 0.0, 1e6)


PARAMS = K.PARAMS.after(
    "mission parameters",
    "P_",
    col("science_z", "m", "science altitude: science time counts at or above it"),
    col("w_science", "", "science_reward: the reward of a whole window at science altitude"),
    col("success_l", "m", "cable length of a retrieved balloon"),
    col("w_late", "", "late_penalty: the balloon still aloft when the window closes"),
)
P_SCIENCE_Z, P_W_SCIENCE, P_SUCCESS_L, P_W_LATE = PARAMS.indices(
    "science_z", "w_science", "success_l", "w_late"
)

INFO = K.INFO.after(
    "mission info",
    "J_",
    col("reward_science", "", "+science_reward / N at science altitude; the forfeit at the end"),
    col("at_science", "", "at or above the science altitude this step", kind="bool"),
    col("late", "", "the window closed with the balloon not retrieved", kind="bool"),
)
J_REWARD, J_AT_SCIENCE, J_LATE = INFO.indices("reward_science", "at_science", "late")


@njit(cache=True, borrows=True)
def potential(tp, d, y, k, e):
    """No shaping: phi = 0 (the reward is for science time and the balloon's return)."""
    return 0.0


@njit(cache=True, borrows=True)
def judge(tp, d, y, k, e, row):
    """Science time at or above the science altitude (+w_science / N a step); success when
    the balloon is back (the cable shorter than ``success_l``) after some science time; the
    window closing with the balloon aloft is late, and late or lost (a break, the balloon
    coming down) forfeits w_science (late also w_late), so every such episode returns below
    every one that ends safely."""
    up = d[pc.D_Z] >= tp[P_SCIENCE_Z]
    if up:
        e[K.E_DWELL] += tp[K.T_DT]
    back = y[2 * k] <= tp[P_SUCCESS_L]
    lost = K.balloon_lost(d)
    closing = e[K.E_ELAPSED] >= tp[K.T_EPISODE_S] - 1e-9
    late = closing and not back and not lost
    r = tp[P_W_SCIENCE] * tp[K.T_INV_N] if up else 0.0
    if lost:
        r = -tp[P_W_SCIENCE]
    elif late:
        r = -tp[P_W_SCIENCE] - tp[P_W_LATE]
    row[J_REWARD] = r
    row[J_AT_SCIENCE] = 1.0 if up else 0.0
    row[J_LATE] = 1.0 if late else 0.0
    return back and e[K.E_DWELL] > 0.0 and not lost, r


def _goal(task, b: int, wind_index: int, station: float) -> tuple[float, bool]:
    """The science altitude (what ``observe_goal`` measures from)."""
    return float(task.config.science_altitude_m), False


DOC = """Fly a science mission in a weather window: launch, hold at altitude, bring it back in time.

    ## Description
    The system of ``Deploy-v2`` in Station-v2's drifting, gusty wind, for a window of
    ``max_episode_s`` (default 12 h). The balloon starts on a short cable at the winch, as a
    launch does. Science counts while the balloon is at or above ``science_altitude_m``
    (default 25,000 m: in static equilibrium about 26 km of cable at the 75th percentile and
    27.5 km at the 90th; at the 99th even 31 km holds the balloon near 21.6 km, below it); the
    mission succeeds when the balloon is back at the winch (the deployed cable shorter than
    ``success_cable_length_m``, 250 m) after some science time. A retrieval from float takes
    hours (9,170 s on average for the tuned retrieval rule at the 90th percentile), the mean wind
    drifts between percentiles over hours, and a strong wind both strains the cable at float
    and makes the way down through the jet dangerous. So the decisions that matter are when to
    stop the science and come down: late enough for science, early enough to be down before
    the window closes and before the wind the forecast shows. By default the observation
    carries that forecast (``observe_forecast_h`` = (1, 3, 6): the percentile 1, 3 and 6 h
    ahead, with the sourced error of ``forecast_error``). ``info["station_time_s"]`` is the
    science time so far, ``info["at_science"]`` this step's flag, ``info["late"]`` whether the
    window closed with the balloon aloft, ``info["goal_altitude_m"]`` the science altitude.

    ## Starting State
    Static equilibrium on 200 m of cable, the winch at rest, helium ``initial_helium`` x the
    nominal fill, in the episode's wind (the start percentile; it drifts from there).

    ## Mission reward
    ``reward_science``: +``science_reward`` / N in a step that ends at science altitude (its
    sum over a window is ``science_reward`` (100) x the fraction of the window at altitude),
    and -``science_reward`` in the step where the cable breaks or the balloon comes down (on
    top of ``reward_break``/``reward_ground``) or, with a further -``late_penalty`` (50),
    where the window closes with the balloon not retrieved. A retrieved balloon earns
    ``reward_weights.success`` (100). By default ``reward_weights`` has ``progress`` 0 and
    ``time`` 0, so the penalties' budget is 40. Contract: a mission that brings the balloon
    back returns at least 60 (more science, more return); one that never flies to science
    altitude and ends at the winch returns in [-40, 0]; a late one at most -50; one that breaks
    the cable or loses the balloon at most -100.

    ## Task options
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``science_altitude_m`` | float | 25,000 | science time counts at or above this altitude, m, in [1000, 40000] |
    | ``science_reward`` | float | 100 | reward of a whole window at science altitude, in [0, 1e6] |
    | ``success_cable_length_m`` | float | 250 | the balloon is back when the cable is this short, m, in [10, 1e4] |
    | ``late_penalty`` | float | 50 | further penalty when the window closes with the balloon aloft, in [0, 1e6] |
    | ``observe_forecast_h`` | tuple of float | (1, 3, 6) | the forecast's leads, hours (() for none) |
    | ``wind_drift`` | WindDrift, dict or None | ``WindDrift(rate_pct_per_h=10)`` | the drifting mean wind (None: a steady mean wind) |
    | ``gusts`` | bool or GustModel | ``GUSTS`` | gusts on the mean wind (True: ``GUSTS``, Station-v2's; False: none) |
"""  # noqa: E501

SPEC = register_task(
    TaskSpec(
        name="mission",
        env_id="tether_gym/Mission-v2",
        config=MissionConfig,
        potential=potential,
        judge=judge,
        params=PARAMS,
        param_values=lambda task: (
            task.config.science_altitude_m,
            task.config.science_reward,
            task.config.success_cable_length_m,
            task.config.late_penalty,
        ),
        info=INFO,
        start_length=lambda config, full_length: DEFAULT_START_M,
        default_episode_s=DEFAULT_EPISODE_S,
        initial_helium_min=INITIAL_HELIUM_MIN,
        goal=_goal,
        goal_follows_drift=False,
        summary="launch, hold at science altitude and retrieve within a 12 h weather window",
        doc=DOC,
    ),
    replace=True,
)
