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
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent, kept_indices, layout_of, make_layout
from agents.controllers import residual_base

POLICY_DIR = Path(__file__).resolve().parent / "policies"


ALGOS = ("ppo", "sac", "tqc")


def algorithm_class(algo: str):
    """The stable-baselines3 class of ``algo``: ``"ppo"``, ``"sac"`` or ``"tqc"`` (Truncated
    Quantile Critics, from sb3-contrib, the ``train`` extra)."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {ALGOS}, got {algo!r}")
    if algo == "tqc":
        try:
            from sb3_contrib import TQC
        except ImportError as err:  # pragma: no cover - the train extra installs it
            raise ImportError(
                "algo 'tqc' needs sb3-contrib, of the train extra: pip install 'tether_gym[train]' "
                "(in a checkout: pip install -e '.[train]')"
            ) from err
        return TQC
    try:
        from stable_baselines3 import PPO, SAC
    except ImportError as err:
        raise ImportError(
            f"a trained {algo.upper()} policy needs stable-baselines3 and torch, the agents "
            "extra: pip install torch==2.13.0 'tether_gym[agents]' (in a checkout: pip "
            "install -e '.[agents]'); the rule-based agents need neither"
        ) from err
    return {"ppo": PPO, "sac": SAC}[algo]


def shipped_policies() -> list[str]:
    """Names of the policies shipped under ``agents/policies/``."""
    if not POLICY_DIR.is_dir():
        return []
    return sorted(p.name for p in POLICY_DIR.iterdir() if (p / "model.zip").is_file())


def policy_task(name: str) -> str | None:
    """The task a shipped policy was trained for (its agent.json), None if it has none."""
    meta = POLICY_DIR / name / "agent.json"
    return json.loads(meta.read_text()).get("task") if meta.is_file() else None


def policy_layout(name_or_path: str | Path) -> dict[str, Any]:
    """The observation layout a policy (a shipped one by name, or a folder or zip) was trained
    with, from its agent.json without loading the model (the default layout if it has
    none)."""
    path = policy_files(policy_path(name_or_path)).agent_json
    meta = json.loads(path.read_text()) if path else {}
    return layout_of(meta.get("env_kwargs", {}), meta.get("task", "deploy"))


_STEPS_ZIP = re.compile(r"(.*)_(\d+)_steps\.zip")


@dataclass(frozen=True)
class PolicyFiles:
    """The files of one evaluable policy: a policy folder, a training run's ``best/``, or a
    checkpoint zip.

    Attributes:
        model: the SB3 model zip.
        vecnormalize: its observation statistics (None: the policy was trained unnormalised).
        agent_json: its agent.json (a checkpoint's is its training folder's).
        replay_buffer: the replay buffer beside a checkpoint (SAC), or None; never loaded for
            evaluation.
        steps: the checkpoint's step count, or None for a folder.
        kind: ``"final"`` (a folder's model.zip), ``"best"`` (a folder named best, or
            EvalCallback's best_model.zip) or ``"checkpoint"``.
    """

    model: Path
    vecnormalize: Path | None
    agent_json: Path | None
    replay_buffer: Path | None
    steps: int | None
    kind: str


def _beside(folder: Path, name: str) -> Path | None:
    """``folder/name`` or, for a checkpoint or best folder, ``folder/../name``."""
    for d in (folder, folder.parent):
        if (d / name).is_file():
            return d / name
    return None


def policy_files(path: str | Path) -> PolicyFiles:
    """Locate a policy's files from a folder (``model.zip`` or ``best_model.zip`` inside) or a
    model zip (``model.zip``, ``best_model.zip``, or CheckpointCallback's
    ``model_1000_steps.zip``, whose statistics are ``model_vecnormalize_1000_steps.pkl``
    beside it). Raises FileNotFoundError naming what is missing."""
    p = Path(path)
    if p.is_dir():
        model = next((p / n for n in ("model.zip", "best_model.zip") if (p / n).is_file()), None)
        if model is None:
            raise FileNotFoundError(f"no model.zip (or best_model.zip) in {p}")
        p = model
    if not p.is_file():
        raise FileNotFoundError(f"no policy at {p}")
    folder = p.parent
    m = _STEPS_ZIP.fullmatch(p.name)
    if m:
        prefix, steps = m.group(1), int(m.group(2))
        vn = folder / f"{prefix}_vecnormalize_{steps}_steps.pkl"
        rb = folder / f"{prefix}_replay_buffer_{steps}_steps.pkl"
        kind = "checkpoint"
    else:
        steps = None
        vn, rb = folder / "vecnormalize.pkl", folder / "replay_buffer.pkl"
        kind = "best" if folder.name == "best" or p.name == "best_model.zip" else "final"
    return PolicyFiles(
        model=p,
        vecnormalize=vn if vn.is_file() else None,
        agent_json=_beside(folder, "agent.json"),
        replay_buffer=rb if rb.is_file() else None,
        steps=steps,
        kind=kind,
    )


def resolve_policy_dir(name_or_path: str | Path) -> Path:
    """A shipped policy's folder by name, or a policy's folder by path (for a model zip, the
    folder holding it; :func:`policy_files` finds the files)."""
    path = Path(name_or_path)
    if path.suffix == ".zip" and path.is_file():
        return path.parent
    if path.is_dir() and any((path / n).is_file() for n in ("model.zip", "best_model.zip")):
        return path
    shipped = POLICY_DIR / str(name_or_path)
    if (shipped / "model.zip").is_file():
        return shipped
    raise FileNotFoundError(
        f"no policy {str(name_or_path)!r}: neither a folder with model.zip, a model zip nor a "
        f"shipped policy (shipped: {shipped_policies()})"
    )


def policy_path(name_or_path: str | Path) -> Path:
    """The folder or zip that :func:`policy_files` reads for a name or path."""
    path = Path(name_or_path)
    if path.is_file() or path.is_dir():
        return path
    return resolve_policy_dir(name_or_path)


class _Normalizer:
    """Frozen observation normalisation (VecNormalize's ``normalize_obs``) from statistics."""

    def __init__(self, vecnormalize) -> None:
        import copy

        self.norm_obs = bool(getattr(vecnormalize, "norm_obs", True))
        self.obs_rms = copy.deepcopy(vecnormalize.obs_rms)
        self.clip_obs = float(vecnormalize.clip_obs)
        self.epsilon = float(vecnormalize.epsilon)

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        if not self.norm_obs:
            return obs
        rms = self.obs_rms
        out = (obs - rms.mean) / np.sqrt(rms.var + self.epsilon)
        return np.clip(out, -self.clip_obs, self.clip_obs).astype(np.float32)


class PolicyAgent(Agent):
    """A trained SB3 policy acting on raw observations (normalised internally, deterministic).

    A residual policy (``residual_agent`` in agent.json) adds its action to its base
    controller's action on the same raw observation, as in training.

    Args:
        path: the policy folder (``model.zip``, ``agent.json``, optional ``vecnormalize.pkl``),
            a training run's ``best/`` or a checkpoint zip (see :func:`policy_files`).
        deterministic: use the policy's mean action (default) instead of sampling.
    """

    stateless = True

    def __init__(self, path: str | Path, deterministic: bool = True) -> None:
        files = policy_files(policy_path(path))
        if files.agent_json is None:
            raise FileNotFoundError(
                f"no agent.json beside {files.model} or in its parent folder (scripts/train.py "
                "writes it into the training folder)"
            )
        self.path = files.model.parent
        self.files = files
        meta = json.loads(files.agent_json.read_text())
        model = algorithm_class(meta["algo"]).load(files.model, device="cpu")
        vecnormalize = None
        if files.vecnormalize is not None:
            with files.vecnormalize.open("rb") as fh:
                vecnormalize = pickle.load(fh)
        self._setup(model, meta, vecnormalize, deterministic)
        if files.kind == "checkpoint":
            self.name = f"{self.name}@{files.steps}"
        elif files.kind == "best":
            self.name = f"{self.name}@best"

    @classmethod
    def from_model(
        cls, model, meta: dict[str, Any], vecnormalize=None, deterministic: bool = True
    ) -> PolicyAgent:
        """An agent on a model in memory (a training run's validation), with frozen copies of
        ``vecnormalize``'s observation statistics; ``meta`` is the run's agent.json content."""
        self = cls.__new__(cls)
        self.path = None
        self.files = None
        self._setup(model, meta, vecnormalize, deterministic)
        return self

    def _setup(self, model, meta: dict[str, Any], vecnormalize, deterministic: bool) -> None:
        self.meta: dict[str, Any] = meta
        env_kwargs = meta.get("env_kwargs", {})
        Agent.__init__(self, meta["task"], **layout_of(env_kwargs, meta["task"]))
        self.trained_layout = dict(self.layout)  # what it was trained on (read_layout widens)
        self.name = meta.get("name", self.path.name if self.path else "policy")
        self.algo = meta["algo"]
        self.deterministic = deterministic
        self.keep = kept_indices(meta.get("drop_observations", []), **self.layout)
        self.model = model
        self.base = None
        residual = meta.get("residual_agent")
        if residual:
            self.base = residual_base(residual, self.task, env_kwargs)
        self.vecnormalize = None if vecnormalize is None else _Normalizer(vecnormalize)

    def read_layout(
        self,
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] = (),
    ) -> PolicyAgent:
        """Act on the observations of another layout that holds every component the policy
        reads (an extra it was not trained with is left out: a policy trained without the goal
        offset plays an evaluation run with ``observe_goal``, on the same episodes). ValueError
        where the layout lacks one (another link count, or an extra the policy needs)."""
        trained = self.layout
        given = make_layout(n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
        if given == trained:
            return self
        lacking = (
            given["n_links"] != trained["n_links"]
            or any(trained[k] and not given[k] for k in ("observe_wind_percentile", "observe_goal"))
            or not set(trained["observe_forecast_h"]) <= set(given["observe_forecast_h"])
        )
        if lacking:
            text = ", ".join(f"{k}={v}" for k, v in given.items())
            raise ValueError(
                f"policy {self.name!r} reads {self.layout_text()}; the environment gives {text} "
                "(pass the options it was trained with, e.g. --env-kwarg observe_goal=true)"
            )
        names = [self.obs_names[i] for i in self.keep]
        Agent.__init__(self, self.task, **given)
        self.keep = np.array([self.idx(n) for n in names], dtype=np.intp)
        if self.base is not None:
            self.base = residual_base(self.meta["residual_agent"], self.task, given)
        return self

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
    """Load a shipped policy by name (``"ppo-deploy"``), a trained one by folder (or its
    ``best/``), or a checkpoint zip."""
    return PolicyAgent(name_or_path, deterministic=deterministic)
