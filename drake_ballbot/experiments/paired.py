"""Paired comparisons of two controllers run on the same draws (the
report's Monte Carlo): the draws matched by their sampled values, and
what the pairs allow one to say about the difference.

    pairs = paired(rows_a, rows_b, keys)       # [(row_a, row_b), ...]
    on_ball_difference(pairs, level)   -> HeldDifference: b's share of
        draws held less a's, Newcombe's interval, exact McNemar p
    ranked_rmse_difference(pairs, key, level) -> RmseDifference over every
        pair, a fall ranked worse than any RMSE: median, sign-test
        interval, sign-test p
    rmse_difference(pairs, key, level) -> RmseDifference over the pairs
        both held (the survivors): median, its interval, n
    holm(p_values)                     -> Holm's step-down adjusted p
    simultaneous_level(m)              -> 1 - ALPHA / m (Bonferroni)
    shown(estimate, adjusted_p, n, threshold) -> whether to read it

The methods:

- The hold rate (each draw held or fell): the difference of two paired
  proportions.  Its interval is Newcombe's method 10 (Newcombe 1998,
  Statist. Med. 17:2635-2650): the square-and-add of the two Wilson score
  intervals with the pairs' correlation, which keeps its width when every
  pair agrees (10 of 10 held by both: -0.28 to +0.28 at 95 %, not the
  zero width of a bootstrap).  Its test is the exact McNemar test: the
  discordant pairs binomial with p = 1/2 (scipy.stats.binomtest).
- The position RMSE over every pair, falls counted: a fall ranks worse
  than any RMSE and two falls tie, so each pair's difference is b's RMSE
  less a's when both held, +inf when only b fell, -inf when only a fell
  and 0 when both fell.  The test is the sign test on those differences
  (exact, scipy.stats.binomtest; it needs only their signs, so a fall
  needs no size), the estimate their median and the interval the sign
  test's inversion: order statistics of the differences, distribution
  free (and possibly unbounded, at a fall).
- The survivors' RMSE (the draws both held): the median of the
  differences with the same order-statistic interval, and how many they
  are; it is shown, never read (it leaves out what the falls say).
- Several rows against one reference: Holm's step-down over a table's
  rows, per column, and intervals at the Bonferroni level 1 - ALPHA / m
  (simultaneous over the m rows); a difference is read only when its
  Holm-adjusted p is at most ALPHA, it rests on at least MIN_PAIRS pairs
  and its estimate is at least the practical threshold fixed before any
  run (HELD_THRESHOLD, RMSE_THRESHOLD_M).
"""

import math
from typing import NamedTuple

import numpy as np
from scipy import stats

from drake_ballbot.experiments.sweep_results import succeeded, wilson_interval

RMSE_KEY = "ball_position_rmse_m"
# The family-wise error rate of each table's column, and the level of one
# interval alone.
ALPHA = 0.05
LEVEL = 1 - ALPHA
# Practical thresholds, fixed before any run: a difference smaller than
# these is not read whatever its p.
HELD_THRESHOLD = 0.15          # share of draws held
RMSE_THRESHOLD_M = 0.005       # position RMSE, m
# The fewest pairs a reading may rest on.
MIN_PAIRS = 5


def paired(rows_a, rows_b, keys):
    """(row_a, row_b) for each draw both ran (status ok), matched by the
    values of `keys`, in rows_a's order."""
    def draw(row):
        return tuple(row.get(k) for k in keys)
    by_draw = {draw(r): r for r in rows_b if r.get("status") == "ok"}
    return [(a, by_draw[draw(a)]) for a in rows_a
            if a.get("status") == "ok" and draw(a) in by_draw]


# --------------------------------------------------------------------------
# The hold rate: two paired proportions.


class HeldCounts(NamedTuple):
    """The pairs by outcome: both held, only a held, only b held, neither
    (only_a and only_b are the discordant pairs)."""
    both: int
    only_a: int
    only_b: int
    neither: int

    @property
    def n(self):
        return self.both + self.only_a + self.only_b + self.neither


class HeldDifference(NamedTuple):
    """b's share of draws held less a's, its interval [low, high] at the
    level asked, the exact McNemar p and the pairs' counts (None but the
    counts for no pairs)."""
    estimate: float | None
    low: float | None
    high: float | None
    p: float | None
    counts: HeldCounts

    @property
    def n(self):
        return self.counts.n


def held_counts(pairs):
    """HeldCounts of (row_a, row_b) pairs, held as
    sweep_results.succeeded reads it (on the ball, or not fallen)."""
    both = only_a = only_b = neither = 0
    for a, b in pairs:
        up_a, up_b = bool(succeeded(a)), bool(succeeded(b))
        if up_a and up_b:
            both += 1
        elif up_a:
            only_a += 1
        elif up_b:
            only_b += 1
        else:
            neither += 1
    return HeldCounts(both, only_a, only_b, neither)


def z_value(level):
    """The two-sided standard normal quantile of `level` (1.96 at 95 %)."""
    return float(stats.norm.ppf(1 - (1 - level) / 2))


def newcombe_interval(both, first_only, second_only, neither, level=LEVEL):
    """Newcombe's method 10 for paired proportions: the interval of
    p_first - p_second, p_first = (both + first_only) / n and p_second =
    (both + second_only) / n, from the Wilson score interval of each
    (l1, u1 and l2, u2) and the pairs' correlation phi:

        low  = d - sqrt((p1 - l1)^2 - 2 phi (p1 - l1)(u2 - p2) + (u2 - p2)^2)
        high = d + sqrt((u1 - p1)^2 - 2 phi (u1 - p1)(p2 - l2) + (p2 - l2)^2)

    phi is (both neither - first_only second_only) / sqrt(product of the
    four margins), its numerator less n/2 when it exceeds n/2 and 0
    between 0 and n/2 (Newcombe's correction), and 0 when a margin is
    empty.  (None, None) for no pairs."""
    n = both + first_only + second_only + neither
    if n == 0:
        return None, None
    z = z_value(level)
    p1, p2 = (both + first_only) / n, (both + second_only) / n
    l1, u1 = wilson_interval(both + first_only, n, z)
    l2, u2 = wilson_interval(both + second_only, n, z)
    margins = ((both + first_only) * (second_only + neither)
               * (both + second_only) * (first_only + neither))
    cross = both * neither - first_only * second_only
    # An empty margin makes cross 0, so phi is 0 then by the first branch.
    # (The correction is continuous at 0 and at n/2: which branch takes
    # either value does not matter.)
    if 0 <= cross <= n / 2:
        phi = 0.0
    elif cross > 0:
        phi = (cross - n / 2) / math.sqrt(margins)
    else:
        phi = cross / math.sqrt(margins)
    d = p1 - p2
    below = math.sqrt((p1 - l1)**2 - 2 * phi * (p1 - l1) * (u2 - p2)
                      + (u2 - p2)**2)
    above = math.sqrt((u1 - p1)**2 - 2 * phi * (u1 - p1) * (p2 - l2)
                      + (p2 - l2)**2)
    return d - below, d + above


def mcnemar_exact(first_only, second_only):
    """The exact (conditional) McNemar test's two-sided p: the discordant
    pairs binomial with p = 1/2 (binomtest's default); 1 when they split
    evenly (also when there are none)."""
    if first_only == second_only:
        return 1.0
    return float(stats.binomtest(first_only,
                                 first_only + second_only).pvalue)


def on_ball_difference(pairs, level=LEVEL):
    """HeldDifference of b against a: the mean over the pairs of up_b -
    up_a (each 1 on the ball, 0 fell), Newcombe's interval at `level` and
    the exact McNemar p."""
    counts = held_counts(pairs)
    if counts.n == 0:
        return HeldDifference(None, None, None, None, counts)
    low, high = newcombe_interval(counts.both, counts.only_b, counts.only_a,
                                  counts.neither, level)
    return HeldDifference((counts.only_b - counts.only_a) / counts.n, low,
                          high, mcnemar_exact(counts.only_b, counts.only_a),
                          counts)


# --------------------------------------------------------------------------
# The position RMSE: medians of paired differences and the sign test.


class RmseDifference(NamedTuple):
    """The median of b - a over the pairs counted, its sign-test interval
    [low, high] at the level asked (either end may be infinite), the sign
    test's p, how many pairs and how many of them b did worse / better
    (None for the figures of no pairs)."""
    estimate: float | None
    low: float | None
    high: float | None
    p: float | None
    n: int
    worse: int
    better: int


def median(values):
    """The median of values that may hold +-inf: the middle one, or the
    midpoint of the middle two (infinite when one of them is; 0 between
    -inf and +inf); None for no values."""
    x = sorted(values)
    if not x:
        return None
    middle = len(x) // 2
    if len(x) % 2:
        return float(x[middle])
    low, high = x[middle - 1], x[middle]
    if low == high:
        return float(low)
    if math.isinf(low) and math.isinf(high):
        return 0.0
    return float((low + high) / 2)


def median_interval(values, level=LEVEL):
    """The distribution-free interval of a median from order statistics,
    the sign test inverted: [x_(k), x_(n+1-k)] for the largest k whose
    binomial tail P(B(n, 1/2) <= k - 1) is at most (1 - level) / 2, its
    coverage at least `level`; (-inf, inf) when even the extremes cover
    less (n too small for the level); (None, None) for no values."""
    x = sorted(values)
    n = len(x)
    if n == 0:
        return None, None
    # The count of j = 0 .. n - 1 whose tail P(B <= j) is at most the
    # level's: the tail is increasing, so this is the largest k (and k
    # stays below (n + 1) / 2 for any level above 0, the tail below 1/2).
    tails = stats.binom.cdf(np.arange(n), n, 0.5)
    k = int(np.sum(tails <= (1 - level) / 2))
    if k == 0:
        return -math.inf, math.inf
    return float(x[k - 1]), float(x[n - k])


def sign_test(differences):
    """The exact two-sided sign test of paired differences against a
    median of zero: the positive ones among the non-zero binomial with
    p = 1/2 (binomtest's default); 1 when as many are negative (also when
    all are zero)."""
    worse = sum(d > 0 for d in differences)
    better = sum(d < 0 for d in differences)
    if worse == better:
        return 1.0
    return float(stats.binomtest(worse, worse + better).pvalue)


def ranked_difference(a, b, key=RMSE_KEY):
    """b's RMSE less a's with a fall ranked worse than any RMSE: the
    difference when both held, +inf when only b fell, -inf when only a
    fell, 0 when both fell (a tie); None when a held run has no RMSE."""
    up_a, up_b = bool(succeeded(a)), bool(succeeded(b))
    if (up_a and a.get(key) is None) or (up_b and b.get(key) is None):
        return None
    if up_a and up_b:
        return float(b[key] - a[key])
    if up_a != up_b:
        return math.inf if up_a else -math.inf
    return 0.0


def _median_difference(differences, level):
    low, high = median_interval(differences, level)
    return RmseDifference(
        median(differences), low, high,
        sign_test(differences) if differences else None, len(differences),
        sum(d > 0 for d in differences), sum(d < 0 for d in differences))


def ranked_rmse_difference(pairs, key=RMSE_KEY, level=LEVEL):
    """RmseDifference over every pair (ranked_difference): a fall counts
    as worse than any RMSE, two falls tie; pairs whose held run has no
    RMSE are left out."""
    differences = [d for d in (ranked_difference(a, b, key)
                               for a, b in pairs) if d is not None]
    return _median_difference(differences, level)


def rmse_difference(pairs, key=RMSE_KEY, level=LEVEL):
    """RmseDifference over the pairs both held (the survivors): the median
    of b's RMSE less a's, its interval and sign-test p, and n."""
    differences = [float(b[key] - a[key]) for a, b in pairs
                   if succeeded(a) and succeeded(b)
                   and a.get(key) is not None and b.get(key) is not None]
    return _median_difference(differences, level)


# --------------------------------------------------------------------------
# Several rows at once.


def holm(p_values):
    """Holm's step-down adjusted p-values, in the order given: the k-th
    smallest p times (m - k + 1), never below an earlier one, at most 1;
    m counts the p-values that are not None (None stays None)."""
    tested = sorted((p, i) for i, p in enumerate(p_values) if p is not None)
    m = len(tested)
    adjusted = [None] * len(p_values)
    running = 0.0
    for rank, (p, i) in enumerate(tested):
        running = max(running, min(1.0, (m - rank) * p))
        adjusted[i] = running
    return adjusted


def simultaneous_level(m, alpha=ALPHA):
    """The Bonferroni level 1 - alpha / m of m intervals that hold
    together with probability at least 1 - alpha (1 - alpha for m < 2)."""
    return 1 - alpha / max(m, 1)


def shown(estimate, adjusted_p, n, threshold, alpha=ALPHA):
    """Whether a difference may be read: its adjusted p at most alpha, at
    least MIN_PAIRS pairs, and its estimate at least `threshold` in size
    (an infinite estimate is)."""
    return (adjusted_p is not None and adjusted_p <= alpha
            and n >= MIN_PAIRS and estimate is not None
            and abs(estimate) >= threshold)
