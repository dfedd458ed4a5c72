"""Train PPO, SAC or TQC on ``Deploy-v2`` / ``Retrieve-v2`` (the engine of ``scripts/train.py``).

Hyperparameters come from YAML files in RL Baselines3 Zoo's layout (``agents/hyperparams/
ppo.yml``, ``sac.yml``): one block per environment id with ``n_envs``, ``n_timesteps``,
``policy``, ``normalize`` (bool or VecNormalize's keyword arguments), ``env_kwargs``,
``policy_kwargs`` (a dict or the Zoo's ``"dict(...)"`` string) and the algorithm's own keyword
arguments (``learning_rate`` may be the Zoo's ``lin_3e-4``), and the Zoo's ``env_wrapper``
with the two wrappers of :mod:`agents.wrappers`, innermost first::

    env_wrapper:
      - agents.wrappers.ResidualActionsWrapper: {base: tension-limited}
      - agents.wrappers.DropObservationsWrapper: {drop: [time_left]}

(residual policy learning on a rule-based controller, ``base_kwargs`` for its constructor; the
observation components the policy does not see, by name). The committed files hold only keys
that RL Baselines3 Zoo knows, so ``python -m rl_zoo3.train --conf-file agents/hyperparams/
ppo.yml`` trains the same configurations (on one Gymnasium environment per worker, with the
Gymnasium wrappers); here the entries become the batched simulator's VecEnv wrappers
(``ResidualActions``, ``DropObservations``), which act identically.

Keys that only this module reads (a file with them is not a valid Zoo file): ``eval_env_kwargs``
(merged over ``env_kwargs`` for the periodic evaluation), ``initial_action`` (the untrained
policy's mean action, set through the output layer's bias, so exploration starts near a
sensible winch rate instead of a standing winch and a half-open valve), and the older spellings
of the wrappers, ``drop_observations`` (a list of names) and ``residual_agent`` (a rule-based
agent, by name or as ``{name: ..., kwargs: {...}}``).

Training runs on the batched simulator (``make_sb3_vec_env``) wrapped in VecMonitor and, with
``normalize``, VecNormalize, its sub-environments seeded from the train split of
:mod:`agents.evaluation` (training seed s: ``s * 10,000 + i``). Every ``eval_freq`` steps the
policy (with frozen copies of the normalisation statistics) plays the validation split's first
``eval_episodes`` seeds at every validation percentile (the training winds' percentiles; the
same paired episodes every time), and the best mean return so far is kept in ``OUT/best``
(model.zip, vecnormalize.pkl, agent.json: evaluable as it is). Checkpoints (model +
VecNormalize statistics, and for SAC the replay buffer, only the newest one kept, in its own
``model_replay_buffer_<N>_steps.pkl``) go to ``OUT/checkpoints`` with the wall time so far in
``model_train_state_<N>_steps.json``; per-episode info terms go to the SB3 logger under
``episode/``. ``OUT`` receives ``model.zip``, ``vecnormalize.pkl``, ``agent.json`` (written at the
start, completed at the end) and ``MODEL_CARD.md``, also when training is interrupted
(KeyboardInterrupt / SIGINT: the model as it stands is saved, marked ``interrupted``); never a
replay buffer. After ``--resume`` the wall times are those of all segments together. PPO trains
whole rollouts (``n_steps * n_envs``), so it may pass the requested step count by up to one
rollout; the progress bar's total is the count it will reach.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.base import ENV_IDS, TASKS, as_tuples, check_task, parse_env_kwargs
from agents.constrained import LagrangeCallback, LagrangeConfig, LagrangianReward, find_lagrangian
from agents.controllers import residual_base
from agents.evaluation import (
    SUITES,
    VALIDATION_EPISODES,
    default_percentiles,
    run_episodes,
    train_env_seed,
    validation_seeds,
)
from agents.policy import ALGOS, PolicyAgent, algorithm_class, policy_files
from agents.wrappers import DropObservations, ResidualActions

HYPERPARAMS_DIR = Path(__file__).resolve().parent / "hyperparams"
OWN_KEYS = (
    "n_envs",
    "n_timesteps",
    "policy",
    "normalize",
    "env_kwargs",
    "env_wrapper",
    "eval_env_kwargs",
    "drop_observations",
    "initial_action",
    "residual_agent",
    "lagrangian",
)


# ---------------------------------------------------------------------------- config
def _linear_schedule(initial: float):
    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial

    return schedule


def load_hyperparams(algo: str, task: str, config: str | Path | None = None) -> dict[str, Any]:
    """The YAML block for the task's environment id (a copy; Zoo strings left unparsed)."""
    check_task(task)
    path = Path(config) if config is not None else HYPERPARAMS_DIR / f"{algo}.yml"
    doc = yaml.safe_load(path.read_text())
    env_id = ENV_IDS[task]
    if env_id not in doc:
        raise KeyError(f"{path}: no block for {env_id!r} (blocks: {sorted(doc)})")
    return dict(doc[env_id])


def algo_kwargs(hp: dict[str, Any]) -> dict[str, Any]:
    """The algorithm's keyword arguments of a hyperparameter block, Zoo strings parsed."""
    import torch

    kw = {k: v for k, v in hp.items() if k not in OWN_KEYS}
    for key in ("learning_rate", "clip_range"):
        v = kw.get(key)
        if isinstance(v, str) and v.startswith("lin_"):
            kw[key] = _linear_schedule(float(v.removeprefix("lin_")))
    pk = kw.get("policy_kwargs")
    if isinstance(pk, str):
        kw["policy_kwargs"] = eval(pk, {"__builtins__": {}}, {"dict": dict, "nn": torch.nn})
    for key in ("buffer_size", "learning_starts", "batch_size", "n_steps", "train_freq"):
        if isinstance(kw.get(key), float):
            kw[key] = int(kw[key])
    return kw


def normalize_kwargs(hp: dict[str, Any], gamma: float) -> dict[str, Any] | None:
    norm = hp.get("normalize", False)
    if isinstance(norm, str):
        norm = eval(norm, {"__builtins__": {}}, {"dict": dict})
    if norm is False or norm is None:
        return None
    kw = {"gamma": gamma}
    if isinstance(norm, dict):
        kw.update(norm)
    return kw


# ---------------------------------------------------------------------------- envs
def make_env(
    task: str,
    n_envs: int,
    env_kwargs: dict[str, Any],
    drop: list[str],
    norm_kwargs: dict[str, Any] | None,
    training: bool = True,
    seed: int | None = None,
    residual: dict[str, Any] | None = None,
    lagrangian: LagrangeConfig | None = None,
):
    """make_sb3_vec_env -> VecMonitor -> ResidualActions (with ``residual``) ->
    DropObservations -> LagrangianReward (training with ``lagrangian``) -> VecNormalize (when
    normalising). VecMonitor sits below the Lagrangian layer, so the logged episode returns are
    the environment's own."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from tether_gym.envs import make_sb3_vec_env

    venv = make_sb3_vec_env(task, n_envs, **env_kwargs)
    if seed is not None:
        venv.seed(seed)
    venv = VecMonitor(venv, info_keywords=("is_success",))
    if residual is not None:
        venv = ResidualActions(venv, residual_base(residual, task, env_kwargs))
    if drop:
        venv = DropObservations(
            venv,
            drop,
            int(env_kwargs.get("n_links", 3)),
            bool(env_kwargs.get("observe_wind_percentile", False)),
        )
    if lagrangian is not None and training:
        venv = LagrangianReward(venv, lagrangian)
    if norm_kwargs is not None:
        kw = dict(norm_kwargs)
        if not training:
            kw["norm_reward"] = False
        venv = VecNormalize(venv, training=training, **kw)
    return venv


def set_initial_action(model, action) -> None:
    """Make the untrained policy's mean action ``action`` (in [-1, 1]^2): the output layer's
    bias (PPO: the Gaussian mean; SAC: the pre-tanh mean, so atanh of it)."""
    import torch

    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    policy = model.policy
    if hasattr(policy, "action_net"):
        layer, bias = policy.action_net, a
    else:
        layer, bias = policy.actor.mu, np.arctanh(np.clip(a, -0.99, 0.99))
    with torch.no_grad():
        layer.bias.copy_(torch.as_tensor(bias, dtype=layer.bias.dtype))


_WRAPPERS = {
    "agents.wrappers.ResidualActionsWrapper": "residual",
    "agents.wrappers.DropObservationsWrapper": "drop",
}


def wrapper_entries(value) -> list[tuple[str, dict[str, Any]]]:
    """RL Zoo's ``env_wrapper`` (a "module.Class" string, a ``{"module.Class": kwargs}`` dict
    or a list of them, innermost first) as ``[(name, kwargs), ...]``."""
    if value is None:
        return []
    items = value if isinstance(value, list) else [value]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            ((name, kwargs),) = item.items()
            out.append((str(name), dict(kwargs or {})))
        else:
            raise ValueError(
                f"env_wrapper: expected 'module.Class' or {{'module.Class': kwargs}}, got {item!r}"
            )
    return out


def block_wrappers(hp: dict[str, Any]) -> tuple[dict[str, Any] | None, list[str]]:
    """``(residual spec or None, dropped observation names)`` of a hyperparameter block, from
    its ``env_wrapper`` entries or the older ``residual_agent`` / ``drop_observations`` keys."""
    residual = residual_spec(hp.get("residual_agent"))
    drop = list(hp.get("drop_observations") or [])
    entries = wrapper_entries(hp.get("env_wrapper"))
    if entries and (residual is not None or drop):
        raise ValueError("give env_wrapper or residual_agent/drop_observations, not both")
    seen: list[str] = []
    for name, kwargs in entries:
        kind = _WRAPPERS.get(name)
        if kind is None:
            raise ValueError(
                f"env_wrapper {name!r}: agents.training builds only {sorted(_WRAPPERS)} (on the "
                "batched simulator); train other wrappers with python -m rl_zoo3.train"
            )
        if kind in seen:
            raise ValueError(f"env_wrapper: {name} given twice")
        if kind == "residual" and "drop" in seen:
            raise ValueError(
                "env_wrapper: ResidualActionsWrapper must come before DropObservationsWrapper "
                "(its controller reads the full observation)"
            )
        seen.append(kind)
        if kind == "residual":
            unknown = set(kwargs) - {"base", "base_kwargs"}
            if unknown:
                raise ValueError(f"ResidualActionsWrapper: unknown argument(s) {sorted(unknown)}")
            residual = {
                "name": kwargs.get("base", "tension-limited"),
                "kwargs": dict(kwargs.get("base_kwargs") or {}),
            }
        else:
            unknown = set(kwargs) - {"drop"}
            if unknown:
                raise ValueError(f"DropObservationsWrapper: unknown argument(s) {sorted(unknown)}")
            drop = list(kwargs.get("drop", ["time_left"]))
    return residual, drop


def residual_spec(value) -> dict[str, Any] | None:
    """``residual_agent`` of a hyperparameter block as ``{"name": ..., "kwargs": {...}}``."""
    if value is None:
        return None
    if isinstance(value, str):
        return {"name": value, "kwargs": {}}
    return {"name": value["name"], "kwargs": dict(value.get("kwargs") or {})}


def agent_params(agent) -> dict[str, Any]:
    """A rule-based agent's constructor parameters (beyond task and layout) as set."""
    import inspect

    skip = {"self", "task", "n_links", "observe_wind_percentile"}
    names: list[str] = []
    for cls in type(agent).__mro__:  # a subclass taking **kwargs (the tuned controller)
        init = cls.__dict__.get("__init__")  # passes them on: read its bases' names too
        if init is None:
            continue
        for n, prm in inspect.signature(init).parameters.items():
            if prm.kind in (prm.POSITIONAL_OR_KEYWORD, prm.KEYWORD_ONLY) and n not in names:
                names.append(n)
    return {n: getattr(agent, n) for n in names if n not in skip and hasattr(agent, n)}


# ---------------------------------------------------------------------------- callbacks
def _callbacks():
    """Callback classes (defined lazily: stable-baselines3 imports torch)."""
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CheckpointCallback,
        ProgressBarCallback,
    )

    class EpisodeInfoCallback(BaseCallback):
        """Log per-episode info terms: cost sum, peak tension ratio (episodes that did not
        break), success, breaks, helium vented."""

        def _on_training_start(self) -> None:
            self._cost = np.zeros(self.training_env.num_envs)

        def _on_step(self) -> bool:
            infos = self.locals["infos"]
            dones = self.locals["dones"]
            for i, info in enumerate(infos):
                self._cost[i] += float(info.get("cost", 0.0))
                if not dones[i]:
                    continue
                rec = self.logger.record_mean
                rec("episode/cost_sum", self._cost[i])
                if not info["broken"]:  # a breaking step's ratio says only that it broke
                    rec("episode/peak_tension_ratio", float(info["episode_peak_tension_ratio"]))
                rec("episode/is_success", float(info["is_success"]))
                rec("episode/broken", float(info["broken"]))
                rec("episode/helium_vented_kg", float(info["helium_vented_kg"]))
                rec("episode/final_altitude_km", float(info["altitude_m"]) / 1000.0)
                rec("episode/final_cable_km", float(info["cable_length_m"]) / 1000.0)
                self._cost[i] = 0.0
            return True

    class ValidationCallback(BaseCallback):
        """Checkpoint selection on the validation split: every ``eval_freq`` calls the policy
        (deterministic, frozen normalisation statistics) plays ``seeds`` at every percentile of
        ``percentiles`` (paired: the same episodes every time); the best mean return is saved to
        ``best_dir`` as an evaluable policy folder; ``log_path/evaluations.npz`` keeps every
        evaluation (``timesteps``, ``results`` returns, ``successes``, ``breaks``)."""

        def __init__(
            self,
            task,
            meta,
            env_kwargs,
            percentiles,
            seeds,
            eval_freq,
            best_dir,
            log_path,
            best_mean=-np.inf,
            history=None,
            verbose=0,
        ) -> None:
            super().__init__(verbose)
            self.task, self.meta, self.env_kwargs = task, meta, env_kwargs
            self.percentiles, self.seeds = list(percentiles), list(seeds)
            self.eval_freq = eval_freq
            self.best_dir, self.log_path = Path(best_dir), Path(log_path)
            self.best_mean_reward = float(best_mean)
            keys = ("timesteps", "results", "successes", "breaks")
            self.history: dict[str, list] = {k: list((history or {}).get(k, [])) for k in keys}

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.validate()
            return True

        def validate(self) -> dict[str, float]:
            from stable_baselines3.common.vec_env import VecNormalize

            env = self.model.get_env()
            vn = env if isinstance(env, VecNormalize) else None
            agent = PolicyAgent.from_model(self.model, self.meta, vn)
            eps = []
            for p in self.percentiles:
                eps += run_episodes(lambda: agent, self.task, p, self.seeds, self.env_kwargs)
            ret = np.array([e["return"] for e in eps])
            succ = np.array([e["success"] for e in eps], dtype=float)
            brk = np.array([e["broken"] for e in eps], dtype=float)
            h = self.history
            h["timesteps"].append(self.num_timesteps)
            h["results"].append(ret)
            h["successes"].append(succ)
            h["breaks"].append(brk)
            self.log_path.mkdir(parents=True, exist_ok=True)
            np.savez(
                self.log_path / "evaluations.npz",
                percentiles=self.percentiles,
                seeds=self.seeds,
                **{k: np.array(v) for k, v in h.items()},
            )
            result = {
                "mean_return": float(ret.mean()),
                "success_rate": float(succ.mean()),
                "break_rate": float(brk.mean()),
                "n_episodes": int(ret.size),
            }
            self.logger.record("eval/mean_reward", result["mean_return"])
            self.logger.record("eval/success_rate", result["success_rate"])
            self.logger.record("eval/break_rate", result["break_rate"])
            if self.verbose:
                print(
                    f"validation at {self.num_timesteps:,} steps: return "
                    f"{result['mean_return']:.2f}, success {result['success_rate']:.0%}, "
                    f"breaks {result['break_rate']:.0%} ({ret.size} episodes)"
                )
            if result["mean_return"] > self.best_mean_reward:
                self.best_mean_reward = result["mean_return"]
                self.best_dir.mkdir(parents=True, exist_ok=True)
                self.model.save(self.best_dir / "model.zip")
                if vn is not None:
                    vn.save(str(self.best_dir / "vecnormalize.pkl"))
                validation = {
                    **result,
                    "percentiles": self.percentiles,
                    "seeds": self.seeds,
                    "split": "validation",
                }
                doc = {**self.meta, "timesteps": int(self.num_timesteps), "validation": validation}
                (self.best_dir / "agent.json").write_text(json.dumps(doc, indent=1) + "\n")
            return result

    class CheckpointWithState(CheckpointCallback):
        """CheckpointCallback that also writes the cumulative wall times beside each checkpoint
        (``<prefix>_train_state_<N>_steps.json``) and keeps only the newest replay buffer."""

        def __init__(self, *args, clock, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            self.clock = clock

        def _on_step(self) -> bool:
            cont = super()._on_step()
            if self.n_calls % self.save_freq == 0:
                state = {"timesteps": int(self.num_timesteps), **self.clock()}
                path = Path(self._checkpoint_path("train_state_", extension="json"))
                path.write_text(json.dumps(state, indent=1) + "\n")
                if self.save_replay_buffer:
                    newest = Path(self._checkpoint_path("replay_buffer_", extension="pkl"))
                    for old in Path(self.save_path).glob(f"{self.name_prefix}_replay_buffer_*"):
                        if old != newest:
                            old.unlink()
            return cont

    class PlannedProgressBar(ProgressBarCallback):
        """SB3's progress bar with the step count training will actually reach as its total
        (PPO rounds up to whole rollouts)."""

        def __init__(self, total: int) -> None:
            super().__init__()
            self.planned = int(total)

        def _on_training_start(self) -> None:
            import warnings

            from stable_baselines3.common import callbacks as sb3_callbacks

            with warnings.catch_warnings():  # tqdm.rich calls itself experimental
                warnings.simplefilter("ignore")
                self.pbar = sb3_callbacks.tqdm(total=self.planned)

        def close(self) -> None:
            if getattr(self, "pbar", None) is not None:
                self.pbar.refresh()
                self.pbar.close()
                self.pbar = None

        def _on_training_end(self) -> None:
            self.close()

    return EpisodeInfoCallback, ValidationCallback, CheckpointWithState, PlannedProgressBar


def _tensorboard_available() -> bool:
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return False
    return True


# ---------------------------------------------------------------------------- resume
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


# ---------------------------------------------------------------------------- train
def _validation_setup(task: str, eval_kwargs: dict[str, Any]):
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
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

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
    tb = str(out / "tensorboard") if _tensorboard_available() else None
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
    EpisodeInfo, Validation, Checkpoint, ProgressBar = _callbacks()
    cbs = [EpisodeInfo(), *(callbacks or [])]
    if lagrangian is not None:
        cbs.append(LagrangeCallback())
    if checkpoint_freq:
        cbs.append(
            Checkpoint(
                save_freq=max(int(checkpoint_freq) // n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix="model",
                save_vecnormalize=norm is not None,
                save_replay_buffer=hasattr(model, "replay_buffer"),
                clock=clock,
            )
        )
    val_pcts, val_kwargs = _validation_setup(task, eval_kwargs)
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
            Validation(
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
    bar = ProgressBar(planned - done_steps) if progress else None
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
        from agents.evaluation import evaluate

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
        "last_eval": _last_eval(out / "eval" / "evaluations.npz"),
        "validation_setup": {"percentiles": val_pcts, "seeds": val_seeds} if eval_freq else None,
        "card_eval": card_eval,
        "card_benchmark": not card_env_overrides,
        "out": str(out),
    }
    write_model_card(out / "MODEL_CARD.md", summary)
    return summary


def _last_eval(path: Path) -> dict[str, float] | None:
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


def write_model_card(path: Path, s: dict[str, Any]) -> None:
    """MODEL_CARD.md: algorithm, environment, timesteps, seed, wall time, evaluation, command."""
    from agents.evaluation import format_table

    lines = [
        f"# {s['name']}: {s['algo'].upper()} on {s['env_id']}",
        "",
        "| field | value |",
        "| --- | --- |",
        f"| algorithm | {'sb3-contrib' if s['algo'] == 'tqc' else 'stable-baselines3'} "
        f"{s['algo'].upper()} |",
        f"| environment | `{s['env_id']}` |",
        f"| training env_kwargs | `{json.dumps(s['env_kwargs'])}` |",
        f"| observations dropped | {', '.join(s['drop_observations']) or 'none'} |",
        f"| residual on | {_residual_text(s.get('residual_agent'))} |",
        f"| timesteps | {_steps_text(s)} |",
        f"| parallel envs | {s['n_envs']} |",
        f"| seed | {s['seed']} (environments seeded from {s.get('env_seed', s['seed']):,}, "
        "train split) |",
        f"| wall time | {_wall_text(s)} |",
    ]
    if s.get("resumed_from"):
        lines.append(f"| resumed from | `{s['resumed_from']}` |")
    if s.get("interrupted"):
        lines.append(
            f"| stopped early | interrupted at {s['timesteps']:,} of "
            f"{s.get('requested_timesteps', 0):,} steps; this is the model as it stood |"
        )
    lines += [
        "",
        "## Hyperparameters",
        "",
        "```yaml",
        yaml.safe_dump(_plain(s["hyperparams"]), sort_keys=True).rstrip(),
        "```",
    ]
    if s.get("last_eval"):
        e = s["last_eval"]
        v = s.get("validation_setup") or {}
        pcts = ", ".join(f"p{p:g}" for p in v.get("percentiles", []))
        seeds = v.get("seeds", [])
        where = (
            f"the validation split's seeds {seeds[0]:,}-{seeds[-1]:,} ({len(seeds)} per "
            f"percentile, at {pcts}; the same paired episodes every time)"
            if seeds
            else "fixed seeds"
        )
        lines += [
            "",
            "## Evaluation during training (checkpoint selection)",
            "",
            f"On {where}, with the training env_kwargs: mean return {e['mean_reward']:.1f} at "
            f"{e['timesteps']:,} steps (best {e['best_mean_reward']:.1f} at "
            f"{e['best_timesteps']:,}; that model is in `best/` of the training folder).",
        ]
    if s.get("card_eval"):
        doc = s["card_eval"]
        lines += [
            "",
            "## Evaluation",
            "",
            f"`agents.evaluation`, suite `{doc['suite']}` (seeds {doc['seeds']}), env_kwargs "
            f"`{json.dumps(doc['env_kwargs'])}`"
            + (" (the benchmark's conditions):" if s.get("card_benchmark", True) else ":"),
            "",
            format_table(doc),
        ]
    lines += ["", "## Command", "", "```", s.get("command") or "(called from Python)", "```", ""]
    path.write_text("\n".join(lines))


def _steps_text(s: dict[str, Any]) -> str:
    done, asked = s["timesteps"], s.get("requested_timesteps")
    if asked is None or asked == done or s.get("interrupted"):
        return f"{done:,}"
    return f"{done:,} (asked for {asked:,}; {s['algo'].upper()} trains whole rollouts)"


def _wall_text(s: dict[str, Any]) -> str:
    text = (
        f"{s['wall_s'] / 60:.1f} min ({s['learn_wall_s'] / 60:.1f} min learning) on one CPU thread"
    )
    segments = (s.get("training") or {}).get("segments", [])
    if len(segments) > 1:
        text += f", {len(segments)} segments together (resumed)"
    if not (s.get("training") or {}).get("complete", True):
        text += "; at least: the segments before the resume did not record their wall time"
    return text


def _residual_text(spec) -> str:
    if not spec:
        return "nothing (the policy's action is the action)"
    return f"`{spec['name']}` {json.dumps(spec['kwargs'])} (action = base + policy, clipped)"


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, float) and math.isinf(v):
        return str(v)
    return v


# ---------------------------------------------------------------------------- CLI
def _nonnegative_int(text: str) -> int:
    from agents.evaluation.cli import nonnegative_int as parse

    return parse(text)


def _positive_int(text: str) -> int:
    import argparse

    v = _nonnegative_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def main(argv: list[str] | None = None) -> int:
    """The command line; returns 0, or 130 when interrupted (the model saved as it stood)."""
    import argparse

    ap = argparse.ArgumentParser(
        description="Train PPO, SAC or TQC on tether_gym's Deploy-v2 / Retrieve-v2."
    )
    ap.add_argument(
        "--algo",
        choices=ALGOS,
        required=True,
        help="algorithm: stable-baselines3 PPO / SAC, or sb3-contrib TQC",
    )
    ap.add_argument("--task", choices=TASKS, required=True)
    ap.add_argument(
        "--config", type=Path, help="hyperparameter YAML (default agents/hyperparams/ALGO.yml)"
    )
    ap.add_argument(
        "--timesteps", type=float, help="total environment steps (default: the YAML's n_timesteps)"
    )
    ap.add_argument(
        "--seed",
        type=_nonnegative_int,
        default=0,
        help="training seed (the model's; environments from the train split, seed * 10,000)",
    )
    ap.add_argument("--out", type=Path, help="output folder (default runs/ALGO-TASK)")
    ap.add_argument("--resume", type=Path, help="checkpoint zip or training folder to continue")
    ap.add_argument("--n-envs", type=int, help="parallel environments (default: the YAML's n_envs)")
    ap.add_argument(
        "--eval-freq", type=int, default=10_000, help="evaluate every N steps (0: never)"
    )
    ap.add_argument(
        "--eval-episodes",
        type=_positive_int,
        default=VALIDATION_EPISODES,
        help="validation seeds per wind percentile for checkpoint selection (paired, fixed)",
    )
    ap.add_argument(
        "--checkpoint-freq", type=int, default=50_000, help="checkpoint every N steps (0: never)"
    )
    ap.add_argument(
        "--env-kwarg",
        action="append",
        metavar="KEY=VALUE",
        help="override an env kwarg (repeatable)",
    )
    ap.add_argument(
        "--card-suite",
        default="tiny",
        choices=(*SUITES, "none"),
        help="evaluation suite of the model card ('none' skips it)",
    )
    ap.add_argument("--progress", action="store_true", help="show SB3's progress bar")
    ap.add_argument("--verbose", type=int, default=1)
    args = ap.parse_args(argv)
    command = "python scripts/train.py " + " ".join(sys.argv[1:] if argv is None else argv)
    if args.timesteps is not None and not args.timesteps >= 1:
        ap.error(f"--timesteps must be >= 1, got {args.timesteps:g}")
    if args.resume is not None and not args.resume.exists():
        ap.error(f"--resume: no checkpoint zip or training folder at {args.resume}")
    try:
        overrides = parse_env_kwargs(args.env_kwarg)
    except ValueError as err:
        ap.error(str(err))
    s = train(
        args.algo,
        args.task,
        config=args.config,
        timesteps=None if args.timesteps is None else int(args.timesteps),
        seed=args.seed,
        out=args.out or Path("runs") / f"{args.algo}-{args.task}",
        resume=args.resume,
        n_envs=args.n_envs,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        progress=args.progress,
        env_overrides=overrides,
        card_suite=None if args.card_suite == "none" else args.card_suite,
        card_env_overrides={k: v for k, v in overrides.items() if k == "max_episode_s"} or None,
        command=command,
        verbose=args.verbose,
    )
    wall = s["wall_s"] / 60
    print(f"saved {s['out']}/model.zip after {s['timesteps']:,} steps, wall {wall:.1f} min")
    if s.get("interrupted"):
        print("interrupted: the model above is the one as it stood (see agent.json, MODEL_CARD.md)")
        return 130
    if s.get("card_eval"):
        from agents.evaluation import format_table

        print(format_table(s["card_eval"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
