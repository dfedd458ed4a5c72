"""Shared fixtures of the Gymnasium-layer tests (bit-for-bit comparison helpers).

The helpers are fixtures rather than importable functions so that no test module depends on
how pytest names this conftest module.
"""

from __future__ import annotations

import numpy as np
import pytest

import tether_gym  # noqa: F401  (registers the environments)


def _values_equal(a, b) -> bool:
    a_arr, b_arr = np.asarray(a), np.asarray(b)
    return a_arr.shape == b_arr.shape and bool(np.array_equal(a_arr, b_arr))


def _assert_info_equal(a: dict, b: dict, where: str = "") -> None:
    assert set(a) == set(b), f"{where}: info keys differ: {sorted(set(a) ^ set(b))}"
    bad = [k for k in a if not _values_equal(a[k], b[k])]
    assert not bad, f"{where}: info values differ for {bad}: " + ", ".join(
        f"{k}={a[k]!r} vs {b[k]!r}" for k in bad[:4]
    )


def _assert_obs_equal(a, b, where: str = "") -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{where}: observation shapes {a.shape} vs {b.shape}"
    assert a.dtype == b.dtype, f"{where}: observation dtypes {a.dtype} vs {b.dtype}"
    diff = np.flatnonzero(a != b)
    assert diff.size == 0, (
        f"{where}: observations differ at indices {diff.tolist()}: {a[diff]} vs {b[diff]}"
    )


@pytest.fixture
def assert_info_equal():
    """``assert_info_equal(a, b, where)``: same keys, bit-identical values."""
    return _assert_info_equal


@pytest.fixture
def assert_obs_equal():
    """``assert_obs_equal(a, b, where)``: same shape and dtype, bit-identical values."""
    return _assert_obs_equal


@pytest.fixture
def action_rng() -> np.random.Generator:
    """A seeded generator of random actions, so a test's action sequence is reproducible."""
    return np.random.default_rng(20240601)
