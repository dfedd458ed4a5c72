"""Evaluate agents side by side on tether_gym's named, fixed seed suites.

    python scripts/evaluate.py --agent constant-slow constant-intermediate constant-fast \
        tension-limited random ppo --task deploy --percentiles 75 90 95 --suite small --seed 0 \
        --json out/deploy.json --csv out/deploy.csv --plot docs/agents_comparison.png

Suites: tiny (2 seeds), small (10), full (50), derived from --seed. Each agent and percentile runs
as one batched vector environment (one sub-environment per seed; the first episode of each
counts). Winds are Summer I with gusts unless --no-gusts. See agents/evaluation.py.
"""

from agents.evaluation import main

if __name__ == "__main__":
    raise SystemExit(main())
