"""Small helpers that turn bad parameters into clear ValueErrors."""

from __future__ import annotations

import math

import numpy as np


def check_range(
    name: str,
    value,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> None:
    """Raise ValueError naming `name` and the accepted interval if `value` falls outside it.

    Works element-wise on arrays. NaN is always rejected.
    """
    arr = np.asarray(value, dtype=float)
    lo_ok = arr > low if low_open else arr >= low
    hi_ok = arr < high if high_open else arr <= high
    if not np.all(lo_ok & hi_ok):  # NaN fails both comparisons, so it lands here too
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        u = f" {unit}" if unit else ""
        raise ValueError(f"{name} must be in {lb}{low:g}, {high:g}{rb}{u}, got {value!r}")


def check_int_range(name: str, value, low: int, high: int | None = None) -> None:
    """Raise ValueError unless `value` is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if value < low or (high is not None and value > high):
        hi = "inf" if high is None else str(high)
        raise ValueError(f"{name} must be an integer in [{low}, {hi}], got {value!r}")
