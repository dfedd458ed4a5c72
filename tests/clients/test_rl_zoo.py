"""RL Baselines3 Zoo trains and replays the project's own hyperparameter files as they are."""

from __future__ import annotations

import pytest
import yaml

pytestmark = pytest.mark.clients

# Only the sizes change (a few hundred steps); env_kwargs, env_wrapper, normalize as committed.
SMALL = {
    "ppo": ["n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"],
    "sac": ["n_envs:2", "learning_starts:64", "buffer_size:1000", "batch_size:32"],
}


@pytest.fixture(scope="module")
def zoo_train(tmp_path_factory):
    """``zoo_train(run_python, root, algo, env_id)`` -> (log folder, run folder); each
    configuration trains once per module."""
    done: dict[tuple[str, str], tuple] = {}

    def train(run_python, root, algo: str, env_id: str):
        if (algo, env_id) not in done:
            tmp = tmp_path_factory.mktemp(f"zoo-{algo}")
            logs = tmp / "logs"
            conf = root / "agents" / "hyperparams" / f"{algo}.yml"
            run_python(
                ["-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages",
                 "tether_gym", "--conf-file", str(conf), "-n", "256", "-f", str(logs),
                 "--eval-freq", "-1", "--seed", "0", "--device", "cpu", "-params",
                 *SMALL[algo]],
                cwd=tmp,
            )  # fmt: skip
            done[algo, env_id] = (logs, logs / algo / f"{env_id.replace('/', '-')}_1")
        return done[algo, env_id]

    return train


@pytest.mark.parametrize(
    "algo, env_id",
    [("ppo", "tether_gym/Deploy-v2"), ("ppo", "tether_gym/Retrieve-v2"),
     ("sac", "tether_gym/Deploy-v2")],
)  # fmt: skip
def test_train_with_the_committed_file(zoo_train, run_python, root, algo, env_id):
    from stable_baselines3 import PPO, SAC

    _, run = zoo_train(run_python, root, algo, env_id)
    name = env_id.replace("/", "-")
    model_zip = run / f"{name}.zip"
    assert model_zip.is_file(), sorted(p.name for p in run.iterdir())
    assert (run / name / "vecnormalize.pkl").is_file()
    config = yaml.unsafe_load((run / name / "config.yml").read_text())
    wrappers = [next(iter(w)) for w in dict(config)["env_wrapper"]]
    expected = ["agents.wrappers.DropObservationsWrapper"]
    if algo == "ppo":
        expected.insert(0, "agents.wrappers.ResidualActionsWrapper")
    assert wrappers == expected
    model = {"ppo": PPO, "sac": SAC}[algo].load(model_zip, device="cpu")
    assert model.observation_space.shape == (22,)  # time_left dropped by the wrapper
    assert model.num_timesteps >= 256


def test_enjoy_replays_the_trained_agent(zoo_train, run_python, root, tmp_path):
    logs, _ = zoo_train(run_python, root, "ppo", "tether_gym/Deploy-v2")
    out = run_python(
        ["-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "tether_gym/Deploy-v2",
         "--gym-packages", "tether_gym", "-f", str(logs), "--exp-id", "1", "-n", "70",
         "--no-render", "--deterministic", "--device", "cpu", "--env-kwargs",
         "max_episode_s:300"],
        cwd=tmp_path,
    ).stdout  # fmt: skip
    assert "Loading running average" in out  # the VecNormalize statistics
    lengths = [line for line in out.splitlines() if line.startswith("Episode Length")]
    assert lengths and all(line.split()[-1] == "30" for line in lengths), out[-2000:]


def test_record_video_after_importing_tether_gym(zoo_train, run_python, root, tmp_path):
    """rl_zoo3.record_video has no --gym-packages: import tether_gym, then run the module."""
    logs, _ = zoo_train(run_python, root, "ppo", "tether_gym/Deploy-v2")
    launcher = (
        "import runpy, sys, tether_gym; sys.argv[0] = 'record_video'; "
        "runpy.run_module('rl_zoo3.record_video', run_name='__main__')"
    )
    run_python(
        ["-c", launcher, "--algo", "ppo", "--env", "tether_gym/Deploy-v2", "-f", str(logs),
         "--exp-id", "1", "-n", "20", "--deterministic", "-o", str(tmp_path / "videos")],
        cwd=tmp_path,
    )  # fmt: skip
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
