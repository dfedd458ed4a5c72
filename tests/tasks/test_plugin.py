"""A task registered from a file outside the package runs through every face, and the
registry's checks."""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tether_gym
from tether_gym import tasks
from tether_gym.tasks.runtime import TetherTask

REPO = Path(__file__).resolve().parents[2]

# A task of its own: hold the balloon near an altitude on a 3 km cable; a reward per step in
# the band, reported in info as reward_hover; never a success, so it ends by the time limit.
PLUGIN = '''
"""Hover: a plug-in task for the tests (one file, one registry call)."""
from dataclasses import dataclass

from tether_gym.tasks import kernel as K
from tether_gym.tasks.base import TaskConfig
from tether_gym.physics import kernels as pc
from tether_gym.physics.validate import check_range
from tether_gym.physics.kernels import njit
from tether_gym.tasks import TaskSpec, col, register_task


@dataclass(frozen=True)
class HoverConfig(TaskConfig):
    task: str = "hover"
    hover_altitude_m: float = 2500.0
    hover_weight: float = 5.0

    def __post_init__(self):
        super().__post_init__()
        check_range("hover_altitude_m", self.hover_altitude_m, 100.0, 30000.0, unit="m")
        check_range("hover_weight", self.hover_weight, 0.0, 100.0)


PARAMS = K.PARAMS.after(
    "hover parameters", "P_", col("alt", "m", "hover altitude"), col("w", "", "weight")
)
P_ALT, P_W = PARAMS.indices("alt", "w")
EPISODE = K.EPISODE.after("hover episode", "H_", col("in_band", "", "steps in the band"))
(H_IN_BAND,) = EPISODE.indices("in_band")
INFO = K.INFO.after(
    "hover info",
    "J_",
    col("reward_hover", "", "reward in the band"),
    col("in_band", "", "in the band this step", kind="bool"),
)
J_REWARD, J_IN_BAND = INFO.indices("reward_hover", "in_band")


@njit(cache=True)
def potential(tp, d, y, k, e):
    return 1.0 - abs(d[pc.D_Z] - tp[P_ALT]) / tp[P_ALT]


@njit(cache=True)
def judge(tp, d, y, k, e, row):
    here = abs(d[pc.D_Z] - tp[P_ALT]) <= 300.0
    r = tp[P_W] * tp[K.T_INV_N] if here else 0.0
    if here:
        e[H_IN_BAND] += 1.0
    row[J_REWARD] = r
    row[J_IN_BAND] = 1.0 if here else 0.0
    return False, r


SPEC = register_task(
    TaskSpec(
        name="hover",
        env_id="test_plugins/Hover-v1",
        config=HoverConfig,
        potential=potential,
        judge=judge,
        params=PARAMS,
        param_values=lambda task: (task.config.hover_altitude_m, task.config.hover_weight),
        episode=EPISODE,
        info=INFO,
        start_length=lambda config, full_length: 3000.0,
        default_episode_s=600.0,
        doc="Hover near an altitude.",
    ),
    replace=True,
)
'''


def _load_plugin(directory: Path):
    path = directory / "hover_task.py"
    path.write_text(textwrap.dedent(PLUGIN))
    spec = importlib.util.spec_from_file_location("hover_task", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["hover_task"] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    return _load_plugin(tmp_path_factory.mktemp("plugin"))


def test_a_plugin_task_is_known_everywhere(plugin):
    assert "hover" in tasks.task_names() and "test_plugins/Hover-v1" in tasks.env_ids()
    assert tasks.get_task("hover") is plugin.SPEC
    assert tasks.get_task("test_plugins/Hover-v1") is plugin.SPEC
    assert "test_plugins/Hover-v1" in gym.registry
    from agents.base import check_task

    assert check_task("hover") == "hover"


def test_a_plugin_task_runs_through_make(plugin):
    env = gym.make("test_plugins/Hover-v1", hover_altitude_m=3000.0)
    obs, info = env.reset(seed=1)
    assert obs.shape == env.observation_space.shape
    assert "reward_hover" not in info  # a step-only column
    assert abs(info["cable_length_m"] - 3000.0) < 1e-6
    rewards, in_band, steps = [], 0, 0
    trunc = term = False
    while not (term or trunc):
        obs, r, term, trunc, info = env.step(np.array([0.0, -1.0]))
        assert isinstance(info["in_band"], np.bool_)
        assert 0.0 <= info["reward_hover"] <= 5.0 / 60 + 1e-12  # weight / N
        rewards.append(r)
        in_band += bool(info["in_band"])
        steps += 1
    assert trunc and not term and steps == 60 == env.spec.max_episode_steps
    assert in_band > 0, "the balloon never hovered in the band: the test shows nothing"
    t = env.unwrapped.task
    assert t._ep[0, plugin.H_IN_BAND] == in_band
    with pytest.raises(TypeError, match="'target_altitude_m'"):  # deployment's, not hover's
        gym.make("test_plugins/Hover-v1", target_altitude_m=2000.0)
    with pytest.raises(ValueError, match="hover_altitude_m"):
        gym.make("test_plugins/Hover-v1", hover_altitude_m=50.0)


def test_a_plugin_task_in_the_vector_env_and_sb3_adapter_equals_the_single_env(plugin):
    n = 3
    actions = np.random.default_rng(0).uniform(-1, 1, size=(20, n, 2))
    vec = tether_gym.make_vec("hover", n)
    obs_v, _ = vec.reset(seed=10)
    from tether_gym.envs import make_sb3_vec_env

    sb3 = make_sb3_vec_env("hover", n)
    sb3.seed(10)
    obs_s = sb3.reset()
    singles = [gym.make("test_plugins/Hover-v1") for _ in range(n)]
    obs_1 = np.stack([e.reset(seed=10 + i)[0] for i, e in enumerate(singles)])
    assert np.array_equal(obs_v, obs_1) and np.array_equal(obs_s, obs_1)
    for a in actions:
        ov, rv, _tv, _trv, iv = vec.step(a)
        os_, rs, _ds, is_ = sb3.step(a)
        outs = [e.step(a[i]) for i, e in enumerate(singles)]
        assert np.array_equal(ov, np.stack([o[0] for o in outs]))
        assert np.array_equal(rv, [o[1] for o in outs])
        assert np.array_equal(os_, ov)
        assert np.array_equal(rs, rv.astype(np.float32))
        assert np.array_equal(iv["reward_hover"], [o[4]["reward_hover"] for o in outs])
        assert [i["reward_hover"] for i in is_] == [o[4]["reward_hover"] for o in outs]


def test_a_plugin_task_pickles(plugin):
    import pickle

    env = gym.make("test_plugins/Hover-v1")
    env.reset(seed=0)
    env.step(np.zeros(2))
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    a = np.array([0.3, -1.0])
    assert np.array_equal(env.unwrapped.step(a)[0], clone.step(a)[0])


def test_registry_refuses_clashes_and_unknown_names(plugin):
    with pytest.raises(ValueError, match="registered already"):
        tasks.register_task(
            tasks.TaskSpec(**{**plugin.SPEC.__dict__, "_kernels": []})  # a new spec, same name
        )
    with pytest.raises(ValueError, match="built-in"):
        import dataclasses

        tasks.register_task(dataclasses.replace(plugin.SPEC, name="deploy"))
    with pytest.raises(ValueError, match="task must be one of"):
        tasks.get_task("fly")
    with pytest.raises(TypeError, match="task"):
        tasks.get_task(3)
    with pytest.raises(ValueError, match="task must be one of"):
        TetherTask(1, task="fly")
    from tether_gym.envs import make_sb3_vec_env

    with pytest.raises(ValueError, match="hover"):  # the message lists the known tasks
        make_sb3_vec_env("fly", 1)
    with pytest.raises(TypeError, match="njit"):
        import dataclasses

        dataclasses.replace(plugin.SPEC, name="x2", env_id="t/X-v1", judge=lambda *a: 0)


_CHILD = """
import json, sys, importlib.util
import numpy as np
sys.path.insert(0, {repo!r})
spec = importlib.util.spec_from_file_location("hover_task", {path!r})
m = importlib.util.module_from_spec(spec); sys.modules["hover_task"] = m
spec.loader.exec_module(m)
import gymnasium as gym
import tether_gym
from tether_gym.tasks import get_task
e = gym.make("test_plugins/Hover-v1"); e.reset(seed=0); e.step(np.zeros(2))
d = gym.make("tether_gym/Deploy-v2"); d.reset(seed=0); d.step(np.zeros(2))
out = {{}}
for name in ("hover", "deploy"):
    k = get_task(name).kernels
    for f in ("step_serial", "reset_rows"):
        st = getattr(k, f).stats
        out[name + "." + f] = [sum(st.cache_hits.values()), sum(st.cache_misses.values())]
print(json.dumps(out))
"""


def test_a_second_process_loads_the_task_kernels_from_the_cache(plugin, tmp_path):
    """numba's own key of a closure's cache entry pickles its cells, which would miss in every
    process; the tasks' kernels are keyed by their fingerprint instead."""
    code = _CHILD.format(repo=str(REPO), path=plugin.__file__)
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    runs = []
    for _ in range(2):
        out = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=900
        )
        assert out.returncode == 0, out.stderr[-3000:]
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    for key, (hits, misses) in runs[1].items():
        assert hits >= 1 and misses == 0, f"{key} compiled again in a second process: {runs}"


def test_the_fingerprint_follows_the_task_file(plugin, tmp_path):
    from tether_gym.tasks import kernel as _kernel

    a = _kernel._fingerprint(plugin.potential, plugin.judge)
    other = _load_plugin(tmp_path)  # the same source elsewhere: the same key
    assert _kernel._fingerprint(other.potential, other.judge) == a
    path = Path(other.__file__)
    path.write_text(path.read_text().replace("<= 300.0", "<= 301.0"))
    assert _kernel._fingerprint(other.potential, other.judge) != a
    sys.modules["hover_task"] = plugin  # the module the other tests use
    tasks.register_task(plugin.SPEC, replace=True)
