"""Every summary key of metrics.py on small synthetic logs whose answers are
known by hand: a robot trotting on flat ground along its heading with a
known velocity, yaw-rate and height error; a robot on a ball with a known
position, speed, yaw, pitch, contact-force and torque error; how much of
a known planned ball torque the simulated feet deliver; the estimator's
errors against the plant; the timing percentiles and failure counts from
diagnostics held over several log samples; and the helpers (moving mean,
sustained maximum)."""

import types

import numpy as np
import pytest

from drake_ballbot.core import robot
from drake_ballbot.control.signals import (
    BallPath,
    BodyReference,
    FootPlacementDiagnostics,
    MpcDiagnostics,
    WbicDiagnostics,
)
from drake_ballbot.run.metrics import (
    SUMMARY_KEYS,
    compute_summary,
    moving_mean,
    sustained_max,
)
from drake_ballbot.scenario import scenario_from_data

DT = 0.01
T = np.arange(0.0, 4.0 + DT / 2, DT)       # 401 samples
N = T.size


def _quaternion(roll, pitch, yaw):
    """wxyz of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = 0.5 * roll, 0.5 * pitch, 0.5 * yaw
    cr, sr, cp, sp, cy, sy = (np.cos(r), np.sin(r), np.cos(p), np.sin(p),
                              np.cos(y), np.sin(y))
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _robot_state(p, v, rpy=(0.0, 0.0, 0.0), w=(0.0, 0.0, 0.0)):
    """(N, 37) robot states, stand pose, from positions p and velocities v
    (N, 3 each)."""
    x = np.zeros((N, 37))
    x[:, :4] = _quaternion(*rpy)
    x[:, 4:7] = p
    x[:, 7:19] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    x[:, 19:22] = w
    x[:, 22:25] = v
    return x


def _diagnostics(fields, counter, value, values, every=3, failures=0):
    """A diagnostics log whose `counter` steps up every `every` samples and
    whose `value` holds values[k] after the k-th event."""
    d = np.zeros((N, len(fields)))
    events = np.minimum(np.arange(N) // every, len(values) - 1)
    d[:, fields.index(counter)] = events + 1
    d[:, fields.index(value)] = np.asarray(values)[events]
    d[:, fields.index("failures")] = failures
    return d


def _result(scenario, log, *, fell=False, fall_time=None, reason=None,
            wall_time=2.0):
    log = dict(log, time=T)
    return types.SimpleNamespace(
        scenario=scenario, log=log, sim_time=T[-1], wall_time=wall_time,
        fell=fell, fall_time=fall_time, fall_reason=reason)


def _timing_logs():
    mpc = _diagnostics(list(MpcDiagnostics._fields), "solves", "solve_ms",
                       np.arange(1.0, 201.0), failures=2)
    wbic = _diagnostics(list(WbicDiagnostics._fields), "ticks", "tick_ms",
                        np.arange(1.0, 201.0) / 10, failures=1)
    return {"mpc_diagnostics": mpc, "wbic_diagnostics": wbic}


def test_flat_ground_figures():
    scenario = scenario_from_data({"metrics": {"settle_time": 1.0}},
                                  name="flat")
    yaw, speed = 0.3, 0.5
    heading = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    v = np.tile(speed * heading, (N, 1))
    p = np.outer(T, speed * heading) + [0.0, 0.0, 0.3]
    ref = np.zeros((N, 12))
    view = BodyReference(ref.T)
    view.vx = v[:, 0] + 0.1         # velocity error of norm 0.1
    view.vy = v[:, 1]
    view.wz = 0.2                   # the robot does not turn: 0.2 rad/s off
    view.z = 0.32                   # 2 cm above the trunk
    log = {"robot_state": _robot_state(p, v, rpy=(0.0, 0.0, yaw)),
           "body_reference": ref, **_timing_logs()}
    s = compute_summary(_result(scenario, log))
    assert set(s) == set(SUMMARY_KEYS)
    assert s["scenario"] == "flat"
    assert s["sim_time_s"] == pytest.approx(4.0)
    assert s["wall_time_s"] == pytest.approx(2.0)
    assert s["real_time_factor"] == pytest.approx(2.0)
    assert s["fell"] is False and s["fall_time_s"] is None
    assert s["mean_forward_speed_mps"] == pytest.approx(speed, abs=1e-9)
    assert s["velocity_rmse_mps"] == pytest.approx(0.1, abs=1e-9)
    assert s["yaw_rate_rmse_radps"] == pytest.approx(0.2, abs=1e-12)
    assert s["height_rmse_m"] == pytest.approx(0.02, abs=1e-12)
    # 134 events of 1..134 ms (one every 3 samples): median 67.5 ms.
    events = np.arange(1.0, 135.0)
    assert s["mpc_solve_ms_p50"] == pytest.approx(np.percentile(events, 50))
    assert s["mpc_solve_ms_p50"] == pytest.approx(67.5)
    assert s["mpc_solve_ms_p95"] == pytest.approx(np.percentile(events, 95))
    assert s["wbic_ms_p50"] == pytest.approx(6.75)
    # 1.0..13.4 ms: the 95th percentile of 1..134, over ten.
    assert s["wbic_ms_p95"] == pytest.approx(12.735)
    assert s["fall_reason"] is None
    assert s["mpc_failures"] == 2 and s["wbic_failures"] == 1
    for key in ("on_ball", "ball_position_rmse_m", "contact_force_mse_n2",
                "ball_torque_tracking_rmse_nm",
                "ball_torque_delivered_fraction",
                "ball_torque_delivery_rmse_nm",
                # No estimator: the controller read the plant.
                "estimation_position_rmse_m",
                "estimation_velocity_rmse_mps",
                "ball_estimation_position_rmse_m"):
        assert s[key] is None


def _ball_log(scenario):
    R = scenario.ball.radius
    v_ball = np.array([0.2, 0.0, 0.0])
    p_ball = np.outer(T, v_ball) + [0.0, 0.0, R]
    ball = np.zeros((N, 13))
    ball[:, 0] = 1.0
    ball[:, 4:7] = p_ball
    ball[:, 10:13] = v_ball
    ball[:, 7:10] = [0.0, v_ball[0] / R, 0.0]
    path = np.zeros((N, 4))
    view = BallPath(path.T)
    view.x = p_ball[:, 0] + 0.03     # 5 cm from the ball: (0.03, 0.04)
    view.y = p_ball[:, 1] + 0.04
    view.vx = 0.3                    # reference speed 0.3, ball 0.2
    ref = np.zeros((N, 12))
    trunk = p_ball + [0.0, 0.0, R + 0.3]
    # Trunk rolled -0.03 rad, pitched 0.05 rad (nose down), yawed 0.1 rad
    # off a zero-yaw reference.
    state = _robot_state(trunk, np.tile(v_ball, (N, 1)),
                         rpy=(-0.03, 0.05, 0.1))
    # Stance: FR and HL; simulated forces 5 N off the WBIC's there
    # (3, 4, 0), and anything at the swing feet.
    contact = np.tile([1.0, 0.0, 0.0, 1.0], (N, 1))
    wbic = np.tile([0.0, 0.0, 40.0] * 4, (N, 1))
    sim = wbic + np.tile([3.0, 4.0, 0.0] * 4, (N, 1))
    sim[:, 3:9] += 100.0
    # No planned force: the planned torque is 0; tau_b_ref = (0, 1, 0) plus
    # a wave of period 0.25 s (its 0.25 s moving mean is zero).
    tau_ref = np.zeros((N, 3))
    tau_ref[:, 1] = 1.0 + 2.0 * np.sin(2 * np.pi * T / 0.25)
    fp = np.zeros((N, 3))
    fields = list(FootPlacementDiagnostics._fields)
    fp[:, fields.index("solves")] = np.arange(N) // 10 + 1
    fp[:, fields.index("heuristic_error")] = 2.0
    fp[:, fields.index("adjusted_error")] = np.where(T < 2.0, 0.5, 1.5)
    return {"robot_state": state, "ball_state": ball, "ball_path": path,
            "body_reference": ref, "contact": contact, "wbic_forces": wbic,
            "foot_forces": sim, "mpc_forces": np.zeros((N, 12)),
            "ball_torque_reference": tau_ref,
            "foot_placement_diagnostics": fp, **_timing_logs()}


def test_ball_figures():
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "metrics": {"settle_time": 1.0,
                                             "force_mse_window": 3.0}},
        name="ball")
    s = compute_summary(_result(scenario, _ball_log(scenario)))
    assert set(s) == set(SUMMARY_KEYS)
    assert s["on_ball"] is True
    assert s["ball_position_rmse_m"] == pytest.approx(0.05, abs=1e-12)
    assert s["ball_speed_rmse_mps"] == pytest.approx(0.1, abs=1e-12)
    assert s["ball_speed_max_mps"] == pytest.approx(0.2, abs=1e-12)
    assert s["robot_yaw_rmse_rad"] == pytest.approx(0.1, abs=1e-9)
    assert s["pitch_mean_rad"] == pytest.approx(0.05, abs=1e-9)
    assert s["roll_mean_rad"] == pytest.approx(-0.03, abs=1e-9)
    # Only stance feet, first 3 s: |(3, 4, 0)|^2.
    assert s["contact_force_mse_n2"] == pytest.approx(25.0, abs=1e-9)
    # Per component, all four legs, every sample of the first 3 s: the two
    # stance legs' errors (3, 4, 0) and the two swing legs' (103, 104, 100).
    assert s["contact_force_component_mse_n2"] == pytest.approx(
        (2 * (3**2 + 4**2) + 2 * (103**2 + 104**2 + 100**2)) / 12, abs=1e-9)
    # Raw: RMS of 1 + 2 sin over the settled samples, sqrt(1 + 2^2 / 2) up
    # to the sampling; smoothed: 1.
    wave = 1.0 + 2.0 * np.sin(2 * np.pi * T[T >= 1.0] / 0.25)
    assert s["ball_torque_rmse_nm"] == pytest.approx(
        np.sqrt(np.mean(wave**2)), abs=1e-12)
    assert s["ball_torque_rmse_nm"] == pytest.approx(np.sqrt(3.0), abs=3e-3)
    assert s["ball_torque_tracking_rmse_nm"] == pytest.approx(1.0, abs=1e-6)
    assert s["foothold_torque_error_heuristic_nm"] == pytest.approx(2.0)
    # 41 solves, 20 of them (t < 2 s) at 0.5 and 21 at 1.5.
    assert s["foothold_torque_error_adjusted_nm"] == pytest.approx(
        (20 * 0.5 + 21 * 1.5) / 41)
    for key in ("mean_forward_speed_mps", "velocity_rmse_mps",
                "height_rmse_m"):
        assert s[key] is None
    # No planned force: no planned torque to deliver a fraction of.
    assert s["ball_torque_delivered_fraction"] is None


def test_ball_torque_delivery_figures():
    """A level trunk riding the ball, its feet at the stand pose: the plan
    pushes every foot 2.5 N along x, the simulated feet 2 N along x and
    1 N along y, plus a wave of period 0.25 s along y (its 0.25 s mean is
    zero).  A force (fx, fy, 0) at height h above the ball's ground point
    puts (h fy, -h fx) on the ball (r x (-f)), so the planned torque is
    (0, -10 h) and the simulated one (4 h, -8 h): delivered fraction
    (80 h^2) / (100 h^2) = 0.8, delivery RMSE |(4 h, 2 h)| = h sqrt(20)."""
    R = 0.8
    scenario = scenario_from_data({
        "ball": {"radius": R}, "metrics": {"settle_time": 1.0}}, name="ball")
    log = _ball_log(scenario)
    p_ball = log["ball_state"][:, 4:7]
    log["robot_state"] = _robot_state(p_ball + [0.0, 0.0, R + 0.3],
                                      log["ball_state"][:, 10:13])
    # Trunk at 2 R + 0.3 over the ground point; feet (l2 + l3) cos 0.8
    # below it (hip -0.8, knee 1.6: thigh and shank at -0.8 and +0.8 rad).
    h = 2 * R + 0.3 - (robot.HIP_LINK_LENGTH
                       + robot.KNEE_LINK_LENGTH) * np.cos(0.8)
    log["mpc_forces"] = np.tile([2.5, 0.0, 0.0] * 4, (N, 1))
    sim = np.tile([2.0, 1.0, 0.0] * 4, (N, 1))
    sim[:, 1::3] += 3.0 * np.sin(2 * np.pi * T / 0.25)[:, None]
    log["foot_forces"] = sim
    s = compute_summary(_result(scenario, log))
    assert s["ball_torque_delivered_fraction"] == pytest.approx(0.8,
                                                                abs=1e-9)
    assert s["ball_torque_delivery_rmse_nm"] == pytest.approx(
        h * np.sqrt(20.0), abs=1e-9)


def test_estimation_figures():
    """The estimate's error against the plant, RMS over the run, its
    not-yet-estimated (NaN) samples left out: trunk position (0.03, 0.04,
    0) off for samples 10..199 and 0.12 m up from 200 on, velocity 0.2 m/s
    off; ball centre 2 cm off.  The other columns (joints, angular and
    ball velocities) are off by much more and must not count."""
    scenario = scenario_from_data({"ball": {"radius": 0.8}}, name="ball")
    log = _ball_log(scenario)
    est = log["robot_state"].copy()
    est[:200, 4:7] += [0.03, 0.04, 0.0]
    est[200:, 4:7] += [0.0, 0.0, 0.12]
    est[:, 22:25] += [0.0, 0.2, 0.0]
    est[:, 7:22] += 9.0           # joints, angular velocity
    est[:, 25:] += 9.0            # joint velocities
    est[:10] = np.nan
    ball = log["ball_state"].copy()
    ball[:, 4:7] += [0.0, 0.02, 0.0]
    ball[:, 7:10] += 3.0
    ball[:, 10:13] += 5.0
    ball[:5] = np.nan
    log.update(estimated_robot_state=est, estimated_ball_state=ball)
    s = compute_summary(_result(scenario, log))
    assert s["estimation_position_rmse_m"] == pytest.approx(
        np.sqrt((190 * 0.05**2 + 201 * 0.12**2) / 391), abs=1e-12)
    assert s["estimation_velocity_rmse_mps"] == pytest.approx(0.2,
                                                              abs=1e-12)
    assert s["ball_estimation_position_rmse_m"] == pytest.approx(0.02,
                                                                 abs=1e-12)


def test_a_fall_is_reported():
    scenario = scenario_from_data({"ball": {}}, name="ball")
    # The monitor's time, a sum of 0.01 s check periods, is written to the
    # microsecond.
    fall_time = sum([0.01] * 230)
    assert fall_time != 2.3
    s = compute_summary(_result(scenario, _ball_log(scenario), fell=True,
                                fall_time=fall_time,
                                reason="leg touched the ball"))
    assert s["fell"] is True and s["on_ball"] is False
    assert s["fall_time_s"] == 2.3
    assert s["fall_reason"] == "leg touched the ball"


def test_moving_mean_and_sustained_max():
    x = np.arange(10.0)
    t = 0.1 * np.arange(10)
    np.testing.assert_allclose(moving_mean(t, x, 0.3),
                               [0, 0.5, 1, 2, 3, 4, 5, 6, 7, 8])
    speed = np.where((T >= 1.0) & (T < 1.5), 0.9, 0.4)
    speed[(T >= 2.0) & (T <= 3.2)] = 0.6
    assert sustained_max(T, speed, 1.0) == pytest.approx(0.6)
    assert sustained_max(T[:50], speed[:50], 1.0) is None
