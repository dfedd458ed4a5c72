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
from agents.policy import algorithm_class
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
from agents.training.resume import checkpoint_files, planned_steps, training_state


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
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if not isinstance(eval_episodes, (int, np.integer)) or eval_episodes < 1:
        raise ValueError(f"eval_episodes must be an integer >= 1, got {eval_episodes!r}")
    torch.set_num_threads(1)
    t_start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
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
    env_id = ENV_IDS[task]
    env_seed = train_env_seed(int(seed))
    meta: dict[str, Any] = {
        "name": f"{algo}{'-lagrangian' if lagrangian is not None else ''}-{task}",
        "algo": algo,
        "task": task,
        "env_id": env_id,
        "env_kwargs": env_kwargs,
        "drop_observations": drop,
        "residual_agent": residual,
        "lagrangian": dataclasses.asdict(lagrangian) if lagrangian is not None else None,
        "seed": seed,
        "env_seed": env_seed,
    }

    prior = training_state(resume) if resume is not None else None
    venv = make_env(
        task,
        n_envs,
        env_kwargs,
        drop,
        norm,
        training=True,
        seed=env_seed,
        residual=residual,
        lagrangian=lagrangian,
    )
    cls = algorithm_class(algo)
    tb = str(out / "tensorboard") if tensorboard_available() else None
    if resume is not None:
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
    else:
        model = cls(
            hp.get("policy", "MlpPolicy"),
            venv,
            seed=seed,
            verbose=verbose,
            device="cpu",
            tensorboard_log=tb,
            **kwargs,
        )
        if hp.get("initial_action") is not None:
            set_initial_action(model, hp["initial_action"])
        done_steps = 0
    remaining = max(total - done_steps, 0)
    planned = planned_steps(model, done_steps, remaining)

    # Wall times of the earlier segments (resume), so the card covers the whole training.
    prior_train_s = float((prior or {}).get("wall_s", 0.0))
    prior_learn_s = float((prior or {}).get("learn_wall_s", 0.0))
    segments = [dict(seg) for seg in (prior or {}).get("segments", [])]
    if segments and "to" not in segments[-1]:  # a checkpoint's state: its step count
        segments[-1]["to"] = int(prior.get("timesteps", done_steps))
    complete = resume is None or bool(prior and prior.get("complete", True))
    t_learn = time.perf_counter()

    def clock() -> dict[str, Any]:
        now = time.perf_counter()
        return {
            "wall_s": prior_train_s + (now - t_start),
            "learn_wall_s": prior_learn_s + (now - t_learn),
            "segments": [*segments, {"from": done_steps, "wall_s": now - t_start}],
            "complete": complete,
        }

    # agent.json at the start: checkpoints are evaluable while training runs.
    (out / "agent.json").write_text(
        json.dumps({**meta, "timesteps": done_steps, "in_progress": True}, indent=1) + "\n"
    )
    cbs = [EpisodeInfoCallback(), *(callbacks or [])]
    if lagrangian is not None:
        cbs.append(LagrangeCallback())
    if checkpoint_freq:
        cbs.append(
            CheckpointWithState(
                save_freq=max(int(checkpoint_freq) // n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=norm is not None,
                save_replay_buffer=hasattr(model, "replay_buffer"),
                clock=clock,
            )
        )
    val_pcts, val_kwargs = validation_setup(task, eval_kwargs)
    val_seeds = validation_seeds(int(eval_episodes))
    if eval_freq:
        best_dir = out / "best"
        best_mean = -np.inf
        history = None
        if resume is not None and (best_dir / "agent.json").is_file():
            v = json.loads((best_dir / "agent.json").read_text()).get("validation")
            if v and v.get("seeds") == val_seeds and v.get("percentiles") == val_pcts:
                best_mean = float(v["mean_return"])  # keep a better best of an earlier segment
        npz = out / "eval" / "evaluations.npz"
        if resume is not None and npz.is_file():  # continue the earlier segments' record
            with np.load(npz) as old:
                same = "seeds" in old and list(old["seeds"]) == val_seeds
                if same and list(old["percentiles"]) == val_pcts:
                    upto = old["timesteps"] <= done_steps
                    history = {
                        k: list(old[k][upto])
                        for k in ("timesteps", "results", "successes", "breaks")
                    }
        cbs.append(
            ValidationCallback(
                task,
                meta,
                val_kwargs,
                val_pcts,
                val_seeds,
                max(int(eval_freq) // n_envs, 1),
                best_dir,
                out / "eval",
                best_mean=best_mean,
                history=history,
                verbose=verbose,
            )
        )
    bar = PlannedProgressBar(planned - done_steps) if progress else None
    if bar is not None:
        cbs.append(bar)
    interrupted = False
    t_learn = time.perf_counter()
    if remaining > 0:
        try:
            model.learn(
                total_timesteps=remaining,
                callback=CallbackList(cbs),
                reset_num_timesteps=resume is None,
                tb_log_name=f"{algo}-{task}",
            )
        except KeyboardInterrupt:
            interrupted = True
            if verbose:
                print(f"interrupted at {model.num_timesteps:,} steps: saving the model as it is")
        finally:
            if bar is not None:
                bar.close()
    times = clock()
    learn_s = times["learn_wall_s"]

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

    card_eval = None
    if card_suite and not interrupted:
        card_eval = evaluate(
            [str(out)], task, suite=card_suite, seed=0, env_kwargs=card_env_overrides
        )
    wall_s = prior_train_s + (time.perf_counter() - t_start)  # with the card evaluation
    summary = {
        **meta,
        "n_envs": n_envs,
        "hyperparams": {
            **{k: v for k, v in hp.items() if k != "env_kwargs"},
            "n_envs": n_envs,
            "n_timesteps": total,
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
