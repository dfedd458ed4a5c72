"""Classic fourth-order Runge-Kutta over a batch (the paper's integration method).

The state of each system is one row of a 2-D array; each row may take its own step size, so a
system's result never depends on the rest of the batch.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Derivative = Callable[[np.ndarray], np.ndarray]
"""y (B, n) -> dy/dt (B, n) for the rows being integrated."""


def rk4_step(f: Derivative, y: np.ndarray, h: np.ndarray, k1: np.ndarray | None = None):
    """One RK4 step of dy/dt = f(y) for every row of y (B, n), step sizes h (B,).

    ``k1`` may be passed when f(y) is already known. Returns y(t + h).
    """
    hc = h[:, None]
    if k1 is None:
        k1 = f(y)
    k2 = f(y + 0.5 * hc * k1)
    k3 = f(y + 0.5 * hc * k2)
    k4 = f(y + hc * k3)
    return y + (hc / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
