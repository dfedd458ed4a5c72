"""The observation is one declared Layout: the compiled writer's order, the names, the bounds,
the size and the environments' docstring table all follow it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the environments)
from tether_gym.tasks.observation import (
    OBSERVATION,
    observation_bounds,
    observation_dim,
    observation_names,
    observation_table,
)


@pytest.mark.parametrize("n_links", [1, 3, 6])
def test_the_kernel_writes_the_declared_order(n_links):
    env = gym.make("tether_gym/Deploy-v2", n_links=n_links, observe_wind_percentile=True)
    obs, info = env.reset(seed=0)
    for _ in range(3):
        obs, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    names = observation_names(n_links, True)
    assert len(names) == obs.size == observation_dim(n_links, True) == OBSERVATION.size(n_links) + 1
    at = {name: obs[i] for i, name in enumerate(names)}
    assert at["altitude"] * 30_480 == pytest.approx(info["altitude_m"], rel=1e-6)
    assert at["tension_ratio_worst"] == pytest.approx(info["tension_ratio_max"], rel=1e-6)
    assert at["n_links"] == pytest.approx(n_links / 10)
    assert at["wind_percentile"] == pytest.approx((info["wind_percentile"] - 50) / 49)
    for j in range(1, n_links + 1):
        assert at[f"sin_phi_{j}"] ** 2 + at[f"cos_phi_{j}"] ** 2 == pytest.approx(1.0, rel=1e-5)
    low, high = observation_bounds(n_links, True)
    assert np.all(obs >= low) and np.all(obs <= high)
    env.close()


def test_the_docstring_table_is_generated_from_the_layout():
    table = observation_table()
    doc = gym.spec("tether_gym/Deploy-v2").entry_point
    assert "| 4 .. 3+N | sin of each link angle (winch first) | - | 1 |" in table
    assert "| 14+3N | wind percentile" in table
    from tether_gym.envs import DeployEnv

    for line in table.splitlines():
        assert line in DeployEnv.__doc__, (doc, line)


@pytest.mark.parametrize("env_id", ["tether_gym/Deploy-v2", "tether_gym/Station-v2"])
def test_the_info_table_lists_every_info_key(env_id):
    import re

    from tether_gym.tasks import get_task
    from tether_gym.tasks.info import info_table

    env = gym.make(env_id)
    _, reset_info = env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    spec = get_task(env.unwrapped.task_name or "station")
    table = info_table(spec.info)
    keys = re.findall(r"^\| ``(\w+)`` \|", table, flags=re.M)
    assert set(keys) == set(info), set(keys) ^ set(info)
    at_reset = set(re.findall(r"^\| ``(\w+)`` \| [^|]+ \| yes \|", table, flags=re.M))
    assert at_reset == set(reset_info), at_reset ^ set(reset_info)
    if env_id.endswith("Deploy-v2"):  # DeployEnv's own docstring carries the table
        assert table.splitlines()[2] in type(env.unwrapped).__doc__
    env.close()
