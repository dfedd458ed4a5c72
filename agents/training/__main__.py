"""``python -m agents.training``: the command line of ``scripts/train.py``."""

from agents.training.cli import main

raise SystemExit(main())
