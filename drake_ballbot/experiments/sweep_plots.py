"""The plots of a sweep (matplotlib, headless).

One swept key gives `metric_vs_<key>.png` (time up, and the tracking figures
the runs have, against the key); two keys on a grid give heatmaps
`heatmap_time_up.png` (on the ball, or the fall time) and
`heatmap_<metric>.png` for a tracking metric; two sampled keys a scatter.
More keys give no plot (results.csv has everything).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_ballbot.experiments.sweep_results import (  # noqa: E402
    succeeded as stayed_up,
)

# Tracking figures worth a plot, in order of preference; a sweep plots the
# ones its runs have values for.
TRACKING_METRICS = ("ball_position_rmse_m", "contact_force_mse_n2",
                    "ball_torque_tracking_rmse_nm", "ball_speed_max_mps",
                    "velocity_rmse_mps", "mean_forward_speed_mps",
                    "height_rmse_m")
LABELS = {"time_up": "time up (s)"}


def time_up(row):
    """How long the run stayed up: the fall time, else the simulated time;
    None for an error row."""
    if row.get("status") != "ok":
        return None
    return row["fall_time_s"] if row.get("fell") else row.get("sim_time_s")


def _value(row, metric):
    return time_up(row) if metric == "time_up" else row.get(metric)


def _metrics_present(rows, limit=3):
    return [m for m in TRACKING_METRICS
            if any(isinstance(r.get(m), (int, float)) for r in rows)][:limit]


def _numeric(values):
    return all(isinstance(v, (int, float)) and not isinstance(v, bool)
               for v in values)


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def write_sweep_plots(out, keys, rows, mode="grid", duration=None):
    """Writes the plots that fit the sweep's shape (`mode` grid or sample;
    `duration` the cases' simulated time); returns their paths."""
    out = Path(out)
    ok = [r for r in rows if r.get("status") == "ok"]
    # A case list may sweep a whole list or mapping (a `disturbances`
    # entry, say): there is no axis to put it on.
    keys = [k for k in keys if all(_scalar(r.get(k)) for r in ok)]
    if not ok or not keys:
        return []
    if len(keys) == 1:
        return [plot_metrics_vs_key(out / f"metric_vs_{keys[0]}.png", ok,
                                    keys[0])]
    if len(keys) != 2:
        return []
    if mode == "sample":
        return [plot_scatter(out / f"outcome_{keys[0]}_{keys[1]}.png", ok,
                             keys[0], keys[1])]
    paths = [plot_heatmap(out / "heatmap_time_up.png", ok, keys[0], keys[1],
                          "time_up", duration=duration,
                          title="on the ball / fall time (s)")]
    for metric in _metrics_present(ok, limit=1):
        paths.append(plot_heatmap(out / f"heatmap_{metric}.png", ok, keys[0],
                                  keys[1], metric))
    return paths


def _scalar(value):
    return value is None or isinstance(value, (bool, int, float, str))


def _distinct(rows, key):
    values = list(dict.fromkeys(r[key] for r in rows))
    return sorted(values) if _numeric(values) else values


def plot_metrics_vs_key(path, rows, key):
    """Time up and the tracking figures against one key; falls marked red."""
    metrics = ["time_up", *_metrics_present(rows)]
    fig, axes = plt.subplots(len(metrics), 1, figsize=(7, 2.4 * len(metrics)),
                             sharex=True, squeeze=False)
    values = [r[key] for r in rows]
    numeric = _numeric(values)
    order = _distinct(rows, key)
    positions = (np.array(values, float) if numeric else
                 np.array([order.index(v) for v in values], float))
    up = np.array([bool(stayed_up(r)) for r in rows])
    for ax, metric in zip(axes[:, 0], metrics):
        y = np.array([_value(r, metric) if _value(r, metric) is not None
                      else np.nan for r in rows], float)
        sort = np.argsort(positions, kind="stable")
        ax.plot(positions[sort], y[sort], color="tab:blue", lw=0.8,
                alpha=0.6)
        ax.plot(positions[up], y[up], "o", color="tab:blue", label="up")
        ax.plot(positions[~up], y[~up], "x", color="tab:red", ms=8,
                label="fell")
        ax.set_ylabel(LABELS.get(metric, metric), fontsize=8)
    axes[0, 0].legend(loc="best", fontsize=8)
    if not numeric:
        axes[-1, 0].set_xticks(range(len(order)), [str(v) for v in order])
    axes[-1, 0].set_xlabel(key)
    return _save(fig, path)


def plot_heatmap(path, rows, xkey, ykey, metric, *, title=None, ax=None,
                 duration=None):
    """A grid of `metric` over two keys.  For "time_up" the cell says "on"
    when the run stayed up, else the fall time, coloured from red (fell at
    once) to green (up for the whole `duration`)."""
    xs, ys = _distinct(rows, xkey), _distinct(rows, ykey)
    grid = np.full((len(ys), len(xs)), np.nan)
    text = [["" for _ in xs] for _ in ys]
    for r in rows:
        i, j = ys.index(r[ykey]), xs.index(r[xkey])
        value = _value(r, metric)
        if value is None:
            text[i][j] = "error" if r.get("status") != "ok" else "-"
            continue
        grid[i, j] = value
        if metric == "time_up":
            text[i][j] = "on" if stayed_up(r) else f"fell\n{value:.1f} s"
        else:
            text[i][j] = f"{value:.3g}"
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(1.1 * len(xs) + 2.5,
                                        0.7 * len(ys) + 1.8))
    cmap = "RdYlGn" if metric == "time_up" else "viridis_r"
    limits = {"vmin": 0, "vmax": duration} if metric == "time_up" else {}
    image = ax.imshow(grid, origin="lower", cmap=cmap, aspect="auto",
                      **limits)
    for i in range(len(ys)):
        for j in range(len(xs)):
            ax.text(j, i, text[i][j], ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_yticks(range(len(ys)), [str(v) for v in ys])
    ax.set_xlabel(xkey)
    ax.set_ylabel(ykey)
    ax.set_title(title or LABELS.get(metric, metric), fontsize=9)
    ax.figure.colorbar(image, ax=ax, label=LABELS.get(metric, metric))
    return _save(ax.figure, path) if own else None


def plot_scatter(path, rows, xkey, ykey):
    """Two sampled keys: each run a point, coloured by how long it stayed
    up, crossed where it fell."""
    x = np.array([r[xkey] for r in rows], float)
    y = np.array([r[ykey] for r in rows], float)
    t = np.array([time_up(r) for r in rows], float)
    up = np.array([bool(stayed_up(r)) for r in rows])
    fig, ax = plt.subplots(figsize=(6, 5))
    points = ax.scatter(x[up], y[up], c=t[up], cmap="RdYlGn", vmin=0,
                        vmax=np.nanmax(t), marker="o", label="up")
    ax.scatter(x[~up], y[~up], c=t[~up], cmap="RdYlGn", vmin=0,
               vmax=np.nanmax(t), marker="X", s=60, label="fell")
    fig.colorbar(points, ax=ax, label="time up (s)")
    ax.set_xlabel(xkey)
    ax.set_ylabel(ykey)
    ax.legend(loc="best")
    return _save(fig, path)
