"""Reproduce Doyle & Vorachek's tethered-balloon study: ``python -m tether_gym.paper`` (the
``tether-reproduce-paper`` command of an installed wheel) from a checkout.

    python scripts/reproduce_paper.py --out out/paper [--quick] [--docs docs]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tether_gym.paper.__main__ import main

if __name__ == "__main__":
    raise SystemExit(main())
