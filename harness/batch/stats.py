"""Statistics of a Monte Carlo sweep: exact binomial bounds, distribution-free quantile bounds,
paired tests and rank sensitivities. Pure functions of arrays; no files, no sweep objects.

Confidence bounds are one-sided, because a gate asks one question ("is the probability at
least p?", "is the 95th percentile at most 8 m?"):

* :func:`clopper_pearson_lower` / :func:`clopper_pearson_upper`: the exact (Clopper–Pearson)
  binomial bounds, ``beta.ppf(1 − c, k, n − k + 1)`` and ``beta.ppf(c, k + 1, n − k)``.
* :func:`quantile_upper_bound` / :func:`quantile_lower_bound`: the order-statistic bounds of
  a quantile, valid for any continuous distribution: the upper bound of the q-quantile at
  confidence c is the r-th smallest sample, r the least rank with
  ``P(Binomial(n, q) <= r − 1) >= c``. ``X_(r) <= b`` holds exactly when
  ``clopper_pearson_lower(#(X <= b), n, c) >= q``, so a quantile gate and the probability gate
  with the same bound always give the same verdict (tests/harness/test_sweep_mc.py).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def _check_kn(k: int, n: int, confidence: float) -> None:
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"binomial counts: expected 0 <= k <= n, n >= 1, got k={k}, n={n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence: expected a level in (0, 1), got {confidence!r}")


def clopper_pearson_lower(k: int, n: int, confidence: float) -> float:
    """Exact one-sided lower confidence bound of a binomial probability.

    Parameters
    ----------
    k, n : int
        Successes and trials.
    confidence : float
        One-sided level c in (0, 1), e.g. 0.90.

    Returns the largest p_L with P(Binomial(n, p_L) >= k) <= 1 − c: ``beta.ppf(1 − c, k,
    n − k + 1)``, and 0 when k = 0.
    """
    from scipy.stats import beta
    _check_kn(k, n, confidence)
    if k == 0:
        return 0.0
    return float(beta.ppf(1.0 - confidence, k, n - k + 1))


def clopper_pearson_upper(k: int, n: int, confidence: float) -> float:
    """Exact one-sided upper confidence bound: ``beta.ppf(c, k + 1, n − k)``, 1 when k = n."""
    from scipy.stats import beta
    _check_kn(k, n, confidence)
    if k == n:
        return 1.0
    return float(beta.ppf(confidence, k + 1, n - k))


def quantile_rank_upper(n: int, q: float, confidence: float) -> int | None:
    """1-based rank r of the order statistic that bounds the q-quantile from above at
    confidence c (the least r with ``binom.cdf(r − 1, n, q) >= c``); None when even the
    largest sample is not enough (n too small for this q and c)."""
    from scipy.stats import binom
    _check_kn(0, n, confidence)
    r = np.arange(1, n + 1)
    ok = np.nonzero(binom.cdf(r - 1, n, q) >= confidence)[0]
    return int(r[ok[0]]) if ok.size else None


def quantile_rank_lower(n: int, q: float, confidence: float) -> int | None:
    """1-based rank s of the order statistic that bounds the q-quantile from below (the
    greatest s with ``P(Binomial(n, q) >= s) >= c``); None when n is too small."""
    from scipy.stats import binom
    _check_kn(0, n, confidence)
    s = np.arange(1, n + 1)
    ok = np.nonzero(binom.sf(s - 1, n, q) >= confidence)[0]
    return int(s[ok[-1]]) if ok.size else None


def min_samples_upper(q: float, confidence: float) -> int:
    """Fewest samples for which the largest one bounds the q-quantile at confidence c
    (1 − q^n >= c)."""
    return int(math.ceil(math.log(1.0 - confidence) / math.log(q)))


def quantile_upper_bound(x: Sequence[float], q: float, confidence: float) -> float:
    """Distribution-free upper confidence bound of the q-quantile: the r-th smallest sample
    (:func:`quantile_rank_upper`); +inf when n is too small. NaN samples count as +inf (a
    run without the metric is the worst case)."""
    v = np.sort(np.where(np.isnan(np.asarray(x, float)), np.inf, np.asarray(x, float)))
    r = quantile_rank_upper(len(v), q, confidence)
    return math.inf if r is None else float(v[r - 1])


def quantile_lower_bound(x: Sequence[float], q: float, confidence: float) -> float:
    """Distribution-free lower confidence bound of the q-quantile (NaN counts as −inf)."""
    v = np.sort(np.where(np.isnan(np.asarray(x, float)), -np.inf, np.asarray(x, float)))
    s = quantile_rank_lower(len(v), q, confidence)
    return -math.inf if s is None else float(v[s - 1])


def sample_quantile(x: Sequence[float], q: float, *, nan_as: float = math.inf) -> float:
    """The q-quantile estimate: the order statistic ``ceil(q n)`` (no interpolation, so a
    run without the metric, counted as ``nan_as``, cannot turn the estimate into NaN)."""
    v = np.sort(np.where(np.isnan(np.asarray(x, float)), nan_as, np.asarray(x, float)))
    return float(v[max(1, math.ceil(q * len(v))) - 1])


def sign_test(d: Sequence[float]) -> tuple[int, int, float]:
    """Two-sided exact sign test of paired differences: (positives, negatives, p-value);
    zeros and NaN are dropped. p = 1 when nothing is left."""
    from scipy.stats import binomtest
    a = np.asarray(d, float)
    a = a[np.isfinite(a)]
    pos, neg = int((a > 0).sum()), int((a < 0).sum())
    if pos + neg == 0:
        return pos, neg, 1.0
    return pos, neg, float(binomtest(pos, pos + neg, 0.5).pvalue)


def wilcoxon_test(d: Sequence[float]) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired differences (non-finite and zero
    differences dropped); NaN with fewer than 2 left."""
    from scipy.stats import wilcoxon
    a = np.asarray(d, float)
    a = a[np.isfinite(a) & (a != 0)]
    if a.size < 2:
        return math.nan
    return float(wilcoxon(a).pvalue)


def _ranks(a: np.ndarray) -> np.ndarray:
    from scipy.stats import rankdata
    return rankdata(a)


def spearman(x: Sequence[float], y: Sequence[float]) -> float:
    """Spearman rank correlation over the pairs where both are finite; NaN when < 3 or when
    either is constant."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y)
    if m.sum() < 3:
        return math.nan
    rx, ry = _ranks(x[m]), _ranks(y[m])
    if rx.std() == 0 or ry.std() == 0:
        return math.nan
    return float(np.corrcoef(rx, ry)[0, 1])


def prcc(X: np.ndarray, y: Sequence[float]) -> np.ndarray:
    """Partial rank correlation coefficient of y with each column of X: the correlation of
    the residuals of rank(x_j) and rank(y), each regressed on the ranks of the other columns.
    Rows with any non-finite value are dropped; a constant column gives NaN."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    m = np.all(np.isfinite(X), axis=1) & np.isfinite(y)
    X, y = X[m], y[m]
    n, p = X.shape
    out = np.full(p, math.nan)
    if n < p + 3:
        return out
    R = np.column_stack([_ranks(X[:, j]) for j in range(p)])
    ry = _ranks(y)
    for j in range(p):
        if R[:, j].std() == 0 or ry.std() == 0:
            continue
        others = np.column_stack([np.ones(n)] + [R[:, i] for i in range(p)
                                                 if i != j and R[:, i].std() > 0])
        bx, *_ = np.linalg.lstsq(others, R[:, j], rcond=None)
        by, *_ = np.linalg.lstsq(others, ry, rcond=None)
        ex, ey = R[:, j] - others @ bx, ry - others @ by
        if ex.std() > 0 and ey.std() > 0:
            out[j] = float(np.corrcoef(ex, ey)[0, 1])
    return out


#: Quantile bins of a parameter for :func:`correlation_ratio`.
CORRELATION_RATIO_BINS = 10


def correlation_ratio(x: Sequence[float], y: Sequence[float],
                      bins: int = CORRELATION_RATIO_BINS) -> tuple[float, float]:
    """First-order sensitivity of y to x from the sample itself: the correlation ratio
    η² = Var(E[y | x]) / Var(y), E[y | x] estimated as the mean of y in ``bins`` equal-count
    bins of x (the given-data estimator of the first-order variance-based index). Unlike
    Spearman and PRCC it does not need the effect to be monotone: y = |x − x0| has a rank
    correlation near 0 and an η² near 1.

    Returns (η², the no-effect level): for y independent of x, η² is about (b − 1)/(n − 1)
    with b the bins that hold points and n the finite pairs, which is what a sample of this
    size gives by chance. NaN for both when x is constant, y has no variance, or n < 2 bins.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    m = np.isfinite(x) & np.isfinite(y)
    x, y = x[m], y[m]
    n = len(x)
    if n < 2 * bins or np.ptp(x) == 0 or np.var(y) == 0:
        return math.nan, math.nan
    edges = np.unique(np.quantile(x, np.linspace(0.0, 1.0, bins + 1)))
    k = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    used = np.unique(k)
    counts = np.array([(k == b).sum() for b in used], float)
    means = np.array([y[k == b].mean() for b in used])
    eta2 = float((counts * (means - y.mean()) ** 2).sum() / ((y - y.mean()) ** 2).sum())
    return eta2, (len(used) - 1) / (n - 1)
