"""The training and validation VecEnv chain, and the untrained policy's initial action."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.base import layout_of
from agents.constrained import LagrangeConfig, LagrangianReward
from agents.controllers import residual_base
from agents.wrappers import DropObservations, ResidualActions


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
    from tether_gym.envs import make_sb3_vec_env  # the adapter, imported when used

    venv = make_sb3_vec_env(task, n_envs, **env_kwargs)
    if seed is not None:
        venv.seed(seed)
    venv = VecMonitor(venv, info_keywords=("is_success",))
    if residual is not None:
        venv = ResidualActions(venv, residual_base(residual, task, env_kwargs))
    if drop:
        venv = DropObservations(venv, drop, **layout_of(env_kwargs, task))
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
    a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
    policy = model.policy
    if hasattr(policy, "action_net"):
        layer, bias = policy.action_net, a
    else:
        layer, bias = policy.actor.mu, np.arctanh(np.clip(a, -0.99, 0.99))
    with torch.no_grad():
        layer.bias.copy_(torch.as_tensor(bias, dtype=layer.bias.dtype))
