"""Normalized scores: where an agent lies between the best rule and the clairvoyant planner.

For a task and a wind percentile, with R the mean return over the cell's paired test episodes,

    score = 100 (R_agent - R_rule) / (R_clairvoyant - R_rule),

so the best rule-based controller (tuned on the train split) scores 0 and the clairvoyant
planner (the episode's future gusts and drift known: an upper reference, not an agent) 100,
as D4RL normalizes between a random and an expert policy. A score above 100 beats the
planner; below 0, the rule. The mean, not the IQM, is normalized: the difference between
agents here is mostly the few episodes that break the cable (-100 each), the tail an IQM
trims away.

Intervals come from a stratified bootstrap of paired episodes: within each stratum (a wind
percentile) the same seeds are drawn for every agent, so the three returns of a resample
belong to the same episodes; an agent with several training runs counts the mean over its
runs of each seed. Over all percentiles the means are pooled within the resample (every
stratum keeps its size). Where the references do not differ (their returns' difference has
an interval containing 0) the cell has no measured headroom and its scores are None.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from agents import stats

REFERENCES: dict[str, tuple[str, str]] = {
    "deploy": ("tension-limited-tuned", "mpc"),
    "retrieve": ("tension-limited-tuned", "mpc"),
    "station": ("tension-feedback", "mpc"),
    "mission": ("mission-rule", "mpc"),
}
"""Each task's (best rule, clairvoyant planner): the 0 and the 100 of its normalized score."""


def _returns(agent: dict[str, Any], p: str, seeds: Sequence[int]) -> np.ndarray:
    """(runs, seeds) returns of ``agent`` at percentile ``p``, its columns in ``seeds``'
    order; a seed missing from a run is a ValueError (the episodes must be paired)."""
    by_run: dict[str, dict[int, float]] = {}
    for e in agent["percentiles"][p]["episodes"]:
        by_run.setdefault(e.get("run", ""), {})[int(e["seed"])] = float(e["return"])
    rows = []
    for run, got in by_run.items():
        missing = [s for s in seeds if s not in got]
        if missing:
            raise ValueError(
                f"percentile {p}: run {run!r} lacks the paired seeds {missing[:3]}... (the "
                "normalized score compares the same episodes)"
            )
        rows.append([got[s] for s in seeds])
    return np.asarray(rows, dtype=float)


def _interval(samples: np.ndarray) -> tuple[float, float]:
    lo, hi = np.percentile(samples, [2.5, 97.5])
    return float(lo), float(hi)


def _cell(
    table: dict[str, list[np.ndarray]], low: str, high: str, reps: int, seed: int
) -> dict[str, Any]:
    """Scores of every agent over the strata in ``table`` (name -> per-stratum (runs, seeds)
    returns), with the headroom R_high - R_low; all paired bootstrap intervals."""
    rng = np.random.default_rng(seed)
    sizes = [m.shape[1] for m in table[low]]
    draws = [rng.integers(0, n, size=(reps, n)) for n in sizes]

    def point(name: str) -> float:
        return float(np.mean(np.concatenate([m.mean(axis=0) for m in table[name]])))

    def boot(name: str) -> np.ndarray:  # (reps,) pooled means of the resampled seeds
        per_seed = [m.mean(axis=0) for m in table[name]]
        return np.concatenate([v[d] for v, d in zip(per_seed, draws, strict=True)], axis=1).mean(
            axis=1
        )

    r_low, r_high = point(low), point(high)
    b_low, b_high = boot(low), boot(high)
    gap = b_high - b_low
    gap_lo, gap_hi = _interval(gap)
    ci_low, ci_high = _interval(b_low), _interval(b_high)
    measured = gap_lo > 0.0
    out: dict[str, Any] = {
        "reference_returns": {
            low: {"mean": r_low, "low": ci_low[0], "high": ci_low[1]},
            high: {"mean": r_high, "low": ci_high[0], "high": ci_high[1]},
        },
        "headroom": {"mean": r_high - r_low, "low": gap_lo, "high": gap_hi},
        "measured": bool(measured),
        "apart": bool(ci_low[1] < ci_high[0]),
        "agents": {},
    }
    for name in table:
        if not measured:
            out["agents"][name] = None
            continue
        score = 100.0 * (point(name) - r_low) / (r_high - r_low)
        samples = 100.0 * (boot(name) - b_low) / gap
        lo, hi = _interval(samples)
        out["agents"][name] = {"score": score, "low": lo, "high": hi}
    return out


def normalized_scores(
    doc: dict[str, Any],
    low: str | None = None,
    high: str | None = None,
    reps: int = stats.DEFAULT_REPS,
    seed: int = 0,
) -> dict[str, Any] | None:
    """The normalized score of every agent of one task's evaluation document, per wind
    percentile and over all, with 95 % paired stratified-bootstrap intervals.

    ``low`` and ``high`` (default: the task's :data:`REFERENCES`) must be among the agents
    evaluated; None when either is missing. Returns ``{"low", "high", "metric",
    "percentiles": {p: cell}, "all": cell}``, a cell holding ``headroom`` (R_high - R_low with
    its interval), ``measured`` (that interval above 0), ``apart`` (the two references' own
    return intervals disjoint), their ``reference_returns`` and ``agents[name]`` = ``{"score",
    "low", "high"}`` (None where no headroom is measured).
    """
    default = REFERENCES.get(doc.get("task", ""), (None, None))
    low = default[0] if low is None else low
    high = default[1] if high is None else high
    agents = doc["agents"]
    if low not in agents or high not in agents or low == high:
        return None
    pcts = list(agents[low]["percentiles"])
    tables: dict[str, dict[str, np.ndarray]] = {}
    for p in pcts:
        seeds = sorted({int(e["seed"]) for e in agents[low]["percentiles"][p]["episodes"]})
        tables[p] = {name: _returns(a, p, seeds) for name, a in agents.items()}
    out: dict[str, Any] = {
        "low": low,
        "high": high,
        "metric": "mean return",
        "percentiles": {
            p: _cell({n: [m] for n, m in tables[p].items()}, low, high, reps, seed) for p in pcts
        },
    }
    if len(pcts) > 1:
        pooled = {name: [tables[p][name] for p in pcts] for name in agents}
        out["all"] = _cell(pooled, low, high, reps, seed)
    return out
