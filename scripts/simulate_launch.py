"""Simulate one constant-rate launch of the paper's baseline system and summarise it.

Prints a table of the ascent (paper units: ft, lbf, lb/ft^2) and writes a PNG with the
trajectory, the tensions at the winch and at the balloon against the cable's strength there,
and the dynamic pressure on the balloon.

    python scripts/simulate_launch.py --percentile 75 --rate 10 --out out/
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from tether_gym.physics import Simulator, SystemConfig
from tether_gym.units import FT, LBF, PSF


def run_launch(percentile: float, rate_mps: float, n_links: int, start_length_m: float, dt: float):
    """Launch from equilibrium at ``start_length_m`` paying out at ``rate_mps`` to full length."""
    cfg = SystemConfig.paper(wind_percentile=percentile, n_links=n_links)
    sim = Simulator(cfg)
    state = sim.equilibrium(start_length_m)
    rows = [sim.diagnostics(state)]
    settle = 0.0
    while settle < 300.0:
        state, d = sim.step(state, rate_mps, 0.0, dt)
        rows.append(d)
        if d.cable_length[0] >= cfg.drum_capacity_m - 1e-9:
            settle += dt
        if d.diverged[0] or d.time[0] > 50_000:
            break
    return cfg, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--percentile", type=float, default=75.0, help="Summer I wind percentile")
    ap.add_argument("--rate", type=float, default=10.0, help="winch pay-out rate, m/s")
    ap.add_argument("--links", type=int, default=3, help="number of cable links")
    ap.add_argument("--start-length", type=float, default=200.0, help="initial cable, m")
    ap.add_argument("--dt", type=float, default=10.0, help="control interval, s")
    ap.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    _cfg, rows = run_launch(args.percentile, args.rate, args.links, args.start_length, args.dt)
    wall = time.perf_counter() - t0

    t = np.array([d.time[0] for d in rows])
    z = np.array([d.altitude[0] for d in rows])
    x = np.array([d.downrange[0] for d in rows])
    tw = np.array([d.tension_winch[0] for d in rows])
    tb = np.array([d.tension_balloon[0] for d in rows])
    sw = np.array([d.strengths[0, 0] for d in rows])
    sb = np.array([d.strengths[0, -1] for d in rows])
    q = np.array([d.dynamic_pressure[0] for d in rows])
    ratio = np.array([d.tension_ratio_peak[0] for d in rows])

    print(f"Launch: Summer I p{args.percentile:g} wind, {args.rate:g} m/s, N = {args.links}")
    print(
        f"{'t (s)':>7} {'alt (ft)':>9} {'range (ft)':>10} {'T winch (lbf)':>13} "
        f"{'T balloon (lbf)':>15} {'T/S max':>7} {'q (psf)':>8}"
    )
    for i in range(0, len(rows), max(1, len(rows) // 15)):
        print(
            f"{t[i]:7.0f} {z[i] / FT:9.0f} {x[i] / FT:10.0f} {tw[i] / LBF:13.0f} "
            f"{tb[i] / LBF:15.0f} {ratio[i]:7.3f} {q[i] / PSF:8.2f}"
        )
    broken = bool(np.any(ratio >= 1.0))
    print(
        f"final altitude {z[-1] / FT:.0f} ft, peak T/S {ratio.max():.3f}, "
        f"cable {'BROKEN' if broken else 'intact'}, wall time {wall:.1f} s"
    )

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 3, figsize=(14, 4.5))
    ax[0].plot(x / FT, z / FT)
    ax[0].set_xlabel("balloon range (ft)")
    ax[0].set_ylabel("balloon altitude (ft)")
    ax[0].set_title("trajectory")
    ax[1].plot(z / FT, tw / LBF, label="tension at winch")
    ax[1].plot(z / FT, sw / LBF, "--", label="strength at winch")
    ax[1].plot(z / FT, tb / LBF, label="tension at balloon")
    ax[1].plot(z / FT, sb / LBF, "--", label="strength at balloon")
    ax[1].set_xlabel("balloon altitude (ft)")
    ax[1].set_ylabel("force (lbf)")
    ax[1].legend(fontsize=8)
    ax[1].set_title("cable tension")
    ax[2].plot(z / FT, q / PSF)
    ax[2].set_xlabel("balloon altitude (ft)")
    ax[2].set_ylabel("dynamic pressure (lb/ft$^2$)")
    ax[2].set_title("dynamic pressure on the balloon")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(f"Launch in the Summer I p{args.percentile:g} wind at {args.rate:g} m/s")
    fig.tight_layout()
    path = args.out / "launch.png"
    fig.savefig(path, dpi=100)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
