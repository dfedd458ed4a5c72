"""What the findings are computed from: the study (every run's metrics and trace), its view
through one chain model, and the helpers the findings share (static equilibria along the launch,
the link comparison, the equilibrium branches' numbers)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from tether_gym.physics import Simulator, SystemConfig, WindProfile
from tether_gym.units import FT, LBF, PSF

from .cases import (
    LAUNCH_HOLD_S,
    LAUNCH_START_M,
    LINK_COUNTS,
    MODEL_LABELS,
    MODELS,
    STANDARD_RATE,
    VENT_FRACTION,
    Case,
    Trace,
    in_model,
    launch,
    retrieval,
)
from .metrics import at_altitudes, rounded


def quasi_static(cfg: SystemConfig, winds=(75.0, 90.0, 95.0), n: int = 60) -> dict:
    """Static equilibria along the launch, as ``Simulator.equilibrium`` finds them from a
    vertical cable: the largest tension/strength at the winch and where, and the altitude at
    the full length. Where two equilibria exist (balloon held in the jet, or above it) the
    solver may pick either, so this is not the lower branch that a slow launch follows."""
    sim = Simulator(cfg, batch_size=1)
    lengths = np.linspace(LAUNCH_START_M, cfg.drum_capacity_m, n)
    out = {}
    for p in winds:
        idx = sim.register_wind(WindProfile.summer_i(p))
        st = sim.equilibrium(lengths, wind_index=np.full(n, idx))
        d = sim.diagnostics(st)
        ratio = d.tensions[:, 0] / d.strengths[:, 0]
        i = int(np.argmax(ratio))
        out[f"{p:g}"] = {
            "max_winch_ratio_on_solver_branch": rounded(ratio[i]),
            "at_length_m": rounded(lengths[i], 0),
            "balloon_altitude_ft": rounded(d.altitude[i] / FT, 0),
            "equilibrium_altitude_at_full_length_ft": rounded(d.altitude[-1] / FT, 0),
            "equilibrium_downrange_at_full_length_ft": rounded(d.downrange[-1] / FT, 0),
            "static_winch_ratio_at_full_length": rounded(ratio[-1]),
        }
    return out


def link_comparison(tr3: Trace, tr5: Trace, times) -> dict:
    """Differences between the 3- and 5-link launches at equal times."""
    n = min(len(tr3.t), len(tr5.t))
    dz = np.abs(tr3.z[:n] - tr5.z[:n]) / FT
    dx = np.abs(tr3.x[:n] - tr5.x[:n]) / FT
    dist = np.hypot(dz, dx)
    rng = max(tr3.z.max(), tr3.x.max()) / FT
    prof = {}
    for t_s in times:
        i3 = int(np.argmin(np.abs(tr3.t - t_s)))
        i5 = int(np.argmin(np.abs(tr5.t - t_s)))
        # Distance of each 3-link hinge from the 5-link polyline.
        h3 = tr3.hinges[i3] / FT
        h5 = tr5.hinges[i5] / FT
        dmax = 0.0
        for pnt in h3:
            best = np.inf
            for a, b in itertools.pairwise(h5):
                ab = b - a
                u = np.clip(np.dot(pnt - a, ab) / np.dot(ab, ab), 0.0, 1.0)
                best = min(best, float(np.linalg.norm(pnt - (a + u * ab))))
            dmax = max(dmax, best)
        prof[f"{t_s:g}_s"] = {
            "balloon_3_links_ft": [rounded(tr3.x[i3] / FT, 0), rounded(tr3.z[i3] / FT, 0)],
            "balloon_5_links_ft": [rounded(tr5.x[i5] / FT, 0), rounded(tr5.z[i5] / FT, 0)],
            "max_hinge_offset_from_5_link_profile_ft": rounded(dmax, 0),
            "cable_length_m": rounded(tr3.length[i3], 0),
        }
    return {
        "max_position_difference_ft": rounded(dist.max(), 0),
        "max_altitude_difference_ft": rounded(dz.max(), 0),
        "max_range_difference_ft": rounded(dx.max(), 0),
        "max_position_difference_over_trajectory_extent": rounded(dist.max() / rng, 4),
        "peak_tension_ratio_3_links": rounded(tr3.ratio_peak.max()),
        "peak_tension_ratio_5_links": rounded(tr5.ratio_peak.max()),
        "profiles": prof,
    }


# --------------------------------------------------------------------------------------------
# Findings
# --------------------------------------------------------------------------------------------
def pick(d: dict, keys) -> dict:
    """``d``'s values at ``keys`` (None where one is missing)."""
    return {k: d.get(k) for k in keys}


def grid_table(tr: Trace, grid_ft) -> dict:
    """Winch tension, balloon tension (lbf) and q (psf) where the balloon passes each altitude."""
    tw = at_altitudes(tr, tr.tensions[:, 0] / LBF, grid_ft)
    tb = at_altitudes(tr, tr.tensions[:, -1] / LBF, grid_ft)
    q = at_altitudes(tr, tr.q / PSF, grid_ft)
    return {
        f"{g:.0f}_ft": {
            "winch_tension_lbf": rounded(a, 0),
            "balloon_tension_lbf": rounded(b, 0),
            "q_psf": rounded(c),
        }
        for g, a, b, c in zip(grid_ft, tw, tb, q, strict=True)
    }


def higher_everywhere(hi: dict, lo: dict, key: str) -> tuple[bool, int]:
    """Whether hi[key] > lo[key] at every altitude both reach (and how many they share)."""
    pairs = [
        (hi[g][key], lo[g][key]) for g in hi if hi[g][key] is not None and lo[g][key] is not None
    ]
    return bool(pairs) and all(a > b for a, b in pairs), len(pairs)


def count_verdict(n_ok: int, n_all: int, partly_from: int) -> str:
    """The verdict from ``n_ok`` checks of ``n_all`` holding: "reproduced" if all do, "partly
    reproduced" from ``partly_from``, else "not reproduced"."""
    if n_ok == n_all:
        return "reproduced"
    return "partly reproduced" if n_ok >= partly_from else "not reproduced"


@dataclass
class Study:
    """What the findings are computed from: every run's trace and metrics by case key, the
    static equilibria along the launch per model (``qs["converged"]``, ``qs["paper"]``), the
    equilibrium branches and the convergence table."""

    traces: dict
    m: dict
    qs: dict
    quick: bool
    branches: dict = field(default_factory=dict)
    convergence: list = field(default_factory=list)
    info: dict = field(default_factory=dict)

    @property
    def mode(self) -> str:
        return "quick mode: reduced set, dt 20 s" if self.quick else "full run, dt 10 s"

    def model(self, name: str) -> Model:
        """The study through one of MODELS ("converged" or "paper")."""
        return Model(self, name)


@dataclass
class Model:
    """The study through one chain model: the paper's cases (named as built for N = 3) are
    looked up in this model's runs."""

    st: Study
    name: str

    @property
    def label(self) -> str:
        """ "N = 20" or "N = 3, paper's model"."""
        return MODEL_LABELS[self.name]

    @property
    def spec(self) -> str:
        n, rule = MODELS[self.name]
        return f"{rule}, N = {n}"

    @property
    def qs(self) -> dict:
        return self.st.qs[self.name]

    def key(self, c: Case) -> str:
        return in_model(c, self.name).key

    def has(self, c: Case) -> bool:
        return self.key(c) in self.st.m

    def M(self, c: Case) -> dict:
        """Metrics of the case in this model."""
        return self.st.m[self.key(c)]

    def T(self, c: Case) -> Trace:
        """Trace of the case in this model."""
        return self.st.traces[self.key(c)]

    def L(self, p: float, r: float, he: float = 1.0) -> dict:
        return self.M(launch(p, r, he))

    def R(self, p: float, r: float, vent: float = VENT_FRACTION) -> dict:
        return self.M(retrieval(p, r, vent))


def by_model(st: Study, fn) -> dict:
    """``fn(model)`` for the converged model and the paper's, in that order."""
    return {name: fn(st.model(name)) for name in MODELS}


def final_altitude_text(x: dict) -> str:
    """Final altitude of a launch held at full length: the number, or "not settled"."""
    z = x.get("final_altitude_if_cable_held_ft")
    if x.get("settled"):
        return f"{z:,.0f} ft"
    return f"not settled ({z:,.0f} ft after a {x.get('hold_s', 0):,.0f} s hold)"


def link_check(st: Study, p: float, rule: str) -> dict:
    """N = 3 against N = 5 (positions at equal times) and the final altitudes at N = 3/5/20."""
    sr = STANDARD_RATE
    tr = {n: st.traces[launch(p, sr, n_links=n, rule=rule).key] for n in LINK_COUNTS}
    lc = link_comparison(tr[3], tr[5], (500, 1000, 1500))
    fin = {n: st.m[launch(p, sr, n_links=n, rule=rule).key] for n in LINK_COUNTS}
    z = [fin[n]["final_altitude_if_cable_held_ft"] for n in LINK_COUNTS]
    extent = max(float(t.z.max()) for t in tr.values()) / FT
    spread = max(z) - min(z)
    rel = lc["max_position_difference_over_trajectory_extent"]
    return {
        "wind": p,
        "rule": rule,
        "max_position_difference_3_vs_5_ft": lc["max_position_difference_ft"],
        "max_position_difference_3_vs_5_over_extent": rel,
        "final_altitude_ft": {f"N={n}": fin[n]["final_altitude_if_cable_held_ft"] for n in fin},
        f"altitude_after_{LAUNCH_HOLD_S:g}_s_hold_ft": {
            f"N={n}": fin[n].get("altitude_after_least_hold_ft") for n in fin
        },
        "hold_s": {f"N={n}": fin[n].get("hold_s") for n in fin},
        "settled": {f"N={n}": fin[n].get("settled") for n in fin},
        "final_altitude_spread_ft": rounded(spread, 0),
        "final_altitude_spread_over_extent": rounded(spread / extent, 4),
        "peak_tension_ratio": {f"N={n}": fin[n]["peak_tension_ratio_if_cable_held"] for n in fin},
        "nearly_the_same": bool(rel < 0.05 and spread / extent < 0.05),
        "profiles_3_vs_5": lc["profiles"],
    }


def branch_summary(branches: dict, p: float) -> dict:
    """The numbers of the continuous cable's equilibrium branches in one wind (paper units)."""
    b = branches.get(f"{p:g}")
    if not b:
        return {}
    segs = b["continuous"]
    full = b["full_length_m"]
    lower = segs[0]
    upper = segs[-1] if len(segs) > 1 and segs[-1]["stable"] else None
    ratio = np.array(lower["winch_ratio"])
    ls = np.array(lower["length_m"])
    over = np.flatnonzero(ratio >= 1.0)
    at_full = {
        ("stable" if f["stable"] else "unstable") + f"_{f['branch']}": {
            "altitude_ft": rounded(f["balloon_altitude_m"] / FT, 0),
            "winch_ratio": rounded(f["winch_ratio"]),
        }
        for f in b["at_full_length"]
    }
    three = b["three_equilibria_length_range_m"]
    return {
        "branches": [
            {
                "stable": s["stable"],
                "length_range_m": [rounded(v, 0) for v in s["length_range_m"]],
                "altitude_range_ft": [
                    rounded(min(s["balloon_altitude_m"]) / FT, 0),
                    rounded(max(s["balloon_altitude_m"]) / FT, 0),
                ],
            }
            for s in segs
        ],
        "three_equilibria_length_range_m": None
        if three is None
        else [rounded(v, 0) for v in three],
        "full_length_m": rounded(full, 0),
        "lower_end_length_m": rounded(lower["length_range_m"][1], 0),
        "lower_altitude_at_end_ft": rounded(max(lower["balloon_altitude_m"]) / FT, 0),
        "lower_max_winch_ratio": rounded(ratio.max()),
        "lower_breaks_at_length_m": rounded(float(ls[over[0]]), 0) if over.size else None,
        "upper_from_length_m": None if upper is None else rounded(upper["length_range_m"][0], 0),
        "upper_altitude_at_full_ft": None
        if upper is None or upper["length_range_m"][1] < full - 5.0
        else rounded(
            float(np.interp(full, upper["length_m"], upper["balloon_altitude_m"])) / FT, 0
        ),
        "at_full_length": at_full,
        "n_link_solutions_on_each_branch": {
            model: [
                f"{sum(q['on_branch'] for q in seg['points'])}/{len(seg['points'])}"
                for seg in segs_nl
            ]
            for model, segs_nl in b["n_link"].items()
        },
    }
