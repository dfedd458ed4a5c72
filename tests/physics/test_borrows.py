"""The package's ``borrows=True`` njit option: no reference counts on array arguments.

It is numba's private ``_nrt=False`` under a name that says what it asks of a function (it
allocates no array and returns none); the engine's hot functions use it because the atomic
reference counts on their array arguments cost ~14 % of a step.
"""

from __future__ import annotations

import numpy as np
import pytest

from tether_gym._numba_cache import njit, numba_options


def _calls(dispatcher, name: str) -> int:
    return sum(ir.count(f"@{name}(") for ir in dispatcher.inspect_llvm().values())


def _make(borrows: bool):
    @njit(borrows=borrows)
    def inner(a, b, i):
        return a[i] * b[i]

    @njit(borrows=borrows)
    def outer(a, b):
        s = 0.0
        for i in range(a.size):
            s += inner(a[:], b, i)  # a slice and a call: each counts references without borrows
        return s

    return outer


def test_a_borrowing_function_counts_no_references_and_computes_the_same():
    a = np.linspace(0.0, 1.0, 7)
    b = np.linspace(2.0, 3.0, 7)
    plain, borrowing = _make(False), _make(True)
    assert plain(a, b) == borrowing(a, b) == pytest.approx(float(a @ b))
    assert _calls(plain, "NRT_incref") > 0  # the check can fail: the plain one does count
    assert _calls(borrowing, "NRT_incref") == 0 and _calls(borrowing, "NRT_decref") == 0


def test_a_borrowing_function_may_not_allocate():
    @njit(borrows=True)
    def allocates(n):
        return np.empty(n).size

    with pytest.raises(Exception, match=r"NRT|array"):
        allocates(3)


def test_the_option_maps_to_numba_and_nothing_else_leaks():
    assert numba_options({"cache": True, "borrows": True, "parallel": True}) == {
        "_nrt": False,
        "parallel": True,
    }
    assert numba_options({"cache": True, "borrows": False}) == {}
