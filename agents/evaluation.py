"""Evaluation on named, fixed seed suites, batched through the native vector environment.

For every agent and wind percentile one ``TetherVectorEnv`` runs ``num_envs = len(seeds)``
sub-environments, sub-environment i reset with ``seeds[i]``; all are stepped until each has
finished its first episode (what follows an episode's end is ignored). Every agent sees the same
episodes (same winds, same gust sequences). By default the suites run with gusts
(``gusts=True``: 10 % Ornstein-Uhlenbeck gusts on the mean Summer I wind), so the seeds matter;
``gusts=False`` gives the steady wind, where every seed plays the same episode.
"""

from __future__ import annotations

import csv
import json
import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import tether_gym  # noqa: F401  (registers the environments)
from agents.base import ENV_IDS, Agent, check_task

SUITES = {"tiny": 2, "small": 10, "full": 50}
DEFAULT_PERCENTILES = {
    "deploy": (75.0, 90.0, 95.0),
    "retrieve": (75.0, 90.0),
    "station": (75.0, 90.0),
}

# Per-episode metrics (keys of each episode's record) and the aggregated ones of a table row.
EPISODE_KEYS = (
    "seed",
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


def suite_seeds(suite: str, seed: int = 0) -> list[int]:
    """The suite's seeds, derived from ``seed``; tiny ⊂ small ⊂ full (each a prefix)."""
    if suite not in SUITES:
        raise ValueError(f"suite must be one of {tuple(SUITES)}, got {suite!r}")
    full = np.random.default_rng(seed).integers(0, 2**31 - 1, size=SUITES["full"])
    return [int(s) for s in full[: SUITES[suite]]]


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


def summarise(episodes: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Aggregate one agent's episodes at one percentile into the table's metrics."""
    col = {k: np.array([e[k] for e in episodes], dtype=float) for k in EPISODE_KEYS}
    return {
        "success_rate": float(col["success"].mean()),
        "break_rate": float(col["broken"].mean()),
        "mean_peak_tension_ratio": float(col["peak_tension_ratio"].mean()),
        "worst_peak_tension_ratio": float(col["peak_tension_ratio"].max()),
        "mean_peak_dynamic_pressure_pa": float(col["peak_dynamic_pressure_pa"].mean()),
        "mean_time_to_goal_s": _nanmean(col["time_to_goal_s"]),
        "mean_max_downrange_km": float(col["max_downrange_km"].mean()),
        "mean_helium_used_pct": float(col["helium_used_pct"].mean()),
        "mean_return": float(col["return"].mean()),
        "mean_final_altitude_km": float(col["final_altitude_km"].mean()),
        "mean_cost_steps": float(col["cost_steps"].mean()),
        "n_episodes": len(episodes),
    }


def evaluate(
    agents: Sequence[str],
    task: str,
    percentiles: Sequence[float] | None = None,
    suite: str = "small",
    seed: int = 0,
    env_kwargs: dict[str, Any] | None = None,
    n_links: int = 3,
    log: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Evaluate the named agents (or policy folders) side by side; returns the JSON document."""
    from agents.registry import make_agent

    check_task(task)
    pcts = [float(p) for p in (percentiles or DEFAULT_PERCENTILES[task])]
    seeds = suite_seeds(suite, seed)
    kwargs = {"gusts": True, **(env_kwargs or {})}
    kwargs.setdefault("n_links", n_links)
    results: dict[str, Any] = {}
    for spec in agents:
        probe = make_agent(spec, task, n_links=n_links)
        name = probe.name if probe.name not in results else f"{probe.name} ({spec})"
        results[name] = {"spec": spec, "percentiles": {}}
        for p in pcts:
            t0 = time.perf_counter()
            eps = run_episodes(
                lambda s=spec: make_agent(s, task, n_links=n_links), task, p, seeds, kwargs
            )
            summary = summarise(eps)
            summary["wall_s"] = time.perf_counter() - t0
            results[name]["percentiles"][f"{p:g}"] = {"summary": summary, "episodes": eps}
            if log:
                log(
                    f"  {name:<22} p{p:g}: success {summary['success_rate']:.0%}, "
                    f"breaks {summary['break_rate']:.0%}, "
                    f"return {summary['mean_return']:.1f} ({summary['wall_s']:.1f} s)"
                )
    return {
        "task": task,
        "env_id": ENV_IDS[task],
        "suite": suite,
        "seed": seed,
        "seeds": seeds,
        "percentiles": pcts,
        "env_kwargs": kwargs,
        "metrics": list(METRICS),
        "agents": results,
    }


# ---------------------------------------------------------------------------- output
TABLE_COLUMNS = (
    ("agent", None, "{}"),
    ("wind pct", None, "{}"),
    ("success", "success_rate", "{:.0%}"),
    ("breaks", "break_rate", "{:.0%}"),
    ("peak T/S mean", "mean_peak_tension_ratio", "{:.3f}"),
    ("peak T/S worst", "worst_peak_tension_ratio", "{:.3f}"),
    ("peak q (Pa)", "mean_peak_dynamic_pressure_pa", "{:.0f}"),
    ("time to goal (s)", "mean_time_to_goal_s", "{:.0f}"),
    ("drift (km)", "mean_max_downrange_km", "{:.1f}"),
    ("helium used (%)", "mean_helium_used_pct", "{:.1f}"),
    ("return", "mean_return", "{:.1f}"),
)


def _fmt(fmt: str, v) -> str:
    if isinstance(v, float) and math.isnan(v):
        return "-"
    return fmt.format(v)


def table_rows(doc: dict[str, Any]) -> list[list[str]]:
    rows = []
    for name, res in doc["agents"].items():
        for p, entry in res["percentiles"].items():
            s = entry["summary"]
            row = [name, p]
            row += [_fmt(fmt, s[key]) for _, key, fmt in TABLE_COLUMNS[2:]]
            rows.append(row)
    return rows


def format_table(doc: dict[str, Any]) -> str:
    """A markdown table: one row per agent and percentile."""
    head = [c[0] for c in TABLE_COLUMNS]
    rows = table_rows(doc)
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def write_json(doc: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc, indent=1, default=_json_default) + "\n")


def _json_default(o):
    if isinstance(o, (np.integer, np.floating, np.bool_)):
        return o.item()
    if isinstance(o, (tuple, np.ndarray)):
        return list(o)
    return str(o)


def write_csv(docs: Sequence[dict[str, Any]], path: Path) -> None:
    """One row per task, agent and percentile with every metric."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["task", "agent", "wind_percentile", *METRICS])
        for doc in docs:
            for name, res in doc["agents"].items():
                for p, entry in res["percentiles"].items():
                    s = entry["summary"]
                    w.writerow([doc["task"], name, p, *[s[m] for m in METRICS]])


PLOT_PANELS = (
    ("success_rate", "success rate"),
    ("break_rate", "cable-break rate"),
    ("worst_peak_tension_ratio", "worst peak tension / strength"),
    ("mean_peak_dynamic_pressure_pa", "mean peak dynamic pressure (Pa)"),
    ("mean_helium_used_pct", "helium vented (% of start)"),
    ("mean_return", "mean return"),
)


def plot(docs: Sequence[dict[str, Any]], path: Path) -> None:
    """Grouped bars (agents within each wind percentile), one panel row per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nrow, ncol = len(docs), len(PLOT_PANELS)
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.2 * ncol, 3.0 * nrow + 0.8), squeeze=False)
    for r, doc in enumerate(docs):
        names = list(doc["agents"])
        pcts = [f"{p:g}" for p in doc["percentiles"]]
        width = 0.8 / max(len(names), 1)
        cmap = plt.get_cmap("tab10")
        for c, (key, label) in enumerate(PLOT_PANELS):
            ax = axes[r][c]
            for k, name in enumerate(names):
                vals = [doc["agents"][name]["percentiles"][p]["summary"][key] for p in pcts]
                x = np.arange(len(pcts)) + (k - (len(names) - 1) / 2) * width
                ax.bar(x, vals, width, label=name, color=cmap(k % 10))
            if key == "worst_peak_tension_ratio":
                ax.axhline(1.0, color="k", lw=0.8, ls="--")
            ax.set_xticks(np.arange(len(pcts)), [f"p{p}" for p in pcts])
            ax.set_title(f"{doc['task']}: {label}", fontsize=9)
            ax.tick_params(labelsize=8)
            if key == "mean_return":
                ax.axhline(0.0, color="k", lw=0.6)
        axes[r][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    suites = ", ".join(sorted({f"{d['suite']} suite, seed {d['seed']}" for d in docs}))
    fig.suptitle(f"tether_gym baseline agents ({suites}; Summer I winds with gusts)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------- CLI
def main(argv: list[str] | None = None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(
        description="Evaluate agents side by side on tether_gym's fixed seed suites."
    )
    ap.add_argument(
        "--agent",
        nargs="+",
        required=True,
        metavar="NAME_OR_PATH",
        help="agent names (agents.list_agents(); 'ppo'/'sac' mean the shipped <algo>-<task>) "
        "or policy folders written by scripts/train.py",
    )
    ap.add_argument(
        "--task",
        nargs="+",
        choices=("deploy", "retrieve", "station"),
        default=["deploy"],
        help="one task, or both (one table each, one plot row each)",
    )
    ap.add_argument(
        "--percentiles",
        nargs="+",
        type=float,
        help="Summer I wind percentiles (default: deploy 75 90 95, retrieve 75 90)",
    )
    ap.add_argument("--suite", choices=tuple(SUITES), default="small")
    ap.add_argument("--seed", type=int, default=0, help="derives the suite's seeds")
    ap.add_argument("--no-gusts", action="store_true", help="steady mean wind (seeds all alike)")
    ap.add_argument(
        "--max-episode-s",
        type=float,
        help="override the time limit (tests only: the benchmark uses the env's default)",
    )
    ap.add_argument("--json", type=Path, help="write the results (every episode) as JSON")
    ap.add_argument("--csv", type=Path, help="write one row per agent and percentile as CSV")
    ap.add_argument("--plot", type=Path, help="write a comparison plot (PNG)")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    env_kwargs: dict[str, Any] = {"gusts": not args.no_gusts}
    if args.max_episode_s is not None:
        env_kwargs["max_episode_s"] = args.max_episode_s
    command = "python scripts/evaluate.py " + " ".join(sys.argv[1:] if argv is None else argv)
    log = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    docs = {}
    for task in args.task:
        agents_for_task = [a for a in args.agent if _agent_applies(a, task)]
        if log:
            log(f"{task}: suite {args.suite} (seed {args.seed}), {len(agents_for_task)} agents")
        docs[task] = evaluate(
            agents_for_task, task, args.percentiles, args.suite, args.seed, env_kwargs, log=log
        )
        docs[task]["command"] = command
        print(f"\n{ENV_IDS[task]}, suite {args.suite}, seed {args.seed}:\n")
        print(format_table(docs[task]))
    out = {"command": command, "suite": args.suite, "seed": args.seed, "tasks": docs}
    if args.json:
        write_json(out, args.json)
    if args.csv:
        write_csv(list(docs.values()), args.csv)
    if args.plot:
        plot(list(docs.values()), args.plot)
    return 0


def _agent_applies(spec: str, task: str) -> bool:
    """Rule-based agents run on every task; a policy only on the task it was trained for."""
    from agents.policy import resolve_policy_dir
    from agents.registry import RULE_BASED

    if spec in RULE_BASED:
        return True
    key = f"{spec}-{task}" if spec in ("ppo", "sac") else spec
    try:
        folder = resolve_policy_dir(key)
    except FileNotFoundError:
        return True  # let make_agent report the unknown name
    return json.loads((folder / "agent.json").read_text()).get("task") == task
