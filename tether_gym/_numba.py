"""The package's entry to numba: every kernel module takes ``njit``/``prange`` from here.

``njit(cache=True)`` is :func:`tether_gym._numba_cache.njit`: kernels are cached under a stamp
of all the kernel files, and an unusable cache is a warning, never an error.
"""

from __future__ import annotations

from numba import prange

from tether_gym._numba_cache import njit

__all__ = ["njit", "prange"]
