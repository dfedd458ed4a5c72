"""Agents side by side on the paired test episodes: the JSON document of an evaluation."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from agents import stats
from agents.base import ENV_IDS, check_task, layout_of
from agents.controllers import is_controller
from agents.evaluation.episodes import run_episodes
from agents.evaluation.names import AgentEntry, resolve_agents
from agents.evaluation.scores import normalized_scores
from agents.evaluation.seeds import chosen_episodes, default_percentiles, suite_seeds
from agents.evaluation.summary import INTERVAL_METRICS, METRICS, compare, summarise
from agents.policy import policy_layout
from agents.registry import PLANNERS, make_agent

PROGRESS_EVERY_S = 5.0
"""How often a running evaluation reports its progress (a line on the log)."""


class Progress:
    """``run_episodes``' progress as a line on the log every PROGRESS_EVERY_S seconds: the
    agent and percentile, the step of the longest episode of its limit, the episodes done."""

    def __init__(self, log: Callable[[str], None], what: str) -> None:
        self.log, self.what = log, what
        self.t0 = self.last = time.perf_counter()

    def __call__(self, step: int, max_steps: int, done: int, total: int) -> None:
        now = time.perf_counter()
        if now - self.last < PROGRESS_EVERY_S or done == total:
            return
        self.last = now
        of = f"/{max_steps}" if max_steps else ""
        self.log(
            f"    {self.what}: step {step}{of}, {done}/{total} episodes done "
            f"({now - self.t0:.0f} s)"
        )


def _extras_needed(entries: Sequence[AgentEntry], task: str, kwargs: dict[str, Any]) -> dict:
    """The observation options (``observe_wind_percentile``, ``observe_goal``, the leads of
    ``observe_forecast_h``) a trained policy among the agents needs and ``kwargs`` does not
    set: the suite is played with them, as they do not change the episodes (the other agents
    read their own components and leave the extras out), so a policy trained with the goal
    offset or a forecast is evaluated by name. Read from the policies' agent.json."""
    given = layout_of(kwargs, task)
    needed: dict[str, Any] = {}
    leads = set(given["observe_forecast_h"])
    for entry in entries:
        for spec in entry.specs:
            if is_controller(str(spec)) or str(spec) in PLANNERS:
                continue
            try:
                trained = policy_layout(spec)
            except FileNotFoundError:  # not a policy: make_agent says what it is not
                continue
            for key in ("observe_wind_percentile", "observe_goal"):
                if trained[key] and not given[key]:
                    needed[key] = True
            leads |= set(trained["observe_forecast_h"])
    if leads != set(given["observe_forecast_h"]):
        needed["observe_forecast_h"] = tuple(sorted(leads))
    return needed


def evaluate(
    agents: Sequence[str | AgentEntry],
    task: str,
    percentiles: Sequence[float] | None = None,
    suite: str = "small",
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    n_links: int = 3,
    log: Callable[[str], None] | None = None,
    baseline: str | None = None,
    reps: int = stats.DEFAULT_REPS,
    episodes: Sequence[int] | None = None,
    references: tuple[str, str] | None = None,
) -> dict[str, Any]:
    """Evaluate agents side by side on the suite's paired test episodes (or on the test-split
    seeds ``episodes``, e.g. those another agent broke in); returns the JSON
    document (every episode, per-percentile and all-percentile summaries with intervals, per-run
    summaries of agents with several training runs, and the probability of improvement of
    every agent over ``baseline``, default the first agent, on the return), and the normalized
    scores (:func:`~agents.evaluation.scores.normalized_scores`) between ``references`` (the
    best rule and the clairvoyant planner; default the task's) where both were evaluated.

    ``agents`` are specs (see :func:`resolve_agents`; one that does not apply to ``task`` is a
    ValueError here) or resolved entries.
    """
    check_task(task)
    entries: list[AgentEntry] = []
    specs = [a for a in agents if not isinstance(a, AgentEntry)]
    if specs:
        found, skipped = resolve_agents(specs, task)
        if skipped:
            raise ValueError("; ".join(f"agent {s!r}: {why}" for s, why in skipped))
        it = iter(found)
        entries = [a if isinstance(a, AgentEntry) else next(it) for a in agents]
    else:
        entries = list(agents)
    pcts = [float(p) for p in (percentiles or default_percentiles(task))]
    seeds = suite_seeds(suite, seed) if episodes is None else chosen_episodes(episodes)
    kwargs = {"gusts": True, **(env_kwargs or {})}
    kwargs.setdefault("n_links", n_links)
    kwargs.update(_extras_needed(entries, task, kwargs))
    layout = layout_of(kwargs, task)  # the observation every agent reads
    results: dict[str, Any] = {}
    for entry in entries:
        for spec in entry.specs:  # fail before the long runs: layout or task mismatches
            make_agent(spec, task, **layout)
        runs = [
            {"spec": s, "label": lab, "train_seed": ts}
            for s, lab, ts in zip(entry.specs, entry.labels, entry.train_seeds, strict=True)
        ]
        res: dict[str, Any] = {
            "spec": entry.specs[0] if entry.n_runs == 1 else list(entry.specs),
            "runs": runs,
            "percentiles": {},
        }
        by_run: dict[str, dict[str, list]] = {r["label"]: {} for r in runs}
        for p in pcts:
            t0 = time.perf_counter()
            per_run = []
            for run in runs:
                eps = run_episodes(
                    lambda s=run["spec"]: make_agent(s, task, **layout),
                    task,
                    p,
                    seeds,
                    kwargs,
                    progress=Progress(log, f"{entry.name} p{p:g} {run['label']}".strip())
                    if log
                    else None,
                )
                for e in eps:
                    e["run"] = run["label"]
                per_run.append(eps)
                by_run[run["label"]][f"{p:g}"] = eps
            summary = summarise([e for r in per_run for e in r], per_run, reps=reps)
            summary["wall_s"] = time.perf_counter() - t0
            res["percentiles"][f"{p:g}"] = {
                "summary": summary,
                "episodes": [e for r in per_run for e in r],
            }
            if log:
                r = summary["intervals"]["return"]
                done = (
                    f"on station {summary['intervals']['station_time_s']['mean'] / 3600:.2f} h"
                    if task == "station"
                    else f"success {summary['success_rate']:.0%}"
                )
                log(
                    f"  {entry.name:<22} p{p:g}: {done}, "
                    f"breaks {summary['break_rate']:.0%}, return {r['mean']:.1f} "
                    f"[{r['mean_low']:.1f}, {r['mean_high']:.1f}] ({summary['wall_s']:.1f} s)"
                )
        cells = [eps for lab in by_run for eps in by_run[lab].values()]
        res["all"] = {"summary": summarise([e for c in cells for e in c], cells, reps=reps)}
        if entry.n_runs > 1:
            res["per_run"] = {
                lab: {
                    "percentiles": {q: {"summary": summarise(e, reps=reps)} for q, e in d.items()},
                    "all": {
                        "summary": summarise(
                            [e for v in d.values() for e in v], list(d.values()), reps=reps
                        )
                    },
                }
                for lab, d in by_run.items()
            }
        results[entry.name] = res
    doc = {
        "task": task,
        "env_id": ENV_IDS[task],
        "suite": suite if episodes is None else "episodes",
        "seed": seed,
        "seeds": seeds,
        "split": "test",
        "percentiles": pcts,
        "env_kwargs": kwargs,
        "metrics": list(METRICS),
        "interval_metrics": [m[0] for m in INTERVAL_METRICS],
        "bootstrap": {"reps": reps, "seed": 0, "confidence": 0.95, "method": "percentile"},
        "agents": results,
    }
    doc["comparisons"] = compare(doc, baseline, reps=reps)
    low, high = references if references is not None else (None, None)
    doc["scores"] = normalized_scores(doc, low, high, reps=reps)
    return doc
