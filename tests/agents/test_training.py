"""Smoke tests of scripts/train.py's engine: a few hundred steps per algorithm and task, resume."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import agents
from agents.training import algo_kwargs, checkpoint_files, load_hyperparams, main, train

# Short episodes keep a few hundred steps cheap (deploy: 30 steps of 10 s; retrieve: 20 of 30 s).
SHORT = {"deploy": {"max_episode_s": 300.0}, "retrieve": {"max_episode_s": 600.0}}


@pytest.mark.parametrize("algo", ["ppo", "sac"])
@pytest.mark.parametrize("task", ["deploy", "retrieve"])
def test_a_few_hundred_steps_then_resume(tmp_path, small_config, algo, task):
    out = tmp_path / "run"
    s = train(
        algo,
        task,
        config=small_config(algo),
        timesteps=128,
        n_envs=2,
        out=out,
        eval_freq=64,
        eval_episodes=2,
        checkpoint_freq=64,
        env_overrides=SHORT[task],
        card_suite=None,
        verbose=0,
    )
    assert s["timesteps"] >= 128
    for name in ("model.zip", "vecnormalize.pkl", "agent.json", "MODEL_CARD.md"):
        assert (out / name).is_file(), name
    assert (out / "eval" / "evaluations.npz").is_file()
    ckpts = sorted((out / "checkpoints").glob("model_*_steps.zip"))
    assert ckpts, "no checkpoint written"
    _, vn, _ = checkpoint_files(ckpts[0])
    assert vn is not None and vn.is_file()

    # Resume from the first checkpoint and continue to 256 steps in total.
    s2 = train(
        algo,
        task,
        config=small_config(algo),
        timesteps=256,
        n_envs=2,
        out=out,
        resume=ckpts[0],
        eval_freq=0,
        checkpoint_freq=0,
        env_overrides=SHORT[task],
        card_suite=None,
        verbose=0,
    )
    assert s2["timesteps"] >= 256
    assert s2["resumed_from"] == str(ckpts[0])
    meta = json.loads((out / "agent.json").read_text())
    assert meta["algo"] == algo and meta["task"] == task and meta["timesteps"] == s2["timesteps"]
    assert "time_left" in meta["drop_observations"]

    # The result loads as an agent acting on raw observations.
    agent = agents.make_agent(str(out), task)
    obs = np.zeros(len(agent.obs_names), dtype=np.float32)
    a = agent.act(obs)
    assert a.shape == (2,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1.0)


def test_cli_writes_a_model_card_with_an_evaluation(tmp_path, small_config):
    out = tmp_path / "cli"
    rc = main(
        [
            "--algo", "ppo", "--task", "deploy", "--config", str(small_config("ppo")),
            "--timesteps", "128", "--n-envs", "2", "--out", str(out), "--eval-freq", "0",
            "--checkpoint-freq", "0", "--env-kwarg", "max_episode_s=300", "--seed", "3",
            "--verbose", "0",
        ]
    )  # fmt: skip
    assert rc == 0
    card = (out / "MODEL_CARD.md").read_text()
    for text in ("PPO", "tether_gym/Deploy-v1", "| seed | 3 |", "wall time", "## Evaluation",
                 "python scripts/train.py --algo ppo", "success"):  # fmt: skip
        assert text in card, text
    assert json.loads((out / "agent.json").read_text())["seed"] == 3


def test_initial_action_sets_the_untrained_mean(tmp_path, small_config):
    """initial_action (here the paper's fast launch, 10 m/s with the valve closed, on a plain
    policy) makes the untrained PPO policy act near it."""
    path = small_config("ppo")
    doc = yaml.safe_load(path.read_text())
    block = doc["tether_gym/Deploy-v1"]
    block["env_wrapper"] = [w for w in block["env_wrapper"] if "Residual" not in str(w)]
    block["initial_action"] = [0.667, -1.0]
    path.write_text(yaml.safe_dump(doc))
    assert load_hyperparams("ppo", "deploy", path)["initial_action"][0] == pytest.approx(
        10 / 15, abs=1e-3
    )
    out = tmp_path / "init"
    train("ppo", "deploy", config=path, timesteps=1, n_envs=1, out=out,
          eval_freq=0, checkpoint_freq=0, env_overrides=SHORT["deploy"], card_suite=None,
          verbose=0)  # fmt: skip
    # One rollout of 32 steps is trained; the mean action stays near the initial one.
    agent = agents.load_policy(out)
    a = agent.act(np.zeros(len(agent.obs_names), dtype=np.float32))
    assert a[0] == pytest.approx(10 / 15, abs=0.15) and a[1] < -0.7


def test_zoo_strings_are_parsed():
    kw = algo_kwargs(
        {"policy_kwargs": "dict(net_arch=[8, 8], activation_fn=nn.ReLU)", "learning_rate":
         "lin_1e-3", "n_envs": 4, "buffer_size": 1e4}
    )  # fmt: skip
    assert kw["policy_kwargs"]["net_arch"] == [8, 8]
    assert kw["learning_rate"](0.5) == pytest.approx(5e-4)
    assert kw["buffer_size"] == 10_000 and "n_envs" not in kw


def test_residual_actions_add_the_base_controllers_action():
    """With a zero policy action the residual wrapper acts exactly as its base controller."""
    from agents.wrappers import ResidualActions
    from tether_gym.envs import make_sb3_vec_env

    base = agents.make_agent("constant-fast", "retrieve")
    venv = ResidualActions(make_sb3_vec_env("retrieve", 2), base)
    venv.seed(0)
    venv.reset()
    _, _, _, infos = venv.step(np.zeros((2, 2), dtype=np.float32))
    for info in infos:
        assert info["vent_rate_kgps"] == pytest.approx(1.0)  # the 20 % valving has started
    _, _, _, infos = venv.step(np.array([[0.0, -2.0], [0.2, 0.0]], dtype=np.float32))
    assert infos[0]["vent_rate_kgps"] == 0.0  # 1 - 2 clipped: valve closed
    assert infos[1]["vent_rate_kgps"] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="stateless"):
        ResidualActions(make_sb3_vec_env("retrieve", 1), agents.make_agent("random", "retrieve"))


def test_committed_retrieval_policy_config_is_residual(tmp_path, small_config):
    out = tmp_path / "res"
    train("ppo", "retrieve", config=small_config("ppo"), timesteps=1, n_envs=1, out=out,
          eval_freq=0, checkpoint_freq=0, env_overrides=SHORT["retrieve"], card_suite=None,
          verbose=0)  # fmt: skip
    meta = json.loads((out / "agent.json").read_text())
    assert meta["residual_agent"]["name"] == "tension-limited"
    assert meta["residual_agent"]["kwargs"]["set_fraction"] == pytest.approx(0.6)
    agent = agents.load_policy(out)
    assert agent.base is not None and agent.base.name == "tension-limited"
