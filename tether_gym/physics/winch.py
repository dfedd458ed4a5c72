"""The winch law: constant-acceleration segments with exact switch times (SI units).

Within a control step the winch drives the deployed length L toward the commanded rate at its
acceleration limit a, cruises at the command, and brakes at a so that it comes to rest exactly
at an end of the drum (L_min, L_max). The braking curve v^2 = 2 a (L_end - L) is solved
analytically, so a control step of dt seconds is a short sequence of segments of constant
acceleration with exact durations. Within a segment L(t) and dL/dt are the exact quadratic and
linear functions of time; each segment's end values (the command reached, rest at an end of the
drum, a reversal through zero) are imposed exactly, not left to round-off (a length left just
short of L_max would otherwise restart the pay-out).

Conventions:
* A winch at rest against an end of the drum, commanded further, stays at rest.
* A winch moving toward an end faster than the braking curve allows (reachable only from a
  state set from outside) brakes at the constant deceleration v^2 / (2 d) that stops it exactly
  at the end.
* The command is clipped to the winch's rate limits by the caller.
"""

from __future__ import annotations

import math

from tether_gym._numba import njit

MAX_SEGMENTS = 8
"""Most segments one control step can need (ramp, cruise, brake, rest, and a reversal)."""

S_T, S_A, S_L0, S_V0, S_L1, S_V1 = 0, 1, 2, 3, 4, 5
"""Columns of a segment row: duration s, acceleration m/s^2, start L m and rate m/s, end L m
and rate m/s (the end values exact)."""
N_SEG_COLS = 6

_CURVE_TOL = 1e-9
"""Relative tolerance of 'on the braking curve' (v^2 >= 2 a d (1 - tol))."""


@njit(cache=True)
def clip_command(cmd: float, max_in: float, max_out: float) -> float:
    """The commanded rate within the winch's limits [-max_in, max_out], m/s."""
    return min(max(cmd, -max_in), max_out)


@njit(cache=True, inline="always")
def _curve_time(v, acc, a_max, d_out, d_in):
    """When a segment from rate ``v`` at acceleration ``acc`` meets the braking curve toward
    the end it heads for (its speed toward that end no longer falling), s; inf if never."""
    tb = math.inf
    if v >= 0.0 and acc >= 0.0 and (v > 0.0 or acc > 0.0):
        if acc > 0.0:
            tb = (-v + math.sqrt(0.5 * v * v + acc * d_out)) / acc
        else:
            tb = (d_out - v * v / (2.0 * a_max)) / v
    elif v <= 0.0 and acc <= 0.0 and (v < 0.0 or acc < 0.0):
        if acc < 0.0:
            tb = (v + math.sqrt(0.5 * v * v - acc * d_in)) / -acc
        else:
            tb = (d_in - v * v / (2.0 * a_max)) / -v
    return tb


@njit(cache=True, inline="always")
def _drive(v, cmd, rem, a_max, d_out, d_in):
    """A segment off the braking curves: toward the command at the acceleration limit, up to
    the command, a reversal through zero or the braking curve. (acceleration, duration, end
    rate; nan where the end rate is the segment's own)."""
    acc = 0.0
    te = rem
    v1 = math.nan
    if cmd > v:
        acc = a_max
    elif cmd < v:
        acc = -a_max
    if acc != 0.0:
        t_reach = (cmd - v) / acc
        if t_reach <= te:
            te, v1 = t_reach, cmd
        if v * acc < 0.0:  # slowing toward zero: a reversal re-plans the braking
            t_zero = -v / acc
            if t_zero < te:
                te, v1 = t_zero, 0.0
    # Where the speed toward an end stops falling, the braking curve may be met.
    tb = _curve_time(v, acc, a_max, d_out, d_in)
    if tb < te:
        te, v1 = max(tb, 0.0), math.nan
    return acc, te, v1


@njit(cache=True, inline="always")
def _plan(ln, v, cmd, rem, a_max, d_out, d_in, tiny, lmin, lmax):
    """The next segment from length ``ln`` and rate ``v`` with ``rem`` seconds left:
    (acceleration, duration, end length, end rate; nan where an end value is the segment's
    own)."""
    acc = 0.0
    te = rem
    l1 = math.nan
    v1 = math.nan
    if v > 0.0 and v * v >= 2.0 * a_max * d_out * (1.0 - _CURVE_TOL):
        # On the braking curve toward L_max: stop exactly there.
        acc = -v * v / (2.0 * d_out)
        tb = 2.0 * d_out / v
        if tb <= rem:
            te, l1, v1 = tb, lmax, 0.0
    elif v < 0.0 and v * v >= 2.0 * a_max * d_in * (1.0 - _CURVE_TOL):
        acc = v * v / (2.0 * d_in)
        tb = 2.0 * d_in / -v
        if tb <= rem:
            te, l1, v1 = tb, lmin, 0.0
    elif v == 0.0 and ((cmd > 0.0 and d_out <= tiny) or (cmd < 0.0 and d_in <= tiny)):
        acc = 0.0  # at rest against an end, commanded further: stays at rest
        te, l1, v1 = rem, ln, 0.0
    else:
        acc, te, v1 = _drive(v, cmd, rem, a_max, d_out, d_in)
    return acc, te, l1, v1


@njit(cache=True, borrows=True)
def segments(length, rate, cmd, dt, a_max, lmin, lmax, seg):
    """Fill ``seg`` (MAX_SEGMENTS x N_SEG_COLS) with the winch's segments over ``dt`` seconds
    from length ``length`` (m) and rate ``rate`` (m/s) under command ``cmd`` (m/s); returns
    their count. The durations add up to dt exactly (the last one takes what is left)."""
    t = 0.0
    ln = min(max(length, lmin), lmax)
    v = rate
    count = 0
    tiny = 1e-12 * max(lmax, 1.0)
    while dt - t > 1e-12 * dt and count < MAX_SEGMENTS:
        rem = dt - t
        last = count == MAX_SEGMENTS - 1
        d_out = lmax - ln
        d_in = ln - lmin
        if v > 0.0 and d_out <= tiny:
            v = 0.0  # arrived at the end
            ln = lmax
        elif v < 0.0 and d_in <= tiny:
            v = 0.0
            ln = lmin
        acc, te, l1, v1 = _plan(ln, v, cmd, rem, a_max, d_out, d_in, tiny, lmin, lmax)
        if last:  # never reached in practice: the segments are at most 5
            te = rem
        if not math.isfinite(v1):
            v1 = v + acc * te
        if not math.isfinite(l1):
            l1 = ln + v * te + 0.5 * acc * te * te
        l1 = min(max(l1, lmin), lmax)
        seg[count, S_T] = te
        seg[count, S_A] = acc
        seg[count, S_L0] = ln
        seg[count, S_V0] = v
        seg[count, S_L1] = l1
        seg[count, S_V1] = v1
        count += 1
        t += te
        ln, v = l1, v1
    # Whatever round-off left over goes to the last segment.
    if count > 0:
        seg[count - 1, S_T] += dt - t
    return count


@njit(cache=True, inline="always")
def kinematics(seg, i, tau):
    """(L, dL/dt) tau seconds into segment ``i`` of ``seg``: exact, at the end the end values."""
    if tau >= seg[i, S_T]:
        return seg[i, S_L1], seg[i, S_V1]
    a = seg[i, S_A]
    return (
        seg[i, S_L0] + seg[i, S_V0] * tau + 0.5 * a * tau * tau,
        seg[i, S_V0] + a * tau,
    )
