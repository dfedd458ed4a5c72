"""The rule-based agents by name, and the base controller of a residual policy.

One factory, :func:`make_controller`, for every rule-based name (the registry, a residual
policy's base and the evaluator's name check all use it), so a new rule-based agent is a class
in :mod:`agents.rule_based` (or :mod:`agents.station`, :mod:`agents.mission`) and one line
here.
"""

from __future__ import annotations

import re
from typing import Any

from agents.base import Agent, check_task, layout_of, make_layout
from agents.mission import MissionRule
from agents.rule_based import ConstantRate, RandomAgent, TensionLimited, TunedTensionLimited
from agents.station import TensionFeedback

RULE_BASED = (
    "constant-slow",
    "constant-intermediate",
    "constant-fast",
    "tension-limited",
    "tension-limited-tuned",
    "random",
)
"""The rule-based agents of every deployment and retrieval table."""

CONSTANT_RATE = re.compile(r"constant-[0-9]*\.?[0-9]+mps")
"""``constant-<rate>mps``: a constant winch rate of that many m/s (``constant-15mps``)."""

STATION_AGENTS = ("tension-feedback",)
"""Rule-based agents for Station-v2 only (listed for that task, or for no task)."""

MISSION_AGENTS = ("mission-rule",)
"""Rule-based agents for Mission-v2 only (listed for that task, or for no task)."""

TASK_AGENTS = {"station": STATION_AGENTS, "mission": MISSION_AGENTS}
"""The rule-based agents of one task only, by task."""

_CLASSES = {
    "tension-limited": TensionLimited,
    "tension-limited-tuned": TunedTensionLimited,
    "random": RandomAgent,
    "tension-feedback": TensionFeedback,
    "mission-rule": MissionRule,
}


def is_controller(name: str) -> bool:
    """Whether ``name`` names a rule-based agent (see :func:`make_controller`)."""
    return (
        name in RULE_BASED
        or name in STATION_AGENTS
        or name in MISSION_AGENTS
        or bool(CONSTANT_RATE.fullmatch(name))
    )


def make_controller(
    name: str,
    task: str = "deploy",
    n_links: int = 3,
    observe_wind_percentile: bool = False,
    observe_goal: bool = False,
    observe_forecast_h: tuple[float, ...] | None = None,
    **kwargs: Any,
) -> Agent:
    """A rule-based agent for ``task`` by name: ``constant-slow``, ``constant-intermediate``,
    ``constant-fast`` (the paper's rates), ``constant-<rate>mps`` for any rate in m/s (pay-out
    up to 15, reel-in up to 5), ``tension-limited``, ``tension-limited-tuned``, ``random``,
    ``tension-feedback`` (Station-v2); ``kwargs`` go to its constructor. ValueError for a
    name that is none of them."""
    check_task(task)
    if observe_forecast_h is None:  # the task's default
        observe_forecast_h = layout_of({}, task)["observe_forecast_h"]
    layout = make_layout(n_links, observe_wind_percentile, observe_goal, observe_forecast_h)
    if name.startswith("constant-") and name.endswith("mps"):  # constant-15mps: any rate
        text = name.removeprefix("constant-").removesuffix("mps")
        try:
            rate = float(text)
        except ValueError:
            raise ValueError(
                f"unknown agent {name!r}: constant-<rate>mps needs a number of m/s, got {text!r}"
            ) from None
        return ConstantRate(task, rate_mps=rate, **layout, **kwargs)
    if name.startswith("constant-"):
        return ConstantRate(task, speed=name.removeprefix("constant-"), **layout, **kwargs)
    if name in _CLASSES:
        return _CLASSES[name](task, **layout, **kwargs)
    known = [*RULE_BASED, *STATION_AGENTS, *MISSION_AGENTS]
    raise ValueError(f"unknown rule-based agent {name!r}: one of {known}")


def residual_base(spec: dict[str, Any], task: str, env_kwargs: dict[str, Any]) -> Agent:
    """The base agent of a residual policy (``{"name": ..., "kwargs": {...}}``, rule-based,
    on the env's observation layout)."""
    if spec["name"] not in RULE_BASED:
        raise ValueError(f"residual_agent must be one of {RULE_BASED}, got {spec['name']!r}")
    return make_controller(spec["name"], task, **layout_of(env_kwargs, task), **spec["kwargs"])
