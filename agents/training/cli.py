"""The command line of ``scripts/train.py`` (``tether-train``)."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from agents.base import TASKS, parse_env_kwargs, task_argument
from agents.evaluation import SUITES, VALIDATION_EPISODES, format_table
from agents.evaluation.cli import nonnegative_int
from agents.policy import ALGOS
from agents.training.loop import train
from tether_gym.tasks.base import make_config


def _positive_int(text: str) -> int:
    v = nonnegative_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {v}")
    return v


def main(argv: list[str] | None = None) -> int:
    """The command line; returns 0, or 130 when interrupted (the model saved as it stood)."""
    ap = argparse.ArgumentParser(
        description="Train PPO, SAC or TQC on tether_gym's Deploy-v2 / Retrieve-v2."
    )
    ap.add_argument(
        "--algo",
        choices=ALGOS,
        required=True,
        help="algorithm: stable-baselines3 PPO / SAC, or sb3-contrib TQC",
    )
    ap.add_argument("--task", type=task_argument, choices=TASKS, required=True)
    ap.add_argument(
        "--config", type=Path, help="hyperparameter YAML (default agents/hyperparams/ALGO.yml)"
    )
    ap.add_argument(
        "--timesteps", type=float, help="total environment steps (default: the YAML's n_timesteps)"
    )
    ap.add_argument(
        "--seed",
        type=nonnegative_int,
        default=0,
        help="training seed (the model's; environments from the train split, seed * 10,000)",
    )
    ap.add_argument(
        "--out",
        type=Path,
        help="output folder, whose name names the policy in tables (default runs/ALGO-TASK-seedN)",
    )
    ap.add_argument("--resume", type=Path, help="checkpoint zip or training folder to continue")
    ap.add_argument("--n-envs", type=int, help="parallel environments (default: the YAML's n_envs)")
    ap.add_argument(
        "--eval-freq", type=int, default=10_000, help="evaluate every N steps (0: never)"
    )
    ap.add_argument(
        "--eval-episodes",
        type=_positive_int,
        default=VALIDATION_EPISODES,
        help="validation seeds per wind percentile for checkpoint selection (paired, fixed)",
    )
    ap.add_argument(
        "--checkpoint-freq", type=int, default=50_000, help="checkpoint every N steps (0: never)"
    )
    ap.add_argument(
        "--env-kwarg",
        action="append",
        metavar="KEY=VALUE",
        help="override an env kwarg (repeatable)",
    )
    ap.add_argument(
        "--card-suite",
        default="tiny",
        choices=(*SUITES, "none"),
        help="evaluation suite of the model card ('none' skips it)",
    )
    ap.add_argument("--progress", action="store_true", help="show SB3's progress bar")
    ap.add_argument("--verbose", type=int, default=1)
    args = ap.parse_args(argv)
    # Quoted as a shell would need it (a glob of runs stays one argument when pasted).
    command = "python scripts/train.py " + shlex.join(sys.argv[1:] if argv is None else argv)
    if args.timesteps is not None and not args.timesteps >= 1:
        ap.error(f"--timesteps must be >= 1, got {args.timesteps:g}")
    if args.resume is not None and not args.resume.exists():
        ap.error(f"--resume: no checkpoint zip or training folder at {args.resume}")
    try:
        overrides = parse_env_kwargs(args.env_kwarg)
    except ValueError as err:
        ap.error(str(err))
    try:  # a bad option is one line here, not a traceback from the first environment
        make_config(args.task, **overrides)
    except (TypeError, ValueError) as err:
        ap.error(f"--env-kwarg: {err}")
    s = train(
        args.algo,
        args.task,
        config=args.config,
        timesteps=None if args.timesteps is None else int(args.timesteps),
        seed=args.seed,
        out=args.out or Path("runs") / f"{args.algo}-{args.task}-seed{args.seed}",
        resume=args.resume,
        n_envs=args.n_envs,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        checkpoint_freq=args.checkpoint_freq,
        progress=args.progress,
        env_overrides=overrides,
        card_suite=None if args.card_suite == "none" else args.card_suite,
        card_env_overrides={k: v for k, v in overrides.items() if k == "max_episode_s"} or None,
        command=command,
        verbose=args.verbose,
    )
    wall = s["wall_s"] / 60
    print(f"saved {s['out']}/model.zip after {s['timesteps']:,} steps, wall {wall:.1f} min")
    if s.get("interrupted"):
        print("interrupted: the model above is the one as it stood (see agent.json, MODEL_CARD.md)")
        return 130
    if s.get("card_eval"):
        print(format_table(s["card_eval"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
