"""A rule-based station keeper for ``tether_gym/Station-v2``: tension feedback on the winch.

:class:`TensionFeedback` pays cable out when the worst hinge's tension/strength rises above a
set point (a gust: more cable lets the balloon give way and relieves the tension) and
otherwise steers the deployed length toward a target: the station cable, lengthened when the
balloon sits below the station altitude (a stronger mean wind) and shortened when it sits
above, proportional with deadbands. It never vents (helium lost costs reward and cannot be
put back).
"""

from __future__ import annotations

import numpy as np

from agents.base import MAX_PAYOUT_MPS, MAX_REEL_IN_MPS, Agent, checked, winch_action

DRUM_CAPACITY_M = 32_655.5728
"""The paper's drum capacity, m (the observation's cable-length scale)."""
FLOAT_ALTITUDE_M = 30_480.0
"""The observation's altitude scale, m."""


class TensionFeedback(Agent):
    """Proportional tension-and-altitude feedback on the winch rate, with deadbands.

    The station altitude is the altitude of the first observation after ``reset`` (the
    episode starts on station), so the agent is stateful.

    Args:
        task: ``"station"`` (any task's observation works; the rule is for station keeping).
        n_links, observe_wind_percentile, observe_goal, observe_forecast_h: the observation layout.
        set_point: tension/strength above which it pays out, in (0, 1).
        deadband: half-width of the tension deadband around the set point.
        tension_gain_mps: pay-out rate per unit of ratio above set point + deadband, m/s.
        station_cable_length_m: the station cable (the environment's
            ``station_cable_length_m``).
        altitude_gain: metres of cable per metre of altitude below the station.
        length_gain_per_s: winch rate per metre of length error, 1/s.
        length_deadband_m: no winching for a length error below this, m.
    """

    name = "tension-feedback"
    stateless = False

    def __init__(
        self,
        task: str = "station",
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
        set_point: float = 0.62,
        deadband: float = 0.03,
        tension_gain_mps: float = 60.0,
        station_cable_length_m: float = 31_000.0,
        altitude_gain: float = 1.5,
        length_gain_per_s: float = 0.01,
        length_deadband_m: float = 30.0,
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        self.set_point = checked("set_point", set_point, 0.0, 1.0)
        self.deadband = checked("deadband", deadband, 0.0, 0.5)
        self.tension_gain_mps = checked("tension_gain_mps", tension_gain_mps, 0.0, 1e4)
        self.station_cable_length_m = checked(
            "station_cable_length_m", station_cable_length_m, 1000.0, DRUM_CAPACITY_M
        )
        self.altitude_gain = checked("altitude_gain", altitude_gain, 0.0, 100.0)
        self.length_gain_per_s = checked("length_gain_per_s", length_gain_per_s, 0.0, 10.0)
        self.length_deadband_m = checked("length_deadband_m", length_deadband_m, 0.0, 1e4)
        self._z0: float | None = None

    def reset(self, seed: int | None = None) -> None:
        self._z0 = None

    def winch_rate_mps(self, observation: np.ndarray) -> float:
        """The commanded winch rate, m/s (> 0 pays out)."""
        obs = self._check_obs(observation)
        if self._z0 is None:
            self._z0 = float(obs[self.idx("altitude")]) * FLOAT_ALTITUDE_M
        return float(self._rates(obs[None, :])[0])

    def _rates(self, obs: np.ndarray) -> np.ndarray:
        """The winch rates (m/s) of observations (B, obs_dim), the station altitude known."""
        z = obs[:, self.idx("altitude")] * FLOAT_ALTITUDE_M
        length = obs[:, self.idx("cable_length")] * DRUM_CAPACITY_M
        ratio = obs[:, self.idx("tension_ratio_worst")]
        target = self.station_cable_length_m + self.altitude_gain * (self._z0 - z)
        error = np.clip(target, 1000.0, DRUM_CAPACITY_M) - length
        rate = np.where(np.abs(error) < self.length_deadband_m, 0.0, self.length_gain_per_s * error)
        over = ratio - (self.set_point + self.deadband)
        # A gust: give way, whatever the length says.
        rate = np.where(over > 0.0, np.maximum(rate, self.tension_gain_mps * over), rate)
        return np.clip(rate, -MAX_REEL_IN_MPS, MAX_PAYOUT_MPS)

    def act(self, observation: np.ndarray) -> np.ndarray:
        w = float(winch_action(self.winch_rate_mps(observation)))
        return np.array([w, -1.0], dtype=np.float32)

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        """Actions (B, 2) for observations of systems whose station altitude is the one
        remembered (the first row's altitude if none is yet); the planner's tail."""
        obs = np.asarray(observations, dtype=np.float64)
        if self._z0 is None:
            return super().act_batch(obs)
        out = np.full((obs.shape[0], 2), -1.0, dtype=np.float32)
        out[:, 0] = winch_action(self._rates(obs))
        return out
