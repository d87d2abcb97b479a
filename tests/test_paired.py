"""The paired comparisons of the report's Monte Carlo
(experiments/paired.py) on hand-made rows: draws matched by their sampled
values (not by case id or position), error rows and draws the other side
did not run left out; Newcombe's paired interval against the published
values and against a second computation (paired_reference: Wilson limits
by bisection), its width when every pair agrees; the exact McNemar and
sign tests and the order-statistic interval against exact binomial
counting; the RMSE over every draw with a fall ranked worst; Holm's
adjustment against its step-down rejections; and when a difference may
be read (adjusted p, pairs, practical threshold)."""

import math
from fractions import Fraction

import numpy as np
import pytest

from drake_ballbot.experiments.paired import (
    ALPHA,
    HELD_THRESHOLD,
    LEVEL,
    MIN_PAIRS,
    RMSE_KEY,
    RMSE_THRESHOLD_M,
    HeldCounts,
    held_counts,
    holm,
    mcnemar_exact,
    median,
    median_interval,
    newcombe_interval,
    on_ball_difference,
    paired,
    ranked_difference,
    ranked_rmse_difference,
    rmse_difference,
    shown,
    sign_test,
    simultaneous_level,
    z_value,
)
from drake_ballbot.experiments.sweep_results import wilson_interval

from paired_reference import (
    holm_rejected,
    lower_tail,
    newcombe_by_bisection,
    order_statistic_rank,
    two_sided_binomial_p,
    wilson_by_bisection,
    z_of,
)

KEYS = ["ball.mass", "ball.radius"]


def row(case, mass, radius, *, on_ball=True, rmse=None, status="ok"):
    return {"case": case, "ball.mass": mass, "ball.radius": radius,
            "on_ball": on_ball, RMSE_KEY: rmse, "status": status,
            "error": "" if status == "ok" else "synthetic error"}


# --------------------------------------------------------------------------
# paired


def test_paired_matches_draws_by_their_values_in_the_first_rows_order():
    """b's rows in another order, with other case ids: each pair holds the
    same draw, in a's order."""
    a = [row("000-aaaa", 1.0, 0.7), row("001-aaaa", 2.0, 0.8),
         row("002-aaaa", 3.0, 0.9)]
    b = [row("000-bbbb", 3.0, 0.9), row("001-bbbb", 1.0, 0.7),
         row("002-bbbb", 2.0, 0.8)]
    pairs = paired(a, b, KEYS)
    assert [(x["case"], y["case"]) for x, y in pairs] == [
        ("000-aaaa", "001-bbbb"), ("001-aaaa", "002-bbbb"),
        ("002-aaaa", "000-bbbb")]


def test_paired_matches_on_every_key():
    """A draw with the same mass but another radius is another draw; keys
    not given (the case, the outcome) do not matter."""
    a = [row("0", 1.0, 0.7), row("1", 1.0, 0.8)]
    b = [row("0", 1.0, 0.9, on_ball=False), row("1", 1.0, 0.7,
                                                 on_ball=False)]
    pairs = paired(a, b, KEYS)
    assert [(x["case"], y["case"]) for x, y in pairs] == [("0", "1")]
    assert len(paired(a, b, ["ball.mass"])) == 2


def test_paired_leaves_out_error_rows_and_unmatched_draws():
    a = [row("a0", 1.0, 0.7), row("a1", 2.0, 0.8, status="error"),
         row("a2", 3.0, 0.9), row("a3", 4.0, 1.0), row("a4", 1.5, 1.1)]
    b = [row("b0", 1.0, 0.7), row("b1", 2.0, 0.8),
         row("b2", 3.0, 0.9, status="error"), row("b3", 2.5, 1.2),
         row("b4", 1.5, 1.1)]
    # a1: an error; a2: b's is an error; a3: b did not run it; b3: a did
    # not run it.
    assert [(x["case"], y["case"]) for x, y in paired(a, b, KEYS)] == [
        ("a0", "b0"), ("a4", "b4")]
    assert paired([], b, KEYS) == paired(a, [], KEYS) == []


# --------------------------------------------------------------------------
# Newcombe's interval for paired proportions

# Newcombe (1998), Statist. Med. 17:2635-2650, the examples' method 10
# limits as printed (four decimals), cells (both, first only, second
# only, neither): the difference is p_first - p_second.  They include
# the all-agreeing tables (54, 0, 0, 0) and (27, 0, 0, 27), whose
# interval keeps a width.
NEWCOMBE_TABLE = [
    ((36, 12, 2, 0), (0.0569, 0.3404)),
    ((20, 12, 2, 16), (0.0562, 0.3292)),
    ((18, 12, 2, 18), (0.0562, 0.3290)),
    ((36, 14, 0, 0), (0.1528, 0.4167)),
    ((35, 14, 0, 1), (0.1461, 0.4175)),
    ((18, 14, 0, 18), (0.1441, 0.3963)),
    ((2, 97, 1, 0), (0.8721, 0.9854)),
    ((0, 29, 1, 0), (0.6666, 0.9882)),
    ((2, 98, 0, 0), (0.9178, 0.9945)),
    ((1, 98, 0, 1), (0.9171, 0.9916)),
    ((0, 30, 0, 0), (0.8395, 1.0)),
    ((54, 0, 0, 0), (-0.0664, 0.0664)),
    ((27, 0, 0, 27), (-0.0351, 0.0351)),
    # Fagerland, Lydersen and Laake (2017), "Statistical Analysis of
    # Contingency Tables", chapter 8: complete response before and after
    # consolidation therapy (Cavo et al. 2012), -0.0621 (-0.1186 to
    # -0.0046).
    ((59, 6, 16, 80), (-0.1186, -0.0046)),
]


@pytest.mark.parametrize("cells, published", NEWCOMBE_TABLE)
def test_newcombe_interval_is_the_published_method_10(cells, published):
    low, high = newcombe_interval(*cells)
    assert (low, high) == pytest.approx(published, abs=5.01e-5)


@pytest.mark.parametrize("cells, published", NEWCOMBE_TABLE)
def test_the_second_computation_also_gives_the_published_values(
        cells, published):
    """The reference the other tests compare with is itself right."""
    assert newcombe_by_bisection(*cells, 0.95) == pytest.approx(
        published, abs=5.01e-5)


def test_newcombe_interval_against_bisected_wilson_limits():
    """Irregular tables at several levels, positive and negative
    correlations (the correction's three branches) and empty margins:
    the closed form on paired.py's Wilson limits equals the bisection."""
    rng = np.random.default_rng(3)
    cells = [tuple(int(c) for c in rng.integers(0, 9, size=4))
             for _ in range(40)]
    cells += [(7, 0, 0, 0), (0, 0, 0, 5), (0, 3, 4, 0), (3, 1, 1, 3),
              (1, 2, 2, 2), (9, 1, 0, 6)]
    for level in (0.95, 0.99, 1 - 0.05 / 7):
        for c in cells:
            if sum(c) == 0:
                continue
            assert newcombe_interval(*c, level) == pytest.approx(
                newcombe_by_bisection(*c, level), abs=1e-9), (c, level)


def test_newcombe_interval_keeps_its_width_when_every_pair_agrees():
    """Ten pairs, both held: -w to +w with w one less the Wilson lower
    limit of 10 of 10, n / (n + z^2) (0.2775 at 95 %); a bootstrap gives
    zero width here."""
    for level in (0.95, 0.99):
        z = z_of(level)
        width = 1 - 10 / (10 + z**2)
        assert newcombe_interval(10, 0, 0, 0, level) == pytest.approx(
            (-width, width), abs=1e-12)
    assert 1 - 10 / (10 + z_of(0.95)**2) == pytest.approx(0.2775, abs=1e-4)


def test_newcombe_interval_is_antisymmetric_and_widens_with_the_level():
    low, high = newcombe_interval(20, 12, 2, 16)
    assert newcombe_interval(20, 2, 12, 16) == pytest.approx((-high, -low))
    low99, high99 = newcombe_interval(20, 12, 2, 16, 0.99)
    assert low99 < low < 0.2 < high < high99
    assert newcombe_interval(0, 0, 0, 0) == (None, None)


def test_the_wilson_limits_newcombe_combines_are_the_score_roots():
    """sweep_results.wilson_interval at z_value(level), which
    newcombe_interval takes, against bisection on the score equation."""
    for level in (0.95, 0.99, 1 - 0.05 / 18):
        for k, n in ((0, 7), (3, 7), (7, 7), (1, 20), (12, 13)):
            assert wilson_interval(k, n, z_value(level)) == pytest.approx(
                wilson_by_bisection(k, n, level), abs=1e-10)


def test_z_value():
    assert z_value(0.95) == pytest.approx(1.959964, abs=1e-6)
    assert z_value(0.99) == pytest.approx(z_of(0.99), abs=1e-12)


# --------------------------------------------------------------------------
# The held difference and the exact McNemar test


def pair(up_a, up_b, rmse_a=None, rmse_b=None):
    return (row("a", 1.0, 1.0, on_ball=up_a, rmse=rmse_a),
            row("b", 1.0, 1.0, on_ball=up_b, rmse=rmse_b))


# 12 pairs: 3 both held, 5 only a, 2 only b, 2 neither (irregular, so
# that a count in the wrong cell shows, and none is 1).
HELD_PAIRS = [pair(True, True), pair(True, False), pair(False, True),
              pair(False, False), pair(True, False), pair(True, False),
              pair(True, True), pair(True, False), pair(False, True),
              pair(True, False), pair(True, True), pair(False, False)]


def test_held_counts():
    assert held_counts(HELD_PAIRS) == HeldCounts(3, 5, 2, 2)
    assert held_counts(HELD_PAIRS).n == 12
    assert held_counts([]) == HeldCounts(0, 0, 0, 0)


@pytest.mark.parametrize("only_a, only_b", [(5, 1), (1, 5), (0, 0), (7, 0),
                                             (3, 3), (12, 2), (0, 13)])
def test_mcnemar_exact_is_twice_the_binomial_tail(only_a, only_b):
    assert mcnemar_exact(only_a, only_b) == pytest.approx(
        float(two_sided_binomial_p(only_a, only_b)), rel=1e-12)


def test_mcnemar_exact_values_by_hand():
    # 5 against 1: 2 (1 + 6) / 64; none discordant: 1.
    assert mcnemar_exact(5, 1) == pytest.approx(14 / 64)
    assert mcnemar_exact(0, 10) == pytest.approx(2 / 1024)
    assert mcnemar_exact(0, 0) == 1.0
    assert mcnemar_exact(1, 0) == mcnemar_exact(4, 4) == 1.0
    assert mcnemar_exact(2, 0) == pytest.approx(0.5)


def test_on_ball_difference_is_b_held_less_a_held_with_newcombe():
    """(2 - 5) / 12 with Newcombe's interval of p_b - p_a (first: b) at
    the level asked, and the exact McNemar p of 2 against 5, 2 (1 + 7 +
    21) / 128."""
    for level in (LEVEL, 0.99):
        d = on_ball_difference(HELD_PAIRS, level)
        assert d.estimate == pytest.approx(-3 / 12)
        assert (d.low, d.high) == pytest.approx(
            newcombe_by_bisection(3, 2, 5, 2, level), abs=1e-9)
        assert d.low < -3 / 12 < d.high
        assert d.p == pytest.approx(58 / 128)
        assert d.counts == HeldCounts(3, 5, 2, 2) and d.n == 12
    assert on_ball_difference(HELD_PAIRS).high < on_ball_difference(
        HELD_PAIRS, 0.99).high


def test_on_ball_difference_when_all_pairs_agree_keeps_a_width():
    """Ten pairs both held: +0.00 with an interval of about +-0.28, not
    +-0; p 1."""
    d = on_ball_difference([pair(True, True)] * 10)
    assert d.estimate == 0.0
    assert d.high == pytest.approx(1 - 10 / (10 + z_of(0.95)**2))
    assert d.high > 0.27 and d.low == pytest.approx(-d.high)
    assert d.p == 1.0


def test_on_ball_difference_of_nothing():
    d = on_ball_difference([])
    assert (d.estimate, d.low, d.high, d.p, d.n) == (None,) * 4 + (0,)


def test_on_ball_difference_off_the_ball_reads_fell():
    """A row without on_ball (flat ground) counts as held unless it fell,
    as sweep_results.succeeded reads it."""
    a = {"status": "ok", "on_ball": None, "fell": False}
    b = {"status": "ok", "on_ball": None, "fell": True}
    assert on_ball_difference([(a, b)] * 3).estimate == -1.0
    assert on_ball_difference([(a, b)] * 3).counts == HeldCounts(0, 3, 0, 0)
    assert on_ball_difference([(b, a)] * 3).estimate == 1.0


# --------------------------------------------------------------------------
# Medians, their order-statistic interval and the sign test


def test_median_with_falls():
    assert median([0.3, -0.1, 0.2]) == pytest.approx(0.2)
    assert median([0.3, -0.1, 0.2, 0.6]) == pytest.approx(0.25)
    # The middle two a finite value and a fall: the fall.
    assert median([0.1, math.inf, -0.2, math.inf]) == math.inf
    assert median([-math.inf, 0.1, math.inf, 0.3, -math.inf,
                   math.inf]) == pytest.approx(0.2)
    # A fall on each side in the middle: as many worse as better, 0.
    assert median([math.inf, -math.inf, -math.inf, math.inf]) == 0.0
    assert median([-math.inf, math.inf]) == 0.0
    assert median([math.inf, math.inf, 0.5]) == math.inf
    assert median([-math.inf]) == -math.inf
    assert median([]) is None


@pytest.mark.parametrize("n", [1, 2, 5, 6, 8, 9, 10, 11, 12, 17, 20])
@pytest.mark.parametrize("level", [0.9, 0.95, 0.99, 1 - 0.05 / 18])
def test_median_interval_is_the_widest_covering_order_statistics(n, level):
    """[x_(k), x_(n+1-k)] with k the largest whose coverage is at least
    the level (by exact counting); unbounded when no k covers."""
    rng = np.random.default_rng(n)
    values = list(rng.permutation(np.arange(n) * 0.37 - 1.1))
    x = sorted(values)
    k = order_statistic_rank(n, level)
    expected = ((-math.inf, math.inf) if k == 0
                else (x[k - 1], x[n - k]))
    assert median_interval(values, level) == pytest.approx(expected)


def test_median_interval_by_hand():
    """Ten values at 95 %: P(B <= 1) = 11/1024 <= 0.025 < P(B <= 2) =
    56/1024, so the 2nd and 9th; at 1 - 0.05/18 only P(B <= 0) = 1/1024 is
    small enough (the extremes); eight values at that level: none."""
    values = [0.5, -0.3, 0.1, 0.9, 0.2, -0.7, 0.4, 0.0, 0.6, 0.3]
    assert lower_tail(1, 10) == Fraction(11, 1024)
    assert lower_tail(2, 10) == Fraction(56, 1024)
    assert median_interval(values, 0.95) == (-0.3, 0.6)
    assert median_interval(values, 1 - 0.05 / 18) == (-0.7, 0.9)
    assert median_interval(values[:8], 1 - 0.05 / 18) == (-math.inf,
                                                          math.inf)
    assert median_interval([], 0.95) == (None, None)
    # A level whose tail is exactly P(B <= 1) = 11/1024 (coverage exactly
    # the level): the 2nd and 9th still.
    assert median_interval(values, 1 - 22 / 1024) == (-0.3, 0.6)
    assert median_interval(values, 1 - 21.9 / 1024) == (-0.7, 0.9)
    # The lowest level: the middle one or two.
    assert median_interval(values, 0.0) == (0.2, 0.3)
    assert median_interval(values[:9], 0.0) == (0.2, 0.2)
    # With falls: the upper end may be one.
    assert median_interval([0.1, math.inf, 0.2, math.inf, math.inf, 0.3,
                            math.inf, 0.4, math.inf, math.inf],
                           0.95) == (0.2, math.inf)


def test_sign_test_counts_signs_and_drops_ties():
    # 7 worse (two of them falls), 2 better (one a fall of a), 3 ties.
    differences = [0.1, 0.02, math.inf, -0.3, 0.0, 0.4, math.inf, 0.0,
                   0.05, -math.inf, 0.01, 0.0]
    assert sign_test(differences) == pytest.approx(
        float(two_sided_binomial_p(7, 2)), rel=1e-12)
    assert sign_test(differences) == pytest.approx(2 * 46 / 512)
    assert sign_test([0.0, 0.0]) == 1.0
    assert sign_test([-0.2] * 10) == pytest.approx(2 / 1024)


# --------------------------------------------------------------------------
# The RMSE differences


def test_ranked_difference_ranks_a_fall_worse_than_any_rmse():
    assert ranked_difference(*pair(True, True, 0.10, 0.13)) == (
        pytest.approx(0.03))
    # Only b fell: +inf, however small its RMSE before the fall.
    assert ranked_difference(*pair(True, False, 0.50, 0.01)) == math.inf
    assert ranked_difference(*pair(False, True, 0.01, 0.50)) == -math.inf
    # Both fell: a tie.
    assert ranked_difference(*pair(False, False, 0.2, 0.9)) == 0.0
    # A held run without its RMSE cannot be ranked; a fallen one's RMSE
    # is never needed.
    assert ranked_difference(*pair(True, True, 0.1, None)) is None
    assert ranked_difference(*pair(False, True, None, 0.2)) == -math.inf
    assert ranked_difference(*pair(True, False, 0.1, None)) == math.inf


# Ten pairs: seven both held (differences +0.03, -0.02, +0.40, +0.05,
# +0.01, +0.07, -0.005), b fell on two where a held, both fell on one,
# and one held pair without an RMSE (left out).
RMSE_PAIRS = [pair(True, True, 0.10, 0.13),      # +0.03
              pair(True, True, 0.20, 0.18),      # -0.02
              pair(True, True, 0.05, 0.45),      # +0.40
              pair(True, False, 0.05, 0.01),     # b fell: +inf
              pair(False, False, 0.90, 0.10),    # both fell: 0
              pair(True, True, 0.08, None),      # no RMSE: left out
              pair(True, True, 0.07, 0.12),      # +0.05
              pair(True, True, 0.30, 0.31),      # +0.01
              pair(True, False, 0.02, 0.03),     # b fell: +inf
              pair(True, True, 0.11, 0.18),      # +0.07
              pair(True, True, 0.095, 0.09)]     # -0.005
HELD_DIFFERENCES = [0.03, -0.02, 0.40, 0.05, 0.01, 0.07, -0.005]
RANKED = HELD_DIFFERENCES + [math.inf, math.inf, 0.0]


def test_ranked_rmse_difference_counts_the_falls():
    """Over the ten ranked pairs: sorted -0.02, -0.005, 0, 0.01, 0.03,
    0.05, 0.07, 0.4, inf, inf, median (0.03 + 0.05) / 2; 7 worse, 2
    better (the tie dropped), p 2 (1 + 9 + 36) / 512."""
    for level in (LEVEL, 0.99):
        d = ranked_rmse_difference(RMSE_PAIRS, level=level)
        assert d.estimate == pytest.approx(0.04)
        assert (d.n, d.worse, d.better) == (10, 7, 2)
        assert d.p == pytest.approx(2 * 46 / 512)
        x = sorted(RANKED)
        k = order_statistic_rank(10, level)
        assert (d.low, d.high) == pytest.approx((x[k - 1], x[10 - k]))
    # At 95 %: the 2nd and 9th (-0.005 and a fall).
    d = ranked_rmse_difference(RMSE_PAIRS)
    assert (d.low, d.high) == (pytest.approx(-0.005), math.inf)
    assert ranked_rmse_difference([]) == (None, None, None, None, 0, 0, 0)


def test_survivors_rmse_difference_is_over_the_draws_both_held():
    """The median of the seven held differences (0.03, not their mean
    0.077), its interval at the level, the sign test of 5 against 2."""
    for level in (LEVEL, 0.9):
        d = rmse_difference(RMSE_PAIRS, level=level)
        assert d.estimate == pytest.approx(0.03)
        assert (d.n, d.worse, d.better) == (7, 5, 2)
        assert d.p == pytest.approx(float(two_sided_binomial_p(5, 2)))
        x = sorted(HELD_DIFFERENCES)
        k = order_statistic_rank(7, level)
        assert (d.low, d.high) == pytest.approx((x[k - 1], x[7 - k]))
    assert rmse_difference([pair(True, False, 0.1, 0.2)]) == (
        None, None, None, None, 0, 0, 0)


def test_rmse_differences_of_another_key():
    a = {"status": "ok", "on_ball": True, "yaw": 0.5, RMSE_KEY: 0.0}
    b = {"status": "ok", "on_ball": True, "yaw": 0.2, RMSE_KEY: 9.0}
    for difference in (rmse_difference, ranked_rmse_difference):
        d = difference([(a, b)] * 6, key="yaw")
        assert d.estimate == pytest.approx(-0.3)
        assert (d.n, d.worse, d.better) == (6, 0, 6)


# --------------------------------------------------------------------------
# Holm, the simultaneous level, and when a difference is read


def test_holm_by_hand():
    """Sorted 0.01, 0.03, 0.04, 0.2 times 4, 3, 2, 1: 0.04, 0.09, 0.08 ->
    0.09 (never below an earlier one), 0.2; None is no test."""
    adjusted = holm([0.01, 0.04, None, 0.03, 0.2])
    assert adjusted == pytest.approx([0.04, 0.09, None, 0.09, 0.2])
    assert adjusted[2] is None
    assert holm([0.4, 0.6]) == [0.8, 0.8]
    assert holm([0.6, 0.9]) == [1.0, 1.0]
    assert holm([]) == [] and holm([None]) == [None]
    assert holm([0.02]) == [0.02]


def test_holm_rejects_what_the_step_down_rejects():
    """At every alpha, the adjusted p at most alpha are the hypotheses
    Holm's sequential procedure rejects."""
    rng = np.random.default_rng(5)
    for _ in range(200):
        p = list(rng.uniform(0, 0.1, size=int(rng.integers(1, 9))))
        adjusted = holm(p)
        for alpha in (0.01, 0.05, 0.1):
            assert {i for i, q in enumerate(adjusted) if q <= alpha} == (
                holm_rejected(p, alpha))


def test_simultaneous_level_is_bonferronis():
    assert simultaneous_level(18) == pytest.approx(1 - 0.05 / 18)
    assert simultaneous_level(1) == pytest.approx(0.95)
    assert simultaneous_level(0) == pytest.approx(0.95)
    assert simultaneous_level(4, alpha=0.1) == pytest.approx(0.975)


def test_shown_needs_the_adjusted_p_the_pairs_and_the_threshold():
    assert (ALPHA, MIN_PAIRS) == (0.05, 5)
    assert (HELD_THRESHOLD, RMSE_THRESHOLD_M) == (0.15, 0.005)
    # At the boundaries: p equal to alpha, exactly MIN_PAIRS pairs and an
    # estimate exactly the threshold are read.
    assert shown(0.15, 0.05, 5, 0.15)
    assert shown(-0.15, 0.05, 5, 0.15)
    assert not shown(0.15, 0.0501, 5, 0.15)
    assert not shown(0.15, 0.001, 4, 0.15)
    assert not shown(0.149, 0.001, 40, 0.15)
    assert not shown(-0.149, 0.001, 40, 0.15)
    # The audit's -0.0004 m: significant, below 5 mm, not read.
    assert not shown(-0.0004, 0.001, 10, RMSE_THRESHOLD_M)
    assert shown(math.inf, 0.01, 10, RMSE_THRESHOLD_M)
    assert shown(-math.inf, 0.01, 10, RMSE_THRESHOLD_M)
    assert not shown(None, 0.01, 10, 0.15)
    assert not shown(0.5, None, 10, 0.15)
    assert shown(0.2, 0.09, 10, 0.15, alpha=0.1)
    assert not shown(0.2, 0.09, 10, 0.15)
