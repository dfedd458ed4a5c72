"""A rule-based mission flyer for ``tether_gym/Mission-v2``: launch, hold, come down in time.

:class:`MissionRule` chains the project's rules in four phases: it waits at the winch while
the forecast (where it is observed) says the wind will reach ``launch_percentile``, launches
with the tuned tension-limited deployment rule until ``hold_cable_length_m`` is out, keeps
station with :class:`~agents.station.TensionFeedback` (the station altitude is where the hold
starts), and retrieves with the tuned tension-limited retrieval rule once the window has
``retrieve_time_s`` left or any lead of the forecast says the percentile will reach
``retreat_percentile``. It never goes back up, and it does not launch with less than
``retrieve_time_s`` + ``launch_time_s`` of the window left.

The defaults (wait at a forecast of 93, retreat at 99, retrieve with 3 h left) are the best of
a 12-setting grid on 12 train-split seeds per percentile (75, 90): mean return 112 against 66
for retreating at 95 without a launch gate and 99 for the clock alone. That grid was noise: on
24 other train seeds per percentile the same defaults return -0.3 and six settings around
them 37-60 (the best a launch gate at 80), every one breaking 4 to 14 of 24 cables at the
90th. So this is a hand-tuned rule,
not the CMA-ES tuned one of the other tasks, and at the 90th it is the rule's form (fly, hold
on 31 km, come down), not its thresholds, that fails.
"""

from __future__ import annotations

import numpy as np

from agents.base import Agent, checked
from agents.rule_based import TunedTensionLimited
from agents.station import DRUM_CAPACITY_M, TensionFeedback

PHASES = ("wait", "launch", "hold", "retrieve")
WAIT_ACTION = np.array([0.0, -1.0], dtype=np.float32)  # the winch at rest, the valve closed


class MissionRule(Agent):
    """Launch, hold and retrieve by rule (see the module docstring).

    Args:
        task: ``"mission"``.
        n_links, observe_wind_percentile, observe_goal, observe_forecast_h: the observation
            layout (None: the task's default, the mission's forecast).
        hold_cable_length_m: the cable out when the launch ends and the hold begins, m.
        retrieve_time_s: the window time left at which the retrieval starts, s (the tuned
            retrieval takes up to about 2.5 h at the 90th percentile).
        retreat_percentile: a forecast at or above it starts the retrieval early (unused
            without the forecast).
        launch_percentile: a forecast at or above it keeps the balloon at the winch (unused
            without the forecast).
        launch_time_s: the time a launch to the hold takes, s (about 50 min).
        window_s: the mission's window (the environment's ``max_episode_s``), s.
    """

    name = "mission-rule"
    stateless = False

    def __init__(
        self,
        task: str = "mission",
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] | None = None,
        hold_cable_length_m: float = 31_000.0,
        retrieve_time_s: float = 3 * 3600.0,
        retreat_percentile: float = 99.0,
        launch_percentile: float = 93.0,
        launch_time_s: float = 3600.0,
        window_s: float = 12 * 3600.0,
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        self.hold_cable_length_m = checked(
            "hold_cable_length_m", hold_cable_length_m, 1000.0, DRUM_CAPACITY_M
        )
        self.retrieve_time_s = checked("retrieve_time_s", retrieve_time_s, 0.0, 1e6)
        self.retreat_percentile = checked("retreat_percentile", retreat_percentile, 50.0, 100.0)
        self.launch_percentile = checked("launch_percentile", launch_percentile, 50.0, 100.0)
        self.launch_time_s = checked("launch_time_s", launch_time_s, 0.0, 1e6)
        self.window_s = checked("window_s", window_s, 1.0, 1e6)
        layout = self.layout
        self.launch = TunedTensionLimited("deploy", **layout)
        self.hold = TensionFeedback(
            "station", station_cable_length_m=self.hold_cable_length_m, **layout
        )
        self.retrieve = TunedTensionLimited("retrieve", **layout)
        self._forecast = [self.idx(n) for n in self.obs_names if n.startswith("forecast_")]
        self.phase = "wait"

    def reset(self, seed: int | None = None) -> None:
        self.phase = "wait"
        self.hold.reset(seed)

    def _worst_forecast(self, obs: np.ndarray) -> float:
        """The highest percentile the forecast says (50 without one)."""
        if not self._forecast:
            return 50.0
        return 50.0 + 49.0 * float(np.max(obs[self._forecast]))

    def _next_phase(self, obs: np.ndarray) -> str:
        left_s = float(obs[self.idx("time_left")]) * self.window_s
        if self.phase == "wait":
            late = left_s <= self.retrieve_time_s + self.launch_time_s
            if late or self._worst_forecast(obs) >= self.launch_percentile:
                return "wait"
            self.phase = "launch"
        if self.phase == "launch":
            length = float(obs[self.idx("cable_length")]) * DRUM_CAPACITY_M
            if length >= self.hold_cable_length_m:
                self.hold.reset()  # the station is where the hold begins
                return self._hold_or_retrieve(obs, left_s, "hold")
            return self._hold_or_retrieve(obs, left_s, "launch")
        if self.phase == "hold":
            return self._hold_or_retrieve(obs, left_s, "hold")
        return "retrieve"

    def _hold_or_retrieve(self, obs: np.ndarray, left_s: float, phase: str) -> str:
        """``"retrieve"`` once the window's time left or the forecast says so, else
        ``phase``."""
        if left_s <= self.retrieve_time_s or self._worst_forecast(obs) >= self.retreat_percentile:
            return "retrieve"
        return phase

    def act(self, observation: np.ndarray) -> np.ndarray:
        obs = self._check_obs(observation)
        self.phase = self._next_phase(obs)
        if self.phase == "wait":
            return WAIT_ACTION.copy()
        agent = {"launch": self.launch, "hold": self.hold, "retrieve": self.retrieve}[self.phase]
        return agent.act(obs)
