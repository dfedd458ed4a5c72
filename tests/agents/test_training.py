"""Smoke tests of scripts/train.py's engine: a few hundred steps per algorithm and task, resume;
validation on the validation split, checkpoints and best/ evaluable, interrupted runs saved,
wall times accumulated over resumes, no replay buffer in the final folder."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

import agents
from agents import evaluation
from agents.evaluation import split_seeds, train_env_seed
from agents.training import (
    algo_kwargs,
    checkpoint_files,
    load_hyperparams,
    main,
    planned_steps,
    train,
    training_state,
)

ROOT = Path(__file__).resolve().parents[2]

# Short episodes keep a few hundred steps cheap (deploy: 30 steps of 10 s; retrieve: 20 of 30 s).
SHORT = {"deploy": {"max_episode_s": 300.0}, "retrieve": {"max_episode_s": 600.0}}


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc"])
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
    assert not (out / "replay_buffer.pkl").exists()  # never in the final folder
    # Validation: the validation split's first 2 seeds at every training percentile, each time.
    ev = np.load(out / "eval" / "evaluations.npz")
    pcts = [75.0, 90.0, 95.0] if task == "deploy" else [75.0, 90.0]
    assert list(ev["percentiles"]) == pcts and list(ev["seeds"]) == split_seeds("validation", 2)
    assert ev["results"].shape == (len(ev["timesteps"]), 2 * len(pcts))
    best = json.loads((out / "best" / "agent.json").read_text())
    assert best["validation"]["split"] == "validation"
    assert best["validation"]["mean_return"] == pytest.approx(ev["results"].mean(axis=1).max())
    ckpts = sorted((out / "checkpoints").glob("model_*_steps.zip"))
    assert ckpts, "no checkpoint written"
    _, vn, _ = checkpoint_files(ckpts[0])
    assert vn is not None and vn.is_file()
    state = training_state(ckpts[0])
    assert state["timesteps"] == int(ckpts[0].name.split("_")[1]) and state["wall_s"] > 0
    buffers = sorted((out / "checkpoints").glob("model_replay_buffer_*"))
    if algo in ("sac", "tqc"):  # only the newest checkpoint keeps one, beside it
        assert len(buffers) == 1 and buffers[0].name.endswith(f"_{s['timesteps']}_steps.pkl")
    else:
        assert not buffers

    # Resume from the first checkpoint and continue to 256 steps in total.
    s2 = train(
        algo,
        task,
        config=small_config(algo),
        timesteps=256,
        n_envs=2,
        out=out,
        resume=ckpts[0],
        eval_freq=64,
        eval_episodes=2,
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
    assert meta["env_seed"] == train_env_seed(0) and not meta["interrupted"]
    # The validation record continues the first segment's (up to the checkpoint resumed from).
    ev2 = np.load(out / "eval" / "evaluations.npz")
    before = ev["timesteps"][ev["timesteps"] <= state["timesteps"]]
    assert list(ev2["timesteps"][: before.size]) == list(before)
    assert ev2["timesteps"].size > before.size and ev2["timesteps"][-1] == s2["timesteps"]
    # The wall time covers both segments: the first up to its checkpoint, then this one.
    seg = meta["training"]["segments"]
    assert len(seg) == 2 and seg[0]["to"] == state["timesteps"] == seg[1]["from"]
    assert meta["training"]["wall_s"] == pytest.approx(state["wall_s"] + seg[1]["wall_s"])
    assert meta["training"]["learn_wall_s"] > state["learn_wall_s"]
    assert (
        meta["training"]["complete"]
        and "2 segments together" in (out / "MODEL_CARD.md").read_text()
    )
    library = "sb3-contrib" if algo == "tqc" else "stable-baselines3"
    assert f"| algorithm | {library} {algo.upper()} |" in (out / "MODEL_CARD.md").read_text()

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
    for text in ("PPO", "tether_gym/Deploy-v2", "| seed | 3 (", "wall time", "## Evaluation",
                 "python scripts/train.py --algo ppo", "success"):  # fmt: skip
        assert text in card, text
    assert json.loads((out / "agent.json").read_text())["seed"] == 3


def test_initial_action_sets_the_untrained_mean(tmp_path, small_config):
    """initial_action (here the paper's fast launch, 10 m/s with the valve closed, on a plain
    policy) makes the untrained PPO policy act near it."""
    path = small_config("ppo")
    doc = yaml.safe_load(path.read_text())
    block = doc["tether_gym/Deploy-v2"]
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


def test_checkpoints_and_best_are_evaluable(tmp_path, small_config, capsys):
    out = tmp_path / "run"
    train("ppo", "deploy", config=small_config("ppo"), timesteps=128, n_envs=2, out=out,
          eval_freq=64, eval_episodes=1, checkpoint_freq=64, env_overrides=SHORT["deploy"],
          card_suite=None, verbose=0)  # fmt: skip
    ckpt = sorted((out / "checkpoints").glob("model_*_steps.zip"))[0]
    steps = int(ckpt.name.split("_")[1])
    assert agents.load_policy(ckpt).name == f"run@{steps}"  # the run folder's name
    assert agents.load_policy(out / "best").name == "run@best"
    rc = evaluation.main(["--agent", str(ckpt), str(out / "best"), str(out), "--task", "deploy",
                          "--percentiles", "75", "--suite", "tiny", "--max-episode-s", "300",
                          "--reps", "200", "--quiet"])  # fmt: skip
    assert rc == 0
    table = capsys.readouterr().out
    for name in (f"run@{steps}", "run@best", "run"):
        assert f"| {name} | 75 | 2 |" in table, table


def test_steps_round_up_to_whole_rollouts_and_the_card_says_so(tmp_path, small_config):
    out = tmp_path / "round"
    s = train("ppo", "deploy", config=small_config("ppo"), timesteps=100, n_envs=2, out=out,
              eval_freq=0, checkpoint_freq=0, env_overrides=SHORT["deploy"], card_suite=None,
              progress=True, verbose=0)  # fmt: skip
    # n_steps 32 x 2 envs = rollouts of 64: 100 asked -> 128, the count the bar was told.
    assert s["timesteps"] == 128 and s["requested_timesteps"] == 100
    assert "128 (asked for 100" in (out / "MODEL_CARD.md").read_text()
    model = agents.load_policy(out).model
    assert planned_steps(model, 0, 100) == 128 and planned_steps(model, 64, 0) == 64


def test_an_interrupted_run_saves_its_model(tmp_path, small_config):
    from stable_baselines3.common.callbacks import BaseCallback

    class Interrupt(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps >= 64:
                raise KeyboardInterrupt
            return True

    out = tmp_path / "stop"
    s = train("ppo", "deploy", config=small_config("ppo"), timesteps=10_000, n_envs=2, out=out,
              eval_freq=0, checkpoint_freq=0, env_overrides=SHORT["deploy"], card_suite="tiny",
              verbose=0, callbacks=[Interrupt()])  # fmt: skip
    assert s["interrupted"] and s["card_eval"] is None
    meta = json.loads((out / "agent.json").read_text())
    assert meta["interrupted"] and meta["timesteps"] == 64 and meta["requested_timesteps"] == 10_000
    assert "stopped early" in (out / "MODEL_CARD.md").read_text()
    assert agents.load_policy(out).name == "stop"


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_stops_the_command_line_with_a_saved_model(tmp_path, small_config):
    """Ctrl-C on ``train.py``: exit 130 with the model saved as it stood.

    The child gets SIGINT's default disposition back before it starts: a shell without job
    control starts background jobs (a CI runner's, ``cmd &``) with SIGINT *ignored*, an ignored
    signal survives exec, and Python then installs no KeyboardInterrupt handler, so the signal
    would do nothing (this is what made the test hang in clean-clone CI runs, not a defect of
    the command line: there a user's Ctrl-C reaches a foreground process with the default).
    """
    out = tmp_path / "sigint"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "scripts" / "train.py"), "--algo", "ppo", "--task", "deploy",
         "--config", str(small_config("ppo")), "--timesteps", "1e7", "--n-envs", "2", "--out",
         str(out), "--eval-freq", "0", "--checkpoint-freq", "64", "--env-kwarg",
         "max_episode_s=300", "--verbose", "0"],
        cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    try:
        # Until training has written its first checkpoint (a fresh clone compiles the kernels
        # first: allow for it), so the signal lands inside learn(), where it is handled.
        deadline = time.monotonic() + 900.0
        while not list((out / "checkpoints").glob("model_*_steps.zip")):
            if proc.poll() is not None or time.monotonic() > deadline:
                proc.kill()
                _, err = proc.communicate()
                rc = proc.returncode
                pytest.fail(f"no checkpoint before the signal (rc {rc}): {err[-2000:]}")
            time.sleep(0.5)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "interrupted" in stdout and "Traceback" not in stderr
    meta = json.loads((out / "agent.json").read_text())
    assert meta["interrupted"] and 64 <= meta["timesteps"] < 10_000_000
    assert (out / "model.zip").is_file() and (out / "vecnormalize.pkl").is_file()


def test_cli_rejects_bad_arguments(capsys, tmp_path):
    base = ["--task", "deploy", "--out", str(tmp_path / "x")]
    for argv, text in (
        (["--algo", "a2c", *base], "invalid choice: 'a2c'"),
        (["--algo", "ppo", "--seed", "-1", *base], "--seed"),
        (["--algo", "ppo", "--eval-episodes", "0", *base], "--eval-episodes"),
        (["--algo", "ppo", "--resume", str(tmp_path / "none"), *base], "--resume"),
        (["--algo", "ppo", "--card-suite", "huge", *base], "--card-suite"),
        (["--algo", "ppo", "--env-kwarg", "gusts", *base], "KEY=VALUE"),
    ):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        err = capsys.readouterr().err
        assert exc.value.code == 2 and text in err, (argv, err)
    with pytest.raises(ValueError, match="'ppo', 'sac', 'tqc'"):
        agents.policy.algorithm_class("a2c")


def test_lagrangian_block_trains_with_a_multiplier_and_loads(tmp_path):
    """ppo-lagrangian.yml: the multiplier layer sits inside VecNormalize, moves once per
    rollout from the episodes' cost, and its path is recorded; the policy evaluates as usual."""
    doc = yaml.safe_load((ROOT / "agents" / "hyperparams" / "ppo-lagrangian.yml").read_text())
    block = doc["tether_gym/Deploy-v2"]
    block.update({"n_steps": 32, "batch_size": 32, "n_epochs": 1})
    # A zero cost limit and a threshold every state reaches: lambda must rise.
    block["lagrangian"] = {"cost_limit": 0.0, "lr": 0.1, "max_multiplier": 5.0}
    conf = tmp_path / "lag.yml"
    conf.write_text(yaml.safe_dump(doc))
    out = tmp_path / "lag"
    overrides = {**SHORT["deploy"], "cost_threshold": 1e-6}
    train("ppo", "deploy", config=conf, timesteps=192, n_envs=2, out=out, eval_freq=0,
          checkpoint_freq=0, env_overrides=overrides, card_suite=None, verbose=0)  # fmt: skip
    meta = json.loads((out / "agent.json").read_text())
    assert meta["name"] == "lag" and meta["recipe"] == "ppo-lagrangian-deploy"
    lag = meta["lagrangian"]
    assert lag["cost_limit"] == 0.0 and lag["history"], lag
    costs = [c for c, _ in lag["history"]]
    assert all(c > 0 for c in costs)  # every step costs 1 at this threshold
    assert lag["final_multiplier"] == pytest.approx(min(0.1 * sum(costs), 5.0))
    agent = agents.load_policy(out)
    assert agent.task == "deploy"


def test_a_new_run_is_named_by_its_folder_never_as_a_shipped_policy():
    """A freshly trained policy is labelled by its run folder in the tables; a folder named
    like a shipped policy keeps its path, so the two cannot share a row label."""
    from agents.training.loop import run_name

    assert run_name(Path("runs/ppo-deploy-seed3")) == "ppo-deploy-seed3"
    assert run_name(Path("runs/ppo-deploy")) == str(Path("runs/ppo-deploy"))
