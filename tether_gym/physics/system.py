"""System configuration: the winch, the whole system, the paper's baseline and its designed
tether.

``SystemConfig`` is a frozen dataclass that holds every parameter (SI units); change any of them
with ``dataclasses.replace``. ``SystemConfig.paper(...)`` builds the paper's baseline: the
30,000,000 ft^3 balloon, a tether designed by the paper's criterion (strength = 2 x the static
tension in equilibrium at 100,000 ft in the 75-percentile Summer I wind) and N = 3 links. The
integrators it names are described in :mod:`tether_gym.physics.simulator`.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field

import numpy as np

from tether_gym.physics import chain, integrate
from tether_gym.physics.atmosphere import G0
from tether_gym.physics.balloon import (
    BalloonConfig,
    balloon_static_force,
    nominal_helium_mass_kg,
)
from tether_gym.physics.tether import TetherProfile, design_tapered_tether
from tether_gym.physics.validate import (
    check_bool,
    check_int_range,
    check_range,
)
from tether_gym.physics.wind import GustModel, WindProfile
from tether_gym.units import FT

PAPER_FLOAT_ALTITUDE_M = 100_000 * FT
"""The paper's float altitude: 100,000 ft (30,480 m)."""

INTEGRATORS = integrate.INTEGRATORS
"""The time integrators of SystemConfig.integrator: "rk4" and "ros34pw2" (the default)."""


@dataclass(frozen=True)
class WinchConfig:
    """The winch: rate and acceleration limits and drum capacity (SI units).

    Attributes:
        max_payout_rate_mps: fastest pay-out (positive winch rate), m/s.
        max_reel_in_rate_mps: fastest reel-in (magnitude of a negative rate), m/s.
        max_acceleration_mps2: largest change of winch rate per second, m/s^2.
        drum_capacity_m: longest cable that can be deployed, m (None: the tether's length).
        min_length_m: shortest cable the winch leaves out (the balloon's tie-down), m.
    """

    max_payout_rate_mps: float = 15.0
    max_reel_in_rate_mps: float = 5.0
    max_acceleration_mps2: float = 0.5
    drum_capacity_m: float | None = None
    min_length_m: float = 10.0

    def __post_init__(self) -> None:
        check_range("max_payout_rate_mps", self.max_payout_rate_mps, 0.0, 100.0, unit="m/s")
        check_range("max_reel_in_rate_mps", self.max_reel_in_rate_mps, 0.0, 100.0, unit="m/s")
        check_range("max_acceleration_mps2", self.max_acceleration_mps2, 0.0, 100.0, low_open=True)
        if self.drum_capacity_m is not None:
            check_range("drum_capacity_m", self.drum_capacity_m, 0.0, low_open=True, unit="m")
        check_range("min_length_m", self.min_length_m, 0.0, low_open=True, unit="m")


@dataclass(frozen=True)
class SystemConfig:
    """Every parameter of one balloon-tether system (SI units).

    Attributes:
        balloon: the balloon, payload and valve.
        tether: the cable's profile along its length.
        wind: the mean wind profile.
        winch: winch limits.
        gusts: optional gust model on top of the mean wind (None: steady wind).
        n_links: number of rigid links N >= 1.
        pitch_dof: include the balloon's pitch degree of freedom (the paper holds it fixed).
        load_rule: how the cable's distributed loads enter each link. ``"gauss"`` (the
            default): the wind, drag and weight integrated along the link by Gauss-Legendre
            quadrature (drag with the local air, wind, diameter and velocity at each point;
            the weight at the link's centre of mass, some 3 % of the link above its midpoint
            on the designed taper at N = 3, which moves the winch tension by 0.3-0.8 %).
            ``"centre"``: the paper's rule, every load at the link's midpoint with the air,
            wind and diameter there. Against the continuous cable (p75-p95 wind, full cable
            and 20 km, scripts/convergence_table.py) the quadrature brings the worst error
            at N = 3 from 5.8 % to 1.9 % in balloon altitude, 12 % to 3.0 % in winch tension
            and 3.1 % to 1.4 % in top tension; N = 5 is within 1.3 % in all three. It costs
            about twice the time per RK4 sub-step.
        load_points: Gauss-Legendre points per link for ``"gauss"`` (ignored for
            ``"centre"``). None (the default): by the link's present length, one point per
            ``load_point_spacing_m``, at least 2 and at most 16, blended between q - 1 and q
            points over a quarter of the spacing so the loads stay continuous as the winch
            changes the length (the full 32.7 km cable: 8 points at N = 3, 5 at N = 5, 3 at
            N = 10, 2 at N = 20; a short cable at launch: 2).
        load_point_spacing_m: link length per Gauss point of the adaptive rule, m. At 1.5 km
            the paper system's equilibria have converged in the quadrature (to within 0.2 %
            in the winch tension; see scripts/convergence_table.py), the scale of the wind
            profile's structure.
        float_altitude_m: the design float altitude (balloon centre), m.
        gravity: gravitational acceleration, m/s^2 (constant; flat earth).
        integrator: "ros34pw2" (default: the L-stable linearly implicit method, see the
            module doc) or "rk4" (the paper's explicit method with its sub-step rule; the
            energy tests' reference).
        max_step_s: longest ROS34PW2 step while the winch runs steadily, s.
        max_ramp_step_s: longest ROS34PW2 step while the winch accelerates, s.
        jacobian_max_age: ROS34PW2 steps after which the Jacobian is refreshed.
        jacobian_length_change: relative change of the deployed length after which the
            Jacobian is refreshed.
        jacobian_angle_change_rad: change of any link angle after which the Jacobian is
            refreshed, rad (a chain swinging in still air detunes a lagged Jacobian fast).
        steps_per_swing: ROS34PW2 steps per period 2 pi sqrt(L / g) of the balloon's swing
            about the winch, at least (it bounds the step on a cable shorter than ~250 m).
        step_error_limit: largest embedded error estimate of a ROS34PW2 step, on any link
            angle (rad) or angle rate (rad/s): a step above it is redone with a fresh
            Jacobian, then with half the step. The default, 0.01, is ten times the largest
            estimate of the steps of 16 gusty 95th-percentile launches at N = 6 (1.0e-3 rad,
            9.6e-4 rad/s; median 1.2e-4 rad): a guard against a lagged Jacobian's unstable
            step (seen: 38 rad when the winch stopped at the drum's end after a 15 m/s
            pay-out), not an error control of ordinary steps.
        max_substep_s: longest RK4 sub-step, s.
        max_substep_winch_s: longest RK4 sub-step in a step where a braking curve at an end
            of the drum may act, s.
        courant: sub-step as a fraction of the link's wave-crossing time l / c.
        wave_tension_floor: smallest tension/strength ratio assumed for the wave speed c.
        drag_step_factor: sub-step times the largest drag damping rate, at most.
    """

    balloon: BalloonConfig
    tether: TetherProfile
    wind: WindProfile
    winch: WinchConfig = field(default_factory=WinchConfig)
    gusts: GustModel | None = None
    n_links: int = 3
    pitch_dof: bool = False
    load_rule: str = "gauss"
    load_points: int | None = None
    load_point_spacing_m: float = 1500.0
    float_altitude_m: float = PAPER_FLOAT_ALTITUDE_M
    gravity: float = G0
    integrator: str = "ros34pw2"
    max_step_s: float = 10.0
    max_ramp_step_s: float = 7.0
    jacobian_max_age: int = 30
    jacobian_length_change: float = 0.2
    jacobian_angle_change_rad: float = 0.04
    steps_per_swing: float = 3.0
    step_error_limit: float = 0.01
    max_substep_s: float = 2.5
    max_substep_winch_s: float = 1.0
    courant: float = 0.5
    wave_tension_floor: float = 0.1
    drag_step_factor: float = 2.0

    def __post_init__(self) -> None:
        for name, kind in (
            ("balloon", BalloonConfig),
            ("tether", TetherProfile),
            ("wind", WindProfile),
            ("winch", WinchConfig),
        ):
            if not isinstance(getattr(self, name), kind):
                raise TypeError(f"{name} must be a {kind.__name__}, got {getattr(self, name)!r}")
        if self.gusts is not None and not isinstance(self.gusts, GustModel):
            raise TypeError(f"gusts must be None or a GustModel, got {self.gusts!r}")
        check_bool("pitch_dof", self.pitch_dof)
        check_int_range("n_links", self.n_links, 1, 200)
        if self.load_rule not in ("gauss", "centre"):
            raise ValueError(f"load_rule must be 'gauss' or 'centre', got {self.load_rule!r}")
        if self.load_points is not None:
            check_int_range("load_points", self.load_points, 1, 64)
        check_range("load_point_spacing_m", self.load_point_spacing_m, 1.0, 1e6, unit="m")
        check_range("float_altitude_m", self.float_altitude_m, 0.0, 50_000.0, low_open=True)
        check_range("gravity", self.gravity, 0.0, 100.0, low_open=True, unit="m/s^2")
        if self.integrator not in INTEGRATORS:
            raise ValueError(f"integrator must be one of {INTEGRATORS}, got {self.integrator!r}")
        check_range("max_step_s", self.max_step_s, 0.0, 600.0, low_open=True, unit="s")
        check_range("max_ramp_step_s", self.max_ramp_step_s, 0.0, 600.0, low_open=True, unit="s")
        check_int_range("jacobian_max_age", self.jacobian_max_age, 1, 10_000)
        check_range("jacobian_length_change", self.jacobian_length_change, 0.0, 10.0, low_open=True)
        check_range(
            "jacobian_angle_change_rad", self.jacobian_angle_change_rad, 0.0, 10.0, low_open=True
        )
        check_range("steps_per_swing", self.steps_per_swing, 0.0, 100.0, low_open=True)
        check_range("step_error_limit", self.step_error_limit, 0.0, 10.0, low_open=True)
        check_range("max_substep_s", self.max_substep_s, 0.0, 100.0, low_open=True, unit="s")
        check_range(
            "max_substep_winch_s", self.max_substep_winch_s, 0.0, 100.0, low_open=True, unit="s"
        )
        check_range("courant", self.courant, 0.0, 1.4, low_open=True)
        check_range("wave_tension_floor", self.wave_tension_floor, 0.0, 1.0, low_open=True)
        check_range("drag_step_factor", self.drag_step_factor, 0.0, 2.5, low_open=True)
        if self.winch.drum_capacity_m is not None and (
            self.winch.drum_capacity_m <= self.winch.min_length_m
        ):
            raise ValueError("winch.drum_capacity_m must exceed winch.min_length_m")

    @property
    def _load_rule_args(self) -> tuple[int, float, int, bool]:
        """(fixed points or 0 for the adaptive rule, spacing, most points, weight at the
        centre of mass) of the load quadrature, as chain.ChainParams holds them."""
        if self.load_rule == "centre":
            return 1, self.load_point_spacing_m, 16, False
        fixed = 0 if self.load_points is None else self.load_points
        return fixed, self.load_point_spacing_m, 16, True

    def load_quadrature(self, link_length_m: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """The loads' quadrature on a link of the given length: fractions u of the link from
        its lower hinge, weights (summing to 1), and whether the weight acts at the link's
        centre of mass (else at its midpoint)."""
        fixed, spacing, most, at_cm = self._load_rule_args
        u, w = chain.load_quadrature(float(link_length_m), fixed, spacing, most)
        return u, w, at_cm

    @property
    def drum_capacity_m(self) -> float:
        """Longest deployable cable, m."""
        cap = self.winch.drum_capacity_m
        return self.tether.length_m if cap is None else cap

    @classmethod
    def paper(
        cls,
        wind_percentile: float = 75.0,
        n_links: int = 3,
        *,
        helium_ratio: float = 1.0,
        design_wind_percentile: float = 75.0,
        factor_of_safety: float = 2.0,
        balloon: BalloonConfig | None = None,
        **overrides,
    ) -> SystemConfig:
        """The paper's baseline system.

        Args:
            wind_percentile: Summer I wind percentile for operation, in [50, 99].
            n_links: number of links (the paper: 3, with 5 as a check).
            helium_ratio: helium at launch / the nominal fill (which just fills the design
                volume at the float altitude); the paper's excess-buoyancy case is 1.5.
            design_wind_percentile: wind percentile of the tether's design condition, [50, 99].
            factor_of_safety: strength / static tension at the design condition, in (1, 100].
            balloon: balloon parameters (helium is set from ``helium_ratio``).
            **overrides: any other SystemConfig field.
        """
        check_range("wind_percentile", wind_percentile, 50.0, 99.0)
        check_range("helium_ratio", helium_ratio, 0.0, 3.0, low_open=True)
        check_range("design_wind_percentile", design_wind_percentile, 50.0, 99.0)
        check_range("factor_of_safety", factor_of_safety, 1.0, 100.0, low_open=True)
        base = balloon or BalloonConfig()
        float_alt = overrides.pop("float_altitude_m", PAPER_FLOAT_ALTITUDE_M)
        nominal = nominal_helium_mass_kg(base.design_volume_m3, float_alt)
        design_balloon = dataclasses.replace(base, helium_mass_kg=nominal)
        tether = designed_tether(
            design_balloon,
            WindProfile.summer_i(design_wind_percentile),
            float_alt,
            factor_of_safety,
            overrides.get("gravity", G0),
        )
        return cls(
            balloon=dataclasses.replace(base, helium_mass_kg=nominal * helium_ratio),
            tether=tether,
            wind=WindProfile.summer_i(wind_percentile),
            n_links=n_links,
            float_altitude_m=float_alt,
            **overrides,
        )


@functools.lru_cache(maxsize=32)
def designed_tether(
    balloon: BalloonConfig,
    wind: WindProfile,
    float_altitude_m: float,
    factor_of_safety: float = 2.0,
    gravity: float = G0,
    density_kg_m3: float = 2000.0,
    ultimate_stress_pa: float = 1.0e9,
    normal_drag_coefficient: float = 1.1,
    tangential_drag_coefficient: float = 0.01,
) -> TetherProfile:
    """The tether designed by the paper's criterion for this balloon at its float altitude.

    The balloon's centre is at ``float_altitude_m``, at rest in ``wind``; the cable's top is a
    harness length below it. Cached: configurations share the designed profile.
    """
    top_force = balloon_static_force(balloon, wind, float_altitude_m, gravity)
    profile, _sol = design_tapered_tether(
        top_force,
        float_altitude_m - balloon.harness_length_m,
        wind.speed,
        factor_of_safety=factor_of_safety,
        density_kg_m3=density_kg_m3,
        ultimate_stress_pa=ultimate_stress_pa,
        normal_drag_coefficient=normal_drag_coefficient,
        tangential_drag_coefficient=tangential_drag_coefficient,
        gravity=gravity,
    )
    return profile
