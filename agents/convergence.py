"""Outcomes as the link count grows: the same paired test episodes played at two link counts.

What users compare is outcomes (success, a break, the balloon out of lift, the time limit),
so the discretisation is judged by them: every rule-based agent (the paper's constant rates
included) plays the same test-split episodes (same winds, same gusts) at the default N = 3 and
at a converged N (20), and for every agent and wind percentile the rates of each outcome class
and the fraction of episodes whose class agrees are reported. ``scripts/outcome_convergence.py``
writes the JSON and the README's table; ``tests/agents/test_convergence.py`` (slow group)
asserts the goals: the class agrees in >= 95 % of the deployment episodes, and every rate lies
within 3 points in both tasks.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from agents.evaluation import OUTCOMES, default_percentiles, run_episodes, suite_seeds
from agents.registry import make_agent

RULE_AGENTS = {
    "deploy": (
        "constant-slow",
        "constant-intermediate",
        "constant-fast",
        "constant-15mps",
        "tension-limited",
        "tension-limited-tuned",
    ),
    "retrieve": (
        "constant-slow",
        "constant-intermediate",
        "constant-fast",
        "tension-limited",
        "tension-limited-tuned",
    ),
}
"""The rule-based agents compared, per task (``constant-15mps`` is a launch rate)."""

AGREEMENT_GOAL = {"deploy": 0.95}
"""Fraction of episodes whose outcome class must agree between the two link counts."""
RATE_GOAL_POINTS = 3.0
"""Largest difference of any outcome rate between the two link counts, percentage points."""


def outcome_classes(
    agent: str, task: str, percentile: float, seeds: Sequence[int], n_links: int
) -> list[str]:
    """The outcome class (:data:`agents.evaluation.OUTCOMES`) of each seeded test episode."""
    eps = run_episodes(
        lambda: make_agent(agent, task, n_links=n_links),
        task,
        percentile,
        seeds,
        {"gusts": True, "n_links": n_links},
    )
    return [e["outcome"] for e in eps]


def paired_gap(a: Sequence[str], b: Sequence[str], cls: str) -> tuple[float, float, float]:
    """The difference of the rate of outcome ``cls`` between two paired runs of the same
    episodes (``a`` minus ``b``), in points, with its 95 % interval (normal approximation of
    the paired difference: SE = sqrt(n10 + n01 - (n10 - n01)^2 / n) / n, n10 the episodes of
    class ``cls`` in ``a`` only)."""
    n = len(a)
    n10 = sum(x == cls and y != cls for x, y in zip(a, b, strict=True))
    n01 = sum(x != cls and y == cls for x, y in zip(a, b, strict=True))
    d = (n10 - n01) / n
    se = math.sqrt(max(n10 + n01 - (n10 - n01) ** 2 / n, 0.0)) / n
    return 100.0 * d, 100.0 * (d - 1.96 * se), 100.0 * (d + 1.96 * se)


def summarise_cell(a: Sequence[str], b: Sequence[str]) -> dict[str, Any]:
    """A cell's comparison of its episodes' classes at the two link counts: the episodes
    whose class agrees, each class's rate gap (points) with its paired 95 % interval, and the
    goal's verdict: "met" (every gap within :data:`RATE_GOAL_POINTS`), "within noise" (a gap
    above it whose interval still reaches into the band, so these episodes cannot tell it from
    one that meets the goal) or "missed"."""
    gaps = {c: paired_gap(a, b, c) for c in OUTCOMES}
    worst = max(abs(g[0]) for g in gaps.values())
    band = RATE_GOAL_POINTS
    if worst <= band:
        verdict = "met"
    elif all(abs(g) <= band or (lo <= band and hi >= -band) for g, lo, hi in gaps.values()):
        verdict = "within noise"
    else:
        verdict = "missed"
    return {
        "agree": sum(x == y for x, y in zip(a, b, strict=True)),
        "max_rate_diff": worst,
        "rate_gaps": {c: list(g) for c, g in gaps.items()},
        "goal": verdict,
    }


def compare_link_counts(
    task: str,
    agents: Sequence[str] | None = None,
    percentiles: Sequence[float] | None = None,
    seeds: Sequence[int] | None = None,
    n_links: tuple[int, int] = (3, 20),
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Play every agent at every percentile on ``seeds`` (default: the full suite, block 0) at
    both link counts; returns a JSON-able document with each cell's outcome rates (percent)
    at each N, the episodes' classes and :func:`summarise_cell`'s comparison."""
    agents = list(agents or RULE_AGENTS[task])
    pcts = [float(p) for p in (percentiles or default_percentiles(task))]
    seeds = list(seeds if seeds is not None else suite_seeds("full", 0))
    cells = []
    for agent in agents:
        for p in pcts:
            t0 = time.perf_counter()
            classes = {str(n): outcome_classes(agent, task, p, seeds, n) for n in n_links}
            cells.append(
                _cell(agent, p, classes, [str(n) for n in n_links], time.perf_counter() - t0)
            )
            if log:
                c = cells[-1]
                log(f"  {task} {agent} p{p:g}: agree {c['agree']}/{len(seeds)} ({c['wall_s']} s)")
    return _document(task, list(n_links), seeds, pcts, agents, cells)


def _cell(agent: str, p: float, classes: dict, keys: list[str], wall: float) -> dict[str, Any]:
    n = len(classes[keys[0]])
    return {
        "agent": agent,
        "percentile": p,
        "episodes": n,
        "rates": {k: {c: 100.0 * classes[k].count(c) / n for c in OUTCOMES} for k in keys},
        **summarise_cell(classes[keys[0]], classes[keys[1]]),
        "classes": classes,
        "wall_s": round(wall, 1),
    }


def _document(task, n_links, seeds, pcts, agents, cells) -> dict[str, Any]:
    return {
        "task": task,
        "n_links": n_links,
        "seeds": seeds,
        "percentiles": pcts,
        "agents": agents,
        "cells": cells,
        "agreement": sum(c["agree"] for c in cells) / sum(c["episodes"] for c in cells),
    }


def resummarise(doc: dict[str, Any]) -> dict[str, Any]:
    """A document's comparisons recomputed from its stored classes (no episode replayed)."""
    keys = [str(n) for n in doc["n_links"]]
    cells = [
        _cell(c["agent"], c["percentile"], c["classes"], keys, c["wall_s"]) for c in doc["cells"]
    ]
    return _document(
        doc["task"], doc["n_links"], doc["seeds"], doc["percentiles"], doc["agents"], cells
    )


def _gap(cell: dict[str, Any]) -> str:
    gap, lo, hi = max(cell["rate_gaps"].values(), key=lambda g: abs(g[0]))
    return f"{gap:+.0f}" if lo == hi else f"{gap:+.0f} [{lo:+.0f}, {hi:+.0f}]"


def _rates(r: dict[str, float]) -> str:
    shown = [f"{r[c]:.0f}% {c}" for c in OUTCOMES if r[c] > 0]
    return ", ".join(shown) or "-"


def format_agreement(docs: Sequence[dict[str, Any]]) -> str:
    """The agreement table (markdown): one row per task, agent and percentile."""
    head = ["task", "agent", "wind pct", "episodes", "class agrees"]
    n_a, n_b = docs[0]["n_links"]
    head += [
        f"outcomes at N = {n_a}",
        f"outcomes at N = {n_b}",
        "largest rate gap, points [95 % interval]",
        "goal",
    ]
    rows = []
    for doc in docs:
        for c in doc["cells"]:
            rows.append(
                [
                    doc["task"],
                    c["agent"],
                    f"{c['percentile']:g}",
                    str(c["episodes"]),
                    f"{100.0 * c['agree'] / c['episodes']:.0f}%",
                    _rates(c["rates"][str(n_a)]),
                    _rates(c["rates"][str(n_b)]),
                    _gap(c),
                    c["goal"],
                ]
            )
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    totals = ", ".join(f"{d['task']} {100.0 * d['agreement']:.1f}%" for d in docs)
    return "\n".join(lines) + f"\n\nOutcome class agrees in: {totals} of the episodes."
