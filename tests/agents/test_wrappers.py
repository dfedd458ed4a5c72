"""The Gymnasium wrappers that the hyperparameter files name in ``env_wrapper`` (RL Zoo's key)
act as the VecEnv wrappers that ``agents.training`` builds from the same entries."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import yaml

import agents
import tether_gym  # noqa: F401
from agents.base import make_layout
from agents.training import HYPERPARAMS_DIR, OWN_KEYS, block_wrappers, load_hyperparams
from agents.wrappers import (
    DropObservations,
    DropObservationsWrapper,
    ResidualActions,
    ResidualActionsWrapper,
    observation_layout,
)
from tether_gym.envs import make_sb3_vec_env, observation_names

FAST = {"max_episode_s": 100.0, "initial_cable_length_m": 5000.0}


def test_observation_layout_from_the_size():
    for n in (1, 3, 7):
        for pct in (False, True):
            space = gym.spaces.Box(-1, 1, (len(observation_names(n, pct)),))
            assert observation_layout(space) == (n, pct)
    with pytest.raises(ValueError):
        observation_layout(gym.spaces.Box(-1, 1, (19,)))


@pytest.mark.parametrize("task, env_id", [("deploy", "tether_gym/Deploy-v2"),
                                          ("retrieve", "tether_gym/Retrieve-v2")])  # fmt: skip
def test_gymnasium_wrappers_act_as_the_vec_wrappers(task, env_id):
    single = DropObservationsWrapper(
        ResidualActionsWrapper(gym.make(env_id, **FAST)), ["time_left"]
    )
    assert single.observation_space.shape == (22,)
    base = agents.make_agent("tension-limited", task)
    vec = DropObservations(ResidualActions(make_sb3_vec_env(task, 1, **FAST), base), ["time_left"])
    vec.seed(3)
    np.testing.assert_array_equal(vec.reset()[0], single.reset(seed=3)[0])
    rng = np.random.default_rng(0)
    for t in range(12):  # across the 10-step episode's end
        a = rng.uniform(-0.3, 0.3, 2).astype(np.float32)
        obs, reward, done, infos = vec.step(a[None, :])
        o, r, te, tr, info = single.step(a)
        assert info["winch_rate_mps"] == infos[0]["winch_rate_mps"], t
        assert r == pytest.approx(float(reward[0]), rel=1e-6), t
        if te or tr:
            assert done[0]
            np.testing.assert_array_equal(infos[0]["terminal_observation"], o)
            o, _ = single.reset()
        np.testing.assert_array_equal(obs[0], o, err_msg=f"step {t}")
    with pytest.raises(ValueError, match="stateless"):
        ResidualActionsWrapper(gym.make(env_id), base="random")
    with pytest.raises(ValueError, match="unknown"):
        DropObservationsWrapper(gym.make(env_id), ["no_such_component"])


def test_zero_residual_is_the_base_controller():
    env = ResidualActionsWrapper(gym.make("tether_gym/Retrieve-v2", **FAST), base="constant-fast")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert info["vent_rate_kgps"] == pytest.approx(1.0)  # the 20 % valving has started
    _, _, _, _, info = env.step(np.array([0.0, -2.0], np.float32))
    assert info["vent_rate_kgps"] == 0.0  # 1 - 2 clipped: the valve closed


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc"])
def test_committed_files_hold_only_rl_zoo_keys(algo):
    """RL Zoo passes every key it does not know to the algorithm (a TypeError), so the files
    hold only the Zoo's own keys and the algorithm's arguments."""
    import inspect

    from agents.policy import algorithm_class

    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper"}
    algo_args = set(inspect.signature(algorithm_class(algo).__init__).parameters)
    doc = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
    for env_id, block in doc.items():
        extra = set(block) - zoo_keys - algo_args
        assert not extra, f"{algo}.yml {env_id}: keys RL Zoo does not know: {sorted(extra)}"
        assert set(block) & set(OWN_KEYS) <= zoo_keys
        residual, drop = block_wrappers(block)
        assert drop == ["time_left"]
        assert (residual is not None) == (algo in ("ppo", "tqc"))  # sac.yml: plain SAC


def test_block_wrappers_reads_both_spellings_and_checks_the_order():
    hp = load_hyperparams("ppo", "deploy")
    assert block_wrappers(hp) == ({"name": "tension-limited", "kwargs": {}}, ["time_left"])
    legacy = {"residual_agent": "tension-limited", "drop_observations": ["time_left"]}
    assert block_wrappers(legacy) == block_wrappers(hp)
    with pytest.raises(ValueError, match="not both"):
        block_wrappers({**hp, **legacy})
    with pytest.raises(ValueError, match="before"):
        block_wrappers({"env_wrapper": list(reversed(hp["env_wrapper"]))})
    with pytest.raises(ValueError, match="rl_zoo3"):
        block_wrappers({"env_wrapper": ["gymnasium.wrappers.ClipAction"]})


@pytest.mark.parametrize(
    "name",
    [
        "ppo-plain",
        "ppo-residual-tuned",
        "ppo-lagrangian",
        "sac-residual",
        "ppo-station",
        "ppo-station-goal",
    ],
)
def test_the_baseline_variants_files_are_well_formed(name):
    """Each variant YAML: its blocks hold RL Zoo's keys and the algorithm's arguments (plus
    ``lagrangian`` for scripts/train.py), and its wrappers are the ones its header says."""
    import inspect

    from agents.policy import algorithm_class

    zoo_keys = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "env_wrapper"}
    algo = name.split("-")[0]
    algo_args = set(inspect.signature(algorithm_class(algo).__init__).parameters)
    doc = yaml.safe_load((HYPERPARAMS_DIR / f"{name}.yml").read_text())
    assert doc
    for env_id, block in doc.items():
        extra = set(block) - zoo_keys - algo_args - {"lagrangian", "initial_action"}
        assert not extra, f"{name}.yml {env_id}: unknown keys {sorted(extra)}"
        residual, drop = block_wrappers(block)
        assert drop == ["time_left"]
        expected = {
            "ppo-plain": None,
            "ppo-residual-tuned": "tension-limited-tuned",
            "ppo-lagrangian": "tension-limited",
            "sac-residual": "tension-limited",
            "ppo-station": None,
            "ppo-station-goal": None,
        }[name]
        assert (residual or {}).get("name") == expected, (env_id, residual)


def test_a_residual_on_the_tuned_controller_records_its_parameters():
    """The tuned controller takes **kwargs: its parameters (from tuned_controllers.json) are
    still recorded, so a policy trained on it keeps its base if the file is re-tuned."""
    from agents.registry import make_agent
    from agents.rule_based import tuned_parameters
    from agents.training import agent_params

    for task in ("deploy", "retrieve"):
        got = agent_params(make_agent("tension-limited-tuned", task))
        want = tuned_parameters(task)
        assert {k: got[k] for k in want} == want, (task, got)
        assert agent_params(make_agent("tension-limited-tuned", task, **got)) == got


def test_the_gymnasium_wrappers_read_the_goal_offset_from_the_environment():
    """With ``observe_goal`` the size no longer tells the layout (14 + 3N + 1 is also the
    percentile's): the wrappers read the task's options."""
    from agents.wrappers import env_layout

    env = gym.make("tether_gym/Station-v2", observe_goal=True, **FAST)
    assert env_layout(env) == make_layout(observe_goal=True)
    dropped = DropObservationsWrapper(env, drop=["time_left"])
    obs, info = dropped.reset(seed=0)
    names = [n for n in observation_names(3, False, True) if n != "time_left"]
    assert obs.shape == (len(names),) and names[-1] == "goal_offset"
    assert obs[-1] == pytest.approx((info["altitude_m"] - info["goal_altitude_m"]) / 30_480.0)
