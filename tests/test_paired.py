"""The paired comparisons of the report's Monte Carlo
(experiments/paired.py) on hand-made rows: draws matched by their sampled
values (not by case id or position), error rows and draws the other side
did not run left out; the percentile bootstrap against a direct numpy
computation with the same seed; and the two paired differences, their
sign (the second controller less the first), their statistic (mean of
the held differences, median of the RMSE differences) and which pairs
they count."""

import numpy as np
import pytest

from drake_ballbot.experiments.paired import (
    BOOTSTRAP_SEED,
    LEVEL,
    RESAMPLES,
    RMSE_KEY,
    bootstrap,
    on_ball_difference,
    paired,
    rmse_difference,
)

KEYS = ["ball.mass", "ball.radius"]


def row(case, mass, radius, *, on_ball=True, rmse=None, status="ok"):
    return {"case": case, "ball.mass": mass, "ball.radius": radius,
            "on_ball": on_ball, RMSE_KEY: rmse, "status": status,
            "error": "" if status == "ok" else "synthetic error"}


def numpy_interval(values, statistic, level=LEVEL, seed=BOOTSTRAP_SEED):
    """The percentile-bootstrap interval drawn directly: RESAMPLES samples
    of len(values) with replacement (numpy's choice) from the seed."""
    rng = np.random.default_rng(seed)
    picks = rng.choice(np.asarray(values, dtype=float),
                       size=(RESAMPLES, len(values)))
    tail = (1 - level) / 2
    return tuple(np.quantile(statistic(picks, axis=1), [tail, 1 - tail]))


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
# bootstrap


def test_bootstrap_of_a_constant_is_a_zero_width_interval_at_it():
    for statistic in (np.mean, np.median):
        assert bootstrap([0.25] * 7, statistic) == (0.25, 0.25, 0.25)
    assert bootstrap([-1.0], np.mean) == (-1.0, -1.0, -1.0)


def test_bootstrap_of_nothing():
    assert bootstrap([], np.mean) == (None, None, None)


# A sample whose mean and median differ and whose resampled statistics
# take many values (the interval is not an end of the sample).
SAMPLE = [0.31, -0.12, 0.05, 0.44, 0.02, -0.27, 0.18, 0.09, 0.6, -0.05,
          0.13, 0.27]


@pytest.mark.parametrize("statistic", [np.mean, np.median])
def test_bootstrap_is_the_percentile_interval_of_resamples_from_the_seed(
        statistic):
    estimate, low, high = bootstrap(SAMPLE, statistic)
    assert estimate == pytest.approx(statistic(SAMPLE), abs=1e-15)
    assert (low, high) == pytest.approx(numpy_interval(SAMPLE, statistic),
                                        abs=1e-15)
    assert min(SAMPLE) < low < estimate < high < max(SAMPLE)


def test_bootstrap_takes_the_level_the_seed_and_the_resamples():
    _, low, high = bootstrap(SAMPLE, np.mean, level=0.8, seed=7)
    assert (low, high) == pytest.approx(
        numpy_interval(SAMPLE, np.mean, level=0.8, seed=7), abs=1e-15)
    _, low95, high95 = bootstrap(SAMPLE, np.mean)
    assert low95 < low < high < high95
    assert bootstrap(SAMPLE, np.mean) == bootstrap(SAMPLE, np.mean)
    assert bootstrap(SAMPLE, np.mean, resamples=50) != bootstrap(
        SAMPLE, np.mean)


# --------------------------------------------------------------------------
# on_ball_difference, rmse_difference


def pair(up_a, up_b, rmse_a=None, rmse_b=None):
    return (row("a", 1.0, 1.0, on_ball=up_a, rmse=rmse_a),
            row("b", 1.0, 1.0, on_ball=up_b, rmse=rmse_b))


def test_on_ball_difference_is_the_mean_of_b_held_less_a_held():
    pairs = [pair(True, True), pair(True, False), pair(False, True),
             pair(False, False), pair(True, False), pair(True, False),
             pair(True, True), pair(False, True), pair(True, False),
             pair(True, True)]
    differences = [0, -1, 1, 0, -1, -1, 0, 1, -1, 0]
    estimate, low, high = on_ball_difference(pairs)
    assert estimate == pytest.approx(-0.2)
    assert (low, high) == pytest.approx(numpy_interval(differences,
                                                       np.mean))
    assert low < -0.2 < high
    assert on_ball_difference([]) == (None, None, None)


def test_on_ball_difference_off_the_ball_reads_fell():
    """A row without on_ball (flat ground) counts as held unless it fell,
    as sweep_results.succeeded reads it."""
    a = {"status": "ok", "on_ball": None, "fell": False}
    b = {"status": "ok", "on_ball": None, "fell": True}
    assert on_ball_difference([(a, b)] * 3) == (-1.0, -1.0, -1.0)
    assert on_ball_difference([(b, a)] * 3) == (1.0, 1.0, 1.0)


def test_rmse_difference_is_the_median_of_b_less_a_over_draws_both_held():
    pairs = [pair(True, True, 0.10, 0.13),      # +0.03
             pair(True, True, 0.20, 0.18),      # -0.02
             pair(True, True, 0.05, 0.45),      # +0.40 (mean, not median)
             pair(True, False, 0.05, 0.95),     # b fell: left out
             pair(False, True, 0.90, 0.10),     # a fell: left out
             pair(True, True, 0.08, None),      # no RMSE: left out
             pair(True, True, 0.07, 0.12),      # +0.05
             pair(True, True, 0.30, 0.31)]      # +0.01
    differences = [0.03, -0.02, 0.40, 0.05, 0.01]
    estimate, low, high, n = rmse_difference(pairs)
    assert n == 5
    assert estimate == pytest.approx(0.03)
    assert (low, high) == pytest.approx(numpy_interval(differences,
                                                       np.median))
    assert low <= estimate <= high
    assert rmse_difference([pair(True, False, 0.1, 0.2)]) == (
        None, None, None, 0)


def test_rmse_difference_of_another_key():
    a = {"status": "ok", "on_ball": True, "yaw": 0.5, RMSE_KEY: 0.0}
    b = {"status": "ok", "on_ball": True, "yaw": 0.2, RMSE_KEY: 9.0}
    assert rmse_difference([(a, b)] * 4, key="yaw") == pytest.approx(
        (-0.3, -0.3, -0.3, 4))
