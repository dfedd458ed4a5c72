"""The forecast of the mean wind a task observes with ``observe_forecast_h``.

At each step the observation carries, for each lead L (hours), the percentile the mean wind
will have L hours on, as a forecast issued now would give it: the episode's true future
percentile (the drifting percentile of ``wind_drift``, or the episode's own without a drift)
with an error of :class:`~tether_gym.physics.wind.ForecastError` in the jet-level speed.

How the future is known: the drift's normal draws come from the episode's generator, after
the gusts', and neither depends on the actions. At reset a copy of the generator is played
forward over the whole episode and the longest lead (the same draws in the same order), so
the path is the one the episode will fly, bit for bit (tested), and the episode's own
generator is not touched: an episode is the same with and without the forecast. The errors
come from a generator of their own, seeded from the copy's state after that path (so the
same seed gives the same forecast, and the forecast's randomness is not the next episode's).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence

import numpy as np

from tether_gym._numba_cache import njit
from tether_gym.physics.wind import ForecastError, WindDrift, WindProfile, jet_speeds

MAX_LEAD_H = 24.0
"""The longest lead a forecast may have, hours."""

MAX_LEADS = 8
"""The most leads a forecast may observe."""

_SEED_KEY = 0x0F0CA57
"""The error generator's spawn key (another stream than any the episode draws)."""


@njit(cache=True)
def _drift_path(path, z, start, a, s, lo, hi):  # pragma: no cover - compiled
    """``WindDrift.step`` for one system over ``z`` (the same operations, in order): the
    percentile after each step into ``path[1:]``."""
    p = start
    for m in range(z.size):
        p = min(max(start + (p - start) * a + s * z[m], lo), hi)
        path[m + 1] = p


@njit(cache=True)
def _ar1(xi, z, a, b):  # pragma: no cover - compiled
    """The unit-variance AR(1) along each row of ``z``, stationary from the first column."""
    for j in range(z.shape[0]):
        xi[j, 0] = z[j, 0]
        for m in range(1, z.shape[1]):
            xi[j, m] = a * xi[j, m - 1] + b * z[j, m]


def lead_name(lead_h: float) -> str:
    """The observation component of a lead: ``forecast_<lead>h`` (a point as ``p``)."""
    return f"forecast_{lead_h:g}h".replace(".", "p")


class Forecaster:
    """The true future percentiles and the forecast errors of a task's systems.

    Args:
        leads_h: the leads, hours.
        error: the forecast's error model.
        drift: the task's drifting wind (None: the percentile stays the episode's).
        bounds: the percentiles the forecast may say, (low, high): the drift's bounds, or the
            wind's percentile range.
        profile_for: percentile -> the mean wind profile (for the jet-speed curve).
        dt: the control interval, s.
        n_steps: the episode's most steps.
        batch_size: the task's systems.
    """

    def __init__(
        self,
        leads_h: Sequence[float],
        error: ForecastError,
        drift: WindDrift | None,
        bounds: tuple[float, float],
        profile_for: Callable[[float], WindProfile],
        dt: float,
        n_steps: int,
        batch_size: int,
    ) -> None:
        self.leads_h = tuple(float(h) for h in leads_h)
        self.error = error
        self.drift = drift
        self.dt = float(dt)
        self.n_steps = int(n_steps)
        self.lead_steps = np.array([round(h * 3600.0 / dt) for h in self.leads_h], dtype=np.intp)
        self.horizon = self.n_steps + int(self.lead_steps.max()) + 1
        lo, hi = bounds
        # The jet speed versus percentile, on a grid fine enough that the piecewise-linear
        # curve is the profiles' own to a few mm/s; kept non-decreasing for its inverse.
        self.p_grid = np.linspace(lo, hi, max(2, round((hi - lo) / 0.25) + 1))
        u = jet_speeds([profile_for(float(p)) for p in self.p_grid])
        self.u_grid = np.maximum.accumulate(u)
        b = batch_size
        self.path = np.zeros((b, self.horizon))
        self.err = np.zeros((b, len(self.leads_h), self.horizon))
        self.sigma = error.sigma(self.leads_h)
        """The speed error's standard deviation at each lead, m/s."""

    def reset_rows(
        self,
        index: np.ndarray,
        rngs: Sequence[np.random.Generator],
        p0: np.ndarray,
        gusts: bool,
    ) -> None:
        """The path and errors of the systems at ``index`` from their generators as they are
        after the reset (``p0``: their start percentiles; ``gusts``: whether each step draws
        one gust normal before the drift's)."""
        n = self.horizon - 1
        per_step = 2 if gusts else 1
        for i, b in enumerate(index):
            g = copy.deepcopy(rngs[i])
            start = float(p0[i])
            path = self.path[b]
            path[0] = start
            if self.drift is None:
                path[1:] = start
            else:
                z = np.ascontiguousarray(g.standard_normal((n, per_step))[:, per_step - 1])
                a, s = self.drift.coefficients(self.dt)
                lo, hi = self.drift.bounds
                _drift_path(path, z, start, a, s, lo, hi)
            raw = [int(v) for v in g.bit_generator.random_raw(4)]
            seq = np.random.SeedSequence(raw, spawn_key=(_SEED_KEY,))
            zs = np.random.Generator(np.random.PCG64(seq)).standard_normal(self.err[b].shape)
            _ar1(self.err[b], zs, *self.error.ar_coefficients(self.dt))
            self.err[b] *= self.sigma[:, None]

    def _valid(self, steps: np.ndarray, rows: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(rows as a column, the valid step of each lead after ``steps`` steps)."""
        rows = np.arange(self.path.shape[0]) if rows is None else np.asarray(rows)
        k = np.clip(np.asarray(steps, dtype=np.intp), 0, self.n_steps)
        return rows[:, None], k[:, None] + self.lead_steps[None, :]

    def percentiles(self, steps: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The forecast percentiles (len(rows), leads) issued after ``steps`` steps of each
        system (``rows``: all by default)."""
        r, valid = self._valid(steps, rows)
        err = self.err[r, np.arange(len(self.leads_h))[None, :], valid]
        speed = np.interp(self.path[r, valid], self.p_grid, self.u_grid) + err
        return np.interp(speed, self.u_grid, self.p_grid)

    def true_percentiles(self, steps: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """The percentiles the forecast is of: each system's at each lead after ``steps``."""
        r, valid = self._valid(steps, rows)
        return self.path[r, valid]

    def write(self, obs: np.ndarray, start: int, steps: np.ndarray, rows=None) -> None:
        """Write the forecasts into ``obs[rows, start:start + leads]``, scaled as the
        percentile, (p - 50) / 49."""
        rows = np.arange(obs.shape[0]) if rows is None else np.asarray(rows)
        p = self.percentiles(steps, rows)
        obs[rows[:, None], start + np.arange(len(self.leads_h))[None, :]] = np.clip(
            (p - 50.0) / 49.0, 0.0, 1.0
        )
