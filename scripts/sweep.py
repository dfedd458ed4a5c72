"""Training and evaluation grids on Ray (see agents.sweep): a thin command line.

python scripts/sweep.py --algos ppo sac --seeds 0 1 2 --tasks deploy --percentiles 75 90 95
python scripts/sweep.py ... --address auto     # on a running cluster (ray start --head)
python scripts/sweep.py ... --resume           # continue an interrupted sweep under --out
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.sweep import SweepConfig, run


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--algos", nargs="+", default=["ppo"])
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2])
    ap.add_argument("--learning-rates", nargs="+", type=float, default=[3e-4])
    ap.add_argument("--tasks", nargs="+", default=["deploy"])
    ap.add_argument("--percentiles", nargs="+", type=float, default=[75.0, 90.0, 95.0])
    ap.add_argument("--sites", nargs="*", default=[])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--chunk", type=int, default=4_096)
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--eval-episodes", type=int, default=4)
    ap.add_argument("--env-options", type=json.loads, default={}, help='JSON, e.g. {"gusts": true}')
    ap.add_argument("--out", default="runs/sweep")
    ap.add_argument("--address", default=None, help="a Ray cluster (default: embedded local Ray)")
    ap.add_argument("--num-cpus", type=int, default=None, help="CPUs of the embedded Ray")
    ap.add_argument("--max-failures", type=int, default=2)
    ap.add_argument("--resume", action="store_true")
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
    rows = run(cfg)
    print(f"{len(rows)} result rows in {Path(cfg.out) / 'results.json'} (and .csv, .png)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
