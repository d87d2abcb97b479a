"""State estimation (drake_ballbot/estimation/).

The estimator runs on a synthetic trajectory with the ball rolling at
0.3 m/s (tests/synthetic_rolling.py: exact rolling kinematics, a trotting
robot riding the ball, played through the IMU, encoders and tracker at
their default noise): with the moving support it recovers the trunk's
velocity within 0.04 m/s RMS; the same filter taking the feet as fixed is
wrong by about twice the ball's speed (> 0.4 m/s).  The ball's centre,
velocity and spin come out of the tracker and the legs, also with half the
tracker's frames lost.  The orientation filter integrates the gyro,
corrects a wrong tilt from the accelerometer and learns a roll/pitch gyro
bias; on a trunk that accelerates, the accelerometer less the trunk's
acceleration (even a noisy estimate of it) finds the tilt that the at-rest
reference misses; on flat ground the trunk filter holds a standing robot
still.  On a loaded soft ball (the feet sunk into it, the centre below R)
the filter that knows the dimples finds the trunk where the rigid sphere's
would put it several centimetres off; the dimples follow the schedule's
load with the contact's lag; feet that slide back in stance read as a
trunk moving forward unless the filter has their creep in its state."""

import dataclasses as dc

import numpy as np
import pytest
from synthetic_rolling import RollingTrot, run_estimator

from drake_ballbot.core import robot
from drake_ballbot.core.rotations import (
    exp_so3,
    log_so3,
    quaternion_to_rotation,
    skew,
)
from drake_ballbot.estimation.estimator import StateEstimator, feet_relative
from drake_ballbot.estimation.orientation_filter import (
    motion_tilt_correction,
    orientation_step,
    tilt_from_accelerometer,
)
from drake_ballbot.estimation.sinkage import FootSinkage, sinkage_step
from drake_ballbot.estimation.trunk_filter import (
    CREEP,
    NX_BALL,
    NX_FLAT,
    NX_SOFT,
    P_C,
    V_B,
    Support,
    TrunkNoise,
    foot_rolling,
    initial_covariance,
    stance_trust,
    surface_velocity,
    tracker_update,
    trunk_step,
)
from drake_ballbot.scenario import EstimationConfig

from oracles.robot import rpy_to_rotation

DURATION = 1.6
SETTLED = 0.5   # s: the estimate starts at rest while the robot moves


def _rms_norm(error):
    return float(np.sqrt(np.mean(np.sum(error**2, axis=1))))


@pytest.fixture(scope="module")
def rolling():
    return RollingTrot()


@pytest.fixture(scope="module")
def moving_run(rolling):
    return run_estimator(rolling, duration=DURATION, moving_support=True)


def test_moving_support_recovers_trunk_velocity_fixed_feet_do_not(
        rolling, moving_run):
    t, x, x_hat, _, _ = moving_run
    late = t >= SETTLED
    moving = _rms_norm((x_hat - x)[late][:, 22:25])
    t, x, x_hat, _, _ = run_estimator(rolling, duration=DURATION,
                                      moving_support=False)
    fixed_error = (x_hat - x)[late][:, 22:25]
    fixed = _rms_norm(fixed_error)
    assert moving < 0.04
    assert fixed > 0.4
    # Fixed feet read the trunk as moving backwards: the feet ride forward
    # at about twice the ball's speed at the apex.
    assert np.mean(fixed_error[:, 0]) < -0.4
    print(f"trunk velocity RMS error: moving support {moving:.4f} m/s, "
          f"fixed feet {fixed:.4f} m/s")


def test_trunk_position_tracks_the_ball(moving_run):
    t, x, x_hat, _, _ = moving_run
    late = t >= SETTLED
    assert _rms_norm((x_hat - x)[late][:, 4:7]) < 0.01


def test_ball_estimate_from_tracker_and_legs(moving_run):
    t, _, _, b, b_hat = moving_run
    late = t >= SETTLED
    error = (b_hat - b)[late]
    assert _rms_norm(error[:, 4:7]) < 0.003          # centre (m)
    assert _rms_norm(error[:, 10:13]) < 0.06         # velocity (m/s)
    assert _rms_norm(error[:, 7:10]) < 0.08          # spin (rad/s)


def test_ball_estimate_predicts_through_dropped_frames(rolling):
    t, _, x_hat, b, b_hat = run_estimator(rolling, duration=DURATION,
                                          dropout_rate=0.5)
    late = t >= SETTLED
    assert _rms_norm((b_hat - b)[late][:, 4:7]) < 0.005
    assert _rms_norm((b_hat - b)[late][:, 10:13]) < 0.08


def test_surface_velocity_of_a_rolling_ball():
    p_WC = np.array([0.2, -0.1, 1.0])
    v_WC = np.array([0.3, -0.2, 0.0])
    points = np.array([[0.2, -0.1, 2.02], [0.4, 0.0, 1.9]])
    v, dv_dp, dv_dpc, dv_dvc = surface_velocity(points, p_WC, v_WC, 0.1)
    w = np.array([0.2, 0.3, 0.1])   # z x v / R + w_z z
    np.testing.assert_allclose(v, np.cross(w, points - [0.2, -0.1, 0.0]))
    # At the apex a point moves at about twice the centre's speed.
    np.testing.assert_allclose(v[0, :2], 2.02 * v_WC[:2])
    h = 1e-7
    for k in range(3):
        e = np.eye(3)[k] * h
        for jac, args in ((dv_dp, (points + e, p_WC, v_WC)),
                          (dv_dpc, (points, p_WC + e * [1, 1, 0], v_WC)),
                          (dv_dvc, (points, p_WC, v_WC + e))):
            numeric = (surface_velocity(*args, 0.1)[0] - v) / h
            np.testing.assert_allclose(jac[:, :, k] * (
                0.0 if jac is dv_dpc and k == 2 else 1.0), numeric,
                atol=1e-5)


def test_stance_trust_ramps_as_mit():
    np.testing.assert_allclose(
        stance_trust([1, 1, 1, 0], [0.1, 0.5, 0.9, 0.5]), [0.5, 1, 0.5, 0])


def test_orientation_filter_integrates_the_gyro():
    R = np.eye(3)
    w_B = np.array([0.3, -0.2, 0.5])
    for _ in range(500):
        # Pure integration: no accelerometer correction, no bias.
        R, _, _ = orientation_step(R, np.zeros(3), w_B, np.zeros(3), 0.002,
                                   tilt_gain=0.0, bias_gain=0.0)
    np.testing.assert_allclose(R, exp_so3(w_B * 1.0), atol=1e-9)


def test_orientation_filter_corrects_tilt_and_learns_gyro_bias():
    R_true = rpy_to_rotation([0.05, -0.1, 0.3])
    f_B = R_true.T @ [0.0, 0.0, 9.81]
    # Starts 0.1 rad off in roll; the gyro (at rest) reads a bias.
    R = R_true @ exp_so3([0.1, 0.0, 0.0])
    bias_true = np.array([0.01, -0.01, 0.0])
    bias = np.zeros(3)
    for _ in range(int(60 / 0.002)):
        R, bias, _ = orientation_step(R, bias, bias_true, f_B, 0.002,
                                      tilt_gain=0.5, bias_gain=0.05)
    tilt_error = log_so3(R @ R_true.T)
    assert np.linalg.norm(tilt_error[:2]) < 0.005
    np.testing.assert_allclose(bias[:2], bias_true[:2], atol=0.001)


def _tilt_after(correction_of, R_true, seconds=30.0, dt=0.002):
    """The tilt error left (rad) after running the filter on a still
    trunk orientation R_true (gyro at zero, no bias), correction_of(R, k)
    giving the tilt error it corrects at step k."""
    R = R_true @ exp_so3([0.05, -0.05, 0.0])
    bias = np.zeros(3)
    for k in range(int(seconds / dt)):
        R, bias, _ = orientation_step(
            R, bias, np.zeros(3), np.zeros(3), dt, tilt_gain=0.5,
            bias_gain=0.05, correction=correction_of(R, k))
    return np.linalg.norm(log_so3(R @ R_true.T)[:2])


def test_motion_tilt_reference_finds_the_tilt_of_an_accelerating_trunk():
    """A trunk pushed forward at 1.5 m/s^2: the at-rest reference takes
    the push for a tilt (atan(1.5 / g) = 0.15 rad); the accelerometer less
    the trunk's acceleration finds the tilt, also when that acceleration
    is known only to +- 3 m/s^2 per tick (the rate of a velocity
    estimate), since the correction is linear in it."""
    from drake_ballbot.estimation.orientation_filter import (
        gravity_tilt_correction,
    )
    R_true = rpy_to_rotation([0.03, -0.04, 0.2])
    a_WB = np.array([1.5, 0.0, 0.0])
    f_B = R_true.T @ (a_WB + [0.0, 0.0, 9.81])
    at_rest = _tilt_after(lambda R, k: gravity_tilt_correction(R, f_B),
                          R_true)
    assert at_rest > 0.1
    exact = _tilt_after(lambda R, k: motion_tilt_correction(R, f_B, a_WB),
                        R_true)
    assert exact < 0.002
    rng = np.random.default_rng(3)
    noisy = _tilt_after(lambda R, k: motion_tilt_correction(
        R, f_B, a_WB + rng.normal(0.0, 3.0, 3)), R_true)
    assert noisy < 0.01


def test_tilt_from_accelerometer():
    R_true = rpy_to_rotation([0.2, -0.3, 0.4])
    R = tilt_from_accelerometer(R_true.T @ [0, 0, 9.81], yaw=0.4)
    np.testing.assert_allclose(R, R_true, atol=1e-12)


def test_flat_ground_standing_robot_stays_put():
    rng = np.random.default_rng(0)
    q_joints = np.tile(robot.STAND_JOINT_ANGLES, 4)
    r_WF, _ = feet_relative(np.eye(3), q_joints, np.zeros(12), np.zeros(3))
    p_WB = np.array([0.0, 0.0, robot.FOOT_RADIUS - r_WF[:, 2].mean()])
    noise = TrunkNoise()
    x = np.concatenate([p_WB + [0.02, 0.0, 0.01], [0.1, 0.0, 0.0],
                        (p_WB + r_WF).ravel()])
    P = initial_covariance(noise, NX_FLAT)
    support = Support(foot_radius=robot.FOOT_RADIUS)
    for _ in range(1000):
        x, P = trunk_step(x, P, dt=0.002, a_W=rng.normal(0, 0.005, 3),
                          r_WF=r_WF + rng.normal(0, 1e-4, (4, 3)),
                          rdot_WF=rng.normal(0, 0.01, (4, 3)),
                          contact=np.ones(4), trust=np.ones(4),
                          support=support, noise=noise)
    assert abs(x[2] - p_WB[2]) < 0.002       # height from the feet
    assert np.linalg.norm(x[3:6]) < 0.01     # at rest


def test_estimator_before_and_at_its_first_readings():
    config = EstimationConfig(kind="estimator")
    guess = np.zeros(37)
    guess[0] = 1.0
    guess[4:7] = [0.0, 0.0, 0.5]
    estimator = StateEstimator(config, period=0.002, guess_robot_state=guess,
                               initial_yaw=0.3)
    context = estimator.CreateDefaultContext()
    # Before any reading: the guess (what the controller's initialization
    # sees).
    np.testing.assert_array_equal(
        estimator.GetOutputPort("robot_state").Eval(context), guess)
    R_true = rpy_to_rotation([0.05, 0.02, 0.3])
    q_joints = np.tile(robot.STAND_JOINT_ANGLES, 4)
    estimator.GetInputPort("imu").FixValue(
        context, np.concatenate([np.zeros(3), R_true.T @ [0, 0, 9.81]]))
    estimator.GetInputPort("joints").FixValue(
        context, np.concatenate([q_joints, np.zeros(12)]))
    estimator.ExecuteInitializationEvents(context)
    state = estimator.GetOutputPort("robot_state").Eval(context)
    np.testing.assert_allclose(state[7:19], q_joints)
    np.testing.assert_allclose(quaternion_to_rotation(state[:4]), R_true,
                               atol=1e-9)
    # Feet on the ground: the trunk at its stance height.
    r_WF, _ = feet_relative(R_true, q_joints, np.zeros(12), np.zeros(3))
    assert state[6] == pytest.approx(robot.FOOT_RADIUS - r_WF[:, 2].mean())


def test_estimator_config_fixed_feet_changes_only_the_support():
    config = dc.replace(EstimationConfig(), moving_support=False)
    estimator = StateEstimator(config, period=0.002, ball_radius=1.0,
                               guess_robot_state=np.eye(1, 37).ravel(),
                               guess_ball_state=np.eye(1, 13).ravel())
    support = estimator._support(type("Spin", (), {"w_z": 0.2})())
    assert support.has_ball and not support.moving


# The 65 cm yoga ball at 1600 Pa under the standing robot: its centre 3 cm
# low, each foot 3.7 cm deep (kinds.loaded_radii).
YOGA_R, YOGA_CENTRE, YOGA_DEPTH = 0.325, 0.295, 0.037


def _standing_on_loaded_ball():
    """(p_WB, r_WF, p_WC): a level trunk whose feet, under their hips, are
    sunk YOGA_DEPTH into the ball."""
    q_joints = np.tile(robot.STAND_JOINT_ANGLES, 4)
    r_WF, _ = feet_relative(np.eye(3), q_joints, np.zeros(12), np.zeros(3))
    p_WC = np.array([0.0, 0.0, YOGA_CENTRE])
    reach = YOGA_R + robot.FOOT_RADIUS - YOGA_DEPTH
    p_WF = r_WF - r_WF.mean(axis=0)
    d_sq = np.sum(p_WF[:, :2]**2, axis=1)
    p_WF[:, 2] = YOGA_CENTRE + np.sqrt(reach**2 - d_sq)
    p_WB = np.mean(p_WF - r_WF, axis=0)
    return p_WB, p_WF - p_WB, p_WC


def _filter_standing_robot(depth, steps=1500):
    """The trunk filter on a robot standing still on the loaded ball
    (measured exactly but for small noise), the tracker's frames every
    10 ms; starts 2 cm off.  Returns (estimated, true trunk position)."""
    rng = np.random.default_rng(1)
    p_WB, r_WF, p_WC = _standing_on_loaded_ball()
    noise = TrunkNoise()
    x = np.concatenate([p_WB + [0.01, -0.01, 0.02], np.zeros(3),
                        (p_WB + r_WF).ravel(), p_WC, np.zeros(3)])
    P = initial_covariance(noise, NX_BALL)
    support = Support(foot_radius=robot.FOOT_RADIUS, has_ball=True,
                      radius=YOGA_R, depth=depth,
                      sink_rate=None if depth is None else np.zeros(4))
    for k in range(steps):
        x, P = trunk_step(x, P, dt=0.002, a_W=rng.normal(0, 0.005, 3),
                          r_WF=r_WF + rng.normal(0, 1e-4, (4, 3)),
                          rdot_WF=rng.normal(0, 0.01, (4, 3)),
                          contact=np.ones(4), trust=np.ones(4),
                          support=support, noise=noise)
        if k % 5 == 0:
            x, P = tracker_update(x, P, p_WC + rng.normal(0, 1e-3, 3), 0.0,
                                  noise)
    return x, p_WB


def test_loaded_ball_filter_finds_the_trunk_the_rigid_sphere_misses():
    x, p_WB = _filter_standing_robot(np.full(4, YOGA_DEPTH))
    assert np.linalg.norm(x[:3] - p_WB) < 0.003
    np.testing.assert_allclose(x[P_C], [0.0, 0.0, YOGA_CENTRE], atol=0.002)
    # The rigid sphere stands the feet 3.7 cm too far out: the trunk
    # reads high by about that much along the feet's normals.
    x_rigid, _ = _filter_standing_robot(None)
    assert x_rigid[2] - p_WB[2] > 0.025
    print(f"trunk height error: loaded {x[2] - p_WB[2]:+.4f} m, "
          f"rigid sphere {x_rigid[2] - p_WB[2]:+.4f} m")


def _trot_with_skidding_feet(nx, skid=-0.05, seconds=6.0, dt=0.002):
    """The trunk filter (state size nx) on a robot trotting in place on
    the loaded ball, whose stance feet slide back over the sphere at
    `skid` (m/s, along the heading x) from their place at touch-down, as
    the yoga ball's hind feet do on landing.  Returns (the mean estimated
    trunk velocity (3), the mean creep (None without it)) over the last
    half."""
    rng = np.random.default_rng(2)
    p_WB, r_WF, p_WC = _standing_on_loaded_ball()
    noise = TrunkNoise()
    x = np.zeros(nx)
    x[:NX_BALL] = np.concatenate([p_WB, np.zeros(3), (p_WB + r_WF).ravel(),
                                  p_WC, np.zeros(3)])
    P = initial_covariance(noise, nx)
    support = Support(foot_radius=robot.FOOT_RADIUS, has_ball=True,
                      radius=YOGA_R, depth=np.full(4, YOGA_DEPTH),
                      sink_rate=np.zeros(4), creep_axis=np.array([1, 0, 0]))
    offsets = p_WB + r_WF - p_WC
    w_skid = np.array([0.0, skid / np.linalg.norm(offsets[0]), 0.0])
    half = 0.1
    velocities, creeps = [], []
    for k in range(int(seconds / dt)):
        t = k * dt
        contact = (np.array([1, 0, 0, 1]) if (t // half) % 2 == 0
                   else np.array([0, 1, 1, 0]))
        since = t % half
        turned = offsets @ exp_so3(w_skid * since).T
        sliding = contact[:, None] * (turned - offsets)
        rdot = contact[:, None] * (turned @ skew(w_skid).T)
        x, P = trunk_step(
            x, P, dt=dt, a_W=rng.normal(0, 0.005, 3),
            r_WF=r_WF + sliding + rng.normal(0, 1e-4, (4, 3)),
            rdot_WF=rdot + rng.normal(0, 0.01, (4, 3)), contact=contact,
            trust=stance_trust(contact, np.full(4, since / half)),
            support=support, noise=noise)
        if k % 5 == 0:
            x, P = tracker_update(x, P, p_WC + rng.normal(0, 1e-3, 3), 0.0,
                                  noise)
        if t > seconds / 2:
            velocities.append(x[V_B])
            creeps.append(x[CREEP] if nx == NX_SOFT else np.nan)
    return np.mean(velocities, axis=0), np.mean(creeps)


def test_soft_ball_filter_learns_the_feet_creep():
    """Feet that slide back 5 cm/s in stance read as a trunk moving
    forward at 5 cm/s; with the creep in the state the filter finds the
    trunk still (within 1 cm/s: the slide over the sphere is not all
    horizontal) and the feet sliding."""
    v_plain, _ = _trot_with_skidding_feet(NX_BALL)
    v_creep, creep = _trot_with_skidding_feet(NX_SOFT)
    print(f"trunk velocity x: without creep {v_plain[0]:+.4f}, with "
          f"{v_creep[0]:+.4f} m/s; creep {creep:+.4f} m/s")
    assert v_plain[0] > 0.02
    assert abs(v_creep[0]) < 0.01
    assert creep == pytest.approx(-0.05, abs=0.01)


def test_dimples_follow_the_schedules_load_with_the_contacts_lag():
    sinkage = FootSinkage(depths=(0.15, 0.075, 0.05, 0.037),
                          dissipation=0.66, initial_depth=0.037)
    contact = np.array([1, 0, 0, 1])
    depth = np.full(4, 0.037)
    dt = 0.002
    tau = 0.66 * 0.075
    depth, rate = sinkage_step(sinkage, depth, contact, dt)
    # Two feet take the robot's weight and sink toward their depth, the
    # swing feet's dimples are gone.
    expected = 0.075 + (0.037 - 0.075) * np.exp(-dt / tau)
    np.testing.assert_allclose(depth, [expected, 0, 0, expected])
    np.testing.assert_allclose(rate, (depth - 0.037) / dt)
    for _ in range(int(5 * tau / dt)):
        depth, _ = sinkage_step(sinkage, depth, contact, dt)
    np.testing.assert_allclose(depth, [0.075, 0, 0, 0.075], atol=5e-4)
    # Without dissipation the dimple is its load's at once.
    instant = FootSinkage(depths=sinkage.depths)
    np.testing.assert_allclose(
        sinkage_step(instant, np.zeros(4), np.ones(4), dt)[0], 0.037)


def test_deep_foot_turns_about_a_point_above_its_centre():
    x = np.zeros(NX_BALL)
    x[6:18] = np.tile([0.0, 0.0, 0.3], 4)    # feet straight above p_C = 0
    w_WS = np.tile([0.0, 2.0, 0.0], (4, 1))
    rigid = Support(foot_radius=0.02, has_ball=True, radius=0.325,
                    moving=False)
    deep = dc.replace(rigid, depth=np.full(4, 0.07),
                      sink_rate=np.zeros(4), contact_fraction=0.8)
    # Rolling on the surface the centre moves at w x (r n); sunk 7 cm,
    # with the contact 0.8 of the depth out, at w x ((r - 0.056) n).
    np.testing.assert_allclose(foot_rolling(x, rigid, w_WS)[0],
                               [0.04, 0.0, 0.0])
    np.testing.assert_allclose(foot_rolling(x, deep, w_WS)[0],
                               [2.0 * (0.02 - 0.056), 0.0, 0.0])
