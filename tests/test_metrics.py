"""Every summary key of metrics.py on small synthetic logs whose answers are
known by hand: a robot trotting on flat ground along its heading with a
known velocity, yaw-rate and height error; a robot on a ball with a known
position, speed, yaw, pitch, contact-force and torque error; how much of
a known planned ball torque the simulated feet deliver; the estimator's
errors against the plant; the timing percentiles and failure counts from
diagnostics held over several log samples; and the helpers (moving mean,
sustained maximum).  The fixtures are irregular where a regular one would
hide a wrong reading: force errors that change from sample to sample and
at the window's last sample (mean against median, the window's end), a
planned torque that is not zero against tau_b,ref (the sign), simulated
torques whose power differs from their product with the plan (the
delivered fraction), plateaus of exactly and just under the sustained
maximum's window on an exact time grid."""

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
    # A cumulative count: `failures` only at the last sample.
    d[:, fields.index("failures")] = (np.arange(N) * failures) // (N - 1)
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
    # 0.3 m/s in the first half, 0.9 at its last sample (t = 2 s, the
    # first of the last half) and 0.5 after: the mean over the last half
    # is (0.9 + 200 * 0.5) / 201.
    along = np.where(T < 2.0, 0.3, speed)
    along[200] = 0.9
    v = along[:, None] * heading
    p = np.outer(T, speed * heading) + [0.0, 0.0, 0.3]
    ref = np.zeros((N, 12))
    view = BodyReference(ref.T)
    view.vx = v[:, 0] + 0.1         # velocity error of norm 0.1
    view.vy = v[:, 1]
    view.wz = 0.25                  # the trunk turns at 0.05: 0.2 rad/s off
    view.z = 0.32                   # 2 cm above the trunk
    log = {"robot_state": _robot_state(p, v, rpy=(0.0, 0.0, yaw),
                                       w=(0.0, 0.0, 0.05)),
           "body_reference": ref, **_timing_logs()}
    s = compute_summary(_result(scenario, log))
    assert set(s) == set(SUMMARY_KEYS)
    assert s["scenario"] == "flat"
    assert s["sim_time_s"] == pytest.approx(4.0)
    assert s["wall_time_s"] == pytest.approx(2.0)
    assert s["real_time_factor"] == pytest.approx(2.0)
    assert s["fell"] is False and s["fall_time_s"] is None
    assert T[200] == 2.0
    assert s["mean_forward_speed_mps"] == pytest.approx(
        (0.9 + 200 * speed) / 201, abs=1e-9)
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
    # A vertical velocity, which the ball's (horizontal) speed leaves out.
    ball[:, 12] = 0.15
    ball[:, 7:10] = [0.0, v_ball[0] / R, 0.0]
    path = np.zeros((N, 4))
    view = BallPath(path.T)
    view.x = p_ball[:, 0] + 0.03     # 5 cm from the ball: (0.03, 0.04)
    view.y = p_ball[:, 1] + 0.04
    view.vx = 0.3                    # reference speed 0.3, ball 0.2
    ref = np.zeros((N, 12))
    trunk = p_ball + [0.0, 0.0, R + 0.3]
    # Trunk rolled -0.03 rad, pitched 0.05 rad (nose down), yawed 0.35
    # rad, 0.1 off a 0.25 rad reference.
    BodyReference(ref.T).yaw = 0.25
    state = _robot_state(trunk, np.tile(v_ball, (N, 1)),
                         rpy=(-0.03, 0.05, 0.35))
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
    # A yaw torque, which the (xy) torque figures leave out.
    tau_ref[:, 2] = 0.7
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


def _trailing_mean(x, samples):
    """The trailing mean of x (N, ...) over the last `samples` samples,
    fewer at the start: a loop, not metrics.moving_mean's cumulative
    sums."""
    return np.array([np.mean(x[max(0, k - samples + 1):k + 1], axis=0)
                     for k in range(len(x))])


def test_ball_torque_delivery_figures():
    """A level trunk riding the ball, its feet at the stand pose: the plan
    pushes every foot 2.5 N along x, the simulated feet 2 N along x and
    1.5 N along y until 2.5 s and then 1.5 N and 0.375 N, plus a wave of
    period 0.25 s along y (its 0.25 s mean is zero).  A force (fx, fy, 0)
    at height h above the ball's ground point puts (h fy, -h fx) on the
    ball (r x (-f)), so the planned torque is (0, -10 h) and the simulated
    one (6 h, -8 h), then (1.5 h, -6 h): before the step the delivered
    fraction is 80 h^2 / 100 h^2 = 0.8 (not |sim|^2 / |plan|^2 = 1) and
    after it 60 / 100 = 0.6; over the settled samples' 0.25 s means the
    least-squares gain and the RMS of the difference, by a loop."""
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
    step = T >= 2.5
    sim = np.tile([2.0, 1.5, 0.0] * 4, (N, 1))
    sim[step] = np.tile([1.5, 0.375, 0.0] * 4, (step.sum(), 1))
    sim[:, 1::3] += 3.0 * np.sin(2 * np.pi * T / 0.25)[:, None]
    log["foot_forces"] = sim
    s = compute_summary(_result(scenario, log))
    # A thousandth of the forces: the same fraction (the planned torque's
    # power far below 1).
    small = dict(log, mpc_forces=log["mpc_forces"] / 1000,
                 foot_forces=sim / 1000)
    assert compute_summary(_result(scenario, small))[
        "ball_torque_delivered_fraction"] == pytest.approx(
            s["ball_torque_delivered_fraction"], rel=1e-9)
    planned = np.tile([0.0, -10 * h], (N, 1))
    simulated = np.where(step[:, None], [1.5 * h, -6 * h], [6 * h, -8 * h])
    # The wave's 0.25 s mean is zero: the simulated means are the steps'.
    mean = _trailing_mean(simulated, 25)[T >= 1.0]
    fraction = (np.sum(mean[:, 1] * -10 * h)) / (np.sum(T >= 1.0)
                                                 * 100 * h**2)
    assert s["ball_torque_delivered_fraction"] == pytest.approx(
        fraction, abs=1e-9)
    # Half the settled samples before the step, half (less the ramp)
    # after: between 0.6 and 0.8.
    assert 0.68 < fraction < 0.72
    assert s["ball_torque_delivery_rmse_nm"] == pytest.approx(
        np.sqrt(np.mean(np.sum((mean - planned[T >= 1.0])**2, axis=1))),
        abs=1e-9)
    assert s["ball_torque_delivery_rmse_nm"] > h * np.sqrt(40.0) * 0.7
    # Against tau_b,ref = (0, 1 + 2 sin(2 pi t / 0.25)): the planned
    # torque's error (0, -10 h - 1 - 2 sin), whose 0.25 s mean is
    # (0, -10 h - 1).
    wave = 1.0 + 2.0 * np.sin(2 * np.pi * T[T >= 1.0] / 0.25)
    assert s["ball_torque_rmse_nm"] == pytest.approx(
        np.sqrt(np.mean((10 * h + wave)**2)), abs=1e-9)
    assert s["ball_torque_tracking_rmse_nm"] == pytest.approx(
        10 * h + 1.0, abs=1e-6)


def test_torque_tracking_takes_the_quarter_second_mean():
    """tau_b,ref steps from 1 to 4 N m at 2.5 s on a zero plan: the 0.25 s
    trailing mean ramps over 25 samples, a longer mean would over more;
    the tracking RMSE is that of the ramped step."""
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "metrics": {"settle_time": 1.0}},
        name="ball")
    log = _ball_log(scenario)
    tau_ref = np.zeros((N, 3))
    tau_ref[:, 0] = np.where(T >= 2.5, 4.0, 1.0)
    log["ball_torque_reference"] = tau_ref
    s = compute_summary(_result(scenario, log))
    ramped = _trailing_mean(tau_ref[:, 0], 25)[T >= 1.0]
    assert s["ball_torque_tracking_rmse_nm"] == pytest.approx(
        np.sqrt(np.mean(ramped**2)), abs=1e-9)
    assert s["ball_torque_tracking_rmse_nm"] != pytest.approx(
        np.sqrt(np.mean(_trailing_mean(tau_ref[:, 0], 125)[T >= 1.0]**2)),
        abs=1e-3)


def test_contact_force_mse_is_the_mean_over_its_window():
    """Irregular stance errors (FR (a_k, 0, 0) with a_k = 7 k mod 11, HL
    (0, b_k, 0) with b_k 9 every third sample and 2 otherwise), 40 N at
    the window's last sample (t = 3 s, which counts) and 100 N after it
    (which does not): the stance MSE is the mean (not the median) of the
    squared errors over t <= 3 s, the paper's reading the mean over all
    twelve components, swing legs' 100 N included."""
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "metrics": {"settle_time": 1.0,
                                             "force_mse_window": 3.0}},
        name="ball")
    log = _ball_log(scenario)
    a = (7 * np.arange(N)) % 11
    b = np.where(np.arange(N) % 3 == 0, 9.0, 2.0)
    a[300], b[300] = 40.0, 0.0
    a[301:], b[301:] = 100.0, 100.0
    sim = log["wbic_forces"].copy()
    sim[:, 0] += a
    sim[:, 10] += b
    sim[:, 3:9] += 100.0
    log["foot_forces"] = sim
    s = compute_summary(_result(scenario, log))
    assert T[300] == 3.0
    squares = sum(float(a[k])**2 + float(b[k])**2 for k in range(301))
    assert s["contact_force_mse_n2"] == pytest.approx(squares / 602,
                                                      abs=1e-9)
    # Far from the median of the squared errors, and from the window
    # without its last sample.
    both = np.concatenate([a[:301]**2, b[:301]**2])
    assert abs(np.median(both) - squares / 602) > 5.0
    assert abs((squares - 1600) / 600 - squares / 602) > 1.0
    assert s["contact_force_component_mse_n2"] == pytest.approx(
        (squares + 301 * 6 * 100.0**2) / (12 * 301), abs=1e-9)


def test_estimation_figures():
    """The estimate's error against the plant, RMS over the run, its
    not-yet-estimated (NaN) samples left out: trunk position (0.03, 0.04,
    0) off for samples 10..199 and 0.12 m up from 200 on, velocity (0.12,
    0.16, 0) m/s off (0.2); ball centre (1.2, 1.6, 0) cm off (2 cm).  The
    other columns (orientations, joints, angular and ball velocities) are
    off by much more and must not count."""
    scenario = scenario_from_data({"ball": {"radius": 0.8}}, name="ball")
    log = _ball_log(scenario)
    est = log["robot_state"].copy()
    est[:200, 4:7] += [0.03, 0.04, 0.0]
    est[200:, 4:7] += [0.0, 0.0, 0.12]
    est[:, 22:25] += [0.12, 0.16, 0.0]
    est[:, :4] += 0.5             # the orientation
    est[:, 7:22] += 9.0           # joints, angular velocity
    est[:, 25:] += 9.0            # joint velocities
    est[:10] = np.nan
    ball = log["ball_state"].copy()
    ball[:, 4:7] += [0.012, 0.016, 0.0]
    ball[:, :4] += 0.5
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
    # No top speed for a run that fell (the same log held gives 0.2 m/s,
    # test_ball_figures); the other figures stay.
    assert s["ball_speed_max_mps"] is None
    assert s["ball_speed_rmse_mps"] == pytest.approx(0.1, abs=1e-12)


def test_moving_mean_and_sustained_max():
    x = np.arange(10.0)
    t = 0.1 * np.arange(10)
    np.testing.assert_allclose(moving_mean(t, x, 0.3),
                               [0, 0.5, 1, 2, 3, 4, 5, 6, 7, 8])
    speed = np.where((T >= 1.0) & (T < 1.5), 0.9, 0.4)
    speed[(T >= 2.0) & (T <= 3.2)] = 0.6
    assert sustained_max(T, speed, 1.0) == pytest.approx(0.6)
    assert sustained_max(T[:50], speed[:50], 1.0) is None


# An exact time grid (1/8 s): a plateau of 9 samples spans exactly 1 s.
EIGHTHS = np.arange(48) / 8.0


def plateaus(*spans, background=0.2):
    """Speeds on EIGHTHS: background, and each (first sample, samples,
    value)."""
    x = np.full(EIGHTHS.size, background)
    for first, samples, value in spans:
        x[first:first + samples] = value
    return x


def test_sustained_max_holds_for_exactly_the_window():
    """A plateau of exactly 1 s (9 samples, 0 to 1 s inclusive) counts; a
    higher one of 0.875 s (8 samples) does not, nor one cut off by the
    log's end."""
    x = plateaus((5, 9, 0.9), (20, 8, 1.2), (43, 5, 2.0))
    assert sustained_max(EIGHTHS, x, 1.0) == 0.9
    # One sample fewer: the 0.9 plateau no longer counts.
    x = plateaus((5, 8, 0.9), (20, 8, 1.2), (30, 7, 0.5))
    assert sustained_max(EIGHTHS, x, 1.0) == 0.2
    # Ending at the log's last sample, exactly 1 s long: counts.
    x = plateaus((39, 9, 0.7), (10, 8, 1.5))
    assert sustained_max(EIGHTHS, x, 1.0) == 0.7
    # A 2 s window: only the 17-sample plateau.
    x = plateaus((2, 17, 0.45), (25, 16, 0.8))
    assert sustained_max(EIGHTHS, x, 2.0) == 0.45
    assert sustained_max(EIGHTHS, x, 1.0) == 0.8


def test_sustained_max_needs_a_log_as_long_as_the_window():
    x = plateaus((0, 9, 0.3), background=0.6)
    assert sustained_max(EIGHTHS[:9], x[:9], 1.0) == 0.3
    # A log that starts later: its span, not its end time, counts.
    assert sustained_max(EIGHTHS[:9] + 10.0, x[:9], 1.0) == 0.3
    assert sustained_max(EIGHTHS[:8] + 0.5, x[:8], 1.0) is None
    # Held for no time at all: the maximum.
    assert sustained_max(EIGHTHS, plateaus((7, 1, 3.0)), 0.0) == 3.0
    assert sustained_max(EIGHTHS, plateaus((0, 1, 3.0)), 0.0) == 3.0
    assert sustained_max(EIGHTHS[:8], x[:8], 1.0) is None
    assert sustained_max(EIGHTHS[:0], x[:0], 1.0) is None


def test_top_speed_is_held_for_one_second():
    """The ball at 0.35 m/s, then 0.5 m/s for 1.5 s, then 0.3 m/s: the
    summary's top speed (SUSTAINED_WINDOW, 1 s) is 0.5; held for 2 s it
    would be 0.35."""
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "metrics": {"settle_time": 1.0}},
        name="ball")
    log = _ball_log(scenario)
    speed = np.where(T < 0.6, 0.35, np.where(T < 2.1, 0.5, 0.3))
    log["ball_state"][:, 10] = speed
    s = compute_summary(_result(scenario, log))
    assert s["ball_speed_max_mps"] == pytest.approx(0.5)
    assert sustained_max(T, speed, 2.0) == pytest.approx(0.35)


def test_helpers_at_their_edges():
    """Angles wrapped to [-pi, pi); pitch at +-pi/2 when rounding puts
    R[2, 0] just past -+1; events of an empty or one-sample log; moving
    means of two samples, of a window shorter than a sample and of a log
    not starting at 0."""
    from drake_ballbot.run.metrics import _rpy, unique_events, wrap_angle
    np.testing.assert_allclose(wrap_angle([3.5, -3.5, 7.0, 0.2]),
                               [3.5 - 2 * np.pi, 2 * np.pi - 3.5,
                                7.0 - 2 * np.pi, 0.2])
    past = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0],
                     [-1.0 - 1e-12, 0.0, 0.0]])
    assert _rpy(past)[1] == pytest.approx(np.pi / 2)
    assert _rpy(-past)[1] == pytest.approx(-np.pi / 2)
    fields = ["solves", "value"]
    assert unique_events(np.zeros((0, 2)), "solves", "value",
                         fields).shape == (0,)
    # No event at all: no percentile.
    from drake_ballbot.run.metrics import _timing_figures
    none = np.zeros((5, 3))
    assert _timing_figures(none, ["solves", "value", "failures"], "solves",
                           "value", "mpc_solve_ms") == {
        "mpc_solve_ms_p50": None, "mpc_solve_ms_p95": None,
        "mpc_failures": 0}
    one = np.array([[1.0, 4.5]])
    np.testing.assert_array_equal(unique_events(one, "solves", "value",
                                                fields), [4.5])
    t = 5.0 + 0.1 * np.arange(6)
    x = np.array([1.0, 3.0, 2.0, 6.0, 4.0, 0.0])
    np.testing.assert_allclose(moving_mean(t[:2], x[:2], 0.2), [1.0, 2.0])
    np.testing.assert_allclose(moving_mean(t, x, 0.2),
                               [1.0, 2.0, 2.5, 4.0, 5.0, 2.0])
    np.testing.assert_allclose(moving_mean(t, x, 0.04), x)
    np.testing.assert_allclose(moving_mean(t[:1], x[:1], 0.2), [1.0])


def test_times_rounded_and_a_zero_wall_time():
    """sim_time_s and fall_time_s to the microsecond, wall_time_s to the
    millisecond; no real-time factor for a zero wall time."""
    scenario = scenario_from_data({"ball": {}}, name="ball")
    result = _result(scenario, _ball_log(scenario), fell=True,
                     fall_time=2.3000004, wall_time=1.23456)
    result.sim_time = 4.0000004
    s = compute_summary(result)
    assert (s["sim_time_s"], s["fall_time_s"], s["wall_time_s"]) == (
        4.0, 2.3, 1.235)
    assert all(type(s[k]) is float
               for k in ("sim_time_s", "fall_time_s", "wall_time_s"))
    assert s["real_time_factor"] == pytest.approx(4.0000004 / 1.23456)
    assert compute_summary(_result(scenario, _ball_log(scenario),
                                   wall_time=0.5))["real_time_factor"] == (
        pytest.approx(8.0))
    assert compute_summary(_result(scenario, _ball_log(scenario),
                                   wall_time=0.0))["real_time_factor"] is None


def test_flat_height_without_a_body_reference():
    """The stand controller logs no body reference: the height error is
    against the trunk's first height (0.29 m; 0.3 until 1 s, 0.33 after)."""
    scenario = scenario_from_data({"metrics": {"settle_time": 1.0}},
                                  name="flat")
    z = np.where(T < 1.0, 0.3, 0.33)
    z[0] = 0.29
    p = np.column_stack([np.zeros(N), np.zeros(N), z])
    s = compute_summary(_result(scenario, {
        "robot_state": _robot_state(p, np.zeros((N, 3))),
        **_timing_logs()}))
    assert s["height_rmse_m"] == pytest.approx(0.04, abs=1e-12)
    assert s["mean_forward_speed_mps"] is None


def test_ball_figures_of_a_run_shorter_than_its_settling_time():
    """Nothing settled: no tracking figure, no pitch or roll; no stance
    sample: no force MSE; no foot placement solve: no foothold figure."""
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "metrics": {"settle_time": 5.0}},
        name="ball")
    log = _ball_log(scenario)
    log["contact"] = np.zeros((N, 4))
    s = compute_summary(_result(scenario, log))
    assert s["contact_force_mse_n2"] is None
    # A log without the contact schedule, or without the plan's forces:
    # no force or torque figure.
    for key, figures in (("contact", ("contact_force_mse_n2",
                                      "contact_force_component_mse_n2")),
                         ("mpc_forces", ("ball_torque_rmse_nm",
                                         "ball_torque_tracking_rmse_nm"))):
        less = {k: v for k, v in log.items() if k != key}
        s = compute_summary(_result(scenario, less))
        assert [s[f] for f in figures] == [None, None], key
    log["foot_placement_diagnostics"][:, list(
        FootPlacementDiagnostics._fields).index("solves")] = 0.0
    s = compute_summary(_result(scenario, log))
    for key in ("pitch_mean_rad", "roll_mean_rad", "ball_position_rmse_m",
                "contact_force_mse_n2",
                "foothold_torque_error_heuristic_nm",
                "foothold_torque_error_adjusted_nm"):
        assert s[key] is None, key
    # The paper's reading counts every sample, stance or not.
    assert s["contact_force_component_mse_n2"] is not None


def test_ball_torque_is_about_the_balls_ground_point():
    """r x (-f) summed over the feet, r from the ground point under the
    ball's centre (its centre less R, not the centre): forces with a
    vertical part on a ball off the origin, against a loop over the
    feet."""
    from drake_ballbot.run.metrics import ball_torque, feet_positions
    R = 0.8
    scenario = scenario_from_data({"ball": {"radius": R}}, name="ball")
    log = _ball_log(scenario)
    log["ball_state"][:, 4:6] += [0.4, -0.3]
    rng = np.random.default_rng(2)
    log["mpc_forces"] = rng.normal(0.0, 10.0, size=(N, 12)) + [0, 0, 40] * 4
    tau = ball_torque(log, R, "mpc_forces")
    feet = feet_positions(log["robot_state"])
    for k in (0, 137, 400):
        ground = log["ball_state"][k, 4:7] - [0.0, 0.0, R]
        expected = np.zeros(3)
        for foot in range(4):
            r = feet[k, foot] - ground
            f = log["mpc_forces"][k, 3 * foot:3 * foot + 3]
            expected += [r[1] * -f[2] - r[2] * -f[1],
                         r[2] * -f[0] - r[0] * -f[2],
                         r[0] * -f[1] - r[1] * -f[0]]
        np.testing.assert_allclose(tau[k], expected, atol=1e-9)
    # The simulated forces by name, the plan by default.
    log["foot_forces"] = -log["mpc_forces"]
    np.testing.assert_allclose(ball_torque(log, R, "foot_forces"), -tau)
    np.testing.assert_allclose(ball_torque(log, R), tau)


def test_a_fall_before_the_path_starts_is_a_fall_standing_on_the_ball():
    scenario = scenario_from_data({
        "ball": {"radius": 0.8}, "reference": {"kind": "circle",
                                               "start_time": 1.3},
        "metrics": {"settle_time": 1.0}}, name="ball")
    log = _ball_log(scenario)
    standing = compute_summary(_result(scenario, log, fell=True,
                                       fall_time=1.29, reason="roll"))
    rolling = compute_summary(_result(scenario, log, fell=True,
                                      fall_time=1.31, reason="roll"))
    held = compute_summary(_result(scenario, log))
    assert standing["path_start_s"] == 1.3
    assert standing["fell_before_path"] is True
    assert rolling["fell_before_path"] is False
    assert held["fell_before_path"] is False
    # A hold has no path.
    hold = scenario_from_data({"ball": {"radius": 0.8}}, name="ball")
    still = compute_summary(_result(hold, _ball_log(hold), fell=True,
                                    fall_time=0.5, reason="roll"))
    assert still["path_start_s"] is None
    assert still["fell_before_path"] is None


def test_forward_speed_over_the_last_half_of_an_odd_log():
    """A log of 399 steps (to 3.99 s): its last half starts at 1.995 s, so
    the sample at 1.99 s (0.9 m/s) is not in it, those from 2 s on (0.5
    m/s) are."""
    scenario = scenario_from_data({"metrics": {"settle_time": 1.0}},
                                  name="flat")
    along = np.where(T < 2.0, 0.3, 0.5)
    along[199] = 0.9
    v = along[:, None] * [1.0, 0.0, 0.0]
    p = np.column_stack([np.cumsum(along) * DT, np.zeros(N),
                         np.full(N, 0.3)])
    log = {"robot_state": _robot_state(p, v)[:400],
           "body_reference": np.zeros((400, 12))}
    result = _result(scenario, log)
    result.log["time"] = T[:400]
    assert T[199] == pytest.approx(1.99) and T[399] == pytest.approx(3.99)
    s = compute_summary(result)
    assert s["mean_forward_speed_mps"] == pytest.approx(0.5, abs=1e-12)
