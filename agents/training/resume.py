"""Resuming a training run: a checkpoint's files, the model and statistics loaded from them, the
wall times recorded with it (and their running total), the earlier segments' validation record,
and the step count a ``learn`` will reach."""

from __future__ import annotations

import json
import math
import re
import time
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecNormalize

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


def resumed_model(cls, resume: str | Path, venv, norm: dict[str, Any] | None, tb, verbose: int):
    """``(model, venv, steps done)`` of a run resumed from ``resume``: the model on ``venv``, the
    VecNormalize statistics (when normalising) and, for off-policy algorithms, the replay
    buffer found beside the checkpoint."""
    model_path, vn_path, rb_path = checkpoint_files(resume)
    if norm is not None:
        if vn_path is None:
            raise FileNotFoundError(f"resume: no VecNormalize statistics beside {model_path}")
        venv = VecNormalize.load(str(vn_path), venv.venv)
        venv.training = True
    model = cls.load(model_path, env=venv, device="cpu", tensorboard_log=tb)
    if hasattr(model, "load_replay_buffer"):
        if rb_path is not None:
            model.load_replay_buffer(rb_path)
        elif verbose:
            print(f"resume: no replay buffer beside {model_path}; starting with an empty one")
    done_steps = int(model.num_timesteps)
    if verbose:
        print(f"resumed {model_path} at {done_steps} steps")
    return model, venv, done_steps


class WallClock:
    """The cumulative wall times of a training run, the earlier segments' (``prior``, the
    resumed checkpoint's :func:`training_state`) included; calling it gives them as recorded
    beside checkpoints and in agent.json's ``training``."""

    def __init__(
        self, prior: dict[str, Any] | None, t_start: float, done_steps: int, resumed: bool
    ) -> None:
        self.prior_train_s = float((prior or {}).get("wall_s", 0.0))
        self.prior_learn_s = float((prior or {}).get("learn_wall_s", 0.0))
        self.segments = [dict(seg) for seg in (prior or {}).get("segments", [])]
        if self.segments and "to" not in self.segments[-1]:  # a checkpoint's state: its steps
            self.segments[-1]["to"] = int(prior.get("timesteps", done_steps))
        self.complete = not resumed or bool(prior and prior.get("complete", True))
        self.t_start = t_start
        self.done_steps = done_steps
        self.t_learn = time.perf_counter()

    def start_learning(self) -> None:
        self.t_learn = time.perf_counter()

    def total_s(self) -> float:
        """The wall time of the whole training so far."""
        return self.prior_train_s + (time.perf_counter() - self.t_start)

    def __call__(self) -> dict[str, Any]:
        now = time.perf_counter()
        return {
            "wall_s": self.prior_train_s + (now - self.t_start),
            "learn_wall_s": self.prior_learn_s + (now - self.t_learn),
            "segments": [*self.segments, {"from": self.done_steps, "wall_s": now - self.t_start}],
            "complete": self.complete,
        }


def resumed_validation(
    out: Path, val_seeds: list[int], val_pcts: list[float], done_steps: int
) -> tuple[float, dict[str, list] | None]:
    """``(best mean return, evaluation history)`` that the earlier segments of a resumed run
    left in ``out`` (``best/agent.json``, ``eval/evaluations.npz``, the history up to
    ``done_steps``), where they validated on the same seeds and percentiles; ``-inf`` and None
    otherwise."""
    best_dir = out / "best"
    best_mean = -np.inf
    history = None
    if (best_dir / "agent.json").is_file():
        v = json.loads((best_dir / "agent.json").read_text()).get("validation")
        if v and v.get("seeds") == val_seeds and v.get("percentiles") == val_pcts:
            best_mean = float(v["mean_return"])  # keep a better best of an earlier segment
    npz = out / "eval" / "evaluations.npz"
    if npz.is_file():  # continue the earlier segments' record
        with np.load(npz) as old:
            same = "seeds" in old and list(old["seeds"]) == val_seeds
            if same and list(old["percentiles"]) == val_pcts:
                upto = old["timesteps"] <= done_steps
                history = {
                    k: list(old[k][upto]) for k in ("timesteps", "results", "successes", "breaks")
                }
    return best_mean, history
