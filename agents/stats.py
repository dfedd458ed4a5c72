"""Interval estimates for benchmark results, after rliable (Agarwal et al. 2021, "Deep
Reinforcement Learning at the Edge of the Statistical Precipice"), in numpy only.

- :func:`iqm`: the interquartile mean, the mean of the middle 50 % of the scores, the samples
  at the 25 % and 75 % boundaries weighted by the fraction of them inside (equal to
  ``scipy.stats.trim_mean(x, 0.25)`` when ``len(x)`` is a multiple of 4, as rliable computes it).
- :func:`stratified_bootstrap_ci`: a percentile-bootstrap 95 % interval of any statistic of a
  set of strata (wind percentiles, or training seeds x percentiles), every stratum resampled
  with replacement within itself, so each keeps its size, as rliable's ``StratifiedBootstrap``.
- :func:`wilson_interval`: the Wilson score interval of a binomial proportion (success and
  break rates), which, unlike the normal approximation, stays inside [0, 1] and is not empty at
  0/n or n/n.
- :func:`probability_of_improvement`: P(X > Y) + P(X = Y) / 2 between two agents' scores,
  averaged over strata (the Mann-Whitney U statistic over n m), with a stratified bootstrap
  interval in which X and Y are resampled independently (rliable's
  ``StratifiedIndependentBootstrap``).

Every bootstrap takes a seed (default 0), so a report is reproducible to the last digit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

# Two-sided 95 % normal quantile (scipy.stats.norm.ppf(0.975)).
Z95 = 1.959963984540054
DEFAULT_REPS = 2000

Strata = Sequence[np.ndarray] | np.ndarray


def _as_strata(strata: Strata, name: str) -> list[np.ndarray]:
    """A list of 1-D float arrays, one per stratum; a single 1-D array is one stratum."""
    if isinstance(strata, np.ndarray) and strata.ndim == 1:
        strata = [strata]
    out = [np.asarray(s, dtype=np.float64).ravel() for s in strata]
    if not out or any(s.size == 0 for s in out):
        sizes = [s.size for s in out]
        raise ValueError(f"{name}: every stratum needs at least one score, got sizes {sizes}")
    if any(not np.all(np.isfinite(s)) for s in out):
        raise ValueError(
            f"{name}: scores must be finite (drop NaN first, e.g. the time to goal of "
            "unsuccessful episodes)"
        )
    return out


def _check_confidence(confidence: float) -> float:
    c = float(confidence)
    if not 0.0 < c < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    return c


def _z(confidence: float) -> float:
    """The two-sided normal quantile for ``confidence`` (bisection on math.erf, to ~1e-12)."""
    c = _check_confidence(confidence)
    if c == 0.95:
        return Z95
    lo, hi = 0.0, 40.0
    target = c  # erf(z / sqrt 2) = c
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if math.erf(mid / math.sqrt(2.0)) < target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# ---------------------------------------------------------------------------- point estimates
def iqm(scores, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean of ``scores`` (flattened, or along ``axis``).

    The sorted samples each cover 1/n of the quantile axis; sample i is weighted by the
    length of [i/n, (i+1)/n] inside [0.25, 0.75], and the weights are normalised. For n a
    multiple of 4 this is the mean of the middle n/2 samples (scipy.stats.trim_mean(x, 0.25)).
    """
    x = np.asarray(scores, dtype=np.float64)
    if axis is None:
        x = x.ravel()
        axis = 0
    x = np.moveaxis(x, axis, -1)
    n = x.shape[-1]
    if n == 0:
        raise ValueError("iqm: scores must not be empty")
    edges = np.arange(n + 1) / n
    w = np.clip(np.minimum(edges[1:], 0.75) - np.maximum(edges[:-1], 0.25), 0.0, None)
    out = (np.sort(x, axis=-1) * w).sum(axis=-1) / w.sum()
    return float(out) if np.ndim(out) == 0 else out


def mean(scores, axis: int | None = None) -> float | np.ndarray:
    """Arithmetic mean (flattened, or along ``axis``)."""
    out = np.asarray(scores, dtype=np.float64).mean(axis=axis)
    return float(out) if np.ndim(out) == 0 else out


# ---------------------------------------------------------------------------- bootstrap
def _resample(strata: list[np.ndarray], reps: int, rng: np.random.Generator) -> np.ndarray:
    """(reps, total) resampled scores, stratum by stratum (columns grouped as the strata)."""
    cols = []
    for s in strata:
        idx = rng.integers(0, s.size, size=(reps, s.size))
        cols.append(s[idx])
    return np.concatenate(cols, axis=1)


def _check_reps(reps: int) -> int:
    if not isinstance(reps, (int, np.integer)) or reps < 100:
        raise ValueError(f"reps must be an integer >= 100, got {reps!r}")
    return int(reps)


def stratified_bootstrap_ci(
    strata: Strata,
    statistic: Callable[[np.ndarray], np.ndarray] = mean,
    confidence: float = 0.95,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(point, low, high)``: the statistic of the pooled scores and its percentile-bootstrap
    interval, every stratum resampled with replacement within itself.

    Args:
        strata: one array of scores per stratum (or one 1-D array: a plain bootstrap).
        statistic: maps a (reps, total) array to (reps,) along axis 1 (``mean``, ``iqm`` or any
            function with an ``axis`` keyword); called once on the pooled scores for the point.
        confidence: the interval's coverage, in (0, 1).
        reps: bootstrap replicates (>= 100).
        seed: seed of the resampling (numpy's default_rng).
    """
    parts = _as_strata(strata, "stratified_bootstrap_ci")
    c = _check_confidence(confidence)
    reps = _check_reps(reps)
    rng = np.random.default_rng(seed)
    pooled = np.concatenate(parts)
    point = float(statistic(pooled[None, :], axis=1)[0])
    boot = np.asarray(statistic(_resample(parts, reps, rng), axis=1), dtype=np.float64)
    lo, hi = np.quantile(boot, [(1.0 - c) / 2.0, (1.0 + c) / 2.0])
    return point, float(lo), float(hi)


# ---------------------------------------------------------------------------- proportions
def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval ``(low, high)`` of a proportion ``successes / n``.

    (p + z^2 / 2n +- z sqrt(p (1 - p) / n + z^2 / 4n^2)) / (1 + z^2 / n), z the two-sided
    normal quantile of ``confidence`` (1.96 at 95 %).
    """
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be an integer >= 1, got {n!r}")
    if not isinstance(successes, (int, np.integer)) or not 0 <= successes <= n:
        raise ValueError(f"successes must be an integer in [0, n={n}], got {successes!r}")
    z = _z(confidence)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    # At 0/n and n/n the bound is exactly 0 or 1 (the formula leaves rounding error).
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return lo, hi


# ---------------------------------------------------------------------------- comparisons
def _poi_matrix(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 along the last axis of x (..., n) and y (..., m)."""
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def probability_of_improvement(
    x_strata: Strata,
    y_strata: Strata,
    confidence: float = 0.95,
    reps: int = DEFAULT_REPS,
    seed: int = 0,
) -> tuple[float, float, float]:
    """``(point, low, high)`` of P(X > Y): the probability that agent X's score on an episode
    beats agent Y's on an episode of the same stratum, ties counting half, averaged over the
    strata with equal weight; the interval resamples X and Y independently within each stratum.

    ``x_strata`` and ``y_strata`` hold the same number of strata, in the same order (e.g. the
    wind percentiles); a stratum's two samples may differ in size.
    """
    xs = _as_strata(x_strata, "probability_of_improvement x")
    ys = _as_strata(y_strata, "probability_of_improvement y")
    if len(xs) != len(ys):
        raise ValueError(f"x and y need the same number of strata, got {len(xs)} and {len(ys)}")
    c = _check_confidence(confidence)
    reps = _check_reps(reps)
    rng = np.random.default_rng(seed)
    point = float(np.mean([_poi_matrix(x, y) for x, y in zip(xs, ys, strict=True)]))
    boot = np.zeros(reps)
    chunk = max(1, 2_000_000 // max(x.size * y.size for x, y in zip(xs, ys, strict=True)))
    for x, y in zip(xs, ys, strict=True):
        bx = x[rng.integers(0, x.size, size=(reps, x.size))]
        by = y[rng.integers(0, y.size, size=(reps, y.size))]
        for a in range(0, reps, chunk):
            boot[a : a + chunk] += _poi_matrix(bx[a : a + chunk], by[a : a + chunk])
    boot /= len(xs)
    lo, hi = np.quantile(boot, [(1.0 - c) / 2.0, (1.0 + c) / 2.0])
    return point, float(lo), float(hi)


# ---------------------------------------------------------------------------- one metric
def describe(
    strata: Strata, confidence: float = 0.95, reps: int = DEFAULT_REPS, seed: int = 0
) -> dict[str, float | int]:
    """Mean and IQM of the pooled scores, each with its stratified-bootstrap interval, and n.

    Returns ``{"n", "mean", "mean_low", "mean_high", "iqm", "iqm_low", "iqm_high"}``.
    """
    parts = _as_strata(strata, "describe")
    m = stratified_bootstrap_ci(parts, mean, confidence, reps, seed)
    q = stratified_bootstrap_ci(parts, iqm, confidence, reps, seed)
    return {
        "n": int(sum(p.size for p in parts)),
        "mean": m[0],
        "mean_low": m[1],
        "mean_high": m[2],
        "iqm": q[0],
        "iqm_low": q[1],
        "iqm_high": q[2],
    }


def describe_rate(successes: int, n: int, confidence: float = 0.95) -> dict[str, float | int]:
    """A proportion with its Wilson interval: ``{"n", "k", "rate", "low", "high"}``."""
    lo, hi = wilson_interval(int(successes), int(n), confidence)
    return {"n": int(n), "k": int(successes), "rate": successes / n, "low": lo, "high": hi}
