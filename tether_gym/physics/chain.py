"""N-link Lagrangian dynamics of the balloon-tether chain (paper Eqs. 1-13), batched.

Coordinates and kinematics
--------------------------
Plane motion, flat non-rotating earth, winch at the origin, x downwind, z up. The cable is N
rigid links of equal length l = L/N hinged without friction; link i (i = 1 at the winch) makes
the angle phi_i with the horizontal, counter-clockwise positive. With the optional pitch degree
of freedom the harness (length l_h, from the top of the cable to the balloon's centre) is one
more segment whose angle is theta + pi/2; without it the balloon's centre sits a fixed l_h above
the top of the cable (the paper holds the pitch constant). All segments are handled alike: with
angles psi_j, lengths lambda_j and unit vectors u_j = (cos psi_j, sin psi_j),
u'_j = (-sin psi_j, cos psi_j), every mass point is r = sum_j alpha_j lambda_j u_j with
alpha in {0, 1/2, 1}, so its velocity is linear in the angle rates (paper Eqs. 3, 4, 6, 7):

    v = J(psi) psi_dot + b(psi) L_dot.

External loads on a link (``SystemConfig.load_rule``; see :func:`load_rules`): either all at
the link's centre (the paper's Fig. 3; the distributed drag's moment about the centre
neglected), or integrated along the straight link by Gauss-Legendre quadrature (by default one
point per 1.5 km of the link's present length, at least 2, blended between counts so that the
loads stay continuous in the length). A point
at fraction u of link j from its lower hinge moves with that hinge plus u times the link's own
motion, so a force F there contributes lambda_i u'_i . F to the generalized force of every
link i < j below it and u lambda_j u'_j . F to link j's own (1/2 at the centre). The link's
weight acts at its centre of mass with the quadrature rule (its midpoint with the centre rule);
the kinetic energy keeps each link's mass at its midpoint with inertia m l^2 / 12 (the paper's
Eq. 5), which is exact for an untapered link and leaves statics untouched.

Equations of motion
-------------------
T = sum_p m_p |v_p|^2 / 2 + sum_j I_j psi_dot_j^2 / 2 with time-varying link masses m_i(L(t))
and lengths l(t). Lagrange's equations d/dt(dT/dpsi_dot) - dT/dpsi = Q (paper Eqs. 1, 2, 12,
13), with L(t) a prescribed (rheonomic) function, reduce exactly to

    sum_p J_p^T (m_p a_p + m_dot_p v_p) + I_dot psi_dot + I psi_ddot = sum_p J_p^T F_p,

where a_p is the true acceleration of point p. The m_dot v terms are the paper's length-rate
terms: cable paid out of the drum enters the chain at rest and must be accelerated (equivalent
to mass accreting with zero velocity); the re-meshing of equal links moves mass between links
with the same rule. Writing a_p = J_p psi_ddot + a_bias,p gives the linear system

    M(psi) psi_ddot = G,   M_jk = lambda_j lambda_k cos(psi_j - psi_k) W_jk + delta_jk I_j,

with W_jk = S_k + m_k/2 (j < k), W_kk = S_k + m_k/4 and S_k the mass above segment k (cable
links above plus the balloon's effective mass); G = sum_p J_p^T (F_p - m_p a_bias,p -
m_dot_p v_p) - I_dot psi_dot. Link inertia about its centre is m l^2/12 (paper Eq. 5).

Forces
------
* Gravity on every link and on the balloon's structure, payload and helium.
* Cable drag on each link by the cross-flow principle (see :mod:`tether_gym.physics.tether`),
  at each load point with the local diameter, air density, wind and cable velocity (the
  velocity varies linearly along the link).
* Balloon: buoyancy, drag and added mass per :mod:`tether_gym.physics.balloon`.

Tension (paper Eq. 16)
----------------------
The force on the hinge at the bottom of segment k is the sum, over everything above it, of
m a + m_dot v - F (Newton's law for that subsystem; F a link's total load, the sum of its
quadrature forces); the tension is its magnitude. At the top
of the cable the same sum covers only the balloon (and harness): the balloon's force balance.

This module holds the model's statement (above), its parameters (:class:`ChainParams`), the
load rules and the evaluation's record (:class:`ChainEval`); the equations are implemented
once, compiled, in :mod:`tether_gym.physics.equations` (``evaluate_at``). A plain numpy
implementation written from this text is the test suite's independent oracle
(``tests/reference/numpy_oracle.py``), against which the compiled one is tested.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ChainParams:
    """Numbers the kernel needs, gathered once from a SystemConfig (SI units)."""

    n_links: int
    pitch: bool
    gravity: float
    # cable
    cable_nodes: np.ndarray  # s nodes (with a far node appended), m
    cable_area: np.ndarray  # area at the nodes, m^2
    cable_cum_mass: np.ndarray  # cumulative mass at the nodes, kg
    cable_density: float
    cable_strength_per_area: float
    cd_normal: float
    cf_tangential: float
    # balloon
    design_volume: float
    structural_mass: float
    harness_length: float
    harness_mass: float
    drag_coefficient: float
    smooth_sphere_drag: bool
    added_mass_coefficient: float
    # wind: tables on a uniform altitude grid, one row per registered profile
    wind_dz: float
    wind_tables: np.ndarray  # (P, G) m/s
    # US76 air density on the same grid (kg/m^3), for the cable's loads (see density_at)
    density_table: np.ndarray | None = None
    # loads along a link (see load_quadrature): a fixed number of Gauss-Legendre points per
    # link (1: the paper's centre rule), or 0: by the link's length, one per load_spacing m;
    # and where the weight acts
    load_points: int = 1
    load_spacing: float = 1500.0
    load_max_points: int = 16
    weight_at_cm: bool = False  # at the link's centre of mass (else its midpoint)

    @property
    def n_segments(self) -> int:
        """Number of generalized coordinates (links, plus the harness with pitch on)."""
        return self.n_links + (1 if self.pitch else 0)


LOAD_BLEND = 0.25
"""Width, in units of the point spacing, over which the adaptive load rule blends from q - 1 to
q Gauss points as a link grows (so that the loads stay continuous in the link length)."""


@functools.lru_cache(maxsize=128)
def gauss_legendre(q: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes on [0, 1] (as fractions of a link) and weights summing to 1."""
    x, w = np.polynomial.legendre.leggauss(q)
    return 0.5 * (1.0 + x), 0.5 * w


def load_rules(link: float, points: int, spacing: float, max_points: int):
    """The Gauss rules ((q, factor), ...) whose blend integrates the loads on a link of length
    ``link``: ``points`` of them when ``points`` > 0; otherwise q = ceil(link / spacing) (at
    least 2, at most ``max_points``), blended linearly with q - 1 points over the first
    LOAD_BLEND of each step in q, so that the loads are continuous in the link length."""
    if points > 0:
        return ((points, 1.0),)
    x = link / spacing
    k = math.ceil(x - 1e-12)
    hi = min(max(k, 2), max_points)
    lo = min(max(k - 1, 2), max_points)
    alpha = (x - (k - 1)) / LOAD_BLEND
    if lo == hi or alpha >= 1.0:
        return ((hi, 1.0),)
    if alpha <= 0.0:
        return ((lo, 1.0),)
    return ((lo, 1.0 - alpha), (hi, alpha))


def load_quadrature(link: float, points: int, spacing: float, max_points: int):
    """Fractions u (from the link's lower hinge) and weights (summing to 1) of the points at
    which the loads on a link of length ``link`` are sampled (see :func:`load_rules`)."""
    us, ws = [], []
    for q, factor in load_rules(link, points, spacing, max_points):
        u, w = gauss_legendre(q)
        us.append(u)
        ws.append(factor * w)
    return np.concatenate(us), np.concatenate(ws)


@dataclass
class ChainEval:
    """Everything one evaluation of the equations of motion produced (arrays over the batch)."""

    psi_ddot: np.ndarray  # (B, K) rad/s^2
    hinge: np.ndarray  # (B, N+1, 2) positions of the cable's hinges, winch first, m
    balloon_pos: np.ndarray  # (B, 2) m
    balloon_vel: np.ndarray  # (B, 2) m/s
    link_mass: np.ndarray  # (B, N) kg
    helium_held: np.ndarray  # (B,) kg
    volume: np.ndarray  # (B,) m^3
    rho_balloon: np.ndarray  # (B,) kg/m^3
    wind_balloon: np.ndarray  # (B,) m/s
    balloon_mass: np.ndarray  # (B,) effective (with added mass) kg
    buoyancy: np.ndarray  # (B,) N
    q_balloon: np.ndarray  # (B,) Pa
    hinge_area: np.ndarray  # (B, N+1) cable cross-section at the hinges, m^2
    drag_rate: np.ndarray | None = None  # (B,) 1/s, largest linearised drag damping rate
    force_above: np.ndarray | None = None  # (B, K, 2) force transmitted through each centre, N
    generalized_force: np.ndarray | None = None  # (B, K) right-hand side G, N m
    tension_vec: np.ndarray | None = None  # (B, N+1, 2) force on each hinge from below, N
    kinetic_energy: np.ndarray | None = None  # (B,) J
    potential_energy_grav: np.ndarray | None = None  # (B,) J (without buoyancy)
    point_z: np.ndarray | None = None
