"""Interval estimates and effect sizes for the analysis of a sweep, in plain NumPy and the
standard library (no SciPy at run time; tests check every function against SciPy).

- `wilson(k, n)`: the Wilson score interval of a binomial proportion (a success rate). It
  keeps its coverage near the nominal level at the small n and the rates near 0 or 1 that
  sweeps produce, where the normal ("Wald") interval collapses to zero width.
- `t_quantile(p, df)`: Student's t quantile, for intervals of a mean at small n (8 pairs
  need 2.36, not 1.96).
- `mean_ci(x)`: a mean with its t interval.
- `vargha_delaney(x, y)`: the A measure of stochastic superiority, P(X > Y) + P(X = Y) / 2
  (Vargha and Delaney 2000), with its conventional magnitude labels.
"""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np

CONFIDENCE = 0.95
POWER = 0.8  # the chance of detecting a true difference that sample sizes are chosen for


def z_quantile(p: float) -> float:
    """The standard normal quantile."""
    return NormalDist().inv_cdf(p)


def wilson(k, n, confidence: float = CONFIDENCE):
    """Wilson score interval (lo, hi) of k successes in n trials; arrays broadcast. NaN
    where n == 0."""
    k = np.asarray(k, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    z = z_quantile(0.5 + confidence / 2)
    with np.errstate(invalid="ignore", divide="ignore"):
        p = k / n
        denom = 1 + z * z / n
        centre = (p + z * z / (2 * n)) / denom
        half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
        lo, hi = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
    # exact at the ends: 0 successes -> lo = 0, n successes -> hi = 1 (rounding aside)
    lo = np.where((k == 0) & (n > 0), 0.0, lo)
    hi = np.where((k == n) & (n > 0), 1.0, hi)
    if lo.ndim == 0:
        return float(lo), float(hi)
    return lo, hi


def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < 1e-15:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """The regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    front = math.exp(ln)
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _betacf(a, b, x) / a
    return 1.0 - front * _betacf(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """Student's t distribution function with `df` degrees of freedom."""
    # 1/2 +- I_y(1/2, df/2) / 2 with y = t^2 / (df + t^2): no cancellation near t = 0
    half = 0.5 * betainc(0.5, df / 2.0, t * t / (df + t * t))
    return 0.5 + half if t > 0 else 0.5 - half


def t_quantile(p: float, df: float) -> float:
    """Student's t quantile: the t with t_cdf(t, df) = p (bisection, to ~1e-12)."""
    if not 0.0 < p < 1.0 or not df > 0:
        return math.nan
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_cdf(mid, df) < p:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


def mean_ci(x, confidence: float = CONFIDENCE) -> tuple[int, float, float, float]:
    """(n, mean, lo, hi) of the finite values of `x`, with the t interval of the mean
    (NaN bounds below two values)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    n = len(x)
    if n == 0:
        return 0, math.nan, math.nan, math.nan
    m = float(x.mean())
    if n < 2:
        return n, m, math.nan, math.nan
    half = t_quantile(0.5 + confidence / 2, n - 1) * float(x.std(ddof=1)) / math.sqrt(n)
    return n, m, m - half, m + half


def vargha_delaney(x, y) -> float:
    """A = P(X > Y) + P(X = Y) / 2 over all pairs of a value of `x` and one of `y` (NaN
    values dropped; +inf allowed, e.g. a trial that never finished). 0.5: no tendency."""
    x = np.asarray(x, dtype=np.float64)
    y = np.sort(np.asarray(y, dtype=np.float64))
    x, y = x[~np.isnan(x)], y[~np.isnan(y)]
    if len(x) == 0 or len(y) == 0:
        return math.nan
    below = np.searchsorted(y, x, side="left")
    ties = np.searchsorted(y, x, side="right") - below
    return float((below.sum() + 0.5 * ties.sum()) / (len(x) * len(y)))


# Vargha and Delaney (2000): |A - 0.5| at 0.06, 0.14, 0.21 (A = 0.56, 0.64, 0.71)
_A_BANDS = ((0.06, "negligible"), (0.14, "small"), (0.21, "medium"))


def a_magnitude(a: float) -> str:
    """Vargha and Delaney's label for an A value: negligible, small, medium or large."""
    if math.isnan(a):
        return "-"
    d = round(abs(a - 0.5), 12)  # 0.71 - 0.5 is 0.2099999... in floats
    return next((name for edge, name in _A_BANDS if d < edge), "large")


def n_for_halfwidth(sd: float, halfwidth: float, confidence: float = CONFIDENCE, n_max: int = 10**7) -> float:
    """The smallest n whose Student t interval of a mean, t(n-1) sd / sqrt(n), is at most
    `halfwidth` wide on either side (NaN when it cannot be said: sd or width not positive
    and finite; n_max + 1 when more than n_max)."""
    if not (math.isfinite(sd) and math.isfinite(halfwidth) and sd > 0 and halfwidth > 0):
        return math.nan

    return _smallest(
        lambda n: t_quantile(0.5 + confidence / 2, n - 1) * sd / math.sqrt(n), halfwidth, 2, n_max
    )


def n_for_power(
    sd: float, diff: float, confidence: float = CONFIDENCE, power: float = POWER, n_max: int = 10**7
) -> float:
    """The smallest n of pairs whose two-sided paired t test at level 1 - confidence detects
    a true mean difference `diff` with probability `power`, for differences of spread `sd`:
    (t(1 - alpha/2, n-1) + t(power, n-1)) sd / sqrt(n) <= |diff| (the usual normal-theory
    sample size with t quantiles; within a pair or two of the noncentral t's exact answer).
    NaN when it cannot be said (sd or diff not positive and finite)."""
    d = abs(diff)
    if not (math.isfinite(sd) and math.isfinite(d) and sd > 0 and d > 0) or not 0.5 <= power < 1.0:
        return math.nan
    return _smallest(
        lambda n: (t_quantile(0.5 + confidence / 2, n - 1) + t_quantile(power, n - 1)) * sd / math.sqrt(n),
        d,
        2,
        n_max,
    )


def n_for_wilson_halfwidth(
    rate: float, halfwidth: float, confidence: float = CONFIDENCE, n_max: int = 10**7
) -> float:
    """The smallest n whose Wilson interval at the success rate `rate` (k = rate n) is at
    most `halfwidth` wide on either side: (hi - lo) / 2 <= halfwidth."""
    if not (0.0 <= rate <= 1.0 and halfwidth > 0):
        return math.nan
    return _smallest(
        lambda n: float(np.subtract(*wilson(rate * n, n, confidence)[::-1])) / 2, halfwidth, 1, n_max
    )


def _smallest(half, target: float, lo: int, n_max: int) -> int:
    """The smallest n >= lo with half(n) <= target, half decreasing in n."""
    if half(lo) <= target:
        return lo
    hi = 2 * lo
    while half(hi) > target:
        if hi > n_max:
            return n_max + 1
        lo, hi = hi, 2 * hi
    while hi - lo > 1:  # half(lo) > target >= half(hi)
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if half(mid) > target else (lo, mid)
    return hi


def nested_sizes(n: int, first: int = 5) -> list[int]:
    """Nested subset sizes first, 2 first, 4 first, ... below n, then n itself."""
    sizes, k = [], first
    while k < n:
        sizes.append(k)
        k *= 2
    return sizes + [n] if n > 0 else []
