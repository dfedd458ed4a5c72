"""The paper's cases: the stated choices, the launch and retrieval cases, their records."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from tether_gym.physics import SystemConfig
from tether_gym.units import FT

# --------------------------------------------------------------------------------------------
# The choices (stated in the report)
# --------------------------------------------------------------------------------------------
LAUNCH_START_M = 200.0  # cable deployed at the start of a launch (static equilibrium), m
LAUNCH_HOLD_S = 3000.0  # least time held at the full length after a launch, s
# After LAUNCH_HOLD_S the hold goes on until the balloon has settled: its altitude moved less
# than SETTLE_TOL_M over the last SETTLE_WINDOW_S (the 3-link chain's slowest mode takes about
# 3,000 s), or until MAX_HOLD_S; a hold that ends unsettled is reported as "not settled".
SETTLE_WINDOW_S = 1000.0
SETTLE_TOL_M = 10.0
MAX_HOLD_S = 24_000.0
RETRIEVAL_END_M = 250.0  # a retrieval stops at this deployed length, m
# The paper's model puts every load at the link centres. SystemConfig's default ("gauss")
# integrates them along each link and converges faster with N; with it (or with N >= 5 under
# either rule) the valved 1 m/s retrieval in the 90 % wind of finding 7 breaks the cable (peak
# T/S 1.16 at N = 3, 1.27 at N = 10), so that finding holds only for the paper's N = 3 model.
PAPER_LOAD_RULE = "centre"
# The converged model: the library's default load rule with N = CONVERGED_N links (the
# convergence table puts its static equilibria within 0.1 % of the continuous cable).
CONVERGED_RULE = "gauss"
CONVERGED_N = 20
# The two models every finding is computed with: the verdicts rest on the converged one; the
# paper's own (N = 3, loads at the link centres) is reported beside it.
MODELS = {"converged": (CONVERGED_N, CONVERGED_RULE), "paper": (3, PAPER_LOAD_RULE)}
MODEL_LABELS = {"converged": f"N = {CONVERGED_N}", "paper": "N = 3, paper's model"}
LINK_COUNTS = (3, 5, 20)  # finding 1 under the current defaults
VENT_FRACTION = 0.20  # helium valved off during a retrieval (the paper's 20 percent)
SLOW, INTERMEDIATE, FAST = 2.5, 5.0, 10.0  # launch winching rates, m/s
EXTRA_FAST = 15.0  # extra case: the winch's largest pay-out rate, m/s
STANDARD_RATE = INTERMEDIATE  # rate of the wind-profile and excess-helium studies, m/s
RETRIEVAL_RATES = (0.25, 0.5, 1.0)  # one order of magnitude below the launch rates, m/s
RETRIEVAL_STANDARD = 0.5  # the retrieval shown in Figs. 21-24, m/s
RATE_STUDY_WIND = 90.0  # wind of Figs. 13-16 (the 75-percentile runs are in the report too)
EXCESS_HELIUM = 1.5  # helium at launch / nominal fill in the excess-buoyancy case
JET_TOP_FT = 50_000.0  # above this altitude the balloon has left the high-wind region, ft
Q_LIMIT_FT = 40_000.0  # the paper's "up to an altitude of 40,000 ft", ft
SWEEP_RATES = (0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.5, 10.0, 12.5, 15.0)  # m/s
QUICK_SWEEP_RATES = (2.5, 5.0, 10.0, 15.0)

VERDICTS = ("reproduced", "partly reproduced", "not reproduced")
STRENGTH_LS = (0, (6, 3))  # dashed: the cable's ultimate strength
COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def ft_per_min(mps: float) -> float:
    """Winch rate in ft/min."""
    return mps / FT * 60.0


# --------------------------------------------------------------------------------------------
# Cases and their simulation
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Case:
    """One launch or retrieval of the paper's system (SI units)."""

    key: str
    kind: str  # "launch" or "retrieval"
    wind: float  # Summer I percentile
    rate: float  # winch rate magnitude, m/s
    helium_ratio: float = 1.0
    vent_fraction: float = 0.0
    n_links: int = 3
    extra: bool = False
    note: str = ""
    load_rule: str = PAPER_LOAD_RULE

    @property
    def model(self) -> str:
        """The chain model: load rule and number of links."""
        return f"{self.load_rule}, N = {self.n_links}"


@dataclass
class Trace:
    """The recorded history of one case (arrays over the recorded steps, SI units)."""

    case: Case
    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    length: np.ndarray
    tensions: np.ndarray  # (n, N+1)
    strengths: np.ndarray  # (n, N+1)
    ratio_peak: np.ndarray  # largest tension/strength within each step
    q: np.ndarray
    helium: np.ndarray
    vented_valve: np.ndarray
    vented_ducts: np.ndarray
    hinges: np.ndarray  # (n, N+1, 2)
    broken: np.ndarray
    diverged: bool
    # Out of lift within each step (Diagnostics.slack: a hinge in compression or the balloon
    # down at the winch's level; the model ends there, so a run stops at the first one) and
    # the cable lying on the ground at the winch (Diagnostics.cable_grounded: a flagged state
    # that ends nothing).
    slack: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    grounded: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))
    helium0: float = 0.0
    i_break: int | None = field(default=None)

    def __post_init__(self) -> None:
        hits = np.flatnonzero(self.broken)
        self.i_break = int(hits[0]) if hits.size else None

    @property
    def intact(self) -> slice:
        """The recorded steps up to and including the break (all when it never breaks)."""
        return slice(0, None if self.i_break is None else self.i_break + 1)


def paper_config(n_links: int = 3) -> SystemConfig:
    """The documented defaults: ``SystemConfig.paper`` with the 75-percentile wind at index 0."""
    return SystemConfig.paper(wind_percentile=75.0, n_links=n_links, load_rule=PAPER_LOAD_RULE)


def check_batching_equivalence(cfg: SystemConfig) -> None:
    """The batched runs share one configuration with per-system winds and helium; make sure
    that is the same as ``SystemConfig.paper(wind_percentile=p, helium_ratio=h)``."""
    for p, h in ((90.0, 1.0), (95.0, 1.0), (75.0, EXCESS_HELIUM)):
        other = SystemConfig.paper(
            wind_percentile=p, n_links=cfg.n_links, helium_ratio=h, load_rule=cfg.load_rule
        )
        same = dataclasses.replace(
            other,
            wind=cfg.wind,
            balloon=dataclasses.replace(other.balloon, helium_mass_kg=cfg.balloon.helium_mass_kg),
        )
        if same != cfg or not math.isclose(
            other.balloon.helium_mass_kg, h * cfg.balloon.helium_mass_kg, rel_tol=1e-12
        ):
            raise RuntimeError(f"SystemConfig.paper({p}, helium_ratio={h}) differs unexpectedly")


# --------------------------------------------------------------------------------------------
# The study
# --------------------------------------------------------------------------------------------
def launch(wind, rate, helium=1.0, n_links=3, extra=False, note="", rule=PAPER_LOAD_RULE) -> Case:
    key = f"launch_p{wind:g}_r{rate:g}_he{helium:g}_n{n_links}"
    if rule != PAPER_LOAD_RULE:
        key += f"_{rule}"
    return Case(key, "launch", wind, rate, helium, 0.0, n_links, extra, note, rule)


def retrieval(
    wind, rate, vent=VENT_FRACTION, extra=False, note="", n_links=3, rule=PAPER_LOAD_RULE
) -> Case:
    key = f"retrieval_p{wind:g}_r{rate:g}_vent{vent:g}"
    if (n_links, rule) != (3, PAPER_LOAD_RULE):
        key += f"_n{n_links}_{rule}"
    return Case(key, "retrieval", wind, rate, 1.0, vent, n_links, extra, note, rule)


def converged(c: Case) -> Case:
    """The same case with the converged model (CONVERGED_RULE, CONVERGED_N links)."""
    if c.kind == "launch":
        return launch(c.wind, c.rate, c.helium_ratio, CONVERGED_N, c.extra, c.note, CONVERGED_RULE)
    return retrieval(c.wind, c.rate, c.vent_fraction, c.extra, c.note, CONVERGED_N, CONVERGED_RULE)


def in_model(c: Case, model: str) -> Case:
    """A paper-model case (N = 3, centre) in one of MODELS: itself, or :func:`converged`."""
    return converged(c) if model == "converged" else c


def build_cases(quick: bool) -> list[Case]:
    """Every case of the study: the paper's model (loads at the link centres, N = 3; N = 5
    for Figs. 5-6), every one of them again with the converged model, the link
    comparison under the current defaults and the finding-7 retrieval under every model."""
    rates = QUICK_SWEEP_RATES if quick else SWEEP_RATES
    cases: dict[str, Case] = {}

    def add(c: Case) -> None:
        cases.setdefault(c.key, c)

    for p in (75.0, 90.0):
        for r in rates:
            extra = r not in (SLOW, INTERMEDIATE, FAST)
            add(launch(p, r, extra=extra, note="rate sweep" if extra else ""))
    for r in (SLOW, INTERMEDIATE, FAST) if not quick else (INTERMEDIATE,):
        add(launch(95.0, r))
    for r in (STANDARD_RATE, FAST) if not quick else (STANDARD_RATE,):
        add(launch(90.0, r, helium=EXCESS_HELIUM))
    r_rates = (1.0,) if quick else RETRIEVAL_RATES
    for p in (75.0, 90.0):
        for r in r_rates:
            add(retrieval(p, r))
            add(retrieval(p, r, vent=0.0, extra=True, note="no valving"))
        for r in (INTERMEDIATE,) if quick else (SLOW, INTERMEDIATE):
            add(retrieval(p, r, extra=True, note="launch-rate retrieval"))
    # The same cases with the converged model (the verdicts' basis), the rate sweep included.
    for c in list(cases.values()):
        add(converged(c))
    # Finding 1: N = 3/5/20 under both rules at the standard rate in the 75 and 90 % winds.
    for p in (75.0, 90.0):
        for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
            for n in LINK_COUNTS:
                add(launch(p, STANDARD_RATE, n_links=n, rule=rule, note="link comparison"))
    # Finding 7: the paper's slow valved retrieval in the 90 % wind under every model.
    for rule in (PAPER_LOAD_RULE, CONVERGED_RULE):
        for n in (3, 5, 20) if quick else (3, 5, 10, 20):
            add(retrieval(90.0, 1.0, n_links=n, rule=rule, note="model check"))
    return list(cases.values())


def model_config(n_links: int, rule: str) -> SystemConfig:
    """The documented defaults with the given chain model (75-percentile wind at index 0)."""
    return SystemConfig.paper(wind_percentile=75.0, n_links=n_links, load_rule=rule)
