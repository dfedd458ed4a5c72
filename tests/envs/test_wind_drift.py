"""The drifting mean wind (``wind_drift``): seeded, bounded, quantised, and a wind-row change
never reuses the integrator's carried evaluation of the old wind."""

from __future__ import annotations

import numpy as np
import pytest

from tether_gym.envs import DeployEnv, RetrieveEnv, WindDrift
from tether_gym.physics import WindProfile
from tether_gym.physics.kernels import C_VALID
from tether_gym.tasks.runtime import TetherTask

# A fast drift, so that a short episode crosses several quanta.
FAST = WindDrift(low=60.0, high=95.0, rate_pct_per_h=100.0, reversion_h=2.0, quantum_pct=0.5)


def _episode(task: TetherTask, seeds, steps: int = 40, zero_carry: bool = False):
    rngs = [np.random.default_rng(s) for s in seeds]
    task.reset(np.arange(len(seeds)), rngs, None)
    act = np.random.default_rng(99).uniform(-1, 1, size=(steps, len(seeds), 2))
    out = []
    for a in act:
        if zero_carry:  # every system evaluates its state afresh
            task._carry[:, C_VALID] = 0.0
        r, te, tr = task.step(a, rngs)
        out.append((r, te, tr, task.observe(), task._info.copy(), task._widx.copy()))
    return out


def _opts(**kw):
    # No gusts: a changing gust factor alone would invalidate the carry every step.
    return dict(task="deploy", gusts=False, wind_drift=FAST, initial_cable_length_m=3000.0, **kw)


def test_same_seed_same_drifting_episode_and_the_drift_moves_within_bounds():
    a = _episode(TetherTask(3, **_opts()), [1, 2, 3])
    b = _episode(TetherTask(3, **_opts()), [1, 2, 3])
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            assert np.array_equal(u, v)
    pct = np.array([row[4][:, 10] for row in a])  # info wind_percentile, (steps, B)
    assert np.all((pct >= FAST.low) & (pct <= FAST.high))
    assert np.allclose(pct[1:] * 2, np.round(pct[1:] * 2))  # quantised to 0.5
    assert all(len(np.unique(pct[:, i])) >= 3 for i in range(3)), pct
    c = _episode(TetherTask(3, **_opts()), [4, 5, 6])
    assert not np.array_equal(np.array([r[4][:, 10] for r in c]), pct)


def _stale_carry_task(**options):
    """A task whose drift forgets to invalidate the carry (the bug the next test catches)."""

    class Stale(TetherTask):
        def _drift(self, dt, rngs):
            valid = self._carry[:, C_VALID].copy()
            super()._drift(dt, rngs)
            self._carry[:, C_VALID] = valid

    return Stale(3, **options)


# A kept evaluation equals a fresh one up to round-off: where the winch's acceleration jumps
# the integrator shifts the kept evaluation to the new acceleration (exact in arithmetic, not in
# floating point), and 25-40 steps of the chain carry that round-off to ~3e-7 relative. A stale
# evaluation of the old wind is off by order one (~40 relative), so 1e-5 separates the two.
ROUND_OFF = 1e-5


def _rel_diff(a, b) -> float:
    """Largest relative difference of rewards, flags, observations and info over two episodes
    (relative to each array's scale; flags and wind rows compared exactly)."""
    worst = 0.0
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            u, v = np.asarray(u, float), np.asarray(v, float)
            if u.dtype == bool or v.size == 0:
                assert np.array_equal(u, v)
                continue
            scale = np.abs(v) + 1e-6 * np.nanmax(np.abs(v)) + 1e-12
            assert np.array_equal(np.isnan(u), np.isnan(v))
            worst = max(worst, float(np.nanmax(np.abs(u - v) / scale, initial=0.0)))
    return worst


def test_a_fresh_evaluation_equals_the_kept_one_in_a_steady_wind():
    """The reference of the next test: without a wind change, evaluating afresh every step
    changes only round-off (the kept evaluation is the state's)."""
    opts = {**_opts(), "wind_drift": None}
    kept = _episode(TetherTask(3, **opts), [1, 2, 3], steps=25)
    fresh = _episode(TetherTask(3, **opts), [1, 2, 3], steps=25, zero_carry=True)
    for x, y in zip(kept, fresh, strict=True):
        assert np.array_equal(x[1], y[1]) and np.array_equal(x[2], y[2])  # flags exactly
    assert _rel_diff(kept, fresh) < ROUND_OFF


@pytest.mark.parametrize("batch", [3, 40])  # serial and threaded kernels
def test_a_wind_row_change_equals_the_same_step_from_a_fresh_carry(batch):
    seeds = list(range(batch))
    kept = _episode(TetherTask(batch, **_opts()), seeds)
    fresh = _episode(TetherTask(batch, **_opts()), seeds, zero_carry=True)
    switches = sum(int(np.any(k[5] != p[5])) for k, p in zip(kept[1:], kept[:-1], strict=True))
    assert switches >= 3, "the wind row never changed: the test shows nothing"
    for x, y in zip(kept, fresh, strict=True):
        assert np.array_equal(x[5], y[5])  # the same wind rows
        assert np.array_equal(x[1], y[1]) and np.array_equal(x[2], y[2])
    assert _rel_diff(kept, fresh) < ROUND_OFF, "the carried step differs from a fresh one"
    if batch == 3:  # the check fails without the invalidation
        stale = _episode(_stale_carry_task(**_opts()), seeds)
        assert _rel_diff(stale, fresh) > 1e3 * ROUND_OFF


def test_without_drift_nothing_draws_or_moves():
    a = _episode(TetherTask(2, **{**_opts(), "wind_drift": None}), [1, 2], steps=5)
    assert all(np.all(row[5] == a[0][5]) for row in a)


def test_the_wind_bank_stays_bounded_over_many_drifting_resets():
    task = TetherTask(2, task="retrieve", wind_drift=FAST, wind_percentile_range=(60.0, 95.0))
    rngs = [np.random.default_rng(0), np.random.default_rng(1)]
    for _ in range(30):
        task.reset(np.arange(2), rngs, None)
        for _ in range(20):
            task.step(np.zeros((2, 2)), rngs)
    bank = task.sim.params.wind_tables.shape[0]
    assert bank <= 1 + task._wind_bank_size + 2, bank
    assert len(task._wind_rows) <= task._wind_bank_size


@pytest.mark.parametrize(
    ("value", "err", "text"),
    [
        ("yes", TypeError, "wind_drift"),
        ({"rate": 1.0}, TypeError, "wind_drift keys"),
        ({"low": 40.0}, ValueError, "wind_drift.low must be in [50, 99]"),
        ({"low": 90.0, "high": 80.0}, ValueError, "low <= high"),
        ({"reversion_h": 0.0}, ValueError, "wind_drift.reversion_h"),
        ({"quantum_pct": True}, TypeError, "wind_drift.quantum_pct"),
    ],
)
def test_bad_wind_drift_raises_naming_it(value, err, text):
    with pytest.raises(err) as info:
        DeployEnv(wind_drift=value)
    assert text in str(info.value)


def test_wind_drift_needs_a_percentile_wind():
    with pytest.raises(ValueError, match="wind_drift"):
        RetrieveEnv(wind_drift=WindDrift(), wind_profile=WindProfile.uniform(10.0))
    with pytest.raises(ValueError, match=r"wind_drift.low must be in \[70, 99\]"):  # the site's
        DeployEnv(wind_drift=WindDrift(low=60.0), wind_profile="zonal_lat_45", wind_percentile=80)
