"""A task's own reward terms as (name, compiled term) pairs: each is added after the common
terms, reported in info["reward_<name>"], and the step's reward is the sum of every term."""

from __future__ import annotations

import importlib.util
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

from tether_gym import tasks
from tether_gym.tasks import kernel

PLUGIN = """
from dataclasses import dataclass

from tether_gym.physics import kernels as pc
from tether_gym.physics.kernels import njit
from tether_gym.tasks import TaskSpec, register_task
from tether_gym.tasks import kernel as K
from tether_gym.tasks.base import TaskConfig


@dataclass(frozen=True)
class ClimbConfig(TaskConfig):
    task: str = "climb"


@njit(cache=True)
def potential(tp, d, y, k, e):
    return d[pc.D_Z] / 5000.0


@njit(cache=True)
def judge(tp, d, y, k, e, row):
    return False, 0.0


@njit(cache=True)
def above(tp, d, y, k, e):
    return 2.0 * tp[K.T_INV_N] if d[pc.D_Z] > 400.0 else 0.0


@njit(cache=True)
def cable(tp, d, y, k, e):
    return -0.001 * y[2 * k] / tp[K.T_FULL_L]


SPEC = register_task(
    TaskSpec(
        name="climb",
        env_id="test_plugins/Climb-v1",
        config=ClimbConfig,
        potential=potential,
        judge=judge,
        rewards=(("above", above), ("cable", cable)),
        start_length=lambda config, full_length: 300.0,
        default_episode_s=300.0,
    ),
    replace=True,
)
"""

COMMON = tuple(n for n in kernel.INFO.names if n.startswith("reward_"))
"""The common reward terms' info columns (declared once, in the INFO layout)."""


@pytest.fixture(scope="module")
def climb(tmp_path_factory):
    path = tmp_path_factory.mktemp("climb") / "climb_task.py"
    path.write_text(textwrap.dedent(PLUGIN))
    spec = importlib.util.spec_from_file_location("climb_task", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["climb_task"] = module
    spec.loader.exec_module(module)
    return module


def test_task_terms_are_added_in_order_and_reported(climb):
    assert climb.SPEC.info.names == ("reward_above", "reward_cable")
    env = gym.make("test_plugins/Climb-v1")
    _, info = env.reset(seed=0)
    assert "reward_above" not in info  # step-only, as every reward term
    seen_above = False
    for _ in range(20):
        _, reward, terminated, truncated, info = env.step(np.array([1.0, -1.0], np.float32))
        n = env.unwrapped.task._tp[kernel.T_INV_N]
        above = 2.0 * n if info["altitude_m"] > 400.0 else 0.0
        assert info["reward_above"] == above
        seen_above = seen_above or above > 0.0
        full = env.unwrapped.task.full_length
        assert info["reward_cable"] == pytest.approx(-0.001 * info["cable_length_m"] / full)
        total = sum(info[key] for key in COMMON) + info["reward_above"] + info["reward_cable"]
        assert reward == pytest.approx(total, abs=1e-12)
        if terminated or truncated:
            break
    assert seen_above
    env.close()


def test_bad_reward_terms_are_refused(climb):
    base = climb.SPEC
    kwargs = {
        "name": "climb2",
        "env_id": "test_plugins/Climb2-v1",
        "config": base.config,
        "potential": base.potential,
        "judge": base.judge,
    }
    with pytest.raises(TypeError, match="tuple of"):
        tasks.TaskSpec(**kwargs, rewards=[("above", climb.above)])
    with pytest.raises(TypeError, match="must be compiled"):
        tasks.TaskSpec(**kwargs, rewards=(("above", lambda *a: 0.0),))
    with pytest.raises(ValueError, match="identifier"):
        tasks.TaskSpec(**kwargs, rewards=(("not a name", climb.above),))
    with pytest.raises(ValueError, match="duplicate columns"):
        tasks.TaskSpec(**kwargs, rewards=(("above", climb.above), ("above", climb.cable)))
