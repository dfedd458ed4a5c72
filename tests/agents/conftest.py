"""Fixtures of the agents tests: small hyperparameter files derived from the committed ones."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from agents.training import HYPERPARAMS_DIR

# Sizes that make a training run a few hundred steps (everything else as committed).
SMALL = {
    "ppo": {"n_steps": 32, "batch_size": 32, "n_epochs": 2},
    "sac": {"learning_starts": 64, "buffer_size": 2000, "batch_size": 32},
    "tqc": {"learning_starts": 64, "buffer_size": 2000, "batch_size": 32},
}


@pytest.fixture
def small_config(tmp_path: Path):
    """Path of a copy of agents/hyperparams/<algo>.yml with small rollout/buffer sizes."""

    def make(algo: str) -> Path:
        doc = yaml.safe_load((HYPERPARAMS_DIR / f"{algo}.yml").read_text())
        for block in doc.values():
            block.update(SMALL[algo])
        path = tmp_path / f"{algo}-small.yml"
        path.write_text(yaml.safe_dump(doc))
        return path

    return make
