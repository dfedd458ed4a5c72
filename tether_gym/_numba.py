"""The package's entry to numba: every kernel module takes ``njit``/``prange`` from here.

Importing this module first registers the package's cache locators (see
:mod:`tether_gym._numba_cache`), which must be in place before any kernel is decorated.
"""

from __future__ import annotations

from numba import njit, prange

from tether_gym import _numba_cache

_numba_cache.install()

__all__ = ["njit", "prange"]
