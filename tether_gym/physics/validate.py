"""Small helpers that turn bad parameters into clear ValueErrors."""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable

import numpy as np


def did_you_mean(name: object, choices: Iterable[str], cutoff: float = 0.6) -> str:
    """``" (did you mean 'x'?)"`` with the choice closest to ``name``, or ``""`` if none is
    close: the tail of an error message about an unknown name."""
    near = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=cutoff)
    return f" (did you mean {near[0]!r}?)" if near else ""


def check_range(
    name: str,
    value,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
    array: bool = False,
) -> None:
    """Raise ValueError naming `name` and the accepted interval if `value` falls outside it.

    `value` must be one real number, or with ``array`` any array of them (checked
    element-wise). NaN is always rejected; a value that is not a real number (a string, a
    bool, None, a complex number; a sequence where one number is expected) raises TypeError
    naming `name`.
    """
    arr = as_real(name, value)
    if arr.ndim and not array:
        raise TypeError(f"{name} must be a real number, got {value!r}")
    lo_ok = arr > low if low_open else arr >= low
    hi_ok = arr < high if high_open else arr <= high
    if not np.all(lo_ok & hi_ok):  # NaN fails both comparisons, so it lands here too
        lb = "(" if low_open else "["
        rb = ")" if high_open else "]"
        u = f" {unit}" if unit else ""
        shown = value.item() if isinstance(value, np.generic) else value  # 101.0, not np.float64
        raise ValueError(f"{name} must be in {lb}{low:g}, {high:g}{rb}{u}, got {shown!r}")


def as_real(name: str, value) -> np.ndarray:
    """``value`` as a float array; TypeError naming `name` unless it holds real numbers (bools
    and strings are not numbers here)."""
    if not isinstance(value, (float, int, np.floating, np.integer)) or isinstance(
        value, (bool, np.bool_)
    ):
        try:
            raw = np.asarray(value)
            ok = raw.dtype.kind in "fiu"
        except (TypeError, ValueError):  # ragged sequences
            ok = False
        if not ok:
            raise TypeError(f"{name} must be a real number, got {value!r}")
    return np.asarray(value, dtype=float)


def check_bool(name: str, value) -> None:
    """Raise TypeError unless `value` is a bool (``True``/``False``, or a numpy bool)."""
    if not isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a bool (True or False), got {value!r}")


def check_int_range(name: str, value, low: int, high: int | None = None) -> None:
    """Raise ValueError unless `value` is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    if value < low or (high is not None and value > high):
        hi = "inf" if high is None else str(high)
        raise ValueError(f"{name} must be an integer in [{low}, {hi}], got {value!r}")


def check_shapes(**arrays) -> None:
    """Raise ValueError unless each ``name=(array, shape)`` has that shape (None: no check)."""
    for name, (arr, shape) in arrays.items():
        if shape is not None and np.shape(arr) != shape:
            raise ValueError(f"{name} must have shape {shape}, got {np.shape(arr)}")


def check_finite(name: str, value, unit: str = "") -> None:
    """Raise ValueError naming the first NaN or infinite entry of ``value``."""
    arr = np.asarray(value)
    if not np.isfinite(arr).all():
        _raise_not_finite(name, unit, arr, "")


# ------------------------------------------------------------------ simulator states
# (field, unit) of a SimState's float arrays, in Simulator.pack's order: y holds psi (K),
# psi_dot (K) and the three after them; aux the next three, then the diverged flag.
_ANGLES = (("psi", "rad"), ("psi_dot", "rad/s"))
_Y_TAIL = (("cable_length", "m"), ("winch_rate", "m/s"), ("helium_mass", "kg"))
_AUX = (("time", "s"), ("helium_vented_valve", "kg"), ("helium_vented_ducts", "kg"))
N_AUX = len(_AUX) + 1  # the diverged flag (0 or 1) last


def _check_wind_index(widx, n_wind: int, where: str) -> None:
    widx = np.asarray(widx)
    if widx.size == 0:
        return
    if widx.dtype.kind not in "iu":
        whole = widx.dtype.kind == "f" and np.all(np.isfinite(widx)) and np.all(widx % 1 == 0)
        if not whole:
            raise ValueError(f"{where}wind_index must hold integers, got {widx!r}")
    if widx.min() >= 0 and widx.max() < n_wind:
        return
    b = int(np.flatnonzero((widx < 0) | (widx >= n_wind))[0])
    raise ValueError(
        f"{where}wind_index must be in [0, {n_wind - 1}] (this simulator's wind bank; a state "
        f"from another Simulator needs its profiles registered here, see register_wind), "
        f"got {widx[b].item()!r} for system {b}"
    )


def _raise_not_finite(name: str, unit: str, arr: np.ndarray, where: str) -> None:
    """Raise for the first non-finite entry of ``arr`` (if any)."""
    bad = np.argwhere(~np.isfinite(arr))
    if bad.size:
        at = "[" + ", ".join(str(int(i)) for i in bad[0]) + "]" if arr.ndim else ""
        u = f" ({unit})" if unit else ""
        raise ValueError(f"{where}{name}{at} must be finite{u}, got {arr[tuple(bad[0])].item()!r}")


_STATE_FLOATS = tuple(name for name, _ in (*_ANGLES, *_Y_TAIL, *_AUX, ("gust", "")))


def check_state(state, n_wind: int, n_segments: int) -> None:
    """Raise ValueError naming the field unless ``state`` (a SimState) fits a simulator with
    ``n_wind`` wind profiles and ``n_segments`` segments: every wind index in
    [0, n_wind - 1], every float entry finite, and the arrays' shapes (B, K) and (B,).

    Cheap when all is well (it runs in every ``Simulator.step``): one pass over the floats.
    """
    arrays = [getattr(state, name) for name in _STATE_FLOATS]
    widx = state.wind_index
    try:
        b = arrays[0].shape[0]
        fits = (
            arrays[0].shape == arrays[1].shape == (b, n_segments)
            and all(a.shape == (b,) for a in arrays[2:])
            and widx.shape == state.diverged.shape == (b,)
            and widx.dtype.kind in "iu"
            and widx.min() >= 0
            and widx.max() < n_wind
            and np.isfinite(np.concatenate([a.reshape(-1) for a in arrays])).all()
        )
    except (AttributeError, IndexError, TypeError, ValueError):  # not arrays, or B = 0
        fits = False
    if not fits:
        _explain_state(state, n_wind, n_segments)


def _explain_state(state, n_wind: int, n_segments: int) -> None:
    """check_state's slow path: raise for the first problem found (if any)."""
    b = state.psi.shape[0] if np.ndim(state.psi) == 2 else -1
    for name, _ in _ANGLES:
        arr = getattr(state, name)
        if np.shape(arr) != (b, n_segments):
            raise ValueError(
                f"state.{name} must have shape (B, {n_segments}) (this simulator's segments), "
                f"got {np.shape(arr)}"
            )
    rows = (*_Y_TAIL, *_AUX, ("gust", ""), ("wind_index", ""), ("diverged", ""))
    for name, _ in rows:
        if np.shape(getattr(state, name)) != (b,):
            raise ValueError(
                f"state.{name} must have shape ({b},) like state.psi's rows, got "
                f"{np.shape(getattr(state, name))}"
            )
    _check_wind_index(state.wind_index, n_wind, "state.")
    for name, unit in (*_ANGLES, *_Y_TAIL, *_AUX, ("gust", "")):
        _raise_not_finite(name, unit, np.asarray(getattr(state, name), dtype=float), "state.")


def check_packed_state(y, aux, wind_index, gust, n_wind: int, n_segments: int) -> None:
    """:func:`check_state` for packed systems (``Simulator.pack``'s layout: y (B, 2K + 3),
    aux (B, 4), wind_index and gust (B,)); errors name the field and the packed entry."""
    k = n_segments
    b = np.shape(y)[0] if np.ndim(y) == 2 else -1
    for name, arr, shape in (
        ("y", y, (b, 2 * k + 3)),
        ("aux", aux, (b, N_AUX)),
        ("wind_index", wind_index, (b,)),
        ("gust", gust, (b,)),
    ):
        if np.shape(arr) != shape:
            raise ValueError(
                f"{name} must have shape {shape} (B systems of this simulator's {k} segments, "
                f"see Simulator.pack), got {np.shape(arr)}"
            )
    _check_wind_index(wind_index, n_wind, "")
    if np.isfinite(y).all() and np.isfinite(aux).all() and np.isfinite(gust).all():
        return
    for packed, arr in (("y", np.asarray(y)), ("aux", np.asarray(aux))):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            i, j = (int(v) for v in bad[0])
            if packed == "aux":
                name, unit = (*_AUX, ("diverged", ""))[j]
                field = f"state.{name}[{i}]"
            elif j < 2 * k:
                name, unit = _ANGLES[j // k]
                field = f"state.{name}[{i}, {j % k}]"
            else:
                name, unit = _Y_TAIL[j - 2 * k]
                field = f"state.{name}[{i}]"
            u = f" ({unit})" if unit else ""
            raise ValueError(
                f"{packed}[{i}, {j}] ({field}) must be finite{u}, got {arr[i, j].item()!r}"
            )
    _raise_not_finite("gust", "", np.asarray(gust), "")
