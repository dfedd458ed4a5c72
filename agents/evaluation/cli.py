"""The command line of ``scripts/evaluate.py`` (``tether-evaluate``)."""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

from agents import stats
from agents.base import ENV_IDS, TASKS, parse_env_kwargs, task_argument
from agents.evaluation.names import AgentEntry, resolve_agents
from agents.evaluation.plots import plot
from agents.evaluation.report import format_report
from agents.evaluation.runner import evaluate
from agents.evaluation.seeds import SUITES, chosen_episodes
from agents.evaluation.writers import write_csv, write_json
from tether_gym.cli import wind_percentile
from tether_gym.tasks.base import make_config


def nonnegative_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {v}")
    return v


def _setting(n_links: int, extra: dict[str, Any]) -> str:
    """The table title's note of a non-default environment setting ('' for the default)."""
    parts = [] if n_links == 3 else [f"N = {n_links} links"]
    parts += [f"{k}={v!r}" for k, v in extra.items()]
    return "; " + ", ".join(parts) if parts else ""


def _parser() -> argparse.ArgumentParser:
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
        type=task_argument,
        choices=TASKS,
        default=["deploy"],
        help="one task or several (one table each, one plot row each)",
    )
    ap.add_argument(
        "--percentiles",
        nargs="+",
        type=wind_percentile,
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
        type=nonnegative_int,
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
        "--references",
        nargs=2,
        metavar=("RULE", "PLANNER"),
        help="the normalized score's 0 and 100 (default per task, e.g. tension-limited-tuned "
        "and mpc); the leaderboard is printed when both are among the agents",
    )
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
    return ap


def _check_args(ap: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    if args.reps < 100:
        ap.error(f"--reps must be >= 100, got {args.reps}")
    if args.episodes is not None:
        try:
            chosen_episodes(args.episodes)
        except ValueError as err:
            ap.error(f"--{err}")


def _env_kwargs(
    ap: argparse.ArgumentParser, args: argparse.Namespace
) -> tuple[dict[str, Any], dict[str, Any]]:
    """(every episode's env kwargs, the --env-kwarg ones among them), checked: an option with a
    flag of its own is refused as --env-kwarg."""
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
    for task in args.task:  # a bad option is one line here, not a traceback from the first env
        try:
            make_config(task, **env_kwargs, n_links=args.n_links)
        except (TypeError, ValueError) as err:
            ap.error(f"--env-kwarg: {err}")
    return env_kwargs, extra


def _plan(ap: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, list[AgentEntry]]:
    """The agent entries of every task asked for that any applies to; the skipped agents and
    tasks noted on stderr (an error where no task is left)."""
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
        for ref in args.references or ():
            if entries and ref not in [e.name for e in entries]:
                ap.error(
                    f"--references: {ref!r} is not among the {task} agents "
                    f"{[e.name for e in entries]} (both references must be evaluated)"
                )
    if not plan:
        ap.error("no agent given applies to the task(s) asked for: " + "; ".join(notes))
    for note in notes:
        print(note, file=sys.stderr)
    return plan


def _episodes_text(args: argparse.Namespace) -> str:
    """Which episodes every agent plays, for the log and the table titles."""
    if args.episodes is None:
        return (
            f"suite {args.suite} ({SUITES[args.suite]} paired test episodes per percentile), "
            f"seed {args.seed}"
        )
    return f"{len(args.episodes)} chosen paired test episodes per percentile"


def _write_outputs(args: argparse.Namespace, out: dict[str, Any]) -> None:
    docs = list(out["tasks"].values())
    if args.json:
        write_json(out, args.json)
    if args.csv:
        write_csv(docs, args.csv)
    if args.plot:
        plot(docs, args.plot)


def main(argv: list[str] | None = None) -> int:
    ap = _parser()
    args = ap.parse_args(argv)
    _check_args(ap, args)
    env_kwargs, extra = _env_kwargs(ap, args)
    # Quoted as a shell would need it (a glob of runs stays one argument when pasted).
    command = "python scripts/evaluate.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    log = None if args.quiet else (lambda s: print(s, file=sys.stderr, flush=True))
    plan = _plan(ap, args)
    which = _episodes_text(args)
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
                references=tuple(args.references) if args.references else None,
            )
        except (TypeError, ValueError) as err:  # a bad option, or a policy's layout
            ap.error(str(err))
        played = docs[task]["env_kwargs"]  # with the observation options a policy needed
        auto = {
            k: played[k]
            for k in ("observe_wind_percentile", "observe_goal", "observe_forecast_h")
            if played.get(k)
        }
        setting = _setting(args.n_links, {**extra, **auto})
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
    _write_outputs(args, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
