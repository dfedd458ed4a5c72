"""Evaluate agents side by side on tether_gym's paired test-seed suites, with 95 % intervals.

    python scripts/evaluate.py --agent constant-slow constant-intermediate constant-fast \
        tension-limited random ppo --task deploy --percentiles 75 90 95 --suite small --seed 0 \
        --json out/deploy.json --csv out/deploy.csv --plot docs/agents_comparison.png
    python scripts/evaluate.py --agent tension-limited 'runs/ppo-deploy-seed*' --task deploy \
        --suite full --baseline tension-limited
    python scripts/evaluate.py --agent runs/ppo-deploy-seed0/checkpoints/model_500000_steps.zip \
        runs/ppo-deploy-seed0/best --task deploy

Suites: tiny (2), small (10), full (100) paired episodes per percentile from the test split
(--seed picks a block of it; 0 is the reported one); agents.evaluation.split_seeds gives the
train / validation / test splits. Each agent and percentile runs as one batched vector
environment (one sub-environment per seed; the first episode of each counts). Tables give the
mean and IQM with stratified-bootstrap intervals, Wilson intervals for the success and break
rates, peak T/S over the unbroken episodes, and P(agent > baseline) on the return. A quoted glob
or NAME=PATTERN[,...] makes several training runs one agent (pooled and per run). Winds are
Summer I with gusts unless --no-gusts. See agents/evaluation/ and agents/stats.py.
"""

from agents.evaluation import main

if __name__ == "__main__":
    raise SystemExit(main())
