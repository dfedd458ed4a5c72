"""Aggregation: a table row's metrics with interval estimates (:mod:`agents.stats`), and the
probability of improvement over a baseline agent."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from agents import stats
from agents.evaluation.episodes import NUMERIC_KEYS

# The aggregated metrics of a table row.
METRICS = (
    "success_rate",
    "break_rate",
    "mean_peak_tension_ratio",
    "worst_peak_tension_ratio",
    "mean_peak_dynamic_pressure_pa",
    "mean_time_to_goal_s",
    "mean_max_downrange_km",
    "mean_helium_used_pct",
    "mean_return",
    "mean_final_altitude_km",
    "mean_cost_steps",
    "n_episodes",
)
# Metrics with interval estimates: (name, episode key, which episodes count).
INTERVAL_METRICS = (
    ("return", "return", "all"),
    ("peak_tension_ratio", "peak_tension_ratio", "unbroken"),
    ("time_to_goal_s", "time_to_goal_s", "success"),
    ("peak_dynamic_pressure_pa", "peak_dynamic_pressure_pa", "all"),
    ("max_downrange_km", "max_downrange_km", "all"),
    ("helium_used_pct", "helium_used_pct", "all"),
    ("final_altitude_km", "final_altitude_km", "all"),
    ("cost_steps", "cost_steps", "all"),
    ("station_time_s", "station_time_s", "all"),
)


def _nanmean(values) -> float:
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else float("nan")


def _counted(episodes: Sequence[dict[str, Any]], key: str, which: str) -> np.ndarray:
    """The values of ``key`` over the episodes that count for it (all, unbroken, successful)."""
    keep = [
        e
        for e in episodes
        if which == "all"
        or (which == "unbroken" and not e["broken"])
        or (which == "success" and e["success"])
    ]
    v = np.array([e.get(key, np.nan) for e in keep], dtype=float)
    return v[np.isfinite(v)]


def summarise(
    episodes: Sequence[dict[str, Any]],
    strata: Sequence[Sequence[dict[str, Any]]] | None = None,
    reps: int = stats.DEFAULT_REPS,
    seed: int = 0,
) -> dict[str, Any]:
    """Aggregate episodes into a table row's metrics, with interval estimates.

    ``strata`` (lists of episodes, together ``episodes``; default one stratum) are what the
    bootstrap resamples within. The peak tension ratio counts only the episodes that did not
    break, the time to goal only the successful ones (NaN where none does). Besides the plain
    metrics of :data:`METRICS`: ``success`` and ``breaks`` (rate, Wilson interval),
    ``intervals[name]`` (mean and IQM with 95 % bootstrap intervals, or None where no episode
    counts) for every name of :data:`INTERVAL_METRICS`, and ``n_unbroken``.
    """
    strata = [list(episodes)] if strata is None else [list(s) for s in strata]
    episodes = [e for s in strata for e in s]
    if not episodes:
        raise ValueError("summarise: no episodes")
    # e.get: a record written before a key existed (station_time_s) counts as NaN.
    col = {k: np.array([e.get(k, np.nan) for e in episodes], dtype=float) for k in NUMERIC_KEYS}
    unbroken = col["peak_tension_ratio"][~col["broken"].astype(bool)]
    n = len(episodes)
    out: dict[str, Any] = {
        "success_rate": float(col["success"].mean()),
        "break_rate": float(col["broken"].mean()),
        "mean_peak_tension_ratio": float(unbroken.mean()) if unbroken.size else float("nan"),
        "worst_peak_tension_ratio": float(unbroken.max()) if unbroken.size else float("nan"),
        "mean_peak_dynamic_pressure_pa": float(col["peak_dynamic_pressure_pa"].mean()),
        "mean_time_to_goal_s": _nanmean(col["time_to_goal_s"]),
        "mean_max_downrange_km": float(col["max_downrange_km"].mean()),
        "mean_helium_used_pct": float(col["helium_used_pct"].mean()),
        "mean_return": float(col["return"].mean()),
        "mean_final_altitude_km": float(col["final_altitude_km"].mean()),
        "mean_cost_steps": float(col["cost_steps"].mean()),
        "n_episodes": n,
        "n_unbroken": int(unbroken.size),
        "success": stats.describe_rate(int(col["success"].sum()), n),
        "breaks": stats.describe_rate(int(col["broken"].sum()), n),
    }
    intervals: dict[str, Any] = {}
    for name, key, which in INTERVAL_METRICS:
        parts = [v for v in (_counted(s, key, which) for s in strata) if v.size]
        intervals[name] = stats.describe(parts, reps=reps, seed=seed) if parts else None
    out["intervals"] = intervals
    return out


def compare(
    doc: dict[str, Any],
    baseline: str | None = None,
    metric: str = "return",
    reps: int = stats.DEFAULT_REPS,
) -> dict[str, Any] | None:
    """P(agent's ``metric`` > the baseline's) on each percentile's paired episodes and over all
    percentiles (strata), each with its bootstrap interval; None with fewer than two agents."""
    names = list(doc["agents"])
    if len(names) < 2:
        return None
    base = baseline if baseline is not None else names[0]
    if base not in doc["agents"]:
        raise ValueError(f"baseline {base!r} is not among the agents evaluated: {names}")
    pcts = list(doc["agents"][base]["percentiles"])

    def scores(name: str, p: str) -> np.ndarray:
        return np.array([e[metric] for e in doc["agents"][name]["percentiles"][p]["episodes"]])

    rows: dict[str, Any] = {}
    for name in names:
        if name == base:
            continue
        row = {}
        for p in pcts:
            v, lo, hi = stats.probability_of_improvement(
                scores(name, p), scores(base, p), reps=reps
            )
            row[p] = {"poi": v, "low": lo, "high": hi}
        v, lo, hi = stats.probability_of_improvement(
            [scores(name, p) for p in pcts], [scores(base, p) for p in pcts], reps=reps
        )
        row["all"] = {"poi": v, "low": lo, "high": hi}
        rows[name] = row
    return {"baseline": base, "metric": metric, "agents": rows}
