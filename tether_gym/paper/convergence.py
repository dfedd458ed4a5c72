"""Static N-link equilibria against the continuous cable (the convergence table).

For each Summer I wind percentile and deployed length, the continuous cable
(:mod:`tether_gym.physics.statics`, validated in ``tests/physics/test_equilibrium.py`` against
the closed-form weightless cable) is compared with
``Simulator.equilibrium`` for several N under each load rule (``SystemConfig.load_rule``). The
system is the paper's (designed tether, C_f = 0.01).

Errors are N-link minus continuous: balloon altitude (the balloon's centre, %), tension at the
winch and at the top of the cable (%), and the winch angle (the direction of the cable's pull
at the winch above the horizontal, deg).

``Simulator.equilibrium`` starts from a vertical chain. Where the N-link model has another
equilibrium that the continuous cable lacks (the balloon above the jet instead of held in it),
it may land there; then (altitude off by more than 20 %) the row is marked "other branch" and
a second row gives the N-link equilibrium started from the continuous cable's chords.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, statics

OTHER_BRANCH_PCT = 20.0  # an altitude error above this is another equilibrium branch, %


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


def continuous_solution(cfg: SystemConfig, length: float, z_guess: float) -> dict:
    cont = statics.continuous_equilibrium(cfg, length, z_guess - cfg.balloon.harness_length_m)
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


def errors(sol: dict, cont: dict) -> dict[str, float]:
    return {
        "z": 100.0 * (sol["z"] / cont["z"] - 1.0),
        "t_winch": 100.0 * (sol["t_winch"] / cont["t_winch"] - 1.0),
        "t_top": 100.0 * (sol["t_top"] / cont["t_top"] - 1.0),
        "angle": sol["angle"] - cont["angle"],
    }


def convergence_rows(
    percentiles=(75.0, 90.0),
    lengths=(0.0,),
    n_links=(3, 5, 10, 20),
    rules=("centre", "gauss"),
    points=(None,),
) -> list[dict]:
    """One dict per (wind, length, rule, N): the N-link solution, the continuous cable and the
    errors (see the module's docstring). A length of 0 is the full cable."""
    rows: list[dict] = []
    for pct in percentiles:
        base = SystemConfig.paper(wind_percentile=pct)
        for length in lengths:
            length = base.tether.length_m if length <= 0.0 else float(length)
            cont = None
            for rule in rules:
                for pts in points if rule == "gauss" else [None]:
                    over = {"load_rule": rule}
                    if pts is not None:
                        over["load_points"] = pts
                    label = rule if pts is None else f"{rule} {pts}"
                    for n in n_links:
                        cfg = dataclasses.replace(base, n_links=n, **over)
                        sol = n_link_solution(cfg, length)
                        if cont is None:
                            cont = continuous_solution(cfg, length, sol["z"])
                            rows.append(
                                {
                                    "wind": pct,
                                    "length_m": length,
                                    "rule": "continuous",
                                    "n_links": None,
                                    "solution": _plain(cont),
                                    "errors": None,
                                    "note": "",
                                }
                            )
                        err = errors(sol, cont)
                        note = ""
                        if abs(err["z"]) > OTHER_BRANCH_PCT:
                            rows.append(_row(pct, length, label, n, sol, err, "other branch"))
                            start = chord_angles(cont["profile"], length, n)
                            sol = n_link_solution(cfg, length, initial_psi=start)
                            err = errors(sol, cont)
                            note = "from chords"
                        rows.append(_row(pct, length, label, n, sol, err, note))
    return rows


def _plain(sol: dict) -> dict[str, float]:
    return {k: float(v) for k, v in sol.items() if k != "profile"}


def _row(pct, length, label, n, sol, err, note) -> dict:
    return {
        "wind": pct,
        "length_m": length,
        "rule": label,
        "n_links": n,
        "solution": _plain(sol),
        "errors": err,
        "note": note,
    }


def markdown_table(rows: list[dict]) -> list[str]:
    """The rows of :func:`convergence_rows` as markdown lines."""
    lines = [
        "| wind | L [km] | rule | N | altitude [km] | altitude err | T winch err "
        "| T top err | winch angle err |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        sol, e = r["solution"], r["errors"]
        head = f"| p{r['wind']:g} | {r['length_m'] / 1e3:.2f} "
        if e is None:
            lines.append(
                head + f"| continuous | - | {sol['z'] / 1e3:.3f} "
                f"| T winch {sol['t_winch'] / 1e3:.2f} kN | T top {sol['t_top'] / 1e3:.2f} kN "
                f"| winch angle {sol['angle']:.2f} deg | |"
            )
            continue
        note = f" ({r['note']})" if r["note"] else ""
        lines.append(
            head + f"| {r['rule']}{note} | {r['n_links']} | {sol['z'] / 1e3:.3f} "
            f"| {e['z']:+.2f} % | {e['t_winch']:+.2f} % | {e['t_top']:+.2f} % "
            f"| {e['angle']:+.2f} deg |"
        )
    return lines


def compact_table(rows: list[dict], n_links=(3, 5, 10, 20)) -> list[str]:
    """A short table: altitude and winch-tension errors (%) by wind, rule and N (one length)."""
    head = "| wind, L | rule | " + " | ".join(f"N = {n}" for n in n_links) + " |"
    lines = [head, "|---|---|" + "---|" * len(n_links)]
    keyed: dict[tuple, dict] = {}
    for r in rows:
        if r["errors"] is not None and r["note"] != "other branch":
            keyed[(r["wind"], r["length_m"], r["rule"], r["n_links"])] = r["errors"]
    for wind, length, rule in dict.fromkeys((k[0], k[1], k[2]) for k in keyed):
        cells = []
        for n in n_links:
            e = keyed.get((wind, length, rule, n))
            cells.append("-" if e is None else f"{e['z']:+.2f} / {e['t_winch']:+.2f}")
        lines.append(f"| p{wind:g}, {length / 1e3:.1f} km | {rule} | " + " | ".join(cells) + " |")
    return lines
