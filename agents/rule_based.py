"""Rule-based baselines: the paper's constant winching rates, a tension-limited winch, random.

All three act on the raw observation of either task (see :class:`agents.base.Agent`).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import (
    LAYOUT_KEYS,
    MAX_PAYOUT_MPS,
    MAX_REEL_IN_MPS,
    Agent,
    check_task,
    winch_action,
)

# The paper's constant rates (Doyle & Vorachek 1968 name slow, intermediate and fast launches but
# not their values; these are tether_gym's choices). Retrieval is an order of magnitude slower,
# with 20 % of the starting helium valved off at the start.
LAUNCH_RATES_MPS = {"slow": 2.5, "intermediate": 5.0, "fast": 10.0}
RETRIEVAL_RATES_MPS = {"slow": 0.25, "intermediate": 0.5, "fast": 1.0}
RETRIEVAL_VALVED_FRACTION = 0.2

TUNED_CONTROLLERS_PATH = Path(__file__).with_name("tuned_controllers.json")
"""Tension-limited parameters tuned on the training seeds by ``scripts/tune_controller.py``,
one entry per task with the command, budget and scores that produced them."""


def _action(winch: float, vent: float) -> np.ndarray:
    return np.array([winch, vent], dtype=np.float32)


class ConstantRate(Agent):
    """Pay out (deploy) or reel in (retrieve) at a constant rate, as in the paper's runs.

    Args:
        task: ``"deploy"`` or ``"retrieve"``.
        speed: ``"slow"``, ``"intermediate"`` or ``"fast"``: 2.5 / 5 / 10 m/s pay-out for launch,
            0.25 / 0.5 / 1.0 m/s reel-in for retrieval.
        rate_mps: an explicit winch speed, m/s (> 0), instead of ``speed``.
        valved_fraction: retrieval only: the fraction of the starting helium valved off at the
            valve's largest rate (1 kg/s) from the start (default 0.2, the paper's 20 %); the valve
            closes once ``helium_left`` falls to 1 - valved_fraction, so the overshoot is at most
            one control interval's flow (10 kg, about 0.5 % of the fill, at 10 s steps).
        n_links, observe_wind_percentile, observe_goal, observe_forecast_h: the environment's
            observation layout.

    Launches never vent.
    """

    def __init__(
        self,
        task: str = "deploy",
        speed: str = "fast",
        rate_mps: float | None = None,
        valved_fraction: float = RETRIEVAL_VALVED_FRACTION,
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        rates = LAUNCH_RATES_MPS if task == "deploy" else RETRIEVAL_RATES_MPS
        if rate_mps is None:
            if speed not in rates:
                raise ValueError(f"speed must be one of {tuple(rates)}, got {speed!r}")
            rate_mps = rates[speed]
            self.name = f"constant-{speed}"
        else:
            self.name = f"constant-{rate_mps:g}mps"
        limit = MAX_PAYOUT_MPS if task == "deploy" else MAX_REEL_IN_MPS
        if not 0.0 < rate_mps <= limit:
            raise ValueError(f"rate_mps must be in (0, {limit}] m/s for {task}, got {rate_mps!r}")
        if not 0.0 <= valved_fraction < 1.0:
            raise ValueError(f"valved_fraction must be in [0, 1), got {valved_fraction!r}")
        self.rate_mps = float(rate_mps)
        self.valved_fraction = float(valved_fraction) if task == "retrieve" else 0.0
        self._winch = float(winch_action(self.rate_mps if task == "deploy" else -self.rate_mps))
        self._helium = self.idx("helium_left")

    def act(self, observation: np.ndarray) -> np.ndarray:
        obs = self._check_obs(observation)
        valve_open = obs[self._helium] > 1.0 - self.valved_fraction + 1e-6
        return _action(self._winch, 1.0 if valve_open else -1.0)


class TensionLimited(Agent):
    """A force-limited winch: as fast as the tension margin allows, never past a set fraction.

    The controlled quantity is r, the worst hinge's tension / local strength
    (``tension_ratio_worst``); ``set_fraction`` is the largest r the operator accepts and
    ``band`` the margin below it over which the winch starts to give way.

    Retrieval: reel in at ``reel_in_mps`` while r <= set_fraction - band, slowing in
    proportion to the margin (set_fraction - r) to ``floor`` x reel_in_mps at r >=
    set_fraction (the winch never pays back out: once the balloon has been pulled down into
    the jet, paying out adds cable weight and drag and broke the cable in tuning). Helium is
    vented while r exceeds the set fraction (reel-in then already at its slowest), the valve
    opening in proportion to the excess (fully at ``band`` above), until
    ``max_vented_fraction`` of the starting helium is gone.

    Deployment: in this model holding the balloon back is what loads the cable (the paper's
    finding 4: slow winching overstresses the winch end), so the margin is protected the other
    way, as a force-limited winch renders: pay out at ``cruise_mps``, speeding up to the
    winch's largest rate (15 m/s) as r rises through the band to the set fraction. Launches
    never vent. (Slowing before the drum's end changed no peak in tuning, so there is no taper:
    at 90/95 percentiles the worst tension comes from gusts on the full-length cable.)

    The defaults were tuned by hand on seeds 0 and 1 of the gusty Summer I winds (deploy: 75,
    90, 95 percentiles; retrieve: 75, 90), a few settings per parameter, and checked on seeds
    2-7; the evaluation suites use other seeds.
    """

    name = "tension-limited"

    def __init__(
        self,
        task: str = "deploy",
        set_fraction: float = 0.6,
        band: float = 0.15,
        floor: float = 0.1,
        reel_in_mps: float = 2.0,
        cruise_mps: float = 10.0,
        max_vented_fraction: float = 0.3,
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        if not 0.0 < set_fraction < 1.0:
            raise ValueError(f"set_fraction must be in (0, 1), got {set_fraction!r}")
        if not 0.0 < band < set_fraction:
            raise ValueError(f"band must be in (0, set_fraction), got {band!r}")
        if not 0.0 <= floor <= 1.0:
            raise ValueError(f"floor must be in [0, 1], got {floor!r}")
        if not 0.0 < reel_in_mps <= MAX_REEL_IN_MPS:
            raise ValueError(f"reel_in_mps must be in (0, {MAX_REEL_IN_MPS}], got {reel_in_mps!r}")
        if not 0.0 < cruise_mps <= MAX_PAYOUT_MPS:
            raise ValueError(f"cruise_mps must be in (0, {MAX_PAYOUT_MPS}], got {cruise_mps!r}")
        if not 0.0 <= max_vented_fraction < 1.0:
            raise ValueError(f"max_vented_fraction must be in [0, 1), got {max_vented_fraction!r}")
        self.set_fraction = float(set_fraction)
        self.band = float(band)
        self.floor = float(floor)
        self.reel_in_mps = float(reel_in_mps)
        self.cruise_mps = float(cruise_mps)
        self.max_vented_fraction = float(max_vented_fraction)
        self._ratio = self.idx("tension_ratio_worst")
        self._helium = self.idx("helium_left")

    def margin_fraction(self, ratio: float) -> float:
        """Fraction of the band left below the set fraction: 1 at the band's bottom, 0 at the
        set fraction (clipped to [0, 1])."""
        return float(np.clip((self.set_fraction - ratio) / self.band, 0.0, 1.0))

    def winch_rate_mps(self, observation: np.ndarray) -> float:
        """The commanded winch rate, m/s (> 0 pays out, < 0 reels in)."""
        obs = self._check_obs(observation)
        r = float(obs[self._ratio])
        if self.task == "retrieve":
            return -self.reel_in_mps * (self.floor + (1.0 - self.floor) * self.margin_fraction(r))
        return self.cruise_mps + (MAX_PAYOUT_MPS - self.cruise_mps) * (
            1.0 - self.margin_fraction(r)
        )

    def vent_action(self, observation: np.ndarray) -> float:
        """The valve action in [-1, 1] (<= 0 closed)."""
        if self.task == "deploy":
            return -1.0
        obs = self._check_obs(observation)
        r = float(obs[self._ratio])
        if r <= self.set_fraction or obs[self._helium] <= 1.0 - self.max_vented_fraction:
            return -1.0
        return float(np.clip((r - self.set_fraction) / self.band, 0.0, 1.0))

    def act(self, observation: np.ndarray) -> np.ndarray:
        return _action(
            float(winch_action(self.winch_rate_mps(observation))), self.vent_action(observation)
        )

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        """Actions (B, 2) for observations (B, obs_dim): :meth:`act` row by row, vectorised
        (the same float64 arithmetic, so bit-identical; the tuner and planner call it often)."""
        obs = self._check_obs(observations)
        if obs.ndim != 2:
            raise ValueError(f"observations must have shape (B, obs_dim), got {obs.shape}")
        r = obs[:, self._ratio]
        margin = np.clip((self.set_fraction - r) / self.band, 0.0, 1.0)
        out = np.empty((obs.shape[0], 2), dtype=np.float32)
        if self.task == "retrieve":
            rate = -self.reel_in_mps * (self.floor + (1.0 - self.floor) * margin)
            open_ = (r > self.set_fraction) & (
                obs[:, self._helium] > 1.0 - self.max_vented_fraction
            )
            out[:, 1] = np.where(
                open_, np.clip((r - self.set_fraction) / self.band, 0.0, 1.0), -1.0
            )
        else:
            rate = self.cruise_mps + (MAX_PAYOUT_MPS - self.cruise_mps) * (1.0 - margin)
            out[:, 1] = -1.0
        out[:, 0] = winch_action(rate)
        return out


def tuned_parameters(task: str) -> dict[str, float]:
    """The tuned TensionLimited keyword arguments for ``task`` (from
    :data:`TUNED_CONTROLLERS_PATH`; its entry also records how they were found)."""
    check_task(task)
    doc = json.loads(TUNED_CONTROLLERS_PATH.read_text())
    if task not in doc:
        raise ValueError(f"{TUNED_CONTROLLERS_PATH.name} has no tuned parameters for {task!r}")
    return {k: float(v) for k, v in doc[task]["params"].items()}


class TunedTensionLimited(TensionLimited):
    """:class:`TensionLimited` with the parameters tuned for its task on the training seeds
    (``agents/tuned_controllers.json``: CMA-ES over the task's parameters maximising the mean
    return over the train split at every percentile, gusts on; the file records the command,
    budget and train / held-out scores). Keyword arguments override single parameters."""

    name = "tension-limited-tuned"

    def __init__(self, task: str = "deploy", **kwargs: Any) -> None:
        layout = {k: kwargs.pop(k) for k in LAYOUT_KEYS if k in kwargs}
        super().__init__(task, **{**tuned_parameters(task), **kwargs}, **layout)


class RandomAgent(Agent):
    """Uniform random actions in [-1, 1]^2 from its own generator (seeded by ``reset``)."""

    name = "random"
    stateless = False

    def __init__(
        self,
        task: str = "deploy",
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> None:
        super().__init__(task, n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        self._rng = np.random.default_rng()

    def reset(self, seed: int | None = None) -> None:
        self._rng = np.random.default_rng(seed)

    def act(self, observation: np.ndarray) -> np.ndarray:
        self._check_obs(observation)
        return self._rng.uniform(-1.0, 1.0, size=2).astype(np.float32)
