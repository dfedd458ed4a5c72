"""Numba's on-disk cache for the package's kernels, invalidated by any kernel file's change.

Numba keys a cached function on its own source file only, so a compiled function that calls
kernels from another file (the environments' fused step calls the physics step) would keep
stale machine code after that other file changes (and constants imported from other modules
are compiled in too). This module registers cache locators that stamp every kernel of the
package with a hash of all those files together. It touches only functions defined in those
files, and does nothing if numba's internals differ.
"""

from __future__ import annotations

import hashlib
import os

_ROOT = os.path.dirname(os.path.abspath(__file__))
KERNEL_FILES = tuple(
    os.path.join(_ROOT, *parts)
    for parts in (
        ("physics", "_compiled.py"),
        ("physics", "winch.py"),
        ("physics", "reference.py"),
        ("envs", "_kernel.py"),
        # Their constants are compiled into the kernels (atmosphere layers, helium's gas
        # constant, the smooth-sphere drag table).
        ("physics", "atmosphere.py"),
        ("physics", "balloon.py"),
    )
)
"""The files whose code or constants the compiled kernels contain."""


def _combined_stamp() -> bytes:
    digest = hashlib.sha256()
    for path in KERNEL_FILES:
        with open(path, "rb") as fh:
            digest.update(fh.read())
    return digest.digest()


def install() -> bool:
    """Register the locators (idempotent); returns whether they are in place."""
    try:
        from numba.core import caching
    except ImportError:  # pragma: no cover - numba missing: nothing is cached anyway
        return False
    impl = getattr(caching, "CacheImpl", None)
    classes = getattr(impl, "_locator_classes", None)
    if classes is None:  # pragma: no cover - another numba layout: keep its default
        return False
    if any(getattr(c, "_tether_gym", False) for c in classes):
        return True

    class _Mixin:
        _tether_gym = True

        @classmethod
        def from_function(cls, py_func, py_file):
            if os.path.abspath(py_file) not in KERNEL_FILES:
                return None
            return super().from_function(py_func, py_file)

        def get_source_stamp(self):
            return _combined_stamp()

    out = []
    for base in classes:
        name = base.__name__
        if name in ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator"):
            out.append(type(f"TetherGym{name}", (_Mixin, base), {}))
        out.append(base)
    classes[:] = out
    return True
