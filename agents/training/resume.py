"""Resuming a training run: a checkpoint's files, the wall times recorded with it, and the
step count a ``learn`` will reach."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any

from agents.policy import policy_files


def checkpoint_files(path: str | Path) -> tuple[Path, Path | None, Path | None]:
    """(model zip, VecNormalize pickle or None, replay buffer or None) of a checkpoint.

    ``path`` is a CheckpointCallback zip (``model_1000_steps.zip``, whose statistics are
    ``model_vecnormalize_1000_steps.pkl``) or a folder written by this module (``model.zip``,
    ``vecnormalize.pkl``).
    """
    try:
        files = policy_files(path)
    except FileNotFoundError as err:
        raise FileNotFoundError(f"resume: {err}") from err
    return files.model, files.vecnormalize, files.replay_buffer


def training_state(path: str | Path) -> dict[str, Any] | None:
    """The cumulative wall times recorded with a checkpoint (its ``..._train_state_<N>_steps
    .json``) or a training folder (its agent.json's ``training``); None where not recorded."""
    p = Path(path)
    if p.is_dir():
        meta = p / "agent.json"
        if meta.is_file():
            return json.loads(meta.read_text()).get("training")
        return None
    m = re.fullmatch(r"(.*)_(\d+)_steps\.zip", p.name)
    if m:
        state = p.with_name(f"{m.group(1)}_train_state_{m.group(2)}_steps.json")
        if state.is_file():
            return json.loads(state.read_text())
    return None


def planned_steps(model, done: int, remaining: int) -> int:
    """The step count a ``learn`` of ``remaining`` steps from ``done`` ends at: PPO collects
    whole rollouts of ``n_steps * n_envs``, off-policy algorithms ``train_freq`` vector steps."""
    if remaining <= 0:
        return done
    if hasattr(model, "n_steps") and not hasattr(model, "replay_buffer"):
        chunk = int(model.n_steps) * int(model.n_envs)
    else:
        tf = getattr(model, "train_freq", None)
        freq = int(getattr(tf, "frequency", 1)) if tf is not None else 1
        unit = str(getattr(getattr(tf, "unit", None), "value", "step"))
        chunk = int(model.n_envs) * (freq if unit == "step" else 1)
    return done + math.ceil(remaining / chunk) * chunk
