"""Outcome classes of the rule-based agents at two link counts on the same paired test episodes.

    python scripts/outcome_convergence.py --json docs/results/outcome_convergence.json.gz
    python scripts/outcome_convergence.py --task deploy --suite small --n-links 3 6

Every rule-based agent (the paper's constant rates included) plays the suite's episodes (the
full suite: 100 per percentile, block 0) at both link counts; the table gives, per agent and
wind percentile, the fraction of episodes whose outcome class (success, break, ground, diverged,
timeout) agrees and each count's outcome rates. See agents/convergence.py.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.convergence import RULE_AGENTS, compare_link_counts, format_agreement
from agents.evaluation import SUITES, suite_seeds, write_json


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", nargs="+", choices=tuple(RULE_AGENTS), default=list(RULE_AGENTS))
    ap.add_argument("--suite", choices=tuple(SUITES), default="full", help="episodes per cell")
    ap.add_argument("--seed", type=int, default=0, help="block of the test split")
    ap.add_argument("--n-links", type=int, nargs=2, default=[3, 20], metavar=("N1", "N2"))
    ap.add_argument("--json", type=Path, help="write the document (every episode's class)")
    args = ap.parse_args(argv)
    seeds = suite_seeds(args.suite, args.seed)
    docs = []
    t0 = time.perf_counter()
    for task in args.task:
        print(f"{task}: {len(seeds)} episodes per cell, N = {args.n_links}", file=sys.stderr)
        docs.append(
            compare_link_counts(
                task,
                seeds=seeds,
                n_links=tuple(args.n_links),
                log=lambda s: print(s, file=sys.stderr, flush=True),
            )
        )
    wall = time.perf_counter() - t0
    print(format_agreement(docs))
    if args.json:
        doc = {
            "command": "python scripts/outcome_convergence.py "
            + " ".join(sys.argv[1:] if argv is None else argv),
            "date": time.strftime("%Y-%m-%d"),
            "wall_s": round(wall, 1),
            "tasks": docs,
        }
        write_json(doc, args.json)
    print(f"({wall:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
