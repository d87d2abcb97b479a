"""Summary figures of a run, computed from its log (never set by hand).

Every key of docs/usage.md "summary.json" is present; figures that do not
apply to the run (ball figures on flat ground, controller timings of the
stand controller) are None.  Tracking figures skip the first
`metrics.settle_time` seconds.
"""

import numpy as np

from drake_ballbot.control.signals import (
    BallPath,
    BodyReference,
    FootPlacementDiagnostics,
    MpcDiagnostics,
    WbicDiagnostics,
)
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_VELOCITY,
    X_ANGULAR,
    X_LINEAR,
    X_POSITION,
    X_QUATERNION,
)
from drake_ballbot.core.rotations import quaternion_to_rotation

COMMON_KEYS = ("scenario", "sim_time_s", "wall_time_s", "real_time_factor",
               "fell", "fall_time_s", "fall_reason", "mpc_solve_ms_p50",
               "mpc_solve_ms_p95", "wbic_ms_p50", "wbic_ms_p95",
               "mpc_failures", "wbic_failures")
FLAT_KEYS = ("mean_forward_speed_mps", "velocity_rmse_mps",
             "yaw_rate_rmse_radps", "height_rmse_m")
BALL_KEYS = ("on_ball", "path_start_s", "fell_before_path",
             "ball_position_rmse_m", "ball_speed_max_mps",
             "ball_speed_rmse_mps", "robot_yaw_rmse_rad", "pitch_mean_rad",
             "roll_mean_rad",
             "contact_force_mse_n2", "contact_force_component_mse_n2",
             "ball_torque_rmse_nm",
             "ball_torque_tracking_rmse_nm", "ball_torque_delivered_fraction",
             "ball_torque_delivery_rmse_nm",
             "foothold_torque_error_heuristic_nm",
             "foothold_torque_error_adjusted_nm")
ESTIMATION_KEYS = ("estimation_position_rmse_m",
                   "estimation_velocity_rmse_mps",
                   "ball_estimation_position_rmse_m")
SUMMARY_KEYS = COMMON_KEYS + FLAT_KEYS + BALL_KEYS + ESTIMATION_KEYS
SUSTAINED_WINDOW = 1.0  # s, for ball_speed_max_mps
TORQUE_MEAN_WINDOW = 0.25  # s, moving mean of ball_torque_tracking_rmse_nm


def _rms(x):
    x = np.asarray(x)
    return float(np.sqrt(np.mean(x**2))) if x.size else None


def _percentile(values, q):
    return float(np.percentile(values, q)) if len(values) else None


def wrap_angle(a):
    return np.mod(np.asarray(a) + np.pi, 2 * np.pi) - np.pi


def unique_events(diagnostics, counter_field, value_field, fields):
    """Values of `value_field` once per event, events counted by
    `counter_field` (the log samples a held value several times)."""
    counter = diagnostics[:, fields.index(counter_field)]
    values = diagnostics[:, fields.index(value_field)]
    if counter.size == 0:
        return np.zeros(0)
    changed = np.flatnonzero(np.diff(counter, prepend=0.0) > 0)
    return values[changed]


def _timing_figures(diagnostics, fields, counter, value, prefix):
    """p50/p95 of a per-event time, and the failure count."""
    times = unique_events(diagnostics, counter, value, fields)
    system = prefix.split("_")[0]
    return {f"{prefix}_p50": _percentile(times, 50),
            f"{prefix}_p95": _percentile(times, 95),
            f"{system}_failures": int(diagnostics[-1,
                                                  fields.index("failures")])}


def trunk_kinematics(robot_state):
    """Yaw, pitch, roll (N each), position (N, 3), velocity (N, 3),
    angular velocity (N, 3) from the logged robot state."""
    q = robot_state[:, X_QUATERNION]
    rpy = np.array([_rpy(quaternion_to_rotation(qi)) for qi in q])
    return {"rpy": rpy, "p": robot_state[:, X_POSITION],
            "w": robot_state[:, X_ANGULAR],
            "v": robot_state[:, X_LINEAR]}


def _rpy(R):
    return np.array([np.arctan2(R[2, 1], R[2, 2]),
                     np.arcsin(np.clip(-R[2, 0], -1, 1)),
                     np.arctan2(R[1, 0], R[0, 0])])


def sustained_max(t, x, window):
    """The largest value that x holds for at least `window` seconds: the
    maximum over t of the minimum of x over [t, t + window]."""
    if t.size == 0 or t[-1] - t[0] < window:
        return None
    best = -np.inf
    end = 0
    for start in range(t.size):
        while end < t.size and t[end] < t[start] + window:
            end += 1
        if end >= t.size:
            break
        best = max(best, x[start:end + 1].min())
    return float(best) if np.isfinite(best) else None


def compute_summary(result):
    scenario = result.scenario
    log = result.log
    t = log["time"]
    summary = dict.fromkeys(SUMMARY_KEYS)
    summary.update({
        "scenario": scenario.name,
        "sim_time_s": round(float(result.sim_time), 6),
        "wall_time_s": round(float(result.wall_time), 3),
        "real_time_factor": (float(result.sim_time / result.wall_time)
                             if result.wall_time > 0 else None),
        "fell": bool(result.fell),
        # To the microsecond, as sim_time_s: the monitor's time is a sum of
        # check periods (2.3000000000000003).
        "fall_time_s": (round(float(result.fall_time), 6)
                        if result.fall_time is not None else None),
        "fall_reason": result.fall_reason,
    })
    for name, fields, counter, value, prefix in (
            ("mpc_diagnostics", MpcDiagnostics._fields, "solves", "solve_ms",
             "mpc_solve_ms"),
            ("wbic_diagnostics", WbicDiagnostics._fields, "ticks", "tick_ms",
             "wbic_ms")):
        if name in log:
            summary.update(_timing_figures(log[name], list(fields), counter,
                                           value, prefix))
    summary.update(estimation_figures(log))
    trunk = trunk_kinematics(log["robot_state"])
    settled = t >= scenario.metrics.settle_time
    if scenario.ball is None:
        summary.update(_flat_figures(log, t, trunk, settled))
    else:
        summary.update(_ball_figures(result, log, t, trunk, settled))
    return summary


def estimation_figures(log):
    """RMS over the whole run of the estimate's error against the plant:
    trunk origin position and velocity (norm, 3-D), ball centre position.
    None without an estimator (the controller then reads the plant)."""
    out = dict.fromkeys(ESTIMATION_KEYS)

    def rms_error(estimate, truth, columns):
        error = np.linalg.norm(estimate[:, columns] - truth[:, columns],
                               axis=1)
        return _rms(error[np.isfinite(error)])

    if "estimated_robot_state" in log:
        est, true = log["estimated_robot_state"], log["robot_state"]
        out["estimation_position_rmse_m"] = rms_error(est, true, slice(4, 7))
        out["estimation_velocity_rmse_mps"] = rms_error(est, true,
                                                        slice(22, 25))
    if "estimated_ball_state" in log:
        out["ball_estimation_position_rmse_m"] = rms_error(
            log["estimated_ball_state"], log["ball_state"], slice(4, 7))
    return out


def _flat_figures(log, t, trunk, settled):
    if "body_reference" not in log:
        z0 = trunk["p"][0, 2]
        return {"height_rmse_m": _rms(trunk["p"][settled, 2] - z0)}
    ref = log["body_reference"]
    fields = list(BodyReference._fields)
    col = fields.index
    yaw = trunk["rpy"][:, 2]
    heading = np.column_stack([np.cos(yaw), np.sin(yaw)])
    forward = np.sum(trunk["v"][:, :2] * heading, axis=1)
    last_half = t >= t[-1] / 2 if t.size else t
    v_err = trunk["v"][:, :2] - ref[:, [col("vx"), col("vy")]]
    return {
        "mean_forward_speed_mps": float(np.mean(forward[last_half])),
        "velocity_rmse_mps": _rms(np.linalg.norm(v_err[settled], axis=1)),
        "yaw_rate_rmse_radps": _rms(trunk["w"][settled, 2]
                                    - ref[settled, col("wz")]),
        "height_rmse_m": _rms(trunk["p"][settled, 2]
                              - ref[settled, col("z")]),
    }


def _ball_figures(result, log, t, trunk, settled):
    scenario = result.scenario
    ball = log["ball_state"]
    p_ball = ball[:, BALL_POSITION]
    v_ball = ball[:, BALL_VELOCITY]
    out = {"on_ball": not result.fell}
    # Standing apart from rolling: the path starts at reference.start_time
    # (the ball terms fade in over reference.ramp_time from then); a fall
    # before it is a fall standing on the ball, whatever the path.  A hold
    # has no path (None).
    if scenario.reference.kind != "hold":
        start = float(scenario.reference.start_time)
        out["path_start_s"] = start
        out["fell_before_path"] = bool(result.fell and result.fall_time
                                       is not None
                                       and result.fall_time < start)
    speed = np.linalg.norm(v_ball[:, :2], axis=1)
    # No top speed for a run that fell: the speed before a fall is not one
    # the controller holds (the report reads this as the ramp's result).
    out["ball_speed_max_mps"] = (None if result.fell else sustained_max(
        t, speed, SUSTAINED_WINDOW))
    out["pitch_mean_rad"] = (float(np.mean(trunk["rpy"][settled, 1]))
                             if settled.any() else None)
    out["roll_mean_rad"] = (float(np.mean(trunk["rpy"][settled, 0]))
                            if settled.any() else None)
    if "ball_path" in log:
        path = log["ball_path"]
        fields = list(BallPath._fields)
        p_ref = path[:, [fields.index("x"), fields.index("y")]]
        v_ref = path[:, [fields.index("vx"), fields.index("vy")]]
        out["ball_position_rmse_m"] = _rms(np.linalg.norm(
            p_ball[settled, :2] - p_ref[settled], axis=1))
        out["ball_speed_rmse_mps"] = _rms(
            speed[settled] - np.linalg.norm(v_ref[settled], axis=1))
    if "body_reference" in log:
        yaw_ref = log["body_reference"][:, list(BodyReference._fields).index(
            "yaw")]
        out["robot_yaw_rmse_rad"] = _rms(wrap_angle(
            trunk["rpy"][settled, 2] - yaw_ref[settled]))
    if "wbic_forces" in log and "contact" in log:
        window = t <= scenario.metrics.force_mse_window
        f_sim = log["foot_forces"][window].reshape(-1, 4, 3)
        f_cmd = log["wbic_forces"][window].reshape(-1, 4, 3)
        stance = log["contact"][window] > 0.5
        err = np.sum((f_sim - f_cmd)**2, axis=2)[stance]
        out["contact_force_mse_n2"] = float(np.mean(err)) if err.size else (
            None)
        # The paper's reading: the mean squared error of each force
        # component, over all four legs and every sample of the window
        # (a swing leg's command and force are both about zero).
        out["contact_force_component_mse_n2"] = (
            float(np.mean((f_sim - f_cmd)**2)) if f_sim.size else None)
    if "ball_torque_reference" in log and "mpc_forces" in log:
        tau_ref = log["ball_torque_reference"]
        tau = ball_torque(log, scenario.ball.radius, "mpc_forces")
        out["ball_torque_rmse_nm"] = _rms(np.linalg.norm(
            (tau - tau_ref)[settled, :2], axis=1))
        smoothed = (moving_mean(t, tau, TORQUE_MEAN_WINDOW)
                    - moving_mean(t, tau_ref, TORQUE_MEAN_WINDOW))
        out["ball_torque_tracking_rmse_nm"] = _rms(np.linalg.norm(
            smoothed[settled, :2], axis=1))
        out.update(_delivery_figures(
            moving_mean(t, tau, TORQUE_MEAN_WINDOW)[settled, :2],
            moving_mean(t, ball_torque(log, scenario.ball.radius,
                                       "foot_forces"),
                        TORQUE_MEAN_WINDOW)[settled, :2]))
    if "foot_placement_diagnostics" in log:
        out.update(_foot_placement_figures(log["foot_placement_diagnostics"]))
    return out


def _delivery_figures(planned, simulated):
    """How much of the planned ball torque reaches the ball (0.25 s means,
    xy): the least-squares gain of the simulated torque on the planned one,
    and the RMS of their difference."""
    if planned.size == 0:
        return {}
    power = float(np.sum(planned**2))
    return {"ball_torque_delivered_fraction": (
                float(np.sum(planned * simulated)) / power if power > 0
                else None),
            "ball_torque_delivery_rmse_nm": _rms(np.linalg.norm(
                simulated - planned, axis=1))}


def _foot_placement_figures(diagnostics):
    """Mean over the foot placement QP's solves of |tau_b - tau_b_ref| of
    the touch-down forces at the heuristic and at the adjusted footholds."""
    fields = list(FootPlacementDiagnostics._fields)
    figures = {}
    for key, field in (("foothold_torque_error_heuristic_nm",
                        "heuristic_error"),
                       ("foothold_torque_error_adjusted_nm",
                        "adjusted_error")):
        values = unique_events(diagnostics, "solves", field, fields)
        figures[key] = float(np.mean(values)) if values.size else None
    return figures


def moving_mean(t, x, window):
    """Trailing mean of x (N, ...) over the last `window` seconds of equally
    spaced samples t (partial windows at the start)."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 2:
        return x.copy()
    n = max(1, int(round(window / (t[1] - t[0]))))
    total = np.cumsum(x, axis=0)
    shifted = np.zeros_like(total)
    shifted[n:] = total[:-n]
    count = np.minimum(np.arange(1, x.shape[0] + 1), n)
    return (total - shifted) / count.reshape((-1,) + (1,) * (x.ndim - 1))


def ball_torque(log, radius, forces="mpc_forces"):
    """Torque on the ball about its ground contact point (N, 3) from the
    feet at their current positions and the given forces on the robot:
    "mpc_forces" (the plan, the paper's definition of the torque "exerted on
    the ball from the R-MPC") or "foot_forces" (the simulated ones)."""
    p_feet = feet_positions(log["robot_state"])
    p_ground = (log["ball_state"][:, BALL_POSITION]
                - np.array([0.0, 0.0, radius]))
    f = log[forces].reshape(-1, 4, 3)
    r = p_feet - p_ground[:, None, :]
    return np.sum(np.cross(r, -f), axis=1)


def feet_positions(robot_state):
    """Foot points (N, 4, 3) from the logged robot state."""
    from drake_ballbot.control.robot_model import RobotState
    return np.array([RobotState.from_vector(x).p_WF for x in robot_state])
