"""``python -m agents.evaluation``: the command line of ``scripts/evaluate.py``."""

from agents.evaluation.cli import main

raise SystemExit(main())
