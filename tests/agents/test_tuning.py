"""agents.tuning / scripts/tune_hyperparams.py: the grid, the trial files and the budget."""

from __future__ import annotations

import json

import pytest
import yaml

from agents.tuning import parse_grid, trial_blocks, tune


def test_the_grid_is_parsed_and_checked():
    g = parse_grid(["learning_rate=1e-4,3e-4", "policy_kwargs.log_std_init=-2.5,-1.5"])
    assert g == {"learning_rate": [1e-4, 3e-4], "policy_kwargs.log_std_init": [-2.5, -1.5]}
    for bad in (["learning_rate"], ["=1"], ["learning_rate="], []):
        with pytest.raises(ValueError, match="grid"):
            parse_grid(bad)
    with pytest.raises(ValueError, match="twice"):
        parse_grid(["a=1", "a=2"])


def test_trial_blocks_replace_only_the_grid_keys():
    grid = {"learning_rate": [1e-4, 1e-3], "policy_kwargs.log_std_init": [-2.5]}
    trials = trial_blocks("ppo", "deploy", None, grid)
    base = yaml.safe_load(open("agents/hyperparams/ppo.yml").read())["tether_gym/Deploy-v2"]
    assert [s for s, _ in trials] == [
        {"learning_rate": 1e-4, "policy_kwargs.log_std_init": -2.5},
        {"learning_rate": 1e-3, "policy_kwargs.log_std_init": -2.5},
    ]
    for settings, block in trials:
        assert block["learning_rate"] == settings["learning_rate"]
        # the Zoo's "dict(...)" string is parsed, the one key replaced, the rest kept
        assert block["policy_kwargs"]["log_std_init"] == -2.5
        assert block["policy_kwargs"]["net_arch"] == {"pi": [64, 64], "vf": [64, 64]}
        assert {k: v for k, v in block.items() if k not in ("learning_rate", "policy_kwargs")} == {
            k: v for k, v in base.items() if k not in ("learning_rate", "policy_kwargs")
        }
    with pytest.raises(ValueError, match="no block"):
        trial_blocks("ppo", "station", None, grid)


def test_a_tiny_tuning_run_ranks_its_trials_on_validation(tmp_path, small_config):
    out = tmp_path / "tune"
    doc = tune(
        "ppo",
        "deploy",
        {"learning_rate": [1e-5, 1e-3]},
        config=small_config("ppo"),
        timesteps=128,
        out=out,
        eval_freq=64,
        eval_episodes=1,
        env_overrides={"max_episode_s": 300.0},
        verbose=-1,
    )
    saved = json.loads((out / "tuning.json").read_text())
    assert saved["best"] == doc["best"] and saved["budget"]["trials"] == 2
    scores = [t["score"] for t in doc["trials"]]
    assert scores == sorted(scores, reverse=True) and doc["best"] == doc["trials"][0]["settings"]
    assert doc["budget"]["timesteps"] == sum(t["timesteps"] for t in doc["trials"]) >= 256
    for t in doc["trials"]:
        block = yaml.safe_load(open(t["hyperparams"]).read())["tether_gym/Deploy-v2"]
        assert block["learning_rate"] == t["settings"]["learning_rate"]
        assert (tmp_path / "tune" / f"trial-{t['trial']}" / "model.zip").is_file()
