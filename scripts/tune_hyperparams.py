"""Tune a learned baseline's hyperparameters on a grid, within a stated budget (agents.tuning).

python scripts/tune_hyperparams.py --algo ppo --task deploy \\
    --grid learning_rate=1e-4,3e-4,1e-3 --grid policy_kwargs.log_std_init=-2.5,-1.5 \\
    --timesteps 5e5 --out runs/tune-ppo-deploy

Every trial trains the YAML's block with the grid point's keys replaced, for --timesteps steps
from training seed --seed, and is scored on the validation seeds (never the test split);
OUT/tuning.json lists the trials best first with the budget spent.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.base import parse_env_kwargs
from agents.policy import ALGOS
from agents.tuning import parse_grid, tune


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algo", choices=ALGOS, required=True)
    ap.add_argument(
        "--task", type=str.lower, choices=("deploy", "retrieve", "station"), required=True
    )
    ap.add_argument("--config", help="hyperparameter YAML (default agents/hyperparams/ALGO.yml)")
    ap.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="KEY=V1,V2",
        help="a key of the block and its values (repeatable; dotted keys reach into policy_kwargs)",
    )
    ap.add_argument("--timesteps", type=float, help="steps per trial (default: the YAML's)")
    ap.add_argument("--seed", type=int, default=0, help="training seed of every trial")
    ap.add_argument("--eval-freq", type=int, default=50_000, help="validation every N steps")
    ap.add_argument("--eval-episodes", type=int, help="validation seeds per percentile")
    ap.add_argument(
        "--env-kwarg", action="append", default=[], metavar="KEY=VALUE", help="env override"
    )
    ap.add_argument("--out", default="runs/tune")
    args = ap.parse_args(argv)
    try:
        grid = parse_grid(args.grid)
    except ValueError as err:
        ap.error(str(err))
    try:
        overrides = parse_env_kwargs(args.env_kwarg)
    except ValueError as err:
        ap.error(str(err))
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    command = "python scripts/tune_hyperparams.py " + " ".join(
        sys.argv[1:] if argv is None else argv
    )
    doc = tune(
        args.algo,
        args.task,
        grid,
        config=args.config,
        timesteps=None if args.timesteps is None else int(args.timesteps),
        seed=args.seed,
        out=args.out,
        eval_freq=args.eval_freq,
        eval_episodes=args.eval_episodes,
        env_overrides=overrides or None,
        command=command,
    )
    b = doc["budget"]
    print(
        f"\n{b['trials']} trials x {b['timesteps_per_trial']:,} steps ({b['wall_s'] / 60:.1f} min);"
        " validation score, best first:"
    )
    for t in doc["trials"]:
        print(f"  {t['score']:8.2f}  {t['settings']}  ({t['folder']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
