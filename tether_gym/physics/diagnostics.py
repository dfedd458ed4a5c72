"""What a step reports, compiled: the peak tension ratio, out of lift, the cable on the ground
(:func:`tally`, judged at every full evaluation of a step), and the diagnostic row."""

from __future__ import annotations

import math

import numpy as np

from tether_gym._numba import njit
from tether_gym.physics.equations import full_size
from tether_gym.physics.layout import AUX, DIAG
from tether_gym.physics.params import P_G, P_MS, P_N, P_PITCH, P_SIGMA


@njit(cache=True, inline="always")
def peak_of(prm, out, n, k, peak):
    """The largest of ``peak`` and the hinge tension ratios of a full evaluation."""
    sigma = prm[P_SIGMA]
    i_area = k + 2 * (n + 1) + 2
    for i in range(n + 1):
        tx = out[k + 2 * i]
        tz = out[k + 2 * i + 1]
        r = math.sqrt(tx * tx + tz * tz) / (sigma * out[i_area + i])
        if r > peak:  # a NaN ratio never counts
            peak = r
    return peak


LIFT_OK, LIFT_DOWN, LIFT_SLACK = 0, 1, 2
"""What :func:`out_of_lift` finds: the balloon aloft on a cable in tension; the balloon down
at the winch's level; a hinge in compression (a slack cable)."""


@njit(cache=True, inline="always")
def out_of_lift(out, psi, n, k):
    """Whether a full evaluation (angles psi[:K]; a packed y will do) shows the balloon out of
    lift (LIFT_*): a hinge in compression (a slack cable, which rigid links cannot represent:
    LIFT_SLACK); the balloon at or below the winch's level (LIFT_DOWN); else LIFT_OK. Either
    ends the model's validity (the environments end the episode there, as a failure)."""
    for i in range(n + 1):
        j = i if i < n else n - 1
        if out[k + 2 * i] * math.cos(psi[j]) + out[k + 2 * i + 1] * math.sin(psi[j]) > 0.0:
            return LIFT_SLACK
    if out[full_size(n, k) - 11 - n + 1] <= 0.0:
        return LIFT_DOWN
    return LIFT_OK


@njit(cache=True, inline="always")
def cable_grounded(out, k):
    """Whether a full evaluation shows the cable on the ground at the winch: it leaves the
    winch at or below the horizontal (the force the winch's hinge carries has no downward
    component), so the cable next to the winch would lie on the ground.

    Judged by the direction of the winch hinge's force, the continuous cable's tangent at
    the winch: it converges as the links get shorter (at the paper system's 90th-percentile
    float, 36.49 / 36.41 / 36.35 degrees above the horizontal at N = 3 / 6 / 20), so the rule
    does not depend on the link count, unlike "a hinge below the winch's level", which fired
    only once a link was short enough to dip under it. Under tension the cable's vertical
    force grows along it from the winch up (its weight, and the normal drag of a wind blowing
    up the slope, add to it), so while the cable rises at the winch it is above the ground
    everywhere. A cable on the ground is not out of lift: the balloon flies on, and the model
    keeps the part that would lie on the ground as free cable (its weight, which the ground
    would carry, then loads the balloon: the model errs on the heavy side there)."""
    return out[k + 1] >= 0.0  # the winch hinge's force on the cable: downward while it rises


@njit(cache=True, inline="always")
def tally(prm, out, psi, n, k, peak, slack, grounded):
    """(peak, slack, grounded) after one more full evaluation of a step. Until the first
    state out of lift, each state's hinge ratios count toward the peak, that first state's
    too unless a hinge is in compression there (the balloon at the ground is still held by a
    cable in tension; a compressed one's forces are not a cable's), so a break before or at
    that state is a break; after it nothing counts (the model has ended). ``grounded``: the
    cable lay on the ground at the winch at a state before (see cable_grounded)."""
    if slack:
        return peak, slack, grounded
    lift = out_of_lift(out, psi, n, k)
    if lift != LIFT_SLACK:
        peak = peak_of(prm, out, n, k, peak)
    if lift == LIFT_OK:
        grounded = grounded or cable_grounded(out, k)
    return peak, lift != LIFT_OK, grounded


# ---------------------------------------------------------------- packed hot loop
# The environments keep each system's state packed: y = (psi, psi_dot, L, L_dot, helium) and
# the auxiliary row, and read a flat diagnostic row after each step (advance_batch). Both rows
# are declared in tether_gym.physics.layout; the constants below are checked against it.
A_TIME, A_VALVE, A_DUCTS, A_DIVERGED = AUX.indices("time", "valve", "ducts", "diverged")
N_AUX = AUX.size(0)

(
    D_X,
    D_Z,
    D_VX,
    D_VZ,
    D_Q,
    D_WIND,
    D_NET_LIFT,
    D_CABLE_MASS,
    D_RATIO_MAX,
    D_PEAK,
    D_SLACK,
    D_BROKEN,
    D_GROUNDED,
    D_NSUB,
    D_ACCEL,
    D_VENT_RATE,
    D_NEVAL,
) = DIAG.indices(
    "x",
    "z",
    "vx",
    "vz",
    "q",
    "wind",
    "net_lift",
    "cable_mass",
    "ratio_max",
    "peak",
    "slack",
    "broken",
    "grounded",
    "nsub",
    "accel",
    "vent_rate",
    "neval",
)
D_HINGE = DIAG.offset("hinge")
"""Diagnostic row: the scalars above, then the N+1 tensions and the N+1 strengths (N)."""


def diag_size(n: int) -> int:
    """Length of a diagnostic row for N links."""
    return DIAG.size(n)


@njit(cache=True, borrows=True)
def diagnose_one(prm, out, psi, peak_in, slack_in, grounded_in, drow):
    """Fill a diagnostic row from a full evaluation ``out`` of the state with angles
    ``psi[:K]`` (a packed y will do), after a step whose peak ratio is ``peak_in``, which was
    out of lift at some state if ``slack_in`` and had the cable on the ground at the winch at
    some state if ``grounded_in`` (see tally: this state is tallied too).

    The same quantities as :meth:`Simulator.diagnostics` (net lift, tension ratios, the slack
    and broken flags), computed in the same order. The cable breaks in a step whose peak
    reaches 1: a hinge's tension reached its strength at a state before the balloon was out
    of lift, or at the first such state if the balloon was down there, not the cable slack
    (the break comes first). Otherwise a step with a state out of lift is flagged slack (the
    balloon down or a slack cable, see out_of_lift): the two flags never both hold.
    """
    n = int(prm[P_N])
    k = n + (1 if prm[P_PITCH] > 0.5 else 0)
    sigma = prm[P_SIGMA]
    i_area = k + 2 * (n + 1) + 2
    off = i_area + (n + 1) + 2 * (n + 1)
    ratio_max = 0.0
    for i in range(n + 1):
        tx = out[k + 2 * i]
        tz = out[k + 2 * i + 1]
        t = np.sqrt(tx**2 + tz**2)
        st = sigma * out[i_area + i]
        r = t / st
        if i == 0 or r > ratio_max:
            ratio_max = r
        drow[D_HINGE + i] = t
        drow[D_HINGE + n + 1 + i] = st
    peak, slack, grounded = tally(prm, out, psi, n, k, peak_in, slack_in, grounded_in)
    broken = peak >= 1.0
    he = out[off + 4]
    g = prm[P_G]
    mass = 0.0
    for i in range(n):
        mass += out[off + 11 + i]
    drow[D_X] = out[off]
    drow[D_Z] = out[off + 1]
    drow[D_VX] = out[off + 2]
    drow[D_VZ] = out[off + 3]
    drow[D_Q] = out[off + 7]
    drow[D_WIND] = out[off + 8]
    drow[D_NET_LIFT] = out[off + 6] - (prm[P_MS] + he) * g
    drow[D_CABLE_MASS] = mass
    drow[D_RATIO_MAX] = ratio_max
    drow[D_PEAK] = peak
    drow[D_SLACK] = 1.0 if (slack and not broken) else 0.0
    drow[D_BROKEN] = 1.0 if broken else 0.0
    drow[D_GROUNDED] = 1.0 if grounded else 0.0
