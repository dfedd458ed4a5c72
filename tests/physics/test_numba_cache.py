"""The kernels' on-disk cache is stamped with every kernel file (no stale cross-file code)."""

from __future__ import annotations

import pytest

from tether_gym import _numba_cache
from tether_gym.physics import _compiled

pytestmark = pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba not installed")


def test_every_kernel_uses_the_package_locator():
    from tether_gym.envs import _kernel

    kernels = [
        _compiled.step_one,
        _compiled.advance_one,
        _compiled._advance_serial,
        _compiled._advance_parallel,
        _kernel._step_serial,
        _kernel._step_parallel,
        _kernel.update,
        _kernel.reset_rows,
    ]
    for f in kernels:
        locator = f._cache._impl.locator
        assert getattr(locator, "_tether_gym", False), f"{f.py_func.__name__}: {locator!r}"
        # One stamp for all: editing either kernel file invalidates every cached kernel.
        assert locator.get_source_stamp() == _numba_cache._combined_stamp()


def test_other_functions_keep_numba_default_locator(tmp_path):
    import numba

    src = tmp_path / "other_module.py"
    src.write_text("def f(x):\n    return x + 1\n")
    import importlib.util

    spec = importlib.util.spec_from_file_location("other_module", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    disp = numba.njit(cache=True)(mod.f)
    assert disp(1) == 2
    assert not getattr(disp._cache._impl.locator, "_tether_gym", False)
