"""Static N-link equilibria against the continuous cable, as a markdown table.

The computation is :mod:`tether_gym.paper.convergence` (the same table is in the paper
reproduction's REPORT.md); see its docstring for what the columns mean.

Run from the repository root (the package is imported from there):

    python scripts/convergence_table.py
    python scripts/convergence_table.py --rules gauss --points 2 4 8 16 --n-links 3
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tether_gym.paper.convergence import convergence_rows, markdown_table


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--percentiles", type=float, nargs="+", default=[75.0, 90.0, 95.0])
    ap.add_argument(
        "--lengths", type=float, nargs="+", default=[0.0, 20_000.0], help="m; 0: the full cable"
    )
    ap.add_argument("--n-links", type=int, nargs="+", default=[3, 5, 10, 20])
    ap.add_argument("--rules", nargs="+", default=["centre", "gauss"])
    ap.add_argument(
        "--points", type=int, nargs="+", default=[None], help="Gauss points (default: config's)"
    )
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = convergence_rows(args.percentiles, args.lengths, args.n_links, args.rules, args.points)
    print("\n".join(markdown_table(rows)))
    print(f"\n({time.perf_counter() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
