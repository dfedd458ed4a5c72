"""The compiled physics the environments build on: the one module ``envs/`` imports from the
physics internals.

* ``advance_one``: one control step of one packed system (see ``Simulator.step_packed``);
  ``advance_into`` the same with the caller's work row of ``advance_scratch_size(n, k)``
  (``BLOCK`` systems per work row in the threaded kernels);
* the packed rows' column constants (``A_*`` of the aux row, ``D_*`` of the diagnostic row,
  declared in :mod:`tether_gym.physics.layout`);
* ``C_VALID``, the carry row's flag of its kept evaluation (0: the next step evaluates
  afresh; set it when a system's wind row changes between steps);
* ``njit``/``prange`` (numba with the package's cache, see :mod:`tether_gym._numba_cache`),
  ``PARALLEL_MIN_BATCH`` and ``PARALLEL_LOCK`` (every call into a threaded kernel holds it).
"""

from __future__ import annotations

from tether_gym._numba import njit, prange
from tether_gym.physics._threads import PARALLEL_LOCK
from tether_gym.physics.advance import (
    BLOCK,
    PARALLEL_MIN_BATCH,
    advance_into,
    advance_one,
    advance_scratch_size,
)
from tether_gym.physics.diagnostics import (
    A_DIVERGED,
    A_DUCTS,
    A_TIME,
    A_VALVE,
    D_ACCEL,
    D_BROKEN,
    D_CABLE_MASS,
    D_GROUNDED,
    D_HINGE,
    D_NET_LIFT,
    D_NEVAL,
    D_NSUB,
    D_PEAK,
    D_Q,
    D_RATIO_MAX,
    D_SLACK,
    D_VENT_RATE,
    D_VX,
    D_VZ,
    D_WIND,
    D_X,
    D_Z,
    N_AUX,
    diag_size,
)
from tether_gym.physics.integrate.carry import C_VALID

__all__ = [
    "A_DIVERGED",
    "A_DUCTS",
    "A_TIME",
    "A_VALVE",
    "BLOCK",
    "C_VALID",
    "D_ACCEL",
    "D_BROKEN",
    "D_CABLE_MASS",
    "D_GROUNDED",
    "D_HINGE",
    "D_NET_LIFT",
    "D_NEVAL",
    "D_NSUB",
    "D_PEAK",
    "D_Q",
    "D_RATIO_MAX",
    "D_SLACK",
    "D_VENT_RATE",
    "D_VX",
    "D_VZ",
    "D_WIND",
    "D_X",
    "D_Z",
    "N_AUX",
    "PARALLEL_LOCK",
    "PARALLEL_MIN_BATCH",
    "advance_into",
    "advance_one",
    "advance_scratch_size",
    "diag_size",
    "njit",
    "prange",
]
