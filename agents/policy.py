"""Trained stable-baselines3 policies as agents: ``load_policy("ppo-deploy")``.

A policy folder (what ``scripts/train.py`` writes into ``--out``, and what ships under
``agents/policies/<algo>-<task>/``) holds ``model.zip`` (the SB3 model), ``vecnormalize.pkl``
(observation normalisation statistics; optional), ``agent.json`` (algorithm, task, environment
keyword arguments, dropped observation components, the base controller of a residual policy)
and ``MODEL_CARD.md``.
"""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent
from agents.wrappers import kept_indices

POLICY_DIR = Path(__file__).resolve().parent / "policies"


def algorithm_class(algo: str):
    from stable_baselines3 import PPO, SAC

    algos = {"ppo": PPO, "sac": SAC}
    if algo not in algos:
        raise ValueError(f"algo must be one of {tuple(algos)}, got {algo!r}")
    return algos[algo]


def shipped_policies() -> list[str]:
    """Names of the policies shipped under ``agents/policies/``."""
    if not POLICY_DIR.is_dir():
        return []
    return sorted(p.name for p in POLICY_DIR.iterdir() if (p / "model.zip").is_file())


def resolve_policy_dir(name_or_path: str | Path) -> Path:
    """A shipped policy's folder by name, or a folder (or its model.zip) by path."""
    path = Path(name_or_path)
    if path.suffix == ".zip" and path.is_file():
        path = path.parent
    if (path / "model.zip").is_file():
        return path
    shipped = POLICY_DIR / str(name_or_path)
    if (shipped / "model.zip").is_file():
        return shipped
    raise FileNotFoundError(
        f"no policy {str(name_or_path)!r}: neither a folder with model.zip nor a shipped policy "
        f"(shipped: {shipped_policies()})"
    )


class PolicyAgent(Agent):
    """A trained SB3 policy acting on raw observations (normalised internally, deterministic).

    A residual policy (``residual_agent`` in agent.json) adds its action to its base
    controller's action on the same raw observation, as in training.

    Args:
        path: the policy folder (``model.zip``, ``agent.json``, optional ``vecnormalize.pkl``).
        deterministic: use the policy's mean action (default) instead of sampling.
    """

    stateless = True

    def __init__(self, path: str | Path, deterministic: bool = True) -> None:
        self.path = resolve_policy_dir(path)
        meta = json.loads((self.path / "agent.json").read_text())
        self.meta: dict[str, Any] = meta
        env_kwargs = meta.get("env_kwargs", {})
        super().__init__(
            meta["task"],
            int(env_kwargs.get("n_links", 3)),
            bool(env_kwargs.get("observe_wind_percentile", False)),
        )
        self.name = meta.get("name", self.path.name)
        self.algo = meta["algo"]
        self.deterministic = deterministic
        self.keep = kept_indices(
            meta.get("drop_observations", []), self.n_links, self.observe_wind_percentile
        )
        self.model = algorithm_class(self.algo).load(self.path / "model.zip", device="cpu")
        self.base = None
        residual = meta.get("residual_agent")
        if residual:
            from agents.training import residual_base

            self.base = residual_base(residual, self.task, env_kwargs)
        self.vecnormalize = None
        vn = self.path / "vecnormalize.pkl"
        if vn.is_file():
            with vn.open("rb") as fh:
                self.vecnormalize = pickle.load(fh)
            self.vecnormalize.training = False

    def _prepare(self, observations: np.ndarray) -> np.ndarray:
        obs = self._check_obs(observations).astype(np.float32)[..., self.keep]
        if self.vecnormalize is not None:
            obs = self.vecnormalize.normalize_obs(obs)
        return obs

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self.act_batch(np.asarray(observation)[None, :])[0]

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        action, _ = self.model.predict(
            self._prepare(observations), deterministic=self.deterministic
        )
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        if self.base is not None:
            action = np.clip(action + self.base.act_batch(observations), -1.0, 1.0)
        return action.astype(np.float32)


def load_policy(name_or_path: str | Path, deterministic: bool = True) -> PolicyAgent:
    """Load a shipped policy by name (``"ppo-deploy"``) or a trained one by folder."""
    return PolicyAgent(name_or_path, deterministic=deterministic)
