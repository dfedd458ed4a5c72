"""The simulator's wind bank stays bounded however many percentiles the resets ask for.

Each new percentile used to add a bank row for good (2,001 rows and +47.5 MiB after 2,000
resets); now a task keeps at most ``TetherTask._WIND_BANK_SIZE`` rows and reuses the least
recently used one that no system flies in.
"""

from __future__ import annotations

import numpy as np
import pytest

from tether_gym.envs import DeployEnv, DeployVectorEnv
from tether_gym.physics import WindProfile
from tether_gym.tasks.runtime import TetherTask

FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def _rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError("no VmRSS in /proc/self/status")  # pragma: no cover


def _bank_rows(env) -> int:
    return env.task.sim.params.wind_tables.shape[0]


def _resets_stay_flat(n: int, rss_slack_mib: float) -> None:
    env = DeployEnv(**FAST)
    rng = np.random.default_rng(0)
    warm = 100  # > _WIND_BANK_SIZE: rows are being reused before the measurement
    for _ in range(warm):  # fill the bank and the start cache's working set
        env.reset(options={"wind_percentile": float(rng.uniform(50, 99))})
    rows, rss = _bank_rows(env), _rss_mib()
    assert rows <= TetherTask._WIND_BANK_SIZE + 1
    for i in range(n):
        p = float(rng.uniform(50, 99))
        _, info = env.reset(options={"wind_percentile": p})
        assert info["wind_percentile"] == p
        if i % 97 == 0:  # the row the episode flies in is that percentile's profile
            got = env.task.sim.wind_profile(int(env.task._widx[0]))
            assert got == WindProfile.summer_i(p)
    assert _bank_rows(env) == rows
    grown = _rss_mib() - rss
    assert grown < rss_slack_mib, f"RSS grew {grown:.1f} MiB over {n} resets"


def test_bank_and_memory_flat_over_500_resets():  # 100 to warm up, 400 measured
    _resets_stay_flat(400, rss_slack_mib=8.0)


@pytest.mark.slow
def test_bank_and_memory_flat_over_10000_resets():
    _resets_stay_flat(10_000, rss_slack_mib=8.0)


def test_rows_in_use_are_never_reused():
    """A vector env whose sub-environments keep their episodes while the others reset with
    new percentiles: every live system still flies in its own percentile's profile."""
    n = 4
    vec = DeployVectorEnv(n, **FAST)
    vec.reset(seed=0, options={"wind_percentile": 60.0})
    keep = np.array([True, False, False, False])
    rng = np.random.default_rng(1)
    for step in range(TetherTask._WIND_BANK_SIZE + 16):
        p = float(rng.uniform(50, 99))
        vec.reset(options={"reset_mask": ~keep, "wind_percentile": p})
        t = vec.task
        for i in range(n):
            want = 60.0 if keep[i] else p
            assert t.percentile[i] == want
            prof = t.sim.wind_profile(int(t._widx[i]))
            assert prof == WindProfile.summer_i(want), (step, i)
    assert _bank_rows(vec) <= TetherTask._WIND_BANK_SIZE + 1
    obs, *_ = vec.step(np.zeros((n, 2), np.float32))
    assert np.isfinite(obs).all()


def test_a_reused_row_gives_the_same_episode():
    """A percentile whose row was reused for others starts bit for bit as before."""
    env = DeployEnv(**FAST)
    first, _ = env.reset(seed=3, options={"wind_percentile": 87.3})
    a = [env.step(np.array([0.3, 0.0], np.float32))[0] for _ in range(3)]
    for p in np.linspace(50, 99, TetherTask._WIND_BANK_SIZE + 16):
        env.reset(options={"wind_percentile": float(p)})
    again, _ = env.reset(seed=3, options={"wind_percentile": 87.3})
    b = [env.step(np.array([0.3, 0.0], np.float32))[0] for _ in range(3)]
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(np.array(a), np.array(b))
