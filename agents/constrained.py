"""Cost-constrained training: a Lagrange multiplier on the environments' ``info["cost"]``.

The constrained problem is  max_pi J_r(pi)  subject to  J_c(pi) <= d,  with J_c the expected
episode cost (the sum of ``info["cost"]``: 1 in a step whose tension/strength ratio reaches the
task's ``cost_threshold``, so J_c counts overloaded control steps) and d = ``cost_limit``. Its
Lagrangian relaxation trains the policy on the reward r - lambda c while the multiplier does
projected gradient ascent on the constraint violation, once per rollout::

    lambda <- max(0, lambda + lr (mean episode cost of the episodes that ended - d))

(Ray et al. 2019, "Benchmarking Safe Exploration in Deep RL", the PPO-Lagrangian baseline;
lambda is held when no episode ended in the rollout). The multiplier enters the reward before
any reward normalisation, so :class:`LagrangianReward` must sit inside ``VecNormalize``.
Evaluation uses the environment's own reward: lambda only shapes training.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper


@dataclass(frozen=True)
class LagrangeConfig:
    """The multiplier's settings.

    cost_limit: d, the allowed expected episode cost (overloaded control steps per episode).
    lr: the multiplier's step size per rollout (reward units per unit of cost excess).
    initial: lambda at the start of training (reward units per unit of step cost).
    max_multiplier: an upper bound on lambda, so that one bad rollout cannot swamp the reward.
    """

    cost_limit: float = 5.0
    lr: float = 0.05
    initial: float = 0.0
    max_multiplier: float = 100.0

    def __post_init__(self) -> None:
        for name, low in (("cost_limit", 0.0), ("lr", 0.0), ("initial", 0.0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"lagrangian {name} must be a number >= {low}, got {value!r}")
            if not (math.isfinite(value) and value >= low):
                raise ValueError(f"lagrangian {name} must be finite and >= {low}, got {value!r}")
        m = self.max_multiplier
        if isinstance(m, bool) or not isinstance(m, (int, float)) or not m > 0 or m == math.inf:
            raise ValueError(f"lagrangian max_multiplier must be finite and > 0, got {m!r}")
        if self.initial > m:
            raise ValueError(f"lagrangian initial ({self.initial}) exceeds max_multiplier ({m})")

    @classmethod
    def from_dict(cls, value: dict | None) -> LagrangeConfig:
        """From a hyperparameter block's ``lagrangian`` mapping (unknown keys raise)."""
        value = dict(value or {})
        known = {"cost_limit", "lr", "initial", "max_multiplier"}
        unknown = sorted(set(value) - known)
        if unknown:
            raise ValueError(
                f"lagrangian: unknown keys {unknown}; expected some of {sorted(known)}"
            )
        return cls(**{k: float(v) for k, v in value.items()})


class LagrangianReward(VecEnvWrapper):
    """Subtracts lambda x ``info["cost"]`` from every reward and keeps each episode's cost.

    ``update()`` moves lambda from the episodes that ended since the last update (the callback
    below calls it at the end of every rollout). ``info["lagrange_multiplier"]`` reports lambda.
    """

    def __init__(self, venv: VecEnv, config: LagrangeConfig | None = None) -> None:
        super().__init__(venv)
        self.config = config or LagrangeConfig()
        self.multiplier = float(self.config.initial)
        self._running = np.zeros(self.num_envs)
        self._ended: list[float] = []
        self.history: list[tuple[float, float]] = []  # (mean episode cost, lambda after)

    def reset(self):
        self._running[:] = 0.0
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        costs = np.array([float(info.get("cost", 0.0)) for info in infos])
        if not np.all(np.isfinite(costs)):
            raise ValueError(f"info['cost'] must be finite, got {costs}")
        self._running += costs
        for i in np.flatnonzero(dones):
            self._ended.append(float(self._running[i]))
            self._running[i] = 0.0
        for info in infos:
            info["lagrange_multiplier"] = self.multiplier
        return obs, rewards - self.multiplier * costs, dones, infos

    def update(self) -> float | None:
        """One ascent step on lambda; returns the mean episode cost used (None: none ended)."""
        if not self._ended:
            return None
        mean_cost = float(np.mean(self._ended))
        self._ended.clear()
        c = self.config
        step = self.multiplier + c.lr * (mean_cost - c.cost_limit)
        self.multiplier = float(min(max(step, 0.0), c.max_multiplier))
        self.history.append((mean_cost, self.multiplier))
        return mean_cost


def find_lagrangian(venv: VecEnv) -> LagrangianReward | None:
    """The :class:`LagrangianReward` layer of a wrapped VecEnv, if any."""
    env = venv
    while env is not None:
        if isinstance(env, LagrangianReward):
            return env
        env = getattr(env, "venv", None)
    return None


class LagrangeCallback(BaseCallback):
    """Updates the multiplier after every rollout and logs it (``lagrangian/multiplier``)."""

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        layer = find_lagrangian(self.training_env)
        if layer is None:
            raise RuntimeError("LagrangeCallback: the training env has no LagrangianReward layer")
        mean_cost = layer.update()
        self.logger.record("lagrangian/multiplier", layer.multiplier)
        if mean_cost is not None:
            self.logger.record("lagrangian/episode_cost", mean_cost)
