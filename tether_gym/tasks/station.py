"""``tether_gym/Station-v2``: keep the balloon on station for hours in a drifting, gusty wind.

The operational phase of a tethered aerostat. One file of :mod:`tether_gym.tasks`: options
(:class:`StationConfig`), parameters, episode and info columns, the compiled potential and
judge, the docstring and the :class:`~tether_gym.tasks.TaskSpec`.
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

INITIAL_HELIUM_MIN = 0.86
"""As retrieval's (the balloon must hold up about the whole cable in a 99-percentile wind)."""

DEFAULT_EPISODE_S = 6 * 3600.0
"""Six hours of simulated time."""


GUSTS = GustModel(intensity=0.2, time_scale_s=120.0)
"""Station's default gusts: 20 % of the mean wind, 2 min correlation time (bursts of a few
minutes that raise the tension by about half)."""

DRIFT = WindDrift(rate_pct_per_h=10.0, reversion_h=6.0)
"""Station's default drift: +-17 percentiles of stationary spread, 10 percentiles per
sqrt(hour)."""


def _station_weights() -> RewardWeights:
    # No progress shaping (the task starts done) and no time cost (lasting is the task).
    return RewardWeights(progress=0.0, time=0.0)


@dataclass(frozen=True)
class StationConfig(TaskConfig):
    """Station keeping's options: :class:`~tether_gym.envs.TaskConfig`'s (with gusts and a
    drifting wind by default) and the station's (SI)."""

    task: str = "station"
    gusts: bool | GustModel = GUSTS
    wind_drift: WindDrift | None = DRIFT
    reward_weights: RewardWeights = field(default_factory=_station_weights)
    station_cable_length_m: float = 31_000.0
    station_band_m: float = 1000.0
    station_reward: float = 100.0

    def __post_init__(self) -> None:
        if self.gusts is True:  # gusts on: the station's bursts (the evaluator passes True)
            object.__setattr__(self, "gusts", GUSTS)
        super().__post_init__()
        check_range(
            "station_cable_length_m", self.station_cable_length_m, 5000.0, 32_655.0, unit="m"
        )
        check_range("station_band_m", self.station_band_m, 0.0, 1e4, low_open=True, unit="m")
        check_range("station_reward", self.station_reward, 0.0, 1e6)


PARAMS = K.PARAMS.after(
    "station parameters",
    "P_",
    col("band", "m", "half-width of the band around the station altitude"),
    col("w_station", "", "station_reward: the reward of a whole episode on station"),
)
P_BAND, P_W_STATION = PARAMS.indices("band", "w_station")

INFO = K.INFO.after(
    "station info",
    "J_",
    col("reward_station", "", "+station_reward / N on station; -station_reward at a break"),
    col("on_station", "", "within the band of the station altitude this step", kind="bool"),
)
J_REWARD, J_ON = INFO.indices("reward_station", "on_station")


@njit(cache=True, borrows=True)
def potential(tp, d, y, k, e):
    """No shaping: phi = 0 (the reward is for time on station)."""
    return 0.0


@njit(cache=True, borrows=True)
def judge(tp, d, y, k, e, row):
    """On station: within ``band`` of the goal (the equilibrium altitude on the station cable
    in the episode's starting mean wind). +w_station / N per step on station; a break, or the
    balloon coming down, forfeits w_station (so that a break returns below every episode that
    lasts). Never a success: the episode lasts to the time limit."""
    here = abs(d[pc.D_Z] - e[K.E_GOAL]) <= tp[P_BAND]
    if here:
        e[K.E_DWELL] += tp[K.T_DT]
    lost = K.balloon_lost(d)
    r = -tp[P_W_STATION] if lost else (tp[P_W_STATION] * tp[K.T_INV_N] if here else 0.0)
    row[J_REWARD] = r
    row[J_ON] = 1.0 if here else 0.0
    return False, r


def _goal(task, b: int, wind_index: int, station: float) -> tuple[float, bool]:
    """The equilibrium altitude on the station cable in the episode's starting mean wind
    (cached), fixed for the episode (the drift moves the wind, not the station)."""
    helium = float(task._ep[b, K.E_HE0])
    z = task.station_altitude(wind_index, helium, task.config.station_cable_length_m)
    return z, True


DOC = """Keep a tethered balloon on station at float for hours, riding the gusts with the winch.

    ## Description
    The operational phase of the system of ``Deploy-v2``: the balloon floats on
    ``station_cable_length_m`` (default 31,000 m, leaving about 1.7 km on the drum to pay out)
    under a mean wind that drifts between percentiles (``wind_drift``, default
    ``WindDrift()``: a mean-reverting percentile, +-8.7 percentiles over hours) with gusts
    (``gusts``, default on). A gust raises the cable tension; paying out relieves it (the
    balloon is blown downrange and down), reeling back in returns it to the station. The agent
    keeps the balloon within ``station_band_m`` (default 1000 m) of the station altitude, the
    static equilibrium altitude on the station cable in the episode's starting mean wind
    (fixed for the episode: the drift moves the wind, and with it the balloon, not the
    station), without overloading or breaking the cable and venting as little helium
    as it can. There is no success: the episode lasts to the time limit (default 6 h), unless
    the cable breaks, the balloon comes down or the integration fails.
    ``info["station_time_s"]`` is the time on station so far, ``info["on_station"]`` this
    step's flag, ``info["goal_altitude_m"]`` the station altitude (observed with
    ``observe_goal``: the altitude above it). With ``observe_forecast_h`` the observation
    also carries a forecast of the drifting percentile hours ahead (see the options).

    ## Starting State
    Static equilibrium on the station cable, the winch at rest, helium ``initial_helium`` x
    the nominal fill, in the episode's wind.

    ## Station reward
    ``reward_station``: +``station_reward`` / N in a step that ends on station (its sum over
    an episode is ``station_reward`` (100) x the fraction of the steps on station), and
    -``station_reward`` in the step where the cable breaks or the balloon comes down (on top
    of ``reward_break``/``reward_ground``); per step in [-``station_reward``,
    ``station_reward`` / N]. By default ``reward_weights`` has ``progress`` 0 and ``time`` 0
    (no shaping, no time cost), so the penalties' budget is ``tension`` + ``dynamic_pressure``
    + ``helium`` + ``cable_on_ground`` = 40. Contract: every episode that lasts to the time
    limit returns at least -40, every episode that breaks the cable or loses the balloon at most -``cable_break`` =
    -100 (what it earned on station is forfeited), and an episode on station all the time
    without penalties returns 100.

    ## Task options
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``station_cable_length_m`` | float | 31,000 | cable deployed on station, m, in [5000, 32655] (the drum holds 32,655.6 m) |
    | ``station_band_m`` | float | 1000 | half-width of the band around the station altitude, m, in (0, 1e4] |
    | ``station_reward`` | float | 100 | reward of a whole episode on station, in [0, 1e6] |
    | ``wind_drift`` | WindDrift, dict or None | ``WindDrift()`` | the drifting mean wind (None: a steady mean wind) |
    | ``gusts`` | bool or GustModel | ``GUSTS`` | gusts on the mean wind (True: ``GUSTS``, intensity 0.2 and 120 s, the station's bursts; False: none) |
"""  # noqa: E501

SPEC = register_task(
    TaskSpec(
        name="station",
        env_id="tether_gym/Station-v2",
        config=StationConfig,
        potential=potential,
        judge=judge,
        params=PARAMS,
        param_values=lambda task: (task.config.station_band_m, task.config.station_reward),
        info=INFO,
        start_length=lambda config, full_length: config.station_cable_length_m,
        default_episode_s=DEFAULT_EPISODE_S,
        initial_helium_min=INITIAL_HELIUM_MIN,
        goal=_goal,
        goal_follows_drift=False,
        summary="keep the balloon on station for 6 h in a drifting, gusty wind",
        doc=DOC,
    ),
    replace=True,
)
