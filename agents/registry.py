"""Agents by name: ``make_agent("tension-limited", "retrieve")``, ``list_agents()``."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

from agents.base import Agent, check_task, layout_of, make_layout
from agents.controllers import (
    CONSTANT_RATE,
    RULE_BASED,
    STATION_AGENTS,
    TASK_AGENTS,
    is_controller,
    make_controller,
)
from agents.policy import load_policy, policy_task, resolve_policy_dir, shipped_policies

__all__ = [
    "AGENT_GRAMMAR",
    "CONSTANT_RATE",
    "PLANNERS",
    "RULE_BASED",
    "STATION_AGENTS",
    "list_agents",
    "make_agent",
    "unknown_agent",
]

PLANNERS = ("mpc", "mpc-mean", "mpc-forecast")
"""Planners ``make_agent`` builds but ``list_agents`` leaves out: at tenths of a second per
decision they are too slow for the every-agent sweeps (``scripts/evaluate.py --agent mpc``).
``mpc`` knows the episode's future gusts and drift (a clairvoyant upper reference),
``mpc-mean`` predicts their mean path from what it observes (``gusts="mean"``), and
``mpc-forecast`` flies the drifting wind along the observed forecast (``drift="forecast"``:
the environment needs ``observe_forecast_h``, and so does the agent, e.g. ``--env-kwarg
observe_forecast_h=[1,3,6]``)."""


AGENT_GRAMMAR = (
    "constant-<rate>mps (e.g. constant-12.5mps), ppo / sac / tqc (the shipped <algo>-<task> "
    "policy), a policy folder written by scripts/train.py, a training run's best/ folder, a "
    "checkpoint zip, a quoted glob of them, or NAME=PATTERN[,PATTERN...]"
)
"""What else an agent name may be, beside the names ``list_agents`` and ``PLANNERS`` give."""


def unknown_agent(name: str, task: str | None = None) -> ValueError:
    """The one-line error for an agent name that names nothing: a path that does not exist is
    named as missing (with the closest sibling), a name gets a did-you-mean and the whole
    grammar of agent names."""
    text = str(name)
    known = [*list_agents(task), *PLANNERS]
    looks_like_path = "/" in text or text.endswith((".zip", ".json")) or Path(text).suffix
    if looks_like_path and not Path(text).exists():
        where = Path(text)
        near = []
        if where.parent.is_dir():
            siblings = [str(where.parent / c.name) for c in where.parent.iterdir()]
            near = difflib.get_close_matches(text, siblings, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        return ValueError(f"agent {text!r}: no such file or folder{hint}")
    near = difflib.get_close_matches(text, known, n=1, cutoff=0.6)
    hint = f"did you mean {near[0]!r}? " if near else ""
    return ValueError(f"unknown agent {text!r}: {hint}expected one of {known}, {AGENT_GRAMMAR}")


def list_agents(task: str | None = None) -> list[str]:
    """The rule-based agents' names and the shipped policies (those for ``task``, if given)."""
    policies = shipped_policies()
    own = [name for names in TASK_AGENTS.values() for name in names]
    if task is not None:
        check_task(task)
        policies = [p for p in policies if policy_task(p) == task]
        own = list(TASK_AGENTS.get(task, ()))
    return [*RULE_BASED, *own, *policies]


def make_agent(
    name: str | Path,
    task: str = "deploy",
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] | None = None,
    **kwargs: Any,
) -> Agent:
    """Build an agent for ``task`` by name.

    ``name`` is a rule-based agent (``constant-slow``, ``constant-intermediate``,
    ``constant-fast``, ``constant-<rate>mps`` for any rate in m/s, e.g. ``constant-15mps``
    (pay-out up to 15, reel-in up to 5), ``tension-limited``, ``tension-limited-tuned``,
    ``random``), the planner ``mpc`` or ``mpc-mean`` (:class:`agents.mpc.MPCPlanner` with
    gusts known or predicted; ``kwargs`` go to the constructor), a shipped policy
    (``ppo-deploy``; ``ppo`` alone means ``ppo-<task>``) or the folder of a
    policy trained by ``scripts/train.py``.
    """
    check_task(task)
    if observe_forecast_h is None:  # the task's default
        observe_forecast_h = layout_of({}, task)["observe_forecast_h"]
    layout = make_layout(n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
    key = str(name)
    if is_controller(key) or key.startswith("constant-"):
        return make_controller(key, task, **layout, **kwargs)
    if key in PLANNERS:
        from agents.mpc import MPCPlanner  # imports the planner's task machinery on demand

        if key == "mpc-mean":
            kwargs = {"gusts": "mean", **kwargs}
        elif key == "mpc-forecast":
            kwargs = {"gusts": "mean", "drift": "forecast", **kwargs}
        return MPCPlanner(task, **layout, **kwargs)
    if key in ("ppo", "sac", "tqc"):
        key = f"{key}-{task}"
    try:
        resolve_policy_dir(key)
    except FileNotFoundError as err:
        raise unknown_agent(str(name), task) from err
    agent = load_policy(key, **kwargs)
    if agent.task != task:
        raise ValueError(f"policy {agent.name!r} was trained for {agent.task!r}, not {task!r}")
    return agent.read_layout(**layout)
