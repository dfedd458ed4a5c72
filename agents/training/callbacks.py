"""The SB3 callbacks of a training run: per-episode info terms, checkpoint selection on the
validation split, checkpoints with the wall times so far, and the progress bar."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.callbacks import (
    BaseCallback,
    CheckpointCallback,
    ProgressBarCallback,
)
from stable_baselines3.common.vec_env import VecNormalize

from agents.evaluation import run_episodes
from agents.policy import PolicyAgent
from tether_gym.envs.batched import defer_sigint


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
            self._save_best(vn, result)
        return result

    @defer_sigint  # a Ctrl-C during the save lands after it: best/ is whole or the old one
    def _save_best(self, vn: VecNormalize | None, result: dict[str, float]) -> None:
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


class CheckpointWithState(CheckpointCallback):
    """CheckpointCallback that also writes the cumulative wall times beside each checkpoint
    (``<prefix>_train_state_<N>_steps.json``) and keeps only the newest replay buffer."""

    def __init__(self, *args, clock, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.clock = clock

    @defer_sigint  # a Ctrl-C during a save lands after it (a zip cut mid-write is no model)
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
