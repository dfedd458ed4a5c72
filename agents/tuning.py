"""Hyperparameter tuning within a stated budget: a grid over a hyperparameter file's keys.

Each trial is the file's block for the task with some keys replaced (``learning_rate=3e-4``,
``policy_kwargs.log_std_init=-1.5``: a dotted key reaches into a dict, or into the Zoo's
``"dict(...)"`` string, which is parsed first), trained with :func:`agents.training.train` for
the same number of steps and the same training seed, and scored as checkpoint selection scores:
the best mean return on the validation seeds (every percentile the block trains on, the same
seeds in every trial). The test split is never used, so a tuned setting can still be reported
on the test suite. The budget is what the command says it is: ``trials x timesteps`` steps
(plus the validation episodes), written with the wall time into ``OUT/tuning.json`` with
every trial's score, its YAML and its folder, best first.

A grid rather than a sampler (RL Zoo's Optuna): with a few trials of ~1 M steps each, what
a 2-core machine affords, a small grid over the two or three settings that matter is easier to
read and to repeat than a TPE search, and it states its budget exactly.
"""

from __future__ import annotations

import itertools
import json
import time
from pathlib import Path
from typing import Any

import yaml

from agents.base import ENV_IDS
from agents.training import HYPERPARAMS_DIR, algo_kwargs, train


def _value(text: str) -> Any:
    """A YAML scalar, with numbers such as ``1e-4`` read as floats (YAML 1.1 reads a string)."""
    v = yaml.safe_load(text)
    if isinstance(v, str):
        try:
            return float(v)
        except ValueError:
            return v
    return v


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    """``["key=v1,v2", ...]`` as ``{key: [v1, v2]}`` (values read as YAML scalars, numbers as
    numbers)."""
    grid: dict[str, list[Any]] = {}
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        if not sep or not key or not values.strip():
            raise ValueError(f"grid: expected KEY=V1[,V2...], got {item!r}")
        if key in grid:
            raise ValueError(f"grid: key {key!r} given twice")
        grid[key] = [_value(v) for v in values.split(",") if v.strip()]
    if not grid:
        raise ValueError("grid: at least one KEY=V1[,V2...] is needed")
    return grid


def _set(block: dict[str, Any], key: str, value: Any) -> None:
    head, dot, rest = key.partition(".")
    if not dot:
        block[head] = value
        return
    sub = block.get(head)
    if head == "policy_kwargs":
        sub = algo_kwargs({"policy_kwargs": sub}).get("policy_kwargs") if sub else {}
    if sub is None:
        sub = {}
    if not isinstance(sub, dict):
        raise ValueError(f"grid: {head!r} is not a mapping, cannot set {key!r}")
    sub = dict(sub)
    _set(sub, rest, value)
    block[head] = sub


def trial_blocks(
    algo: str, task: str, config: str | Path | None, grid: dict[str, list[Any]]
) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """``(settings, block)`` for every point of the grid, in the grid's order."""
    path = Path(config) if config is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    doc = yaml.safe_load(path.read_text())
    env_id = ENV_IDS[task]
    if env_id not in doc:
        raise ValueError(f"{path} has no block for {env_id}")
    keys = list(grid)
    out = []
    for values in itertools.product(*(grid[k] for k in keys)):
        block = json.loads(json.dumps(doc[env_id]))  # a deep copy of plain YAML data
        settings = dict(zip(keys, values, strict=True))
        for k, v in settings.items():
            _set(block, k, v)
        out.append((settings, block))
    return out


def tune(
    algo: str,
    task: str,
    grid: dict[str, list[Any]],
    config: str | Path | None = None,
    timesteps: int | None = None,
    seed: int = 0,
    out: str | Path = "runs/tune",
    eval_freq: int = 50_000,
    eval_episodes: int | None = None,
    env_overrides: dict[str, Any] | None = None,
    command: str | None = None,
    verbose: int = 0,
) -> dict[str, Any]:
    """Train every grid point (``OUT/trial-<i>``), score it on the validation seeds and write
    ``OUT/tuning.json``; returns that document (trials best first)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    blocks = trial_blocks(algo, task, config, grid)
    t0 = time.perf_counter()
    trials = []
    for i, (settings, block) in enumerate(blocks):
        folder = out / f"trial-{i}"
        folder.mkdir(parents=True, exist_ok=True)
        yml = folder / "hyperparams.yml"
        yml.write_text(yaml.safe_dump({ENV_IDS[task]: block}, sort_keys=False))
        kw: dict[str, Any] = {} if eval_episodes is None else {"eval_episodes": eval_episodes}
        s = train(
            algo,
            task,
            config=yml,
            timesteps=timesteps,
            seed=seed,
            out=folder,
            eval_freq=eval_freq,
            checkpoint_freq=0,
            env_overrides=env_overrides,
            card_suite=None,
            verbose=verbose,
            **kw,
        )
        last = s.get("last_eval") or {}
        trials.append(
            {
                "trial": i,
                "settings": settings,
                "score": last.get("best_mean_reward"),
                "best_timesteps": last.get("best_timesteps"),
                "final_score": last.get("mean_reward"),
                "timesteps": s["timesteps"],
                "wall_s": s["wall_s"],
                "folder": str(folder),
                "hyperparams": str(yml),
            }
        )
        if verbose >= 0:
            print(f"trial {i} {settings}: validation {last.get('best_mean_reward')}", flush=True)
    if any(t["score"] is None for t in trials):
        raise ValueError("a trial has no validation score (eval_freq must be > 0)")
    ranked = sorted(trials, key=lambda t: -t["score"])
    doc = {
        "algo": algo,
        "task": task,
        "config": str(config) if config is not None else f"{algo}.yml",
        "grid": grid,
        "seed": seed,
        "budget": {
            "trials": len(trials),
            "timesteps_per_trial": trials[0]["timesteps"],
            "timesteps": sum(t["timesteps"] for t in trials),
            "wall_s": time.perf_counter() - t0,
        },
        "score": "best mean validation return (checkpoint selection's)",
        "best": ranked[0]["settings"],
        "trials": ranked,
        "command": command,
    }
    (out / "tuning.json").write_text(json.dumps(doc, indent=1) + "\n")
    return doc
