"""Quick start: make the deployment environment, run a rule of thumb for one episode, print
what happened and save a frame. Trains nothing.

    python -m tether_gym.quickstart --out out      # or tether-quickstart; scripts/quickstart.py
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import tether_gym  # noqa: F401  (registers the environments)
from tether_gym.cli import wind_percentile
from tether_gym.units import FT, LBF


def rule_of_thumb(obs: np.ndarray) -> np.ndarray:
    """Pay out at 10 m/s (2/3 of the winch's 15 m/s), slowing as the worst hinge's
    tension/strength ratio (observation 7 + 3N) passes 0.6; never vent."""
    worst_ratio = obs[-7]  # 7+3N of 14+3N components: the 7th from the end
    payout = np.clip(10.0 / 15.0 * (1.0 - 2.0 * max(worst_ratio - 0.6, 0.0)), 0.1, 1.0)
    return np.array([payout, -1.0], dtype=np.float32)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--percentile", type=wind_percentile, default=75.0, help="Summer I wind percentile, 50-99"
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("out"), help="folder for the frame")
    args = ap.parse_args(argv)

    env = gym.make("tether_gym/Deploy-v2", wind_percentile=args.percentile, render_mode="rgb_array")
    obs, info = env.reset(seed=args.seed)
    total, steps, peak = 0.0, 0, 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(rule_of_thumb(obs))
        total += reward
        steps += 1
        peak = max(peak, info["tension_ratio_peak"])
        if terminated or truncated:
            break
    frame = env.render()  # the episode's end: the balloon on station (or where it failed)
    print(f"Deploy-v2, Summer I p{args.percentile:g} wind, seed {args.seed}")
    print(f"  steps {steps} ({info['time_s']:.0f} s simulated), return {total:.1f}")
    print(f"  success {info['is_success']}, cable broken {info['broken']}")
    print(
        f"  final altitude {info['altitude_m'] / FT:,.0f} ft, downrange "
        f"{info['downrange_m'] / FT:,.0f} ft, cable {info['cable_length_m'] / FT:,.0f} ft"
    )
    print(
        f"  peak tension/strength {peak:.3f}; winch tension now "
        f"{info['tension_winch_n'] / LBF:,.0f} lbf"
    )
    args.out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = args.out / "deploy_frame.png"
    plt.imsave(path, frame)
    print(f"  wrote {path}")
    env.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
