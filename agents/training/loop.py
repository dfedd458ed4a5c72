"""The training run: :func:`train` (or resume), its validation setup and its summary."""

from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.callbacks import CallbackList
from stable_baselines3.common.vec_env import VecNormalize

from agents.base import ENV_IDS, as_tuples, check_task
from agents.constrained import LagrangeCallback, LagrangeConfig, find_lagrangian
from agents.controllers import residual_base
from agents.evaluation import (
    VALIDATION_EPISODES,
    default_percentiles,
    evaluate,
    train_env_seed,
    validation_seeds,
)
from agents.policy import algorithm_class, shipped_policies
from agents.training.callbacks import (
    CheckpointWithState,
    EpisodeInfoCallback,
    PlannedProgressBar,
    ValidationCallback,
)
from agents.training.card import write_model_card
from agents.training.config import (
    agent_params,
    algo_kwargs,
    block_wrappers,
    load_hyperparams,
    normalize_kwargs,
)
from agents.training.envs import make_env, set_initial_action
from agents.training.resume import (
    WallClock,
    planned_steps,
    resumed_model,
    resumed_validation,
    training_state,
)


def tensorboard_available() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


def validation_setup(task: str, eval_kwargs: dict[str, Any]):
    """(percentiles, env kwargs) of the validation: the evaluation winds' percentiles (a tuple
    of them, or the one), each played as its own fixed-wind vector environment."""
    wp = eval_kwargs.get("wind_percentile")
    if isinstance(wp, (list, tuple)):
        pcts = [float(p) for p in wp]
    elif wp is not None and eval_kwargs.get("wind_percentile_range") is None:
        pcts = [float(wp)]
    else:
        pcts = [float(p) for p in default_percentiles(task)]
    kwargs = {
        k: v
        for k, v in eval_kwargs.items()
        if k not in ("wind_percentile", "wind_percentile_range")
    }
    return pcts, kwargs


@dataclasses.dataclass
class RunConfig:
    """A training run's settings: its hyperparameter block with the call's overrides."""

    hp: dict[str, Any]
    n_envs: int
    total: int  # environment steps in all
    env_kwargs: dict[str, Any]
    eval_kwargs: dict[str, Any]  # the validation's (before validation_setup)
    residual: dict[str, Any] | None
    drop: list[str]
    lagrangian: LagrangeConfig | None
    algo_kwargs: dict[str, Any]
    norm: dict[str, Any] | None  # VecNormalize's keyword arguments; None: not normalised


def run_config(
    algo: str,
    task: str,
    config: str | Path | None,
    timesteps: int | None,
    n_envs: int | None,
    env_overrides: dict[str, Any] | None,
) -> RunConfig:
    """The settings of a run: the YAML block of ``algo`` for ``task`` (``config``: another file),
    with ``timesteps``, ``n_envs`` and ``env_overrides`` where given; the residual controller's
    parameters all recorded, so later changes of their defaults do not matter."""
    hp = load_hyperparams(algo, task, config)
    n_envs = int(n_envs or hp.get("n_envs", 1))
    total = int(float(timesteps if timesteps is not None else hp.get("n_timesteps", 100_000)))
    env_kwargs = as_tuples(dict(hp.get("env_kwargs") or {}))
    env_kwargs.update(env_overrides or {})
    eval_kwargs = {**env_kwargs, **as_tuples(dict(hp.get("eval_env_kwargs") or {}))}
    eval_kwargs.update(env_overrides or {})
    residual, drop = block_wrappers(hp)
    lagrangian = (
        LagrangeConfig.from_dict(hp["lagrangian"]) if hp.get("lagrangian") is not None else None
    )
    kwargs = algo_kwargs(hp)
    gamma = float(kwargs.get("gamma", 0.99))
    norm = normalize_kwargs(hp, gamma)
    if residual is not None:  # record every parameter, so later default changes do not matter
        residual["kwargs"] = agent_params(residual_base(residual, task, env_kwargs))
    return RunConfig(
        hp, n_envs, total, env_kwargs, eval_kwargs, residual, drop, lagrangian, kwargs, norm
    )


def run_name(out: Path) -> str:
    """A trained policy's name in the tables: its run folder's (``runs/ppo-deploy-seed3`` ->
    ``ppo-deploy-seed3``); the folder as given where that name is a shipped policy's, so that
    a new run is never shown under the name of the policy it is compared with."""
    return str(out) if out.name in shipped_policies() else out.name


def run_meta(algo: str, task: str, seed: int, cfg: RunConfig, out: Path) -> dict[str, Any]:
    """agent.json's fields known before training: what the policy is and how it was made
    (``recipe``: the hyperparameter block it was trained with)."""
    lagrangian = cfg.lagrangian
    return {
        "name": run_name(out),
        "recipe": f"{algo}{'-lagrangian' if lagrangian is not None else ''}-{task}",
        "algo": algo,
        "task": task,
        "env_id": ENV_IDS[task],
        "env_kwargs": cfg.env_kwargs,
        "drop_observations": cfg.drop,
        "residual_agent": cfg.residual,
        "lagrangian": dataclasses.asdict(lagrangian) if lagrangian is not None else None,
        "seed": seed,
        "env_seed": train_env_seed(int(seed)),
    }


def _check_arguments(seed, eval_episodes) -> None:
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not isinstance(eval_episodes, (int, np.integer)) or eval_episodes < 1:
        raise ValueError(f"eval_episodes must be an integer >= 1, got {eval_episodes!r}")


def _new_model(cls, cfg: RunConfig, venv, seed: int, tb, verbose: int):
    model = cls(
        cfg.hp.get("policy", "MlpPolicy"),
        venv,
        seed=seed,
        verbose=verbose,
        device="cpu",
        tensorboard_log=tb,
        **cfg.algo_kwargs,
    )
    if cfg.hp.get("initial_action") is not None:
        set_initial_action(model, cfg.hp["initial_action"])
    return model


def _checkpoint_callback(
    out: Path, checkpoint_freq: int, cfg: RunConfig, model, clock: WallClock
) -> CheckpointWithState:
    return CheckpointWithState(
        save_freq=max(int(checkpoint_freq) // cfg.n_envs, 1),
        save_path=str(out / "checkpoints"),
        name_prefix="model",
        save_vecnormalize=cfg.norm is not None,
        save_replay_buffer=hasattr(model, "replay_buffer"),
        clock=clock,
    )


def _validation_callback(
    out: Path,
    task: str,
    meta: dict[str, Any],
    validation: tuple[list[float], dict[str, Any], list[int]],
    eval_freq: int,
    n_envs: int,
    resumed_at: int | None,
    verbose: int,
) -> ValidationCallback:
    """The checkpoint selection on ``validation`` (percentiles, env kwargs, seeds); a resumed
    run (``resumed_at``: its step count) keeps the earlier segments' best and record."""
    val_pcts, val_kwargs, val_seeds = validation
    best_mean, history = (
        resumed_validation(out, val_seeds, val_pcts, resumed_at)
        if resumed_at is not None
        else (-np.inf, None)
    )
    return ValidationCallback(
        task,
        meta,
        val_kwargs,
        val_pcts,
        val_seeds,
        max(int(eval_freq) // n_envs, 1),
        out / "best",
        out / "eval",
        best_mean=best_mean,
        history=history,
        verbose=verbose,
    )


def _learn(model, remaining: int, cbs: list, resumed: bool, name: str, bar, verbose: int) -> bool:
    """Run ``learn`` for ``remaining`` steps; True when a KeyboardInterrupt stopped it."""
    interrupted = False
    if remaining > 0:
        try:
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(cbs),
                reset_num_timesteps=not resumed,
                tb_log_name=name,
            )
        except KeyboardInterrupt:
            interrupted = True
            if verbose:
                print(f"interrupted at {model.num_timesteps:,} steps: saving the model as it is")
        finally:
            if bar is not None:
                bar.close()
    return interrupted


def _save_final(
    model,
    venv,
    out: Path,
    meta: dict[str, Any],
    times: dict[str, Any],
    total: int,
    interrupted: bool,
) -> None:
    """model.zip, vecnormalize.pkl and agent.json completed (``meta`` with the steps done of
    ``total``, ``interrupted``, the wall ``times``) in ``out``; closes ``venv``."""
    # The shipped/final folder never holds a replay buffer (checkpoints keep the newest one).
    model.save(out / "model.zip")
    if isinstance(model.get_env(), VecNormalize):
        model.get_env().save(str(out / "vecnormalize.pkl"))
    meta["timesteps"] = int(model.num_timesteps)
    meta["requested_timesteps"] = total
    meta["interrupted"] = interrupted
    layer = find_lagrangian(venv)
    if layer is not None:  # the multiplier's path: (mean episode cost, lambda) per update
        meta["lagrangian"]["final_multiplier"] = layer.multiplier
        meta["lagrangian"]["history"] = layer.history[-50:]
    times["segments"][-1]["to"] = int(model.num_timesteps)
    meta["training"] = times
    (out / "agent.json").write_text(json.dumps(meta, indent=1) + "\n")
    venv.close()


def train(
    algo: str,
    task: str,
    config: str | Path | None = None,
    timesteps: int | None = None,
    seed: int = 0,
    out: str | Path = "runs/train",
    resume: str | Path | None = None,
    n_envs: int | None = None,
    eval_freq: int | None = 10_000,
    eval_episodes: int = VALIDATION_EPISODES,
    checkpoint_freq: int | None = 50_000,
    progress: bool = False,
    env_overrides: dict[str, Any] | None = None,
    card_suite: str | None = "tiny",
    card_env_overrides: dict[str, Any] | None = None,
    command: str | None = None,
    verbose: int = 1,
    callbacks: list | None = None,
) -> dict[str, Any]:
    """Train (or resume) and save ``model.zip``, ``vecnormalize.pkl``, ``agent.json`` and
    ``MODEL_CARD.md`` into ``out``; returns a summary dict (``interrupted`` True when a
    KeyboardInterrupt stopped it: the model is saved as it stands, the card evaluation skipped).

    ``timesteps`` is the total (a resumed run trains what is left of it); ``eval_freq`` and
    ``checkpoint_freq`` count total environment steps (None or 0 disables them);
    ``eval_episodes`` is the number of validation seeds per percentile; ``card_suite`` is the
    evaluation suite of the model card (None skips it), run in the benchmark's evaluation
    conditions (the environment's defaults with gusts) plus ``card_env_overrides``;
    ``callbacks`` are further SB3 callbacks.
    """
    check_task(task)
    _check_arguments(seed, eval_episodes)
    torch.set_num_threads(1)
    t_start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = run_config(algo, task, config, timesteps, n_envs, env_overrides)
    meta = run_meta(algo, task, seed, cfg, out)

    prior = training_state(resume) if resume is not None else None
    venv = make_env(
        task,
        cfg.n_envs,
        cfg.env_kwargs,
        cfg.drop,
        cfg.norm,
        training=True,
        seed=meta["env_seed"],
        residual=cfg.residual,
        lagrangian=cfg.lagrangian,
    )
    cls = algorithm_class(algo)
    tb = str(out / "tensorboard") if tensorboard_available() else None
    if resume is not None:
        model, venv, done_steps = resumed_model(cls, resume, venv, cfg.norm, tb, verbose)
    else:
        model, done_steps = _new_model(cls, cfg, venv, seed, tb, verbose), 0
    remaining = max(cfg.total - done_steps, 0)
    planned = planned_steps(model, done_steps, remaining)
    # Wall times of the earlier segments (resume), so the card covers the whole training.
    clock = WallClock(prior, t_start, done_steps, resumed=resume is not None)

    # agent.json at the start: checkpoints are evaluable while training runs.
    (out / "agent.json").write_text(
        json.dumps({**meta, "timesteps": done_steps, "in_progress": True}, indent=1) + "\n"
    )
    cbs = [EpisodeInfoCallback(), *(callbacks or [])]
    if cfg.lagrangian is not None:
        cbs.append(LagrangeCallback())
    if checkpoint_freq:
        cbs.append(_checkpoint_callback(out, checkpoint_freq, cfg, model, clock))
    val_pcts, val_kwargs = validation_setup(task, cfg.eval_kwargs)
    val_seeds = validation_seeds(int(eval_episodes))
    if eval_freq:
        resumed_at = done_steps if resume is not None else None
        validation = (val_pcts, val_kwargs, val_seeds)
        cbs.append(
            _validation_callback(
                out, task, meta, validation, eval_freq, cfg.n_envs, resumed_at, verbose
            )
        )
    bar = PlannedProgressBar(planned - done_steps) if progress else None
    if bar is not None:
        cbs.append(bar)
    clock.start_learning()
    interrupted = _learn(model, remaining, cbs, resume is not None, f"{algo}-{task}", bar, verbose)
    times = clock()
    learn_s = times["learn_wall_s"]
    _save_final(model, venv, out, meta, times, cfg.total, interrupted)

    card_eval = None
    if card_suite and not interrupted:
        card_eval = evaluate(
            [str(out)], task, suite=card_suite, seed=0, env_kwargs=card_env_overrides
        )
    wall_s = clock.total_s()  # with the card evaluation
    summary = {
        **meta,
        "n_envs": cfg.n_envs,
        "hyperparams": {
            **{k: v for k, v in cfg.hp.items() if k != "env_kwargs"},
            "n_envs": cfg.n_envs,
            "n_timesteps": cfg.total,
        },
        "learn_wall_s": learn_s,
        "wall_s": wall_s,
        "resumed_from": str(resume) if resume else None,
        "command": command,
        "last_eval": last_eval(out / "eval" / "evaluations.npz"),
        "validation_setup": {"percentiles": val_pcts, "seeds": val_seeds} if eval_freq else None,
        "card_eval": card_eval,
        "card_benchmark": not card_env_overrides,
        "out": str(out),
    }
    write_model_card(out / "MODEL_CARD.md", summary)
    return summary


def last_eval(path: Path) -> dict[str, float] | None:
    if not path.is_file():
        return None
    data = np.load(path)
    if data["results"].size == 0:
        return None
    means = data["results"].mean(axis=1)
    best = int(np.argmax(means))
    return {
        "timesteps": int(data["timesteps"][-1]),
        "mean_reward": float(means[-1]),
        "best_timesteps": int(data["timesteps"][best]),
        "best_mean_reward": float(means[best]),
    }
