"""Quick start: one deployment episode under a rule of thumb, a summary and a frame
(``python -m tether_gym.quickstart``, the ``tether-quickstart`` command, from a checkout).

    python scripts/quickstart.py --out out
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tether_gym.quickstart import main

if __name__ == "__main__":
    raise SystemExit(main())
