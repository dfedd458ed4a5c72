"""``tether_gym/Deploy-v2``: launch the balloon from a short cable to station.

One file of :mod:`tether_gym.tasks`: the task's options (:class:`DeployConfig`), its
parameters, its potential and goal as compiled functions, its docstring, and the
:class:`~tether_gym.tasks.TaskSpec` that registers it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tether_gym.physics import kernels as pc
from tether_gym.physics.kernels import njit
from tether_gym.physics.validate import check_range
from tether_gym.tasks import TaskSpec, col, register_task
from tether_gym.tasks import kernel as K
from tether_gym.tasks.base import TaskConfig

DEFAULT_START_M = 200.0
"""Cable deployed at the start, m (without ``initial_cable_length_m``)."""


@dataclass(frozen=True)
class DeployConfig(TaskConfig):
    """Deployment's options: :class:`~tether_gym.envs.TaskConfig`'s and the goal's (SI)."""

    task: str = "deploy"
    target_altitude_m: float | None = None
    target_band_m: float = 600.0
    settle_speed_mps: float = 1.0
    station_window_s: float = 300.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.target_altitude_m is not None:
            check_range("target_altitude_m", self.target_altitude_m, 1000.0, 40000.0, unit="m")
        check_range("target_band_m", self.target_band_m, 0.0, 1e4, low_open=True, unit="m")
        check_range("settle_speed_mps", self.settle_speed_mps, 0.0, 100.0, low_open=True)
        check_range("station_window_s", self.station_window_s, 0.0, 1e5, unit="s")


PARAMS = K.PARAMS.after(
    "deploy parameters",
    "P_",
    col("band", "m", "half-width of the band around the goal altitude"),
    col("settle", "m/s", "speed below which the balloon counts as settled (window 0)"),
    col("window", "s", "time on station before success"),
)
P_BAND, P_SETTLE, P_WINDOW = PARAMS.indices("band", "settle", "window")


def _param_values(task) -> tuple[float, ...]:
    tc = task.config
    return (tc.target_band_m, tc.settle_speed_mps, tc.station_window_s)


@njit(cache=True, borrows=True)
def potential(tp, d, y, k, e):
    """phi = 1 - |altitude - goal| / goal."""
    goal = e[K.E_GOAL]
    return 1.0 - abs(d[pc.D_Z] - goal) / goal


@njit(cache=True, borrows=True)
def judge(tp, d, y, k, e, row):
    """On station: within the band of the goal altitude (the target, or where the target is
    out of reach the station altitude, then with the whole cable out), for ``window`` seconds
    in a row; with no window (0 s), settled at that step instead (the speed of a balloon in
    gusts is seldom below the settle speed for long). No task reward term."""
    dt = tp[K.T_DT]
    here = abs(d[pc.D_Z] - e[K.E_GOAL]) <= tp[P_BAND]
    if e[K.E_STATION_GOAL] > 0.5:
        here = here and y[2 * k] >= tp[K.T_FULL_L] - 1.0
    e[K.E_DWELL] = e[K.E_DWELL] + dt if here else 0.0
    goal = (
        here
        and e[K.E_DWELL] >= tp[P_WINDOW] - 1e-9
        and (tp[P_WINDOW] > 0.0 or math.hypot(d[pc.D_VX], d[pc.D_VZ]) <= tp[P_SETTLE])
    )
    return goal, 0.0


DOC = """Launch a 30,000,000 ft^3 tethered balloon from a short cable to station at 100,000 ft.

    ## Description
    The balloon-tether system of Doyle and Vorachek's feasibility study: a spherical
    zero-pressure balloon that expands as it rises, on a tapered glass-fibre tether of N rigid
    links paid out from a winch at the origin, in a Summer I wind profile of a chosen
    percentile. The agent sets the winch rate and the helium vent rate every
    ``control_interval_s`` seconds. Paying out slowly holds the balloon in the high winds near
    40,000 ft and can break the cable at the winch; paying out fast lets it rise.

    The task succeeds when the balloon is on station, without breaking the cable, for
    ``station_window_s`` seconds in a row (default 300 s: a balloon rising through the band
    does not count, and gusts, which keep its speed above 1 m/s much of the time, do not
    defeat a launch); with ``station_window_s=0`` it succeeds at the first step on station
    with the balloon settled (speed <= ``settle_speed_mps``), v0's rule. On station means
    within ``target_band_m`` (600 m) of the goal altitude. The goal is the target
    (``target_altitude_m``, default 100,000 ft = 30,480 m) where the wind allows it; where it
    does not, the station altitude: the static equilibrium altitude of the balloon on the
    whole cable (drum capacity) in the episode's mean wind, ``info["station_altitude_m"]``
    (computed at reset, cached per wind profile and helium), and then on station also needs
    the cable fully out. The target counts as out of reach when the station altitude is below
    the target by more than the band: the station is near 31.1 km in the 50-percentile wind,
    30.6 km in the 75th, 28.9 km in the 90th, 27.1 km in the 95th and 22.2 km in the 99th
    (the paper's finding that a 90-percentile wind keeps the balloon from 100,000 ft).
    ``info["goal_altitude_m"]`` is the episode's goal and ``info["station_time_s"]`` the
    time on station so far.

    ## Starting State
    Static equilibrium with ``initial_cable_length_m`` (default 200 m) deployed, the winch at
    rest, helium ``initial_helium`` x the nominal fill (which just fills the balloon at
    100,000 ft), in the episode's wind (drawn from the seed when several are allowed).

    ## Task options
    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | ``target_altitude_m`` | float or None | None | target altitude, m, in [1000, 40000] (None: the float altitude, 30,480 m; lower it for a task that strong winds allow) |
    | ``target_band_m`` | float | 600 | success band around the goal altitude (the target, or the station altitude where the target is out of reach), m, in (0, 1e4] |
    | ``settle_speed_mps`` | float | 1.0 | balloon speed below which it counts as settled (only with ``station_window_s=0``), in (0, 100] |
    | ``station_window_s`` | float | 300 | time the balloon must stay on station (in the band, and with the station as goal the cable fully out) before success, s, in [0, 1e5]; 0: one step |
"""  # noqa: E501

SPEC = register_task(
    TaskSpec(
        name="deploy",
        env_id="tether_gym/Deploy-v2",
        config=DeployConfig,
        potential=potential,
        judge=judge,
        params=PARAMS,
        param_values=_param_values,
        start_length=lambda config, full_length: DEFAULT_START_M,
        default_episode_s=20_000.0,
        initial_helium_min=0.5,
        summary="launch from a 200 m cable to station at 100,000 ft (or the altitude the "
        "wind allows)",
        doc=DOC,
        entry_point="tether_gym.envs:DeployEnv",
        vector_entry_point="tether_gym.envs:DeployVectorEnv",
    ),
    replace=True,
)
