"""Static N-link equilibria against the continuous cable, as a markdown table.

For each Summer I wind percentile and deployed length, the continuous cable (the independent
RK4 reference of ``tests/physics/test_equilibrium.py``, loaded from that file so that both use
one validated solver) is compared with ``Simulator.equilibrium`` for several N under each load
rule (``SystemConfig.load_rule``). The system is the paper's (designed tether, C_f = 0.01).

Errors are N-link minus continuous: balloon altitude (the balloon's centre, %), tension at the
winch and at the top of the cable (%), and the winch angle (the direction of the cable's pull
at the winch above the horizontal, deg).

``Simulator.equilibrium`` starts from a vertical chain. Where the N-link model has another
equilibrium that the continuous cable lacks (the balloon above the jet instead of held in it),
it may land there; then (altitude off by more than 20 %) the row is marked "other branch" and
a second row gives the N-link equilibrium started from the continuous cable's chords.

Run from the repository root (the package is imported from there):

    python scripts/convergence_table.py
    python scripts/convergence_table.py --rules gauss --points 2 4 8 16 --n-links 3
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from tether_gym.physics import Simulator, SystemConfig  # noqa: E402


def _reference_module():
    path = ROOT / "tests" / "physics" / "test_equilibrium.py"
    spec = importlib.util.spec_from_file_location("_equilibrium_reference", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses resolve their module by name
    spec.loader.exec_module(mod)
    return mod


def n_link_solution(cfg: SystemConfig, length: float, initial_psi=None) -> dict[str, float]:
    sim = Simulator(cfg, batch_size=1)
    d = sim.diagnostics(sim.equilibrium(cable_length=length, initial_psi=initial_psi))
    fx, fz = (float(v) for v in d.hinge_forces[0, 0])  # on the winch hinge from below
    return {
        "z": float(d.balloon_position[0, 1]),
        "t_winch": float(d.tensions[0, 0]),
        "t_top": float(d.tensions[0, -1]),
        "angle": math.degrees(math.atan2(-fz, -fx)),
    }


def continuous_solution(ref, cfg: SystemConfig, length: float, z_guess: float) -> dict:
    cont = ref._continuous_equilibrium(cfg, length, z_guess - cfg.balloon.harness_length_m)
    prof = cont.profile
    return {
        "z": float(cont.balloon[1]),
        "t_winch": float(prof.tension[-1]),
        "t_top": float(prof.tension[0]),
        "angle": math.degrees(float(prof.phi[-1])),
        "profile": prof,
    }


def chord_angles(prof, length: float, n: int) -> np.ndarray:
    """Angles (1, N) of the chords between the continuous cable's points at the hinges' arc
    lengths (winch first), as a starting point for the N-link equilibrium."""
    s = length * np.arange(n, -1, -1) / n  # from the balloon end: the winch is at s = L
    x, z = np.interp(s, prof.s, prof.x), np.interp(s, prof.s, prof.z)
    return np.arctan2(np.diff(z), np.diff(x))[None, :]


def row(pct, length, label, n, sol, cont, note="") -> str:
    e = errors(sol, cont)
    return (
        f"| p{pct:g} | {length / 1e3:.2f} | {label}{note} | {n} "
        f"| {sol['z'] / 1e3:.3f} | {e['z']:+.2f} % | {e['t_winch']:+.2f} % "
        f"| {e['t_top']:+.2f} % | {e['angle']:+.2f} deg |"
    )


def errors(sol: dict, cont: dict) -> dict[str, float]:
    return {
        "z": 100.0 * (sol["z"] / cont["z"] - 1.0),
        "t_winch": 100.0 * (sol["t_winch"] / cont["t_winch"] - 1.0),
        "t_top": 100.0 * (sol["t_top"] / cont["t_top"] - 1.0),
        "angle": sol["angle"] - cont["angle"],
    }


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
    ref = _reference_module()
    print(
        "| wind | L [km] | rule | N | altitude [km] | altitude err | T winch err "
        "| T top err | winch angle err |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    for pct in args.percentiles:
        base = SystemConfig.paper(wind_percentile=pct)
        for length in args.lengths:
            length = base.tether.length_m if length <= 0.0 else length
            cont = None
            for rule in args.rules:
                for points in args.points if rule == "gauss" else [None]:
                    over = {"load_rule": rule}
                    if points is not None:
                        over["load_points"] = points
                    label = rule if points is None else f"{rule} {points}"
                    for n in args.n_links:
                        cfg = dataclasses.replace(base, n_links=n, **over)
                        sol = n_link_solution(cfg, length)
                        if cont is None:
                            cont = continuous_solution(ref, cfg, length, sol["z"])
                            print(
                                f"| p{pct:g} | {length / 1e3:.2f} | continuous | - "
                                f"| {cont['z'] / 1e3:.3f} | T winch {cont['t_winch'] / 1e3:.2f} kN "
                                f"| T top {cont['t_top'] / 1e3:.2f} kN "
                                f"| winch angle {cont['angle']:.2f} deg | |"
                            )
                        if abs(errors(sol, cont)["z"]) <= 20.0:
                            print(row(pct, length, label, n, sol, cont), flush=True)
                            continue
                        print(row(pct, length, label, n, sol, cont, " (other branch)"))
                        start = chord_angles(cont["profile"], length, n)
                        sol = n_link_solution(cfg, length, initial_psi=start)
                        print(row(pct, length, label, n, sol, cont, " (from chords)"), flush=True)
    print(f"\n({time.perf_counter() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
