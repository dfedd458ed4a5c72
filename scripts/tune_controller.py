"""Tune the tension-limited controller's parameters on the training seeds (CMA-ES, no new deps).

    python scripts/tune_controller.py --task deploy --n-seeds 16 --popsize 8 --generations 10 \
        --write agents/tuned_controllers.json

For each task the parameters that matter (deploy: set_fraction, band, cruise_mps; retrieve:
set_fraction, band, floor, reel_in_mps, max_vented_fraction) are searched in a unit cube by a
small (mu/mu_w, lambda) CMA-ES started at :class:`~agents.rule_based.TensionLimited`'s defaults,
maximising the mean (or IQM) episode return over the ``train`` seed split at every percentile of
the task (deploy 75/90/95, retrieve 75/90; gusts on). A generation's candidates run together as
one batched evaluation per percentile (``agents.evaluation.run_episodes``, the benchmark's own
episodes), so the budget is ``1 + popsize x generations`` candidates x ``n_seeds x
len(percentiles)`` episodes. The best candidate seen (the start included) is returned, so the
result is never worse than the defaults on the training seeds. ``--write`` records the
parameters with the command, budget and scores in the JSON that ``tension-limited-tuned`` loads;
``--held-out`` also scores start and result on a disjoint seed range.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent, check_task
from agents.evaluation import DEFAULT_PERCENTILES, run_episodes
from agents.rule_based import TUNED_CONTROLLERS_PATH, TensionLimited

try:  # the evaluation protocol's disjoint seed splits, once they exist
    from agents.evaluation import split_seeds
except ImportError:  # stand-in with the same signature: "train" is range(n)

    def split_seeds(split: str, n: int) -> list[int]:
        """Seeds of a split; stand-in until agents.evaluation provides it ("train": 0..n-1)."""
        offsets = {"train": 0, "validation": 1_000_000, "test": 2_000_000}
        if split not in offsets:
            raise ValueError(f"split must be one of {tuple(offsets)}, got {split!r}")
        return [offsets[split] + i for i in range(int(n))]


@dataclass(frozen=True)
class Param:
    """One tuned quantity: its range in the constructor's units (band as a fraction of
    set_fraction, so any point of the cube is a valid controller)."""

    name: str
    low: float
    high: float


PARAMS: dict[str, tuple[Param, ...]] = {
    "deploy": (
        Param("set_fraction", 0.3, 0.95),
        Param("band_ratio", 0.05, 0.95),
        Param("cruise_mps", 2.0, 15.0),
    ),
    "retrieve": (
        Param("set_fraction", 0.3, 0.95),
        Param("band_ratio", 0.05, 0.95),
        Param("floor", 0.05, 1.0),
        Param("reel_in_mps", 1.0, 5.0),
        Param("max_vented_fraction", 0.0, 0.6),
    ),
}


def defaults(task: str) -> dict[str, float]:
    """TensionLimited's default parameters for ``task`` (the tuner's start)."""
    tl = TensionLimited(check_task(task))
    return {k: getattr(tl, k) for k in _CONSTRUCTOR[task]}


_CONSTRUCTOR = {
    "deploy": ("set_fraction", "band", "cruise_mps"),
    "retrieve": ("set_fraction", "band", "floor", "reel_in_mps", "max_vented_fraction"),
}


def to_params(task: str, x: np.ndarray) -> dict[str, float]:
    """The constructor's keyword arguments at unit-cube point ``x`` (clipped to the cube)."""
    x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
    v = {p.name: p.low + xi * (p.high - p.low) for p, xi in zip(PARAMS[task], x, strict=True)}
    v["band"] = v.pop("band_ratio") * v["set_fraction"]
    return {k: round(float(v[k]), 4) for k in _CONSTRUCTOR[task]}


def to_unit(task: str, params: dict[str, float]) -> np.ndarray:
    """The unit-cube point of constructor keyword arguments (inverse of :func:`to_params`)."""
    v = dict(params)
    v["band_ratio"] = v["band"] / v["set_fraction"]
    return np.array([(v[p.name] - p.low) / (p.high - p.low) for p in PARAMS[task]])


class _Population(Agent):
    """Several TensionLimited controllers as one stateless agent: rows [k n, (k + 1) n) of a
    batch are controller k's (the evaluator's seeds are the training seeds repeated)."""

    name = "tension-limited-population"

    def __init__(self, task: str, candidates: Sequence[dict[str, float]], n_rows: int) -> None:
        super().__init__(task)
        self.members = [TensionLimited(task, **c) for c in candidates]
        self.n_rows = n_rows

    def act_batch(self, observations: np.ndarray) -> np.ndarray:
        obs = np.asarray(observations)
        n = self.n_rows
        return np.concatenate(
            [m.act_batch(obs[k * n : (k + 1) * n]) for k, m in enumerate(self.members)]
        )


def iqm(values: np.ndarray) -> float:
    """Interquartile mean: the mean after trimming floor(n / 4) values from each end (as
    ``scipy.stats.trim_mean(values, 0.25)``, which rliable's IQM uses)."""
    v = np.sort(np.asarray(values, dtype=float))
    k = v.size // 4
    return float(v[k : v.size - k].mean())


def score_candidates(
    task: str,
    candidates: Sequence[dict[str, float]],
    seeds: Sequence[int],
    percentiles: Sequence[float],
    metric: str = "mean",
    env_kwargs: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Each candidate's objective (``metric`` of its returns over seeds x percentiles) and its
    per-percentile mean return, success and break rates; all candidates run as one batch."""
    if metric not in ("mean", "iqm"):
        raise ValueError(f"metric must be 'mean' or 'iqm', got {metric!r}")
    n, c = len(seeds), len(candidates)
    kwargs = {"gusts": True, **(env_kwargs or {})}
    per: list[dict[str, Any]] = [{"returns": [], "percentiles": {}} for _ in range(c)]
    for p in percentiles:
        eps = run_episodes(
            lambda: _Population(task, candidates, n), task, p, list(seeds) * c, kwargs
        )
        for k in range(c):
            mine = eps[k * n : (k + 1) * n]
            ret = np.array([e["return"] for e in mine])
            per[k]["returns"] += ret.tolist()
            per[k]["percentiles"][f"{p:g}"] = {
                "mean_return": round(float(ret.mean()), 3),
                "success_rate": float(np.mean([e["success"] for e in mine])),
                "break_rate": float(np.mean([e["broken"] for e in mine])),
            }
    agg = iqm if metric == "iqm" else (lambda r: float(np.mean(r)))
    return [
        {"objective": round(agg(np.array(s["returns"])), 4), "percentiles": s["percentiles"]}
        for s in per
    ]


def cma_es(
    evaluate: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    sigma0: float,
    popsize: int,
    generations: int,
    seed: int,
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Maximise over the unit cube with CMA-ES (Hansen's (mu/mu_w, lambda) with rank-one and
    rank-mu updates and cumulative step-size adaptation); samples are clipped into the cube
    and the clipped points are what is evaluated and learnt from. ``evaluate`` maps a
    (popsize, d) array to its fitnesses. Returns every generation's (points, fitnesses)."""
    rng = np.random.default_rng(seed)
    n = x0.size
    lam = int(popsize)
    mu = lam // 2
    w = np.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
    w /= w.sum()
    mueff = 1.0 / np.sum(w**2)
    cc = (4 + mueff / n) / (n + 4 + 2 * mueff / n)
    cs = (mueff + 2) / (n + mueff + 5)
    c1 = 2 / ((n + 1.3) ** 2 + mueff)
    cmu = min(1 - c1, 2 * (mueff - 2 + 1 / mueff) / ((n + 2) ** 2 + mueff))
    damps = 1 + 2 * max(0.0, math.sqrt((mueff - 1) / (n + 1)) - 1) + cs
    chi_n = math.sqrt(n) * (1 - 1 / (4 * n) + 1 / (21 * n**2))
    m, sigma = np.clip(x0.astype(float), 0.0, 1.0), float(sigma0)
    cov, ps, pc = np.eye(n), np.zeros(n), np.zeros(n)
    history = []
    for g in range(generations):
        vals, vecs = np.linalg.eigh(cov)
        d = np.sqrt(np.maximum(vals, 1e-20))
        z = rng.standard_normal((lam, n))
        x = np.clip(m + sigma * (z * d) @ vecs.T, 0.0, 1.0)
        f = np.asarray(evaluate(x), dtype=float)
        history.append((x, f))
        order = np.argsort(-f, kind="stable")[:mu]
        y = (x[order] - m) / sigma
        ymean = w @ y
        m = m + sigma * ymean
        inv_sqrt = vecs @ np.diag(1.0 / d) @ vecs.T
        ps = (1 - cs) * ps + math.sqrt(cs * (2 - cs) * mueff) * inv_sqrt @ ymean
        hsig = (
            np.linalg.norm(ps) / math.sqrt(1 - (1 - cs) ** (2 * (g + 1)))
            < (1.4 + 2 / (n + 1)) * chi_n
        )
        pc = (1 - cc) * pc + hsig * math.sqrt(cc * (2 - cc) * mueff) * ymean
        cov = (
            (1 - c1 - cmu) * cov
            + c1 * (np.outer(pc, pc) + (1 - hsig) * cc * (2 - cc) * cov)
            + cmu * (y.T * w) @ y
        )
        cov = (cov + cov.T) / 2
        sigma *= math.exp((cs / damps) * (np.linalg.norm(ps) / chi_n - 1))
    return history


def tune(
    task: str,
    n_seeds: int = 16,
    popsize: int = 8,
    generations: int = 10,
    sigma0: float = 0.2,
    seed: int = 0,
    metric: str = "mean",
    percentiles: Sequence[float] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    start: dict[str, float] | None = None,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Tune TensionLimited for ``task`` on ``split_seeds("train", n_seeds)``; returns the best
    parameters seen (the start included) with their scores and the budget spent."""
    check_task(task)
    for name, v, lo in (
        ("n_seeds", n_seeds, 1),
        ("popsize", popsize, 2),
        ("generations", generations, 0),
    ):
        if not isinstance(v, (int, np.integer)) or v < lo:
            raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
    pcts = [float(p) for p in (percentiles or DEFAULT_PERCENTILES[task])]
    seeds = split_seeds("train", n_seeds)
    start = dict(start or defaults(task))
    t0 = time.perf_counter()
    start_score = score_candidates(task, [start], seeds, pcts, metric, env_kwargs)[0]
    best = {"params": start, **start_score}
    evaluated = 1
    if log:
        log(f"{task}: start {start} -> {metric} {start_score['objective']:.2f}")

    def evaluate(x: np.ndarray) -> np.ndarray:
        nonlocal best, evaluated
        cands = [to_params(task, xi) for xi in x]
        scores = score_candidates(task, cands, seeds, pcts, metric, env_kwargs)
        evaluated += len(cands)
        for c, s in zip(cands, scores, strict=True):
            if s["objective"] > best["objective"]:
                best = {"params": c, **s}
        if log:
            log(
                f"  {evaluated - 1:4d} candidates, generation best "
                f"{max(s['objective'] for s in scores):.2f}, best so far {best['objective']:.2f} "
                f"({time.perf_counter() - t0:.0f} s)"
            )
        return np.array([s["objective"] for s in scores])

    cma_es(evaluate, to_unit(task, start), sigma0, popsize, generations, seed)
    return {
        "task": task,
        "params": best["params"],
        "train": {k: best[k] for k in ("objective", "percentiles")},
        "start": {"params": start, **start_score},
        "metric": metric,
        "seeds": {"split": "train", "n": n_seeds, "first": seeds[0], "last": seeds[-1]},
        "percentiles": pcts,
        "env_kwargs": {"gusts": True, **(env_kwargs or {})},
        "budget": {
            "candidates": evaluated,
            "episodes_per_candidate": n_seeds * len(pcts),
            "popsize": popsize,
            "generations": generations,
            "sigma0": sigma0,
            "cma_seed": seed,
            "wall_s": round(time.perf_counter() - t0, 1),
        },
    }


def held_out(
    task: str, params: Sequence[dict[str, float]], seeds: Sequence[int], pcts: Sequence[float]
) -> list[dict[str, Any]]:
    """Scores (mean return) of parameter sets on other seeds, e.g. the defaults and the result."""
    return score_candidates(task, params, seeds, pcts, "mean")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--task", type=str.lower, choices=("deploy", "retrieve"), required=True)
    ap.add_argument("--n-seeds", type=int, default=16, help="training seeds per percentile")
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--generations", type=int, default=10)
    ap.add_argument("--sigma0", type=float, default=0.2, help="initial step (unit cube)")
    ap.add_argument("--seed", type=int, default=0, help="CMA-ES sampling seed")
    ap.add_argument("--metric", choices=("mean", "iqm"), default="mean")
    ap.add_argument(
        "--held-out",
        type=int,
        nargs=2,
        metavar=("FIRST", "COUNT"),
        help="also score start and result on seeds FIRST..FIRST+COUNT-1",
    )
    ap.add_argument("--write", type=Path, help=f"update this JSON (e.g. {TUNED_CONTROLLERS_PATH})")
    args = ap.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    res = tune(
        args.task,
        args.n_seeds,
        args.popsize,
        args.generations,
        args.sigma0,
        args.seed,
        args.metric,
        log=log,
    )
    res["command"] = "python scripts/tune_controller.py " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    if args.held_out:
        first, count = args.held_out
        seeds = list(range(first, first + count))
        start_s, best_s = held_out(
            args.task, [res["start"]["params"], res["params"]], seeds, res["percentiles"]
        )
        res["held_out"] = {"seeds": [first, first + count - 1], "start": start_s, "tuned": best_s}
    print(json.dumps(res, indent=1))
    if args.write:
        doc = json.loads(args.write.read_text()) if args.write.exists() else {}
        doc[args.task] = res
        args.write.write_text(json.dumps(doc, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
