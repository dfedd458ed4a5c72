"""One parallel (``numba.prange``) kernel call at a time in a process, and fork-safe.

The compiled kernels run large batches on numba's threads under the workqueue threading
layer (see :mod:`tether_gym.physics.advance`): the one layer installed with numba that
survives ``fork()`` (GNU OpenMP kills a forked child that starts threads again, and TBB is a
separate package). The workqueue is not thread-safe: two Python threads in parallel kernels
at once make numba abort the whole process ("Concurrent access has been detected",
SIGABRT). So every call into a parallel kernel holds :data:`PARALLEL_LOCK`: concurrent
threads take turns on the parallel region (each turn uses all of numba's threads, so little
is lost), and the results are those of the same calls made one after another.

A forked child gets a fresh, unlocked lock: a thread of the parent that held it at the fork
does not exist in the child and would never release it.
"""

from __future__ import annotations

import os
import threading


class _ForkSafeLock:
    """A ``threading.Lock`` for ``with`` statements, renewed in every forked child."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        if hasattr(os, "register_at_fork"):  # POSIX
            os.register_at_fork(after_in_child=self._renew)

    def _renew(self) -> None:
        self._lock = threading.Lock()

    def locked(self) -> bool:
        """Whether some thread is in a parallel kernel now."""
        return self._lock.locked()

    def __enter__(self) -> _ForkSafeLock:
        self._lock.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self._lock.release()


PARALLEL_LOCK = _ForkSafeLock()
"""Held around every call into a ``parallel=True`` kernel."""
