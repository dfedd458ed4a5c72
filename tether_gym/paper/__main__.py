"""Reproduce the results of Doyle & Vorachek's tethered-balloon study on the tether_gym physics.

The command line of :mod:`tether_gym.paper` (see its modules for the cases, the runs, the
findings, the figures and the report). Runs the paper's cases (3 vs 5 links; the effect of the
wind profile, of the winching rate and of excess helium on the launch; retrieval in the 75- and
90-percentile winds) with the paper's model (3 links, loads at the link centres) and with the
converged model (20 links, the library's Gauss-quadrature loads), and writes one PNG per result
figure of the paper (Figs. 5-7 and 9-24, paper units), the equilibrium-branch figure,
``report.json`` and ``REPORT.md`` with a computed verdict and the numbers for each of the seven
findings (the verdicts rest on the converged model, the paper's model is reported beside it;
finding 1, about N itself, compares N = 3/5/20), the convergence table of the N-link statics,
and every parameter of every case.

    python -m tether_gym.paper --out out/paper             # full set (or tether-reproduce-paper)
    python -m tether_gym.paper --out out/quick --quick     # reduced set
    python -m tether_gym.paper --out out/paper --docs docs # also the README figures

(``scripts/reproduce_paper.py`` in a checkout is the same command.)

Nothing is tuned: the systems are ``SystemConfig.paper(...)`` as documented.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tether_gym.paper.report import reproduce


def _progress_mode() -> bool | str:
    """A tqdm bar per batch on a terminal with tqdm installed, else a line per batch."""
    if sys.stderr.isatty():
        try:
            import tqdm  # noqa: F401
        except ImportError:
            return True
        return "bar"
    return True


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--quick", action="store_true", help="reduced set, dt 20 s")
    ap.add_argument("--docs", type=Path, default=None, help="also write README figures here")
    args = ap.parse_args(argv)
    progress = _progress_mode()
    print(f"reproducing the paper's cases{' (quick)' if args.quick else ''} ...", file=sys.stderr)
    report = reproduce(args.out, quick=args.quick, docs=args.docs, progress=progress)
    n = len(report["cases"])
    print(f"{'mode':>8}: {report['mode']}, {n} runs, {report['runtime_s']:.0f} s")
    for f in report["findings"]:
        print(f"finding {f['id']}: {f['verdict']:<18} {f['summary'][:150]}")
    print(
        f"wrote {args.out / 'report.json'}, {args.out / 'REPORT.md'} and "
        f"{len(report['figures'])} figures"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
