"""The exact (Clopper–Pearson) interval of a binomial proportion: a held rate's uncertainty."""

from __future__ import annotations

import math


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The exact (Clopper–Pearson) two-sided interval for a binomial proportion, k successes of n:
    the lower end the p at which P(X ≥ k) = (1 − confidence)/2, the upper the p at which
    P(X ≤ k) = (1 − confidence)/2 (bisection on the binomial tails)."""
    if n < 1 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n >= 1, not k={k}, n={n}")
    alpha = (1.0 - confidence) / 2.0

    def cdf(j: int, p: float) -> float:  # P(X ≤ j) for X ~ Binomial(n, p)
        return sum(math.comb(n, i) * p ** i * (1.0 - p) ** (n - i) for i in range(j + 1))

    def root(decreasing) -> float:  # where a decreasing function of p in [0, 1] crosses zero
        lo, hi = 0.0, 1.0
        for _ in range(60):
            mid = (lo + hi) / 2.0
            lo, hi = (mid, hi) if decreasing(mid) > 0 else (lo, mid)
        return (lo + hi) / 2.0

    lower = 0.0 if k == 0 else root(lambda p: alpha - (1.0 - cdf(k - 1, p)))
    upper = 1.0 if k == n else root(lambda p: cdf(k, p) - alpha)
    return lower, upper
