"""The PNG figures of a run (matplotlib, headless).

Every figure has a title and every axis its unit; yaw is unwrapped (no
jump at +-pi on a circle); the per-leg force figures of a run longer than
2 FORCE_WINDOW seconds show the last FORCE_WINDOW seconds beside the whole
run, where single steps can be told apart.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_ballbot.control.signals import BallPath, BodyReference  # noqa
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_POSITION_XY,
    BALL_VELOCITY_XY,
)
from drake_ballbot.core.robot import LEGS
from drake_ballbot.run.metrics import (  # noqa: E402
    TORQUE_MEAN_WINDOW,
    ball_torque,
    moving_mean,
    trunk_kinematics,
)

FORCE_WINDOW = 2.0    # s: the close-up of the force figures (8 trot cycles)
REF_STYLE = {"color": "tab:orange", "lw": 1.2, "label": "reference"}
ACT_STYLE = {"color": "tab:blue", "lw": 1.0, "label": "actual"}


def _ref(log, name):
    return log["body_reference"][:, list(BodyReference._fields).index(name)]


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_trunk_and_ball(result, out):
    log, t = result.log, result.log["time"]
    trunk = trunk_kinematics(log["robot_state"])
    rows = 2 if "ball_state" in log else 1
    fig, axes = plt.subplots(rows, 1, figsize=(8, 3 * rows), squeeze=False,
                             sharex=True)
    ax = axes[0, 0]
    ax.plot(t, trunk["p"][:, 2], **ACT_STYLE)
    if "body_reference" in log:
        ax.plot(t, _ref(log, "z"), **REF_STYLE)
    ax.set_ylabel("trunk height (m)")
    ax.legend(loc="best")
    if rows == 2:
        ax = axes[1, 0]
        p = log["ball_state"][:, BALL_POSITION]
        ax.plot(t, p[:, 0], label="ball x")
        ax.plot(t, p[:, 1], label="ball y")
        if "ball_path" in log:
            ax.plot(t, log["ball_path"][:, 0], "--", label="ref x")
            ax.plot(t, log["ball_path"][:, 1], "--", label="ref y")
        ax.set_ylabel("ball position, world (m)")
        ax.legend(loc="best", ncol=2)
    axes[-1, 0].set_xlabel("time (s)")
    fig.suptitle("trunk height" + (" and ball position" if rows == 2
                                   else ""))
    _mark_fall(result, axes.ravel())
    return _save(fig, out / "trunk_and_ball.png")


def _mark_fall(result, axes):
    if result.fell:
        for ax in axes:
            ax.axvline(result.fall_time, color="red", ls=":", lw=1)


def plot_velocity(result, out):
    log, t = result.log, result.log["time"]
    trunk = trunk_kinematics(log["robot_state"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for ax, (i, name, label) in zip(axes, (
            (0, "vx", "vx, world (m/s)"), (1, "vy", "vy, world (m/s)"),
            (2, "wz", "yaw rate (rad/s)"))):
        actual = trunk["w"][:, 2] if name == "wz" else trunk["v"][:, i]
        ax.plot(t, actual, **ACT_STYLE)
        ax.plot(t, _ref(log, name), **REF_STYLE)
        ax.set_ylabel(label)
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("trunk velocity: commanded and actual")
    _mark_fall(result, axes)
    return _save(fig, out / "velocity.png")


def unwrapped_yaw(yaw, reference=None):
    """The trunk's yaw unwrapped (np.unwrap: continuous through +-pi), and
    the reference's yaw on the same branch (within pi of it at every
    sample), or None."""
    actual = np.unwrap(yaw)
    if reference is None:
        return actual, None
    return actual, actual + np.mod(reference - actual + np.pi,
                                   2 * np.pi) - np.pi


def plot_attitude(result, out):
    log, t = result.log, result.log["time"]
    trunk = trunk_kinematics(log["robot_state"])
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    for i, (ax, name) in enumerate(zip(axes, ("roll", "pitch", "yaw"))):
        actual = trunk["rpy"][:, i]
        ref = _ref(log, name) if "body_reference" in log else None
        if name == "yaw":
            actual, ref = unwrapped_yaw(actual, ref)
        ax.plot(t, actual, **ACT_STYLE)
        if ref is not None:
            ax.plot(t, ref, **REF_STYLE)
        ax.set_ylabel(f"{name} (rad)")
    axes[0].legend(loc="best")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle("trunk attitude (yaw unwrapped)")
    _mark_fall(result, axes)
    return _save(fig, out / "attitude.png")


def plot_forces(result, out, axis=2):
    """Per-leg force component `axis`: MPC vs WBIC vs simulated, one panel
    a leg; beside the whole run, its last FORCE_WINDOW seconds when it is
    longer than twice that."""
    log, t = result.log, result.log["time"]
    name = "xyz"[axis]
    close_up = t.size > 0 and t[-1] > 2 * FORCE_WINDOW
    columns = 2 if close_up else 1
    fig, axes = plt.subplots(4, columns, figsize=(8 + 5 * close_up, 8),
                             squeeze=False, sharex="col")
    windows = [slice(None)]
    if close_up:
        windows.append(t >= t[-1] - FORCE_WINDOW)
    for column, window in enumerate(windows):
        for leg in range(4):
            ax = axes[leg, column]
            j = 3 * leg + axis
            ax.plot(t[window], log["foot_forces"][window, j],
                    color="tab:blue", lw=0.8, label="simulated")
            ax.plot(t[window], log["wbic_forces"][window, j],
                    color="tab:green", lw=0.8, label="WBIC")
            ax.plot(t[window], log["mpc_forces"][window, j],
                    color="tab:red", lw=0.8, label="MPC")
            ax.set_ylabel(f"{LEGS[leg]} f{name} (N)")
        axes[-1, column].set_xlabel("time (s)")
    axes[0, 0].set_title("whole run")
    if close_up:
        axes[0, 1].set_title(f"last {FORCE_WINDOW:g} s")
    axes[0, 0].legend(loc="upper right", ncol=3)
    fig.suptitle(f"contact force {name} (world) per leg: MPC plan, WBIC, "
                 "simulated")
    return _save(fig, out / f"forces_{name}.png")


def plot_ball_path(result, out):
    log = result.log
    p = log["ball_state"][:, BALL_POSITION_XY]
    trunk = trunk_kinematics(log["robot_state"])
    fig, ax = plt.subplots(figsize=(6, 6))
    if "ball_path" in log:
        ax.plot(log["ball_path"][:, 0], log["ball_path"][:, 1], **REF_STYLE)
    ax.plot(p[:, 0], p[:, 1], color="tab:blue", lw=1.2, label="ball")
    ax.plot(trunk["p"][:, 0], trunk["p"][:, 1], color="tab:gray", lw=0.6,
            label="trunk")
    ax.plot(p[0, 0], p[0, 1], "o", color="red", label="start")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="best")
    ax.set_title("ball path (top view)")
    return _save(fig, out / "ball_path.png")


def plot_ball_speed(result, out):
    log, t = result.log, result.log["time"]
    speed = np.linalg.norm(log["ball_state"][:, BALL_VELOCITY_XY], axis=1)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    if "ball_path" in log:
        ax.plot(t, np.linalg.norm(log["ball_path"][:, 2:4], axis=1),
                **REF_STYLE)
    ax.plot(t, speed, color="tab:blue", lw=1.0, label="ball speed")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("speed (m/s)")
    ax.set_title("ball speed")
    ax.legend(loc="best")
    _mark_fall(result, [ax])
    return _save(fig, out / "ball_speed.png")


def plot_ball_torque(result, out):
    """The paper's Fig. 4: the ball torque command tau_b_ref against the
    torque of the MPC's planned forces at the feet (what the paper plots),
    and of the simulated contact forces, each raw (faint) and as its
    0.25 s moving mean (the window of ball_torque_tracking_rmse_nm)."""
    log, t = result.log, result.log["time"]
    radius = result.scenario.ball.radius
    series = (("reference", log["ball_torque_reference"], "tab:orange"),
              ("planned (MPC)", ball_torque(log, radius, "mpc_forces"),
               "tab:blue"),
              ("simulated", ball_torque(log, radius, "foot_forces"),
               "tab:gray"))
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for i, ax in enumerate(axes):
        for name, tau, color in series:
            mean = moving_mean(t, tau, TORQUE_MEAN_WINDOW)
            if name != "reference":
                ax.plot(t, tau[:, i], color=color, lw=0.4, alpha=0.25)
            ax.plot(t, mean[:, i], color=color, lw=1.2,
                    label=f"{name}, {TORQUE_MEAN_WINDOW:g} s mean")
        ax.set_ylabel(f"tau_b {'xy'[i]} (N m)")
        # Scale to the means; the raw torques spike at touch-downs.
        means = np.concatenate([moving_mean(t, tau, TORQUE_MEAN_WINDOW)[:, i]
                                for _, tau, _ in series])
        span = np.nanpercentile(np.abs(means), 99.5) if means.size else 1.0
        ax.set_ylim(-1.3 * span - 0.1, 1.3 * span + 0.1)
    tracking = result.summary.get("ball_torque_tracking_rmse_nm") if getattr(
        result, "summary", None) else None
    title = "torque on the ball about its ground point"
    if tracking is not None:
        title += f" (tracking RMSE {tracking:.2f} N m)"
    axes[0].set_title(title)
    axes[0].legend(loc="upper right", fontsize=8, ncol=3)
    axes[-1].set_xlabel("time (s)")
    _mark_fall(result, axes)
    return _save(fig, out / "ball_torque.png")


def write_plots(result, out_dir):
    """Writes every figure that applies to the run; returns their paths."""
    out = Path(out_dir)
    paths = [plot_trunk_and_ball(result, out), plot_attitude(result, out)]
    log = result.log
    if "body_reference" in log:
        paths.append(plot_velocity(result, out))
    if "wbic_forces" in log:
        paths.append(plot_forces(result, out, axis=2))
        paths.append(plot_forces(result, out, axis=0))
    if "ball_state" in log:
        paths += [plot_ball_path(result, out), plot_ball_speed(result, out)]
        if "ball_torque_reference" in log:
            paths.append(plot_ball_torque(result, out))
    return paths
