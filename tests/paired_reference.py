"""The paired statistics (experiments/paired.py) computed another way, for
the tests: the normal quantile from the standard library, the Wilson
limits by bisection on their score equation, binomial tails by counting
in exact fractions, Holm by its step-down rejections.  A test that
compares paired.py with these does not compare the code with itself."""

import math
from fractions import Fraction
from statistics import NormalDist


def z_of(level):
    """The two-sided normal quantile of `level` (statistics.NormalDist)."""
    return NormalDist().inv_cdf(1 - (1 - level) / 2)


def _bisect(f, low, high, steps=200):
    """A root of f between low and high, where f changes sign."""
    f_low = f(low)
    for _ in range(steps):
        middle = (low + high) / 2
        if (f(middle) > 0) == (f_low > 0):
            low, f_low = middle, f(middle)
        else:
            high = middle
    return (low + high) / 2


def wilson_by_bisection(k, n, level):
    """The Wilson score interval of k of n: the proportions p whose score
    |k/n - p| / sqrt(p (1 - p) / n) is at most z, found as the two roots
    of (k/n - p)^2 - z^2 p (1 - p) / n (0 and 1 at the ends)."""
    observed, z = k / n, z_of(level)

    def score(p):
        return (observed - p)**2 - z**2 * p * (1 - p) / n
    low = 0.0 if k == 0 else _bisect(score, 0.0, observed)
    high = 1.0 if k == n else _bisect(score, observed, 1.0)
    return low, high


def newcombe_by_bisection(both, first_only, second_only, neither, level):
    """Newcombe's method 10 (paired) on Wilson limits by bisection: the
    interval of p_first - p_second."""
    n = both + first_only + second_only + neither
    p1, p2 = (both + first_only) / n, (both + second_only) / n
    l1, u1 = wilson_by_bisection(both + first_only, n, level)
    l2, u2 = wilson_by_bisection(both + second_only, n, level)
    margins = [both + first_only, second_only + neither, both + second_only,
               first_only + neither]
    cross = both * neither - first_only * second_only
    if 0 in margins:
        phi = 0.0
    elif cross > n / 2:
        phi = (cross - n / 2) / math.sqrt(math.prod(margins))
    elif cross >= 0:
        phi = 0.0
    else:
        phi = cross / math.sqrt(math.prod(margins))
    below = (p1 - l1)**2 + (u2 - p2)**2 - 2 * phi * (p1 - l1) * (u2 - p2)
    above = (u1 - p1)**2 + (p2 - l2)**2 - 2 * phi * (u1 - p1) * (p2 - l2)
    return p1 - p2 - math.sqrt(below), p1 - p2 + math.sqrt(above)


def lower_tail(k, n):
    """P(B(n, 1/2) <= k), exactly."""
    return Fraction(sum(math.comb(n, j) for j in range(k + 1)), 2**n)


def two_sided_binomial_p(successes, failures):
    """The exact two-sided p of `successes` against `failures` at p = 1/2:
    twice the smaller tail, at most 1 (1 for none)."""
    n = successes + failures
    if n == 0 or successes == failures:
        return Fraction(1)
    return min(Fraction(1), 2 * lower_tail(min(successes, failures), n))


def order_statistic_rank(n, level):
    """The largest k whose interval [x_(k), x_(n+1-k)] of a median covers
    it with probability 1 - 2 P(B(n, 1/2) <= k - 1) at least `level` (0
    for none), by trying every k."""
    best = 0
    for k in range(1, (n + 1) // 2 + 1):
        if 1 - 2 * lower_tail(k - 1, n) >= level:
            best = k
    return best


def holm_rejected(p_values, alpha):
    """The indices Holm's step-down rejects at `alpha`: the smallest p
    against alpha / m, the next against alpha / (m - 1), ... until one is
    not rejected."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    m, rejected = len(p_values), set()
    for step, i in enumerate(order):
        if p_values[i] > alpha / (m - step):
            break
        rejected.add(i)
    return rejected
