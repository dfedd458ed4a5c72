"""The evaluation protocol: disjoint seed splits, fixed paired test suites, interval estimates.

**Seed splits** (:func:`split_seeds`). Every episode seed belongs to exactly one of three
disjoint integer ranges:

| split | seeds | used for |
| --- | --- | --- |
| ``train`` | [0, 2^29) | training envs (training seed s: s * 10,000 + i), tuning controllers |
| ``validation`` | [2^29, 2^30) | checkpoint selection (the same seeds at every percentile) |
| ``test`` | [2^30, 2^31 - 1) | the reported suites |

``split_seeds(split, n)`` is the first ``n`` seeds of a split (``start`` skips ahead); episodes
after the first in a training sub-environment come from its own generator, seeded from the
sub-environment's seed, so no test or validation episode is replayed in training.

**Suites** (:func:`suite_seeds`): ``tiny`` (2), ``small`` (10) and ``full`` (100) are prefixes of
one block of the test split; ``--seed k`` picks block k (seeds 2^30 + 1000 k + i), block 0 being
the reported one. Every agent and wind percentile plays the same seeds, so the episodes are
paired (same winds, same gust sequences). For every agent and percentile one
``TetherVectorEnv`` runs ``len(seeds)`` sub-environments, sub-environment i reset with
``seeds[i]``, until each has finished its first episode. By default with gusts (10 %
Ornstein-Uhlenbeck gusts on the mean Summer I wind); ``gusts=False`` gives the steady wind,
where every seed plays the same episode.

**Estimates** (:mod:`agents.stats`, after rliable): for every metric the mean and the IQM with
stratified-bootstrap 95 % intervals (strata: the training runs of an agent at one percentile;
for the row over all percentiles, percentiles x runs), Wilson intervals for the success and
break rates, and the probability of improvement over a baseline agent. The peak tension ratio
is summarised over the episodes that did not break (a breaking step reads above 1 and says
only that it broke: the break rate reports those), the time to goal over successful ones.

**Per-episode results** (the JSON's episodes, ``--episodes``) hold for the link count they
were made at: outcome rates agree between N = 3 and N = 20 (``agents.convergence``), but
which episodes of a close cell break can differ, and peak T/S at N = 3 reads a median 2.2 %
above N = 20's in the tension-limited controller's p90 launches (-0.9 to +4.5 % per episode).

**Agents with several training runs**: ``NAME=PATTERN[,PATTERN...]`` (glob patterns of policy
folders), a quoted glob, or several folders whose agent.json share the name and kind (final,
best, checkpoint) with different seeds are one entry, reported pooled and per run.
"""

from __future__ import annotations

import csv
import glob
import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tether_gym  # noqa: F401  (registers the environments)
from agents import stats
from agents.base import ENV_IDS, TASKS, Agent, check_task, parse_env_kwargs

SPLITS = {"train": (0, 2**29), "validation": (2**29, 2**30), "test": (2**30, 2**31 - 1)}
TRAIN_SEED_BLOCK = 10_000  # train-split seeds per training seed (sub-environments s*1e4 + i)
SUITE_BLOCK = 1_000  # test-split seeds per suite block (--seed)
SUITES = {"tiny": 2, "small": 10, "full": 100}
DEFAULT_PERCENTILES = {
    "deploy": (75.0, 90.0, 95.0),
    "retrieve": (75.0, 90.0),
    "station": (75.0, 90.0),
}
FALLBACK_PERCENTILES = (75.0, 90.0, 95.0)  # a task not listed above (e.g. a new one)
VALIDATION_EPISODES = 8  # per percentile, the training callback's default

OUTCOMES = ("success", "break", "ground", "diverged", "timeout")
"""An episode's outcome class (its record's ``outcome``): the task done; the cable broken; the
balloon out of lift (``info["ground_contact"]``: the balloon down at the winch's level, or a
slack cable); the integration failed; the time limit. (The cable lying on the ground at the
winch, ``info["cable_on_ground"]``, is a state with a cost, not an outcome.)"""

# Per-episode metrics (keys of each episode's record) and the aggregated ones of a table row.
EPISODE_KEYS = (
    "seed",
    "outcome",
    "success",
    "broken",
    "truncated",
    "return",
    "steps",
    "peak_tension_ratio",
    "peak_dynamic_pressure_pa",
    "time_to_goal_s",
    "max_downrange_km",
    "final_altitude_km",
    "final_cable_km",
    "helium_used_pct",
    "cost_steps",
)
NUMERIC_KEYS = tuple(k for k in EPISODE_KEYS if k != "outcome")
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
)


def default_percentiles(task: str) -> tuple[float, ...]:
    """The wind percentiles a task is evaluated at by default."""
    return DEFAULT_PERCENTILES.get(check_task(task), FALLBACK_PERCENTILES)


def split_seeds(split: str, n: int, start: int = 0) -> list[int]:
    """The first ``n`` episode seeds of ``split`` (``"train"``, ``"validation"``, ``"test"``),
    after skipping ``start``; the three splits are disjoint integer ranges (module docstring)."""
    if split not in SPLITS:
        raise ValueError(f"split must be one of {tuple(SPLITS)}, got {split!r}")
    for name, v in (("n", n), ("start", start)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 0:
            raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
    lo, hi = SPLITS[split]
    if lo + start + n > hi:
        raise ValueError(
            f"split {split!r} holds {hi - lo} seeds; start={start} + n={n} runs past its end"
        )
    return list(range(lo + int(start), lo + int(start) + int(n)))


def train_env_seed(training_seed: int) -> int:
    """The seed of a training run's vector environment (sub-environment i: this + i), in the
    train split: ``training_seed * 10,000`` (seed 0 keeps the shipped policies' env seed)."""
    if not isinstance(training_seed, (int, np.integer)) or training_seed < 0:
        raise ValueError(f"training_seed must be an integer >= 0, got {training_seed!r}")
    return split_seeds("train", 1, start=int(training_seed) * TRAIN_SEED_BLOCK)[0]


def validation_seeds(n: int = VALIDATION_EPISODES) -> list[int]:
    """The checkpoint-selection seeds (the same at every percentile)."""
    return split_seeds("validation", n)


def suite_seeds(suite: str, seed: int = 0) -> list[int]:
    """The suite's test-split seeds in block ``seed``; tiny ⊂ small ⊂ full (each a prefix)."""
    if suite not in SUITES:
        raise ValueError(f"suite must be one of {tuple(SUITES)}, got {suite!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0 (a block of the test split), got {seed!r}")
    return split_seeds("test", SUITES[suite], start=int(seed) * SUITE_BLOCK)


def chosen_episodes(seeds: Sequence[int]) -> list[int]:
    """``seeds`` as a list, checked to be distinct seeds of the test split."""
    lo, hi = SPLITS["test"]
    out = []
    for s in seeds:
        if not isinstance(s, (int, np.integer)) or isinstance(s, bool) or not lo <= s < hi:
            raise ValueError(f"episodes: a test-split seed in [{lo}, {hi}) expected, got {s!r}")
        out.append(int(s))
    if not out or len(set(out)) < len(out):
        raise ValueError(f"episodes: distinct test-split seeds expected, got {list(seeds)!r}")
    return out


def run_episodes(
    make_agent: Callable[[], Agent],
    task: str,
    percentile: float,
    seeds: Sequence[int],
    env_kwargs: dict[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Play the first episode of ``len(seeds)`` sub-environments; one record per seed.

    ``make_agent()`` builds the agent; a ``stateless`` agent acts on the whole batch, otherwise
    every episode gets its own instance reset with the episode's seed.
    """
    check_task(task)
    n = len(seeds)
    kwargs = dict(env_kwargs or {})
    kwargs["wind_percentile"] = float(percentile)
    env = gym.make_vec(ENV_IDS[task], num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    obs, info = env.reset(seed=list(seeds))
    first = make_agent()
    if first.stateless:
        first.reset(seed=None)
        agents = None
    else:
        agents = [first] + [make_agent() for _ in range(n - 1)]
        for a, s in zip(agents, seeds, strict=True):
            a.reset(seed=int(s))
    helium0 = np.asarray(info["helium_mass_kg"], dtype=float).copy()
    done = np.zeros(n, dtype=bool)
    rec = {
        "return": np.zeros(n),
        "steps": np.zeros(n, dtype=int),
        "peak_tension_ratio": np.asarray(info["tension_ratio_max"], dtype=float).copy(),
        "peak_dynamic_pressure_pa": np.asarray(info["dynamic_pressure_pa"], dtype=float).copy(),
        "max_downrange_km": np.abs(np.asarray(info["downrange_m"], dtype=float)) / 1000.0,
        "cost_steps": np.zeros(n),
        "outcome": np.full(n, "timeout", dtype=object),
        "success": np.zeros(n, dtype=bool),
        "broken": np.zeros(n, dtype=bool),
        "truncated": np.zeros(n, dtype=bool),
        "time_to_goal_s": np.full(n, np.nan),
        "final_altitude_km": np.zeros(n),
        "final_cable_km": np.zeros(n),
        "helium_used_pct": np.zeros(n),
    }
    while not done.all():
        if agents is None:
            actions = first.act_batch(obs)
        else:
            actions = np.stack([a.act(o) for a, o in zip(agents, obs, strict=True)])
        obs, reward, terminated, truncated, info = env.step(actions)
        live = ~done
        rec["return"][live] += reward[live]
        rec["steps"][live] += 1
        for key, src in (
            ("peak_tension_ratio", "tension_ratio_peak"),
            ("peak_dynamic_pressure_pa", "dynamic_pressure_pa"),
        ):
            rec[key][live] = np.maximum(rec[key][live], np.asarray(info[src])[live])
        drift = np.abs(np.asarray(info["downrange_m"])) / 1000.0
        rec["max_downrange_km"][live] = np.maximum(rec["max_downrange_km"][live], drift[live])
        rec["cost_steps"][live] += np.asarray(info["cost"])[live]
        ended = live & (terminated | truncated)
        if ended.any():
            succ = np.asarray(info["is_success"], dtype=bool)
            rec["success"][ended] = succ[ended]
            rec["broken"][ended] = np.asarray(info["broken"], dtype=bool)[ended]
            rec["truncated"][ended] = truncated[ended] & ~terminated[ended]
            for cls, flag in (
                ("success", succ),
                ("break", np.asarray(info["broken"], dtype=bool)),
                ("ground", np.asarray(info["ground_contact"], dtype=bool)),
                ("diverged", np.asarray(info["diverged"], dtype=bool)),
            ):
                rec["outcome"][ended & flag & terminated] = cls
            t = np.asarray(info["time_s"], dtype=float)
            rec["time_to_goal_s"][ended & succ] = t[ended & succ]
            rec["final_altitude_km"][ended] = np.asarray(info["altitude_m"])[ended] / 1000.0
            rec["final_cable_km"][ended] = np.asarray(info["cable_length_m"])[ended] / 1000.0
            vented = np.asarray(info["helium_vented_kg"], dtype=float)
            rec["helium_used_pct"][ended] = 100.0 * vented[ended] / helium0[ended]
            done |= ended
    env.close()
    out = []
    for i, s in enumerate(seeds):
        row: dict[str, Any] = {"seed": int(s)}
        for key in EPISODE_KEYS[1:]:
            v = rec[key][i]
            row[key] = v.item() if hasattr(v, "item") else v
        out.append(row)
    return out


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
    v = np.array([e[key] for e in keep], dtype=float)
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
    col = {k: np.array([e[k] for e in episodes], dtype=float) for k in NUMERIC_KEYS}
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


# ---------------------------------------------------------------------------- agents
GLOB_CHARS = frozenset("*?[")


@dataclass(frozen=True)
class AgentEntry:
    """One row group of the tables: a rule-based agent, or a learned agent's training runs.

    Attributes:
        name: the entry's name in the tables.
        specs: what :func:`agents.registry.make_agent` builds, one per run.
        labels: each run's label (``"seed 3"``; the spec where seeds repeat; ``""`` alone).
        train_seeds: each run's training seed (None for rule-based agents).
        task: the task the policies were trained for (None: a rule-based agent, any task).
    """

    name: str
    specs: tuple[str, ...]
    labels: tuple[str, ...]
    train_seeds: tuple[int | None, ...]
    task: str | None

    @property
    def n_runs(self) -> int:
        return len(self.specs)


@dataclass(frozen=True)
class _Policy:
    spec: str
    name: str
    task: str
    seed: int | None
    kind: str


def _policy_info(spec: str) -> _Policy:
    from agents.policy import policy_files, policy_path

    files = policy_files(policy_path(spec))
    if files.agent_json is None:
        raise FileNotFoundError(f"{spec}: no agent.json beside {files.model} or above it")
    meta = json.loads(files.agent_json.read_text())
    name = meta.get("name", files.model.parent.name)
    if files.kind == "checkpoint":
        name, kind = f"{name}@{files.steps}", f"checkpoint {files.steps}"
    elif files.kind == "best":
        name, kind = f"{name}@best", "best"
    else:
        kind = "final"
    seed = meta.get("seed")
    return _Policy(spec, name, meta["task"], None if seed is None else int(seed), kind)


def _unknown(spec: str, task: str) -> ValueError:
    from agents.registry import PLANNERS, list_agents

    return ValueError(
        f"unknown agent {spec!r}: expected one of {[*list_agents(task), *PLANNERS]}, a policy "
        "folder, a "
        "training run's best/ folder, a checkpoint zip, a glob of them, or NAME=PATTERN[,...]"
    )


def _expand(pattern: str) -> list[str]:
    """The files or folders a glob pattern matches (sorted), or the pattern if it has none."""
    if GLOB_CHARS & set(pattern):
        found = sorted(glob.glob(pattern))
        if not found:
            raise ValueError(f"agent pattern {pattern!r} matches no file or folder")
        return found
    return [pattern]


def _group(name: str, pols: list[_Policy]) -> AgentEntry:
    tasks = {p.task for p in pols}
    if len(tasks) > 1:
        raise ValueError(f"agent {name!r}: its runs were trained for different tasks {tasks}")
    seeds = [p.seed for p in pols]
    distinct = len(set(seeds)) == len(seeds) and None not in seeds
    labels = (
        tuple(f"seed {s}" for s in seeds)
        if len(pols) > 1 and distinct
        else tuple(p.spec for p in pols)
        if len(pols) > 1
        else ("",)
    )
    return AgentEntry(name, tuple(p.spec for p in pols), labels, tuple(seeds), tasks.pop())


def resolve_agents(
    specs: Sequence[str], task: str
) -> tuple[list[AgentEntry], list[tuple[str, str]]]:
    """The agent entries of ``specs`` for ``task``, and ``(spec, reason)`` for those skipped
    (policies trained for another task; ``ppo``/``sac`` where no such policy ships).

    A spec is a rule-based agent's name (``constant-<rate>mps`` for any constant rate), a
    shipped policy's name (``ppo`` alone: ``ppo-<task>``),
    a policy folder, a training run's ``best/``, a checkpoint zip, a glob of policies (one entry)
    or ``NAME=PATTERN[,PATTERN...]`` (one entry named NAME). Policy folders given one by one
    whose agent.json share the name and kind (final, best, checkpoint) and differ in seed are
    one entry too. Raises ValueError for an unknown agent.
    """
    from agents.policy import shipped_policies
    from agents.registry import CONSTANT_RATE, PLANNERS, RULE_BASED, STATION_AGENTS

    check_task(task)
    entries: list[AgentEntry] = []
    skipped: list[tuple[str, str]] = []
    loose: dict[str, list[_Policy]] = {}  # by name: policy folders given one by one
    order: list[tuple[str, Any]] = []

    def policies(paths: list[str], spec: str) -> list[_Policy]:
        try:
            return [_policy_info(p) for p in paths]
        except FileNotFoundError as err:
            raise ValueError(f"agent {spec!r}: {err}") from err

    for spec in specs:
        spec = str(spec)
        head, sep, tail = spec.partition("=")
        if sep and head and not Path(spec).exists() and "/" not in head:
            paths = [p for pat in tail.split(",") if pat for p in _expand(pat)]
            if not paths:
                raise ValueError(f"agent {spec!r}: no pattern after {head}=")
            order.append(("entry", _group(head, policies(paths, spec))))
        elif (
            spec in RULE_BASED
            or spec in PLANNERS
            or spec in STATION_AGENTS
            or CONSTANT_RATE.fullmatch(spec)
        ):
            order.append(("entry", AgentEntry(spec, (spec,), ("",), (None,), None)))
        elif spec in ("ppo", "sac", "tqc"):
            key = f"{spec}-{task}"
            if key not in shipped_policies():
                skipped.append((spec, f"no shipped {key} policy"))
                continue
            order.append(("entry", _group(key, policies([key], spec))))
        elif GLOB_CHARS & set(spec):
            pols = policies(_expand(spec), spec)
            names = {p.name for p in pols}
            name = names.pop() if len(names) == 1 else spec
            order.append(("entry", _group(name, pols)))
        else:
            from agents.policy import policy_path

            try:
                policy_path(spec)
            except FileNotFoundError:
                raise _unknown(spec, task) from None
            (pol,) = policies([spec], spec)
            if spec in shipped_policies():
                order.append(("entry", _group(pol.name, [pol])))
            else:
                key = f"{pol.name}\0{pol.kind}"
                if key not in loose:
                    loose[key] = []
                    order.append(("loose", key))
                loose[key].append(pol)
    for kind, item in order:
        if kind == "entry":
            entries.append(item)
            continue
        pols = loose[item]
        seeds = [p.seed for p in pols]
        if len(pols) > 1 and (None in seeds or len(set(seeds)) < len(seeds)):
            entries.extend(_group(f"{p.name} ({p.spec})", [p]) for p in pols)
        else:
            entries.append(_group(pols[0].name, pols))
    kept = []
    for e in entries:
        if e.task is not None and e.task != task:
            skipped.append((e.name, f"trained for {e.task!r}, not {task!r}"))
        else:
            kept.append(e)
    names = [e.name for e in kept]
    seen: set[str] = set()
    for i, e in enumerate(kept):
        name = e.name
        if names.count(name) > 1 and e.specs != (name,):
            name = f"{name} ({','.join(e.specs)})"
        k = 2
        while name in seen:  # the same agent twice: "name #2"
            name, k = f"{e.name} #{k}", k + 1
        seen.add(name)
        if name != e.name:
            kept[i] = AgentEntry(name, e.specs, e.labels, e.train_seeds, e.task)
    return kept, skipped


# ---------------------------------------------------------------------------- evaluate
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
) -> dict[str, Any]:
    """Evaluate agents side by side on the suite's paired test episodes (or on the test-split
    seeds ``episodes``, e.g. those another agent broke in); returns the JSON
    document (every episode, per-percentile and all-percentile summaries with intervals, per-run
    summaries of agents with several training runs, and the probability of improvement of
    every agent over ``baseline``, default the first agent, on the return).

    ``agents`` are specs (see :func:`resolve_agents`; one that does not apply to ``task`` is a
    ValueError here) or resolved entries.
    """
    from agents.registry import make_agent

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
    results: dict[str, Any] = {}
    for entry in entries:
        for spec in entry.specs:  # fail before the long runs: layout or task mismatches
            make_agent(spec, task, n_links=n_links)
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
                    lambda s=run["spec"]: make_agent(s, task, n_links=n_links),
                    task,
                    p,
                    seeds,
                    kwargs,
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
                log(
                    f"  {entry.name:<22} p{p:g}: success {summary['success_rate']:.0%}, "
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
    return doc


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


# ---------------------------------------------------------------------------- output
def _pct(r: dict[str, Any]) -> str:
    return f"{r['rate']:.0%} [{100 * r['low']:.0f}, {100 * r['high']:.0f}]"


def _ci(d: dict[str, Any] | None, fmt: str, which: str = "mean") -> str:
    if d is None:
        return "-"
    v, lo, hi = d[which], d[f"{which}_low"], d[f"{which}_high"]
    return f"{fmt.format(v)} [{fmt.format(lo)}, {fmt.format(hi)}]"


def _fmt(fmt: str, v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return fmt.format(v)


TABLE_HEAD = (
    "agent",
    "wind pct",
    "n",
    "success",
    "breaks",
    "return mean",
    "return IQM",
    "peak T/S (unbroken)",
    "peak T/S max (unbroken)",
    "peak q (Pa)",
    "time to goal (s)",
    "drift (km)",
    "helium used (%)",
)


def _row(name: str, p: str, s: dict[str, Any]) -> list[str]:
    iv = s["intervals"]
    if s["n_unbroken"] == 0:
        ts, ts_max = "all broken", "all broken"
    else:
        ts = _ci(iv["peak_tension_ratio"], "{:.3f}")
        ts_max = _fmt("{:.3f}", s["worst_peak_tension_ratio"])
    return [
        name,
        p,
        str(s["n_episodes"]),
        _pct(s["success"]),
        _pct(s["breaks"]),
        _ci(iv["return"], "{:.1f}"),
        _ci(iv["return"], "{:.1f}", "iqm"),
        ts,
        ts_max,
        _fmt("{:.0f}", s["mean_peak_dynamic_pressure_pa"]),
        _ci(iv["time_to_goal_s"], "{:.0f}"),
        _fmt("{:.1f}", s["mean_max_downrange_km"]),
        _ci(iv["helium_used_pct"], "{:.1f}"),
    ]


def table_rows(doc: dict[str, Any], overall: bool = True) -> list[list[str]]:
    """One row per agent and percentile (and one over all percentiles, ``overall``)."""
    rows = []
    for name, res in doc["agents"].items():
        for p, entry in res["percentiles"].items():
            rows.append(_row(name, p, entry["summary"]))
        if overall and len(res["percentiles"]) > 1 and "all" in res:
            rows.append(_row(name, "all", res["all"]["summary"]))
    return rows


def _markdown(head: Sequence[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def format_table(doc: dict[str, Any], overall: bool = True) -> str:
    """A markdown table: one row per agent and percentile, the 95 % intervals in brackets
    (Wilson for the rates, stratified bootstrap for the rest); peak T/S over the episodes that
    did not break; time to goal over the successful ones."""
    return _markdown(TABLE_HEAD, table_rows(doc, overall))


def format_runs_table(doc: dict[str, Any]) -> str | None:
    """Per training run of the agents with several (None if there are none)."""
    rows = []
    for name, res in doc["agents"].items():
        for label, run in (res.get("per_run") or {}).items():
            for p, entry in run["percentiles"].items():
                rows.append(_row(f"{name} {label}", p, entry["summary"]))
            if len(run["percentiles"]) > 1:
                rows.append(_row(f"{name} {label}", "all", run["all"]["summary"]))
    return _markdown(TABLE_HEAD, rows) if rows else None


def format_comparison(doc: dict[str, Any]) -> str | None:
    """P(agent > baseline) on the return per percentile and over all, with 95 % intervals."""
    comp = doc.get("comparisons")
    if not comp:
        return None
    pcts = list(next(iter(comp["agents"].values())))
    head = ["agent", *[f"p{p}" if p != "all" else "all" for p in pcts]]
    rows = [
        [name, *[f"{r[p]['poi']:.2f} [{r[p]['low']:.2f}, {r[p]['high']:.2f}]" for p in pcts]]
        for name, r in comp["agents"].items()
    ]
    title = f"P({comp['metric']} of agent > {comp['metric']} of {comp['baseline']}):"
    return title + "\n\n" + _markdown(head, rows)


def format_report(doc: dict[str, Any]) -> str:
    """The main table, the per-run table and the comparison, as markdown."""
    parts = [format_table(doc)]
    runs = format_runs_table(doc)
    if runs:
        parts.append("Per training run:\n\n" + runs)
    comp = format_comparison(doc)
    if comp:
        parts.append(comp)
    return "\n\n".join(parts)


def _clean(o):
    """JSON-ready: NaN and inf as null (strict JSON), numpy scalars as Python ones."""
    if isinstance(o, dict):
        return {str(k): _clean(v) for k, v in o.items()}
    if isinstance(o, (list, tuple, np.ndarray)):
        return [_clean(v) for v in o]
    if isinstance(o, (np.integer, np.bool_)):
        return o.item()
    if isinstance(o, (float, np.floating)):
        return float(o) if math.isfinite(o) else None
    return o


def write_json(doc: dict[str, Any], path: Path) -> None:
    """The document as strict JSON (NaN as null); a path ending in ``.gz`` gets it compact and
    gzipped with reproducible bytes (the committed results under ``docs/results/``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix == ".gz":
        import gzip

        data = json.dumps(_clean(doc), separators=(",", ":"), default=str, allow_nan=False)
        with gzip.GzipFile(path, "wb", mtime=0) as fh:
            fh.write(data.encode())
        return
    path.write_text(json.dumps(_clean(doc), indent=1, default=str, allow_nan=False) + "\n")


SUMMARY_CSV_EXTRA = (
    "success_low",
    "success_high",
    "break_low",
    "break_high",
    *[
        f"{m[0]}_{k}"
        for m in INTERVAL_METRICS
        for k in ("mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high", "n")
    ],
)


def _summary_csv_row(s: dict[str, Any]) -> list[Any]:
    row = [s[m] for m in METRICS]
    row += [s["success"]["low"], s["success"]["high"], s["breaks"]["low"], s["breaks"]["high"]]
    for name, _, _ in INTERVAL_METRICS:
        d = s["intervals"][name]
        keys = ("mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high", "n")
        row += [(d[k] if d else "") for k in keys]
    return row


def write_csv(docs: Sequence[dict[str, Any]], path: Path) -> Path:
    """The summaries (one row per task, agent, run and percentile, ``all`` included) at
    ``path``, and every episode at ``<path stem>_episodes.csv`` beside it; returns the latter."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "agent", "run", "wind_percentile", *METRICS, *SUMMARY_CSV_EXTRA])
        for doc in docs:
            for name, res in doc["agents"].items():
                groups = [("all runs", res), *(res.get("per_run") or {}).items()]
                for label, g in groups:
                    for p, entry in g["percentiles"].items():
                        w.writerow(
                            [doc["task"], name, label, p, *_summary_csv_row(entry["summary"])]
                        )
                    if "all" in g:
                        w.writerow(
                            [
                                doc["task"],
                                name,
                                label,
                                "all",
                                *_summary_csv_row(g["all"]["summary"]),
                            ]
                        )
    episodes = path.with_name(f"{path.stem}_episodes.csv")
    with episodes.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "agent", "run", "wind_percentile", *EPISODE_KEYS])
        for doc in docs:
            for name, res in doc["agents"].items():
                for p, entry in res["percentiles"].items():
                    for e in entry["episodes"]:
                        w.writerow(
                            [doc["task"], name, e.get("run", ""), p, *[e[k] for k in EPISODE_KEYS]]
                        )
    return episodes


# Panels: (title, how to get (value, low, high) from a summary).
def _rate(key: str):
    return lambda s: (s[key]["rate"], s[key]["low"], s[key]["high"])


def _interval(name: str, which: str = "mean"):
    def get(s):
        d = s["intervals"][name]
        if d is None:
            return (math.nan, math.nan, math.nan)
        return (d[which], d[f"{which}_low"], d[f"{which}_high"])

    return get


PLOT_PANELS = (
    ("success rate (Wilson 95 %)", _rate("success")),
    ("cable-break rate (Wilson 95 %)", _rate("breaks")),
    ("peak tension / strength, unbroken episodes (mean, 95 %)", _interval("peak_tension_ratio")),
    ("peak dynamic pressure, Pa (mean, 95 %)", _interval("peak_dynamic_pressure_pa")),
    ("helium vented, % of start (mean, 95 %)", _interval("helium_used_pct")),
    ("return (IQM, 95 %)", _interval("return", "iqm")),
)


def plot(docs: Sequence[dict[str, Any]], path: Path) -> None:
    """Points with 95 % interval bars (agents side by side within each wind percentile), one
    panel row per task. The tension panel leaves out broken episodes (the break-rate panel
    counts them; a cell where every episode broke is an x at the bottom) and its axis spans
    the intervals, so no breaking step's ratio squashes it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nrow, ncol = len(docs), len(PLOT_PANELS)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 3.0 * nrow + 0.8), squeeze=False)
    cmap = plt.get_cmap("tab10")
    for r, doc in enumerate(docs):
        names = list(doc["agents"])
        pcts = [f"{p:g}" for p in doc["percentiles"]]
        width = 0.8 / max(len(names), 1)
        for c, (label, get) in enumerate(PLOT_PANELS):
            ax = axes[r][c]
            lows, highs = [], []
            for k, name in enumerate(names):
                vals = np.array(
                    [get(doc["agents"][name]["percentiles"][p]["summary"]) for p in pcts]
                )
                x = np.arange(len(pcts)) + (k - (len(names) - 1) / 2) * width
                v, lo, hi = vals.T
                ok = np.isfinite(v)
                ax.errorbar(
                    x[ok],
                    v[ok],
                    yerr=[v[ok] - lo[ok], hi[ok] - v[ok]],
                    fmt="o",
                    ms=3.5,
                    capsize=2,
                    lw=1,
                    color=cmap(k % 10),
                    label=name,
                )
                for xb in x[~ok]:  # no episode counts (all broken, or none succeeded)
                    ax.text(
                        xb,
                        0.03,
                        "x",
                        transform=ax.get_xaxis_transform(),
                        ha="center",
                        color=cmap(k % 10),
                        fontsize=8,
                    )
                lows += list(lo[ok])
                highs += list(hi[ok])
            if c == 2:
                if lows:
                    lo_, hi_ = min(lows), max(max(highs), 1.0)
                    pad = 0.05 * (hi_ - lo_ or 1.0)
                    ax.set_ylim(lo_ - pad, hi_ + pad)
                ax.axhline(1.0, color="k", lw=0.8, ls="--")
            if c in (0, 1):
                ax.set_ylim(-0.05, 1.05)
            if c == 5:
                ax.axhline(0.0, color="k", lw=0.6)
            ax.set_xticks(np.arange(len(pcts)), [f"p{p}" for p in pcts])
            ax.set_title(f"{doc['task']}: {label}", fontsize=8)
            ax.tick_params(labelsize=8)
        axes[r][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    suites = ", ".join(sorted({f"{d['suite']} suite, seed {d['seed']}" for d in docs}))
    settings = "".join(sorted({d.get("setting", "") for d in docs}))
    fig.suptitle(
        f"tether_gym baseline agents ({suites}{settings}; Summer I winds with gusts; 95 % "
        "intervals)",
        fontsize=10,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------- CLI
def _nonnegative_int(text: str) -> int:
    import argparse

    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {v}")
    return v


def _percentile(text: str) -> float:
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [50, 99], got {text!r}") from None
    if not 50.0 <= v <= 99.0:
        raise argparse.ArgumentTypeError(f"wind percentile must be in [50, 99], got {v:g}")
    return v


def _setting(n_links: int, extra: dict[str, Any]) -> str:
    """The table title's note of a non-default environment setting ('' for the default)."""
    parts = [] if n_links == 3 else [f"N = {n_links} links"]
    parts += [f"{k}={v!r}" for k, v in extra.items()]
    return "; " + ", ".join(parts) if parts else ""


def main(argv: list[str] | None = None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(
        description="Evaluate agents side by side on tether_gym's paired test-seed suites, "
        "with 95 % intervals (stratified bootstrap; Wilson for rates)."
    )
    ap.add_argument(
        "--agent",
        nargs="+",
        required=True,
        metavar="NAME_OR_PATH",
        help="agent names (agents.list_agents(); 'ppo'/'sac' mean the shipped <algo>-<task>), "
        "policy folders written by scripts/train.py, their best/ folders, checkpoint zips, "
        "a quoted glob of training runs (one entry, reported across and per seed), or "
        "NAME=PATTERN[,PATTERN...]",
    )
    ap.add_argument(
        "--task",
        nargs="+",
        choices=TASKS,
        default=["deploy"],
        help="one task or several (one table each, one plot row each)",
    )
    ap.add_argument(
        "--percentiles",
        nargs="+",
        type=_percentile,
        help="Summer I wind percentiles (default: deploy 75 90 95, retrieve 75 90)",
    )
    ap.add_argument(
        "--suite",
        choices=tuple(SUITES),
        default="small",
        help=f"paired test episodes per percentile: {SUITES}",
    )
    ap.add_argument(
        "--seed",
        type=_nonnegative_int,
        default=0,
        help="block of the test split the suite is drawn from (0: the reported one)",
    )
    ap.add_argument(
        "--episodes",
        nargs="+",
        type=int,
        metavar="SEED",
        help="test-split seeds to play instead of a suite (e.g. the episodes another agent "
        "broke in, from its --json)",
    )
    ap.add_argument("--baseline", help="agent the others are compared with (default: the first)")
    ap.add_argument(
        "--reps", type=int, default=stats.DEFAULT_REPS, help="bootstrap replicates (seeded)"
    )
    ap.add_argument("--no-gusts", action="store_true", help="steady mean wind (seeds all alike)")
    ap.add_argument(
        "--max-episode-s",
        type=float,
        help="override the time limit (tests only: the benchmark uses the env's default)",
    )
    ap.add_argument(
        "--n-links",
        type=int,
        default=3,
        help="links of the chain (default 3; 6 is the documented fidelity setting): the "
        "environments and the agents' observation layout",
    )
    ap.add_argument(
        "--env-kwarg",
        action="append",
        metavar="KEY=VALUE",
        help="an environment option for every episode, VALUE read as YAML (repeatable; "
        "e.g. --env-kwarg control_interval_s=5): recorded in the JSON and the table title",
    )
    ap.add_argument("--json", type=Path, help="write the results (every episode) as JSON")
    ap.add_argument(
        "--csv",
        type=Path,
        help="write the summaries as CSV (one row per agent, run and percentile) and every "
        "episode to <stem>_episodes.csv",
    )
    ap.add_argument("--plot", type=Path, help="write a comparison plot (PNG)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.reps < 100:
        ap.error(f"--reps must be >= 100, got {args.reps}")
    if args.episodes is not None:
        try:
            chosen_episodes(args.episodes)
        except ValueError as err:
            ap.error(f"--{err}")

    env_kwargs: dict[str, Any] = {"gusts": not args.no_gusts}
    if args.max_episode_s is not None:
        env_kwargs["max_episode_s"] = args.max_episode_s
    try:
        extra = parse_env_kwargs(args.env_kwarg)
    except ValueError as err:
        ap.error(str(err))
    for key in ("n_links", "wind_percentile", "gusts", "max_episode_s"):
        if key in extra:
            flag = {"n_links": "--n-links", "wind_percentile": "--percentiles"}.get(key)
            flag = flag or ("--no-gusts" if key == "gusts" else "--max-episode-s")
            ap.error(f"--env-kwarg {key}=...: use {flag}")
    if args.n_links < 1 or args.n_links > 50:
        ap.error(f"--n-links must be in [1, 50], got {args.n_links}")
    env_kwargs.update(extra)
    setting = _setting(args.n_links, extra)
    command = "python scripts/evaluate.py " + " ".join(sys.argv[1:] if argv is None else argv)
    log = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    plan: dict[str, list[AgentEntry]] = {}
    notes = []
    for task in args.task:
        try:
            entries, skipped = resolve_agents(args.agent, task)
        except ValueError as err:
            ap.error(str(err))
        for spec, why in skipped:
            notes.append(f"{task}: skipping {spec} ({why})")
        if entries:
            plan[task] = entries
        else:
            notes.append(f"{task}: no agent given applies; task skipped")
        if args.baseline and entries and args.baseline not in [e.name for e in entries]:
            ap.error(
                f"--baseline {args.baseline!r} is not among the {task} agents "
                f"{[e.name for e in entries]}"
            )
    if not plan:
        ap.error("no agent given applies to the task(s) asked for: " + "; ".join(notes))
    for note in notes:
        print(note, file=sys.stderr)
    if args.episodes is None:
        which = (
            f"suite {args.suite} ({SUITES[args.suite]} paired test episodes per percentile), "
            f"seed {args.seed}"
        )
    else:
        which = f"{len(args.episodes)} chosen paired test episodes per percentile"
    docs = {}
    for task, entries in plan.items():
        if log:
            log(f"{task}: {which}, {len(entries)} agents")
        try:
            docs[task] = evaluate(
                entries,
                task,
                args.percentiles,
                args.suite,
                args.seed,
                env_kwargs,
                n_links=args.n_links,
                log=log,
                baseline=args.baseline,
                reps=args.reps,
                episodes=args.episodes,
            )
        except (TypeError, ValueError) as err:  # a bad option, or a policy's layout
            ap.error(str(err))
        docs[task]["command"] = command
        docs[task]["setting"] = setting
        print(
            f"\n{ENV_IDS[task]}, {which}{setting}; 95 % intervals: Wilson for rates, stratified "
            f"bootstrap ({args.reps} reps) for means and IQMs:\n"
        )
        print(format_report(docs[task]))
    out = {
        "command": command,
        "date": time.strftime("%Y-%m-%d"),
        "suite": args.suite if args.episodes is None else "episodes",
        "seed": args.seed,
        "tasks": docs,
    }
    if args.json:
        write_json(out, args.json)
    if args.csv:
        write_csv(list(docs.values()), args.csv)
    if args.plot:
        plot(list(docs.values()), args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
