"""Paired comparisons of two controllers run on the same draws (the
report's Monte Carlo): the draws matched by their sampled values, and the
paired differences with percentile-bootstrap intervals.

    pairs = paired(rows_a, rows_b, keys)       # [(row_a, row_b), ...]
    on_ball_difference(pairs)   -> (mean of up_b - up_a, low, high)
    rmse_difference(pairs)      -> (median of rmse_b - rmse_a, low, high, n)

The bootstrap resamples the draws (pairs) with replacement, RESAMPLES
times from a fixed seed, and takes the 2.5 and 97.5 percentiles of the
statistic: a difference whose interval excludes zero is one the draws
show; one whose interval straddles zero is not shown either way, and the
interval's width says how large it could still be.
"""

import numpy as np

from drake_ballbot.experiments.sweep_results import succeeded

RESAMPLES = 10000
BOOTSTRAP_SEED = 0
LEVEL = 0.95
RMSE_KEY = "ball_position_rmse_m"


def paired(rows_a, rows_b, keys):
    """(row_a, row_b) for each draw both ran (status ok), matched by the
    values of `keys`, in rows_a's order."""
    def draw(row):
        return tuple(row.get(k) for k in keys)
    by_draw = {draw(r): r for r in rows_b if r.get("status") == "ok"}
    return [(a, by_draw[draw(a)]) for a in rows_a
            if a.get("status") == "ok" and draw(a) in by_draw]


def bootstrap(values, statistic, *, resamples=RESAMPLES,
              seed=BOOTSTRAP_SEED, level=LEVEL):
    """(statistic(values), low, high): the percentile-bootstrap interval;
    (None, None, None) for no values."""
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        return None, None, None
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, values.size, size=(resamples, values.size))
    stats = statistic(values[picks], axis=1)
    tail = 100 * (1 - level) / 2
    low, high = np.percentile(stats, [tail, 100 - tail])
    return float(statistic(values)), float(low), float(high)


def on_ball_difference(pairs):
    """The mean over draws of up_b - up_a (each 1 on the ball, 0 fell): the
    paired difference in the share of draws held, with its interval."""
    differences = [float(bool(succeeded(b))) - float(bool(succeeded(a)))
                   for a, b in pairs]
    return bootstrap(differences, np.mean)


def rmse_difference(pairs, key=RMSE_KEY):
    """The median over the draws both held of b's position RMSE less a's,
    its interval, and how many draws that is."""
    differences = [b[key] - a[key] for a, b in pairs
                   if succeeded(a) and succeeded(b)
                   and a.get(key) is not None and b.get(key) is not None]
    return (*bootstrap(differences, np.median), len(differences))
