"""swarmvec.stats against SciPy (a test-only dependency: swarmvec itself does not import it)
and against textbook values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

from swarmvec import stats


@pytest.mark.parametrize("df", [1, 2, 3, 4, 5, 7, 9, 15, 29, 49, 99, 500, 10_000])
@pytest.mark.parametrize("p", [0.6, 0.75, 0.9, 0.95, 0.975, 0.99, 0.995, 0.9995, 0.025, 0.1])
def test_t_quantile_is_scipys(df, p):
    assert stats.t_quantile(p, df) == pytest.approx(sps.t.ppf(p, df), rel=1e-9, abs=1e-10)


@pytest.mark.parametrize(
    "df,want", [(1, 12.706), (2, 4.303), (5, 2.571), (7, 2.365), (10, 2.228), (30, 2.042), (120, 1.980)]
)
def test_t_quantile_textbook_two_sided_95(df, want):
    """The 97.5 % points of Student's t in any statistics table."""
    assert round(stats.t_quantile(0.975, df), 3) == want


def test_t_cdf_is_scipys():
    for df in (1, 3, 8, 40):
        for t in (-30.0, -2.5, -0.3, 0.0, 1e-6, 0.7, 2.0, 9.0):
            assert stats.t_cdf(t, df) == pytest.approx(sps.t.cdf(t, df), rel=1e-10, abs=1e-14)


def test_betainc_is_scipys():
    from scipy.special import betainc

    for a, b in ((0.5, 0.5), (0.5, 12.0), (3.0, 0.5), (7.5, 2.5), (40.0, 40.0)):
        for x in (1e-6, 0.01, 0.3, 0.5, 0.77, 0.999):
            assert stats.betainc(a, b, x) == pytest.approx(betainc(a, b, x), rel=1e-10, abs=1e-15)


def test_wilson_is_scipys_for_every_count_up_to_60():
    for n in range(1, 61):
        for k in range(n + 1):
            lo, hi = stats.wilson(k, n)
            ci = sps.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
            assert (lo, hi) == pytest.approx((ci.low, ci.high), abs=1e-12), (k, n)


def test_wilson_textbook_and_edges():
    # Newcombe (1998), Table I: 81/263 -> 0.2553 to 0.3662; 0/10 -> 0 to 0.2775
    assert stats.wilson(81, 263) == pytest.approx((0.2553, 0.3662), abs=5e-5)
    assert stats.wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=5e-5)
    lo, hi = stats.wilson(10, 10)
    assert hi == 1.0 and lo == pytest.approx(1 - 0.2775, abs=5e-5)
    assert all(math.isnan(v) for v in stats.wilson(0, 0))
    lo, hi = stats.wilson(np.array([1, 5]), np.array([10, 10]), confidence=0.9)
    want = [sps.binomtest(k, 10).proportion_ci(0.9, method="wilson") for k in (1, 5)]
    np.testing.assert_allclose(lo, [w.low for w in want], atol=1e-12)
    np.testing.assert_allclose(hi, [w.high for w in want], atol=1e-12)


def test_mean_ci_is_scipys_t_interval():
    rng = np.random.default_rng(3)
    for n in (2, 3, 8, 50):
        x = rng.normal(10, 3, n)
        got = stats.mean_ci(np.r_[x, np.nan])  # NaN dropped
        lo, hi = sps.t.interval(0.95, n - 1, loc=x.mean(), scale=sps.sem(x))
        assert got[0] == n and got[1] == pytest.approx(x.mean())
        assert got[2:] == pytest.approx((lo, hi), rel=1e-10)
    assert stats.mean_ci([4.0])[:2] == (1, 4.0) and math.isnan(stats.mean_ci([4.0])[2])
    assert stats.mean_ci([])[0] == 0


def test_vargha_delaney_is_the_mann_whitney_u_over_mn():
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = np.round(rng.normal(0, 1, rng.integers(1, 30)), 1)  # with ties
        y = np.round(rng.normal(0.3, 1, rng.integers(1, 30)), 1)
        x[: len(x) // 4] = np.inf  # never finished
        u = sps.mannwhitneyu(x, y).statistic
        assert stats.vargha_delaney(x, y) == pytest.approx(u / (len(x) * len(y)), abs=1e-12)
    assert stats.vargha_delaney([1, 2, 3], [1, 2, 3]) == 0.5
    assert stats.vargha_delaney([5, 6], [1, 2]) == 1.0 and stats.vargha_delaney([1], [np.inf]) == 0.0
    assert math.isnan(stats.vargha_delaney([np.nan], [1.0]))


@pytest.mark.parametrize(
    "a,label",
    [
        (0.5, "negligible"),
        (0.559, "negligible"),
        (0.44, "small"),
        (0.64, "medium"),
        (0.70, "medium"),
        (0.71, "large"),
        (0.0, "large"),
        (math.nan, "-"),
    ],
)
def test_a_magnitude_uses_vargha_and_delaneys_thresholds(a, label):
    assert stats.a_magnitude(a) == label


def test_n_for_halfwidth_is_the_smallest_n():
    for sd, h in ((10.0, 2.0), (36.0, 5.0), (1.0, 0.9), (5.0, 0.05)):
        n = stats.n_for_halfwidth(sd, h)
        assert sps.t.ppf(0.975, n - 1) * sd / math.sqrt(n) <= h
        if n > 2:
            assert sps.t.ppf(0.975, n - 2) * sd / math.sqrt(n - 1) > h
    assert stats.n_for_halfwidth(1.0, 100.0) == 2 and math.isnan(stats.n_for_halfwidth(0.0, 1.0))


def _paired_t_power(n: int, d: float, sd: float, alpha: float = 0.05) -> float:
    """The exact power of the two-sided one-sample t test (noncentral t)."""
    crit = sps.t.ppf(1 - alpha / 2, n - 1)
    nc = math.sqrt(n) * d / sd
    return float(sps.nct.sf(crit, n - 1, nc) + sps.nct.cdf(-crit, n - 1, nc))


def test_n_for_power_gives_80_percent_power_by_the_noncentral_t():
    for sd, d in ((30.0, 10.0), (36.0, 5.0), (1.0, 0.9), (5.0, 0.4), (20.0, -6.0)):
        n = stats.n_for_power(sd, d)
        exact = next(k for k in range(2, 10**5) if _paired_t_power(k, abs(d), sd) >= 0.8)
        assert abs(n - exact) <= 2, (sd, d, n, exact)
        assert _paired_t_power(n, abs(d), sd) >= 0.78
    # 10 s of mean difference at 30 s spread needs ~73 pairs, where the
    # half-width rule's 38 detect it about half the time
    assert 71 <= stats.n_for_power(30.0, 10.0) <= 75
    assert 0.45 < _paired_t_power(stats.n_for_halfwidth(30.0, 10.0), 10.0, 30.0) < 0.6
    assert math.isnan(stats.n_for_power(0.0, 1.0)) and math.isnan(stats.n_for_power(1.0, 0.0))


def test_n_for_wilson_halfwidth_is_the_smallest_n():
    def half(rate, m):
        lo, hi = stats.wilson(rate * m, m)
        return (hi - lo) / 2

    for rate in (0.0, 0.3, 0.5, 0.94, 1.0):
        n = stats.n_for_wilson_halfwidth(rate, 0.05)
        assert half(rate, n) <= 0.05 < half(rate, n - 1), rate
    assert stats.n_for_wilson_halfwidth(0.5, 0.05) == 381  # the textbook ~385 (normal)


def test_nested_sizes():
    assert stats.nested_sizes(50) == [5, 10, 20, 40, 50]
    assert stats.nested_sizes(40) == [5, 10, 20, 40] and stats.nested_sizes(3) == [3]
    assert stats.nested_sizes(0) == []
