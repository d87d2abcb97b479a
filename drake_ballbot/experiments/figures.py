"""The paper's figures (Fig. 3-7) drawn from this project's logs.

Each function takes `Run`s (a case folder's log.npz and summary.json, with
a label) and writes one PNG.  A run that is missing (its case ended in an
error) or shorter than asked leaves its panel saying so instead of failing:
the report still shows everything else.
"""

import dataclasses as dc
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_ballbot.control.signals import BallPath, BodyReference  # noqa
from drake_ballbot.core.layouts import (
    BALL_VX,
    BALL_VY,
    X_QUATERNION,
)
from drake_ballbot.core.robot import LEGS
from drake_ballbot.core.rotations import quaternion_to_rotation
from drake_ballbot.run.metrics import ball_torque, trunk_kinematics  # noqa

REF = {"color": "tab:orange", "lw": 1.2, "label": "reference"}
ACT = {"color": "tab:blue", "lw": 1.0, "label": "actual"}


@dc.dataclass
class Run:
    """One finished case with its log."""
    label: str
    log: dict
    summary: dict
    radius: float | None = None

    @property
    def t(self):
        return self.log["time"]

    def fall_time(self):
        return self.summary.get("fall_time_s") if self.summary.get(
            "fell") else None


def load_run(folder, label, radius=None):
    """The Run in a case folder, or None when it has no log (not kept, or
    the case ended in an error)."""
    folder = Path(folder)
    if not (folder / "log.npz").is_file():
        return None
    with np.load(folder / "log.npz") as data:
        log = {k: data[k] for k in data.files if not k.endswith("__names")}
    summary = json.loads((folder / "summary.json").read_text())
    return Run(label=label, log=log, summary=summary, radius=radius)


def _save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def _missing(ax, label):
    ax.text(0.5, 0.5, f"{label}: no run", ha="center", va="center",
            transform=ax.transAxes, color="tab:red")
    ax.set_xticks([])
    ax.set_yticks([])


def _mark_fall(ax, run):
    if run.fall_time() is not None:
        ax.axvline(run.fall_time(), color="red", ls=":", lw=1,
                   label=f"fell at {run.fall_time():.2f} s")


def _ref(log, name):
    return log["body_reference"][:, list(BodyReference._fields).index(name)]


def speed_ramp(runs, path):
    """Fig. 3: ball speed against the step-then-ramp command."""
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.8 * len(runs)),
                             squeeze=False)
    for ax, (label, run) in zip(axes[:, 0], runs):
        if run is None:
            _missing(ax, label)
            continue
        path_ref = run.log["ball_path"]
        fields = list(BallPath._fields)
        command = np.hypot(path_ref[:, fields.index("vx")],
                           path_ref[:, fields.index("vy")])
        speed = np.hypot(run.log["ball_state"][:, BALL_VX],
                         run.log["ball_state"][:, BALL_VY])
        ax.plot(run.t, command, **REF)
        ax.plot(run.t, speed, **{**ACT, "label": "ball speed"})
        _mark_fall(ax, run)
        ax.set_ylabel("speed (m/s)")
        ax.set_title(label, fontsize=9)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    return _save(fig, path)


def ball_torque_tracking(runs, path):
    """Fig. 4: the torque of the MPC's planned forces on the ball about its
    ground point against tau_b,ref (x and y)."""
    fig, axes = plt.subplots(len(runs), 2, figsize=(10, 2.8 * len(runs)),
                             squeeze=False)
    for row, (label, run) in zip(axes, runs):
        if run is None:
            _missing(row[0], label)
            _missing(row[1], label)
            continue
        planned = ball_torque(run.log, run.radius, "mpc_forces")
        for i, ax in enumerate(row):
            ax.plot(run.t, planned[:, i], **{**ACT, "lw": 0.8,
                                              "label": "from the MPC"})
            ax.plot(run.t, run.log["ball_torque_reference"][:, i], **REF)
            _mark_fall(ax, run)
            ax.set_ylabel(f"tau_b {'xy'[i]} (N m)")
            ax.set_title(f"{label}: {'xy'[i]}", fontsize=9)
        row[0].legend(loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    return _save(fig, path)


def contact_force_y(runs, path, leg="FL", window=5.0):
    """Fig. 5: one leg's contact force in y: MPC plan, WBIC command and the
    simulated force, over the first `window` seconds."""
    j = 3 * LEGS.index(leg) + 1
    fig, axes = plt.subplots(len(runs), 1, figsize=(8, 2.8 * len(runs)),
                             squeeze=False)
    for ax, (label, run) in zip(axes[:, 0], runs):
        if run is None:
            _missing(ax, label)
            continue
        shown = run.t <= window
        t = run.t[shown]
        ax.plot(t, run.log["mpc_forces"][shown, j], color="tab:red", lw=0.8,
                label="MPC")
        ax.plot(t, run.log["wbic_forces"][shown, j], color="tab:green",
                lw=0.8, label="WBIC")
        ax.plot(t, run.log["foot_forces"][shown, j], color="tab:blue",
                lw=0.8, label="simulated")
        ax.set_ylabel(f"{leg} f_y (N)")
        ax.set_title(label, fontsize=9)
        ax.legend(loc="upper right", ncol=3, fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    return _save(fig, path)


def tracking_3d(paths, turn, path):
    """Fig. 6: the trunk's position against its reference in 3D for the
    ball paths (red dot: the start), and the trunk's heading against the
    yaw reference as points on a unit sphere for the turn."""
    fig = plt.figure(figsize=(4 * (len(paths) + 1), 4.2))
    for k, (label, run) in enumerate(paths):
        ax = fig.add_subplot(1, len(paths) + 1, k + 1, projection="3d")
        if run is None:
            _missing(ax, label)
            continue
        p = trunk_kinematics(run.log["robot_state"])["p"]
        ref = np.column_stack([_ref(run.log, n) for n in "xyz"])
        ax.plot(*ref.T, **REF)
        ax.plot(*p.T, **ACT)
        ax.scatter(*p[0], color="red", s=20, label="start")
        _same_xy_scale(ax, np.vstack([p, ref]))
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
        ax.legend(loc="upper left", fontsize=7)
    ax = fig.add_subplot(1, len(paths) + 1, len(paths) + 1, projection="3d")
    label, run = turn
    if run is None:
        _missing(ax, label)
    else:
        _heading_sphere(ax, run, label)
    return _save(fig, path)


def _same_xy_scale(ax, points, z_margin=0.1):
    """x and y to the same scale (the path's true shape); z a band of
    +- z_margin around the points, whose height barely changes."""
    centre = (points.max(axis=0) + points.min(axis=0)) / 2
    half = max(np.ptp(points[:, 0]), np.ptp(points[:, 1]), 0.2) / 2 * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(points[:, 2].min() - z_margin, points[:, 2].max() + z_margin)
    ax.set_box_aspect((1, 1, 0.5))


def _heading_sphere(ax, run, label):
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25),
                       np.linspace(0, np.pi, 13))
    ax.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v),
                      np.cos(v), color="0.85", lw=0.4)
    heading = np.array([quaternion_to_rotation(q)[:, 0]
                        for q in run.log["robot_state"][:, X_QUATERNION]])
    yaw = _ref(run.log, "yaw")
    ax.plot(np.cos(yaw), np.sin(yaw), np.zeros_like(yaw), **REF)
    ax.plot(*heading.T, **ACT)
    ax.scatter(*heading[0], color="red", s=20, label="start")
    ax.set_title(f"{label}: heading on the unit sphere", fontsize=9)
    ax.legend(loc="upper left", fontsize=7)


def circle_attitude_velocity(run, label, path):
    """Fig. 7: roll, pitch, yaw and the trunk velocity against their
    references on the circle."""
    fig, axes = plt.subplots(2, 3, figsize=(12, 5.5), sharex=True)
    if run is None:
        for ax in axes.ravel():
            _missing(ax, label)
        return _save(fig, path)
    trunk = trunk_kinematics(run.log["robot_state"])
    for i, name in enumerate(("roll", "pitch", "yaw")):
        actual = trunk["rpy"][:, i]
        ref = _ref(run.log, name)
        if name == "yaw":  # unwrapped, the reference next to the actual
            actual = np.unwrap(actual)
            ref = actual + np.mod(ref - actual + np.pi, 2 * np.pi) - np.pi
        axes[0, i].plot(run.t, ref, **REF)
        axes[0, i].plot(run.t, actual, **ACT)
        axes[0, i].set_ylabel(f"{name} (rad)")
    for i, name in enumerate(("vx", "vy", "vz")):
        axes[1, i].plot(run.t, _ref(run.log, name), **REF)
        axes[1, i].plot(run.t, trunk["v"][:, i], **ACT)
        axes[1, i].set_ylabel(f"{name} (m/s)")
        axes[1, i].set_xlabel("time (s)")
    for ax in axes.ravel():
        _mark_fall(ax, run)
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(label, fontsize=10)
    return _save(fig, path)


def force_mse(run, t_end):
    """Contact-force MSE (N^2) of the simulated force against the WBIC's
    command over stance-foot samples with t <= t_end: the summary's
    contact_force_mse_n2 (metrics.py) over another window, so that two
    runs are compared over the same seconds."""
    window = run.t <= t_end + 1e-9
    f_sim = run.log["foot_forces"][window].reshape(-1, 4, 3)
    f_cmd = run.log["wbic_forces"][window].reshape(-1, 4, 3)
    stance = run.log["contact"][window] > 0.5
    err = np.sum((f_sim - f_cmd)**2, axis=2)[stance]
    return float(np.mean(err)) if err.size else None
