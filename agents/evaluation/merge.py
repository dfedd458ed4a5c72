"""Evaluations made apart, on the same paired episodes, as one document: the ladder of a task.

    python -m agents.evaluation.merge docs/results/baselines.json.gz ladder-mpc.json.gz \
        --task deploy --percentiles 95 --json docs/results/ladder-deploy.json.gz

The planners cost minutes an episode and the rules a fraction of a second, so a ladder's rungs
are evaluated by separate commands (in parallel, or on other days) and merged here. Every part
must have played the same test seeds in the same environment setting (the observation
options aside: what an agent observes does not change the episode, so an agent observing a
forecast is merged with those that do not, its options recorded with its results; an agent
in several parts pools its percentiles, one evaluated here and one there, and where two
parts share one its returns must be the same); the merged document keeps the percentiles
asked for (default: those every agent has), recomputes the summaries
over them, the comparison with the first agent and the normalized scores, and records every
part's command.
"""

from __future__ import annotations

import argparse
import copy
import gzip
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents import stats
from agents.evaluation.scores import normalized_scores
from agents.evaluation.summary import compare, summarise
from agents.evaluation.writers import write_json


def _load(path: Path) -> dict[str, Any]:
    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="utf-8") as fh:
        return json.load(fh)


def _pcts_key(p: float | str) -> str:
    return f"{float(p):g}"


def _restricted(res: dict[str, Any], pcts: list[str], reps: int) -> dict[str, Any]:
    """An agent's results on ``pcts`` only, its all-percentile summaries recomputed."""
    out = copy.deepcopy(res)
    out["percentiles"] = {p: out["percentiles"][p] for p in pcts}
    cells = [out["percentiles"][p]["episodes"] for p in pcts]
    out["all"] = {"summary": summarise([e for c in cells for e in c], cells, reps=reps)}
    for label, run in (out.get("per_run") or {}).items():
        run["percentiles"] = {p: run["percentiles"][p] for p in pcts}
        mine = [[e for e in c if e.get("run", "") == label] for c in cells]
        run["all"] = {"summary": summarise([e for c in mine for e in c], mine, reps=reps)}
    return out


OBSERVATION_OPTIONS = ("observe_wind_percentile", "observe_goal", "observe_forecast_h")
"""Environment options that change what the agent observes, not the episode (the forecast's
draws come from a copy of the episode's generator: tests/tasks/test_forecast.py)."""


def _split(env_kwargs: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the episode's setting, the observation options) of a part's ``env_kwargs``."""
    seen = {k: v for k, v in env_kwargs.items() if k in OBSERVATION_OPTIONS}
    return {k: v for k, v in env_kwargs.items() if k not in OBSERVATION_OPTIONS}, seen


def _returns(res: dict[str, Any], pcts: list[str]) -> list[list[float]]:
    return [[e["return"] for e in res["percentiles"][p]["episodes"]] for p in pcts]


def _check_same(parts: list[dict[str, Any]]) -> None:
    first = parts[0]
    for other in parts[1:]:
        for key in ("task", "env_kwargs", "seeds"):
            a, b = first[key], other[key]
            if key == "env_kwargs":
                a, b = _split(a or {})[0], _split(b or {})[0]
            if a != b:
                raise ValueError(
                    f"the parts differ in {key!r} ({a!r} vs {b!r}): a ladder compares the "
                    "same episodes"
                )


def _pool(parts: list[dict[str, Any]]) -> dict[str, tuple[dict[str, Any], dict[str, Any]]]:
    """Every agent's results over the parts: (its percentiles' cells pooled, the observation
    options of the part it first appears in). An agent in several parts adds the percentiles
    it lacked; where two parts share one, their returns must be equal."""
    pooled: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
    for doc in parts:
        observed = _split(doc.get("env_kwargs") or {})[1]
        for name, res in doc["agents"].items():
            if name not in pooled:
                pooled[name] = (copy.deepcopy(res), observed)
                continue
            mine = pooled[name][0]
            for p, cell in res["percentiles"].items():
                if p not in mine["percentiles"]:
                    mine["percentiles"][p] = copy.deepcopy(cell)
                    for label, run in (res.get("per_run") or {}).items():
                        own = (mine.get("per_run") or {}).get(label)
                        if own is not None:
                            own["percentiles"][p] = copy.deepcopy(run["percentiles"][p])
                elif _returns(mine, [p]) != _returns(res, [p]):
                    raise ValueError(
                        f"agent {name!r} returns differently in two parts at p{p}: they did "
                        "not play the same episodes (another version or setting)"
                    )
    return pooled


def merge(
    parts: Sequence[dict[str, Any]],
    percentiles: Sequence[float] | None = None,
    reps: int = stats.DEFAULT_REPS,
) -> dict[str, Any]:
    """One task document from ``parts`` (task documents of the same task, seeds and setting;
    an agent in several pools its percentiles, see :func:`_pool`), on ``percentiles``
    (default: those every agent has). Its ``merged_from`` lists the commands that evaluated
    the parts (a merged part's own list)."""
    parts = list(parts)
    if not parts:
        raise ValueError("merge: no documents")
    _check_same(parts)
    pooled = _pool(parts)
    common = sorted(
        set.intersection(*(set(res["percentiles"]) for res, _ in pooled.values())), key=float
    )
    pcts = [_pcts_key(p) for p in percentiles] if percentiles else common
    agents: dict[str, Any] = {}
    for name, (res, observed) in pooled.items():
        missing = [p for p in pcts if p not in res["percentiles"]]
        if missing:
            raise ValueError(f"agent {name!r} has no episodes at percentile(s) {missing}")
        agents[name] = _restricted(res, pcts, reps)
        if observed:
            agents[name]["observation"] = observed
    out = {k: v for k, v in parts[0].items() if k not in ("agents", "comparisons", "scores")}
    out["env_kwargs"] = _split(parts[0].get("env_kwargs") or {})[0]
    out["percentiles"] = [float(p) for p in pcts]
    out["agents"] = agents
    # A part that is itself a merge (a rung added to a ladder) contributes its own parts.
    out["merged_from"] = [c for d in parts for c in d.get("merged_from") or [d.get("command", "")]]
    out["comparisons"] = compare(out, None, reps=reps)
    out["scores"] = normalized_scores(out, reps=reps)
    return out


def main(argv: list[str] | None = None) -> int:
    """The command line (see the module's docstring)."""
    ap = argparse.ArgumentParser(prog="python -m agents.evaluation.merge", description=__doc__)
    ap.add_argument("parts", nargs="+", type=Path, help="evaluation JSON files (--json)")
    ap.add_argument("--task", required=True, help="the task to merge")
    ap.add_argument("--percentiles", nargs="+", type=float, help="default: every part's")
    ap.add_argument("--reps", type=int, default=stats.DEFAULT_REPS)
    ap.add_argument("--json", type=Path, required=True, help="the merged file")
    args = ap.parse_args(argv)
    missing = [str(p) for p in args.parts if not p.exists()]
    if missing:
        ap.error(f"no such file: {', '.join(missing)}")
    files = [_load(p) for p in args.parts]
    try:
        parts = [f["tasks"][args.task] for f in files]
    except KeyError:
        ap.error(f"a part has no {args.task!r} evaluation")
    try:
        doc = merge(parts, args.percentiles, reps=args.reps)
    except ValueError as err:
        ap.error(str(err))
    command = "python -m agents.evaluation.merge " + " ".join(
        [*map(str, args.parts), "--task", args.task]
        + (["--percentiles", *(f"{p:g}" for p in args.percentiles)] if args.percentiles else [])
        + ["--json", str(args.json)]
    )
    doc["command"] = command
    write_json(
        {"command": command, "date": time.strftime("%Y-%m-%d"), "tasks": {args.task: doc}},
        args.json,
    )
    pcts = ", ".join(f"p{p:g}" for p in doc["percentiles"])
    print(f"wrote {args.json}: {args.task}, {len(doc['agents'])} agents, {pcts}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
