"""Training and evaluation grids on Ray (see agents.sweep): a thin command line.

python scripts/sweep.py --algos ppo sac --seeds 0 1 2 --tasks deploy --percentiles 75 90 95
python scripts/sweep.py ... --address auto     # on a running cluster (ray start --head)
python scripts/sweep.py ... --resume           # continue an interrupted sweep under --out

Needs Ray Tune (pip install -e ".[sweep]"). Exit status: 0 with the results written; 130 on
Ctrl-C, with no results written (--resume continues the unfinished trials); 1 when Ray is
missing or the cluster at --address does not answer; 2 for a wrong option.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.sweep import (
    ADDRESS_TIMEOUT_S,
    ALGOS,
    TASKS,
    RayNotInstalledError,
    SweepConfig,
    SweepInterrupted,
    run,
)

PROG = "sweep.py"


def build_parser() -> argparse.ArgumentParser:
    """The options, each with its help text (defaults as in ``SweepConfig``)."""
    ap = argparse.ArgumentParser(
        prog=PROG,
        description=__doc__.splitlines()[0],
    )
    ap.add_argument(
        "--algos",
        nargs="+",
        default=["ppo"],
        help=f"algorithms, among {ALGOS} (default: %(default)s)",
    )
    ap.add_argument(
        "--seeds",
        nargs="+",
        type=int,
        default=[0, 1, 2],
        help="training seeds (default: %(default)s)",
    )
    ap.add_argument(
        "--learning-rates",
        nargs="+",
        type=float,
        default=[3e-4],
        help="learning rates to try (default: %(default)s)",
    )
    ap.add_argument(
        "--tasks",
        nargs="+",
        default=["deploy"],
        help=f"tasks, among {TASKS} (default: %(default)s)",
    )
    ap.add_argument(
        "--percentiles",
        nargs="+",
        type=float,
        default=[75.0, 90.0, 95.0],
        help="Summer I wind percentiles of the evaluation, in [50, 99] (default: %(default)s)",
    )
    ap.add_argument(
        "--sites", nargs="*", default=[], help="named wind sites also evaluated (WindProfile names)"
    )
    ap.add_argument(
        "--timesteps",
        type=int,
        default=20_000,
        help="training steps per trial (default: %(default)s)",
    )
    ap.add_argument(
        "--chunk",
        type=int,
        default=4_096,
        help="steps between a trial's reports and checkpoints (default: %(default)s)",
    )
    ap.add_argument(
        "--num-envs",
        type=int,
        default=8,
        help="environments per trial (one batched simulator) (default: %(default)s)",
    )
    ap.add_argument(
        "--eval-episodes",
        type=int,
        default=4,
        help="evaluation episodes per (model, wind) (default: %(default)s)",
    )
    ap.add_argument(
        "--env-options",
        type=json.loads,
        default={},
        help='options of every environment, as JSON, e.g. {"gusts": true}',
    )
    ap.add_argument(
        "--out",
        default="runs/sweep",
        help="where the results and Tune's trial folders go (default: %(default)s)",
    )
    ap.add_argument(
        "--address",
        default=None,
        help="a running Ray cluster: host:port, ray://host:port or auto (default: an embedded "
        f"local Ray); one that does not answer within {ADDRESS_TIMEOUT_S:g} s is an error",
    )
    ap.add_argument(
        "--num-cpus", type=int, default=None, help="CPUs of the embedded Ray (default: all)"
    )
    ap.add_argument(
        "--max-failures",
        type=int,
        default=2,
        help="retries of a failed trial, each from its last checkpoint (default: %(default)s)",
    )
    ap.add_argument(
        "--resume",
        action="store_true",
        help="continue the sweep stored under --out (finished trials are kept)",
    )
    return ap


def main(argv: list[str] | None = None) -> int:
    """The command line; returns 0, 1 (no Ray, or no cluster at --address) or 130 (Ctrl-C)."""
    ap = build_parser()
    a = ap.parse_args(argv)
    try:
        cfg = SweepConfig(
            algos=tuple(a.algos),
            seeds=tuple(a.seeds),
            learning_rates=tuple(a.learning_rates),
            tasks=tuple(a.tasks),
            percentiles=tuple(a.percentiles),
            sites=tuple(a.sites),
            timesteps=a.timesteps,
            chunk=a.chunk,
            num_envs=a.num_envs,
            eval_episodes=a.eval_episodes,
            env_options=a.env_options,
            out=a.out,
            address=a.address,
            num_cpus=a.num_cpus,
            max_failures=a.max_failures,
            resume=a.resume,
        )
    except ValueError as exc:
        ap.error(str(exc))
    try:
        rows = run(cfg)
    except SweepInterrupted as exc:
        if exc.evaluating:
            what = f"while evaluating ({exc.total} trials trained)"
        else:
            what = f"with {exc.unfinished} of {exc.total} trials unfinished"
        print(
            f"{PROG}: interrupted {what}; no results written; "
            f"rerun with --resume --out {cfg.out} to continue",
            file=sys.stderr,
        )
        return 130
    except KeyboardInterrupt:  # a second Ctrl-C, or one before the trials started
        print(
            f"{PROG}: interrupted; no results written; rerun with --resume --out {cfg.out} "
            "to continue",
            file=sys.stderr,
        )
        return 130
    except (RayNotInstalledError, ConnectionError) as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 1
    print(f"{len(rows)} result rows in {Path(cfg.out) / 'results.json'} (and .csv, .png)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
