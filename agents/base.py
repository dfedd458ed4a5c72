"""The agent interface every baseline follows, and the observation layout helpers they share.

An agent maps one raw observation of ``Deploy-v2`` or ``Retrieve-v2`` (the environments' table,
``tether_gym.envs.observation_names``) to an action in [-1, 1]^2: ``[winch, vent]``, where
winch -1 reels in at 5 m/s and +1 pays out at 15 m/s, and vent 1 opens the valve fully
(1 kg/s; <= 0 closes it).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from tether_gym.envs import observation_names
from tether_gym.physics import BalloonConfig, WinchConfig
from tether_gym.physics.validate import did_you_mean
from tether_gym.tasks import get_task, task_names


class _EnvIds(Mapping):
    """Task name -> Gymnasium id, of every task the registry knows (``tether_gym.tasks``;
    plug-in tasks registered later included)."""

    def __getitem__(self, task: str) -> str:
        if task not in task_names():
            raise KeyError(task)
        return get_task(task).env_id

    def __iter__(self) -> Iterator[str]:
        return iter(task_names())

    def __len__(self) -> int:
        return len(task_names())


ENV_IDS: Mapping[str, str] = _EnvIds()

LAYOUT_KEYS = ("n_links", "observe_wind_percentile", "observe_goal", "observe_forecast_h")
"""The environment options that set the observation's layout (what an agent reads where)."""


def __getattr__(name: str):
    if name == "TASKS":  # the registry's task names, at the time of asking
        return task_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# The winch and valve limits behind the action scaling: the default WinchConfig and
# BalloonConfig (one home: a change there moves the agents with the environments).
MAX_PAYOUT_MPS = WinchConfig().max_payout_rate_mps
MAX_REEL_IN_MPS = WinchConfig().max_reel_in_rate_mps
MAX_VENT_KGPS = BalloonConfig().max_vent_rate_kg_s


def check_task(task: str) -> str:
    """``task`` if the registry knows it (``tether_gym.tasks.task_names()``), else ValueError
    with the closest name."""
    names = task_names()
    if not isinstance(task, str) or task not in names:
        hint = did_you_mean(str(task).lower(), names, cutoff=0.5)
        raise ValueError(f"task must be one of {names}, got {task!r}{hint}")
    return task


def task_argument(text: str) -> str:
    """An argparse ``type`` for ``--task``: a task name in any case (``Deploy``), checked."""
    try:
        return check_task(text.strip().lower())
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def winch_action(rate_mps: float | np.ndarray) -> np.ndarray:
    """The action component for a winch rate in m/s (> 0 pays out, < 0 reels in), clipped."""
    rate = np.asarray(rate_mps, dtype=np.float64)
    a = np.where(rate >= 0.0, rate / MAX_PAYOUT_MPS, rate / MAX_REEL_IN_MPS)
    return np.clip(a, -1.0, 1.0)


class Agent:
    """A controller for both tasks: ``reset`` at an episode's start, ``act`` every step.

    Args:
        task: a task name (``"deploy"``, ``"retrieve"``, or another registered task).
        n_links: number of cable links N of the environment (sets the observation layout).
        observe_wind_percentile: whether the environment appends the wind percentile.
        observe_goal: whether it appends the goal offset (``observe_goal``, after the
            percentile).
        observe_forecast_h: the leads (hours) of the forecast percentiles it appends
            (``observe_forecast_h``, last); None: the task's default.

    Subclasses set ``name`` and implement :meth:`act`. ``stateless`` agents (the action depends
    on the observation only) may act on a whole batch with :meth:`act_batch`; the evaluator
    gives every episode its own instance of the others.
    """

    name: str = "agent"
    stateless: bool = True

    def __init__(
        self,
        task: str = "deploy",
        n_links: int = 3,
        observe_wind_percentile: bool = False,
        observe_goal: bool = False,
        observe_forecast_h: tuple[float, ...] | None = None,
    ) -> None:
        self.task = check_task(task)
        if observe_forecast_h is None:  # the task's default (Mission-v2 observes a forecast)
            observe_forecast_h = task_layout(self.task)["observe_forecast_h"]
        self.n_links = int(n_links)
        self.observe_wind_percentile = bool(observe_wind_percentile)
        self.observe_goal = bool(observe_goal)
        self.observe_forecast_h = tuple(float(h) for h in observe_forecast_h)
        self.obs_names = observation_names(
            self.n_links, self.observe_wind_percentile, self.observe_goal, self.observe_forecast_h
        )
        self._index = {n: i for i, n in enumerate(self.obs_names)}

    def idx(self, name: str) -> int:
        """Position of the named component in the observation."""
        return self._index[name]

    def _check_obs(self, observation) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape[-1] != len(self.obs_names):
            raise ValueError(
                f"{self.name}: observation must have {len(self.obs_names)} components "
                f"({self.layout_text()}), got shape {obs.shape}"
            )
        return obs

    @property
    def layout(self) -> dict[str, Any]:
        """The observation layout this agent reads (the environment options of
        :data:`LAYOUT_KEYS`)."""
        return {k: getattr(self, k) for k in LAYOUT_KEYS}

    def layout_text(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.layout.items())

    def reset(self, seed: int | None = None) -> None:
        """Start an episode (seeds the agent's own randomness, if it has any)."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The action ``[winch, vent]`` in [-1, 1]^2 (float32) for one raw observation."""
        raise NotImplementedError

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        """Actions (B, 2) for observations (B, obs_dim); only for ``stateless`` agents."""
        return np.stack([self.act(o) for o in np.asarray(observations)]).astype(np.float32)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, task={self.task!r})"


def as_tuples(value):
    """Lists (and lists in dicts) as tuples: the environments' options are hashable tuples."""
    if isinstance(value, list):
        return tuple(as_tuples(v) for v in value)
    if isinstance(value, dict):
        return {k: as_tuples(v) for k, v in value.items()}
    return value


def parse_env_kwargs(items: list[str] | None, flag: str = "--env-kwarg") -> dict[str, Any]:
    """``KEY=VALUE`` pairs (the command lines' ``--env-kwarg``) as environment options, VALUE
    read as YAML (numbers, lists, booleans, strings; pyyaml, of the train and dev extras) or,
    without pyyaml, as JSON with a bare word taken as a string. ValueError for an item
    without ``=`` or with an empty key."""
    try:
        import yaml

        def load(text: str):
            return yaml.safe_load(text)
    except ImportError:  # pragma: no cover - the extras install pyyaml

        def load(text: str):
            try:
                return json.loads(text)
            except json.JSONDecodeError:
                return text

    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"{flag} expects KEY=VALUE, got {item!r}")
        out[key.strip()] = as_tuples(load(value))
    return out


def checked(name: str, value: Any, lo: float, hi: float) -> float:
    """``value`` as a float if it is a number in [lo, hi], else a ValueError naming ``name``
    and the range (a rule's parameters)."""
    if not (isinstance(value, (int, float)) and lo <= value <= hi):
        raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {value!r}")
    return float(value)


def make_layout(
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: Sequence[float] | float = (),
) -> dict[str, Any]:
    """An observation layout: the options of :data:`LAYOUT_KEYS` as a dict (the forecast's
    leads a tuple of floats, as a JSON list or a single lead gives them)."""
    leads = (observe_forecast_h,) if np.isscalar(observe_forecast_h) else observe_forecast_h
    return {
        "n_links": int(n_links),
        "observe_wind_percentile": bool(observe_wind_percentile),
        "observe_goal": bool(observe_goal),
        "observe_forecast_h": tuple(float(h) for h in leads),
    }


def task_layout(task: str = "deploy") -> dict[str, Any]:
    """A task's default observation layout (its config's defaults: Mission-v2 observes its
    forecast, the others none of the options)."""
    fields = {f.name: f for f in dataclasses.fields(get_task(task).config)}
    return make_layout(**{k: fields[k].default for k in LAYOUT_KEYS})


def layout_of(env_kwargs: dict[str, Any] | None, task: str = "deploy") -> dict[str, Any]:
    """The observation layout (:data:`LAYOUT_KEYS`) that environment options give for
    ``task`` (what they leave unset, the task's default)."""
    kw = env_kwargs or {}
    return make_layout(**{**task_layout(task), **{k: kw[k] for k in LAYOUT_KEYS if k in kw}})


def kept_indices(
    drop: Sequence[str],
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] = (),
) -> np.ndarray:
    """Indices of the observation components that remain after dropping the named ones."""
    names = observation_names(n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
    unknown = sorted(set(drop) - set(names))
    if unknown:
        raise ValueError(f"drop_observations: unknown component(s) {unknown}; known: {names}")
    return np.array([i for i, n in enumerate(names) if n not in set(drop)], dtype=np.intp)
