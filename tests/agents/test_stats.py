"""agents.stats against known cases: Wilson intervals from Newcombe (1998) and scipy, the IQM
against scipy's trimmed mean, bootstrap coverage on simulated normal samples, and the
probability of improvement against the Mann-Whitney U statistic."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from agents.stats import (
    describe,
    describe_rate,
    iqm,
    mean,
    probability_of_improvement,
    stratified_bootstrap_ci,
    wilson_interval,
)


# Newcombe, "Two-sided confidence intervals for the single proportion: comparison of seven
# methods", Statistics in Medicine 17 (1998) 857-872, Table II, method 3 (score, no continuity
# correction); 0/10, 5/10, 10/10 by the formula (as Wikipedia's "Binomial proportion
# confidence interval" states it), to 4 decimals.
@pytest.mark.parametrize(
    ("k", "n", "low", "high"),
    [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
    ],
)
def test_wilson_interval_matches_published_values(k, n, low, high):
    lo, hi = wilson_interval(k, n)
    assert lo == pytest.approx(low, abs=6e-5) and hi == pytest.approx(high, abs=6e-5)


@given(n=st.integers(1, 500), frac=st.floats(0, 1), conf=st.sampled_from([0.8, 0.9, 0.95, 0.99]))
@settings(max_examples=60, deadline=None)
def test_wilson_interval_equals_scipys(n, frac, conf):
    k = round(frac * n)
    ref = sps.binomtest(k, n).proportion_ci(confidence_level=conf, method="wilson")
    lo, hi = wilson_interval(k, n, conf)
    assert lo == pytest.approx(ref.low, abs=1e-9) and hi == pytest.approx(ref.high, abs=1e-9)
    assert 0.0 <= lo <= k / n <= hi <= 1.0


def test_wilson_rejects_bad_input():
    for k, n in ((3, 2), (-1, 5), (1, 0), (0.5, 4)):
        with pytest.raises(ValueError, match=r"successes|n must"):
            wilson_interval(k, n)
    with pytest.raises(ValueError, match="confidence"):
        wilson_interval(1, 2, confidence=1.0)
    rate = describe_rate(3, 12)
    assert rate["rate"] == 0.25 and rate["k"] == 3 and rate["low"] < 0.25 < rate["high"]


def test_iqm_of_known_arrays():
    assert iqm(np.arange(8.0)) == pytest.approx(3.5)  # mean of 2, 3, 4, 5
    assert iqm([1.0, 1.0, 1.0, 1000.0]) == pytest.approx(1.0)  # an outlier does not count
    assert iqm([5.0]) == 5.0
    # n = 5: samples cover fifths; [0.25, 0.75] takes 3/4 of x(1), x(2), 3/4 of x(3) -> weights
    # 0.75, 1, 0.75 on 1, 2, 3.
    assert iqm(np.arange(5.0)) == pytest.approx((0.75 * 1 + 2 + 0.75 * 3) / 2.5)
    assert iqm([10.0, 0.0, 2.0, 1.0, 3.0]) == pytest.approx(iqm([0.0, 1.0, 2.0, 3.0, 10.0]))


@given(
    n4=st.integers(1, 60),
    data=st.data(),
)
@settings(max_examples=60, deadline=None)
def test_iqm_equals_scipys_trimmed_mean_for_multiples_of_four(n4, data):
    x = np.array(data.draw(st.lists(st.floats(-1e6, 1e6), min_size=4 * n4, max_size=4 * n4)))
    assert iqm(x) == pytest.approx(sps.trim_mean(x, 0.25), rel=1e-9, abs=1e-6)
    # Along an axis, as the bootstrap calls it.
    rows = np.stack([x, x[::-1] * 2.0])
    np.testing.assert_allclose(iqm(rows, axis=1), sps.trim_mean(rows, 0.25, axis=1), atol=1e-6)


def test_bootstrap_interval_covers_the_true_mean_about_95_percent():
    rng = np.random.default_rng(12345)
    trials, hits, hits_iqm = 300, 0, 0
    for t in range(trials):
        # Two strata (like two wind percentiles) with different means and spreads.
        a, b = rng.normal(0.0, 1.0, 40), rng.normal(5.0, 3.0, 40)
        _, lo, hi = stratified_bootstrap_ci([a, b], mean, reps=1000, seed=t)
        hits += lo <= 2.5 <= hi
        # An equal-spread mixture is symmetric about 2.5: its IQM is 2.5 too.
        a, b = rng.normal(0.0, 2.0, 40), rng.normal(5.0, 2.0, 40)
        _, lo, hi = stratified_bootstrap_ci([a, b], iqm, reps=1000, seed=t)
        hits_iqm += lo <= 2.5 <= hi
    assert 0.90 <= hits / trials <= 0.985, hits / trials
    assert 0.88 <= hits_iqm / trials <= 0.995, hits_iqm / trials


def test_bootstrap_is_reproducible_and_stratified():
    x = np.random.default_rng(0).normal(size=30)
    assert stratified_bootstrap_ci(x, seed=3) == stratified_bootstrap_ci(x, seed=3)
    assert stratified_bootstrap_ci(x, seed=3) != stratified_bootstrap_ci(x, seed=4)
    # Each stratum keeps its size and values: a stratum of one constant keeps the pooled mean
    # of [0]*10 and [1]*10 at exactly 0.5 in every replicate; unstratified it would vary.
    point, lo, hi = stratified_bootstrap_ci([np.zeros(10), np.ones(10)])
    assert point == lo == hi == 0.5
    _, lo, hi = stratified_bootstrap_ci(np.r_[np.zeros(10), np.ones(10)])
    assert lo < 0.5 < hi
    with pytest.raises(ValueError, match="finite"):
        stratified_bootstrap_ci([np.array([1.0, np.nan])])
    with pytest.raises(ValueError, match="at least one"):
        stratified_bootstrap_ci([np.array([1.0]), np.array([])])
    with pytest.raises(ValueError, match="reps"):
        stratified_bootstrap_ci(x, reps=10)


def test_describe_reports_mean_and_iqm_inside_their_intervals():
    x = np.random.default_rng(1).standard_t(2, size=64)
    d = describe([x[:32], x[32:]])
    assert d["n"] == 64
    assert d["mean"] == pytest.approx(x.mean()) and d["iqm"] == pytest.approx(iqm(x))
    assert d["mean_low"] <= d["mean"] <= d["mean_high"]
    assert d["iqm_low"] <= d["iqm"] <= d["iqm_high"]


def test_probability_of_improvement_of_identical_samples_is_one_half():
    x = np.random.default_rng(2).normal(size=50)
    p, lo, hi = probability_of_improvement([x, x + 3], [x, x + 3])
    assert p == 0.5 and lo < 0.5 < hi
    # Constant equal samples: every pair ties.
    assert probability_of_improvement(np.ones(5), np.ones(7))[0] == 0.5


@given(
    x=st.lists(st.integers(-5, 5), min_size=1, max_size=40),
    y=st.lists(st.integers(-5, 5), min_size=1, max_size=40),
)
@settings(max_examples=60, deadline=None)
def test_probability_of_improvement_is_mann_whitney_u_over_nm(x, y):
    """With ties (integer scores) too: scipy's U counts ties half."""
    xa, ya = np.array(x, float), np.array(y, float)
    u = sps.mannwhitneyu(xa, ya, alternative="two-sided").statistic
    p, lo, hi = probability_of_improvement(xa, ya, reps=200)
    assert p == pytest.approx(u / (xa.size * ya.size), abs=1e-12)
    assert lo <= p + 1e-12 and p - 1e-12 <= hi
    p_rev = probability_of_improvement(ya, xa, reps=200)[0]
    assert p + p_rev == pytest.approx(1.0)


def test_probability_of_improvement_averages_strata_and_separates_agents():
    rng = np.random.default_rng(3)
    better = [rng.normal(1.0, 1.0, 100), rng.normal(11.0, 1.0, 100)]
    worse = [rng.normal(0.0, 1.0, 100), rng.normal(10.0, 1.0, 100)]
    p, lo, hi = probability_of_improvement(better, worse)
    # P(N(1,1) > N(0,1)) = Phi(1 / sqrt 2) = 0.760 in each stratum.
    assert p == pytest.approx(0.760, abs=0.05)
    assert 0.5 < lo < p < hi < 1.0
    with pytest.raises(ValueError, match="same number of strata"):
        probability_of_improvement(better, worse[:1])
