"""The ball reference (control/reference/ball_reference.py) driven through its
ports: a robot at rest centred over a ball that sits at its "hold" point gets a
zero-velocity reference and no force or torque references; a ball
displaced from its reference gives the paper's PD torque that rolls the
ball back (no force reference: that follows the path's acceleration);
ball_path is the path point of paths.make_path; the commanded
robot velocity pulls the centre of mass back over the ball and damps the
robot-ball relative velocity; on a line path the lean and the torque
feed-forward are zero at constant speed; the feed-forward acceleration and
the PD's acceleration are bounded; during the ease-in the torque
reference is the rolling ball's m_b R a + I_b a / R computed by hand, and a
robot leaning by the reference's lean while accelerating with the ball
puts exactly that torque on the ball; the ablations drop the lean and the
relative damping; the lean coefficient is the formula of the module
docstring computed by hand; and reference.lean trunk pitches the trunk by
atan(lean / h) for a path accelerating forward (by hand, 0.284 rad), rolls
it for one accelerating to the left, and is level at constant speed, where
com is level throughout."""

import numpy as np
import pytest

from drake_ballbot.control.ball_model import BallParameters, drop_onto_sphere
from drake_ballbot.control.reference.ball_reference import (
    MAX_ACCELERATION,
    POSITION_LEASH,
    BallReference,
    support_height,
)
from drake_ballbot.control.reference.paths import make_path
from drake_ballbot.control.robot_model import com_offset_in_trunk
from drake_ballbot.control.signals import BallPath, BodyReference
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import rotation_z
from drake_ballbot.scenario import BallPdGains, ReferenceConfig

from oracles.reference import path_acceleration
from oracles.robot import RobotModel, rpy_to_rotation


RADIUS, BALL_MASS = 1.0, 2.0
BALL = BallParameters(radius=RADIUS, mass=BALL_MASS,
                      inertia=0.4 * BALL_MASS * RADIUS**2)
BODY_HEIGHT = 0.28
PERIOD = 0.002
GAINS = dict(kp_velocity=3.5, kd_velocity=1.5, kp_torque=2.5,
             kd_torque=0.9, kp_path=0.5, kd_path=0.0)
RHO = BALL_MASS * RADIUS + 0.4 * BALL_MASS * RADIUS   # m_b R + I_b / R
START_XY = (0.3, -0.2)


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _config(kind="hold", **kwargs):
    return ReferenceConfig(kind=kind, gains=BallPdGains(**GAINS),
                           start_time=1.0, ramp_time=1.0, speed=0.3,
                           **kwargs)


def _system(config, ablate=()):
    return BallReference(config, ball=BALL, body_height=BODY_HEIGHT,
                         period=PERIOD, start_xy=START_XY,
                         parts=dict.fromkeys(ablate, False))


def _com(model, x):
    model.update(x[:19], x[19:])
    return model.plant.CalcCenterOfMassPositionInWorld(model.context)


def _states(model, ball_xy, com_offset=(0.0, 0.0), yaw=0.0, v_robot=(0, 0),
            v_ball=(0, 0), radius=RADIUS):
    """Robot (stand pose, yawed) whose centre of mass is `com_offset` from
    the ball centre (xy), trunk above the apex; the trunk translating at
    v_robot, the ball at v_ball (rolling without slip)."""
    q = np.zeros(19)
    q[:4] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    q[6] = 2 * radius + robot.FOOT_RADIUS + BODY_HEIGHT
    v = np.zeros(18)
    v[3:5] = v_robot
    x = np.concatenate([q, v])
    # Place the trunk so that the whole-robot centre of mass is where asked.
    com = _com(model, x)
    x[4:6] += np.asarray(ball_xy) + np.asarray(com_offset) - com[:2]
    np.testing.assert_allclose(_com(model, x)[:2] - ball_xy, com_offset,
                               atol=1e-12)
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [ball_xy[0], ball_xy[1], radius]
    ball[10:12] = v_ball
    # Rolling: v_c = w x (R z)  =>  w = (-v_y, v_x, 0) / R.
    ball[7:9] = [-v_ball[1] / radius, v_ball[0] / radius]
    return x, ball


def _context(system, x, ball, t):
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, x)
    system.GetInputPort("ball_state").FixValue(context, ball)
    context.SetTime(t)
    system.ExecuteInitializationEvents(context)
    return context


def _eval(system, context, name):
    return system.GetOutputPort(name).Eval(context).copy()


def _velocity(system, context):
    ref = BodyReference(_eval(system, context, "body_reference"))
    return np.array([ref.vx, ref.vy])


def test_centred_at_rest_gives_zero_references(model):
    system = _system(_config())
    x, ball = _states(model, START_XY)
    for t in (0.0, 0.5, 3.0):
        context = _context(system, x, ball, t)
        ref = BodyReference(_eval(system, context, "body_reference"))
        for name in ("vx", "vy", "vz", "wx", "wy", "wz", "roll", "pitch",
                     "yaw"):
            assert getattr(ref, name) == pytest.approx(0.0, abs=1e-12), name
        # Desired xy: the trunk's, as initialized.
        np.testing.assert_allclose([ref.x, ref.y], x[4:6], atol=1e-12)
        # Height: the support under the hips (by hand) + body height.
        hips = x[4:6] + robot.p_BF_nominal_xy
        d_sq = np.sum((hips - START_XY)**2, axis=1)
        support = RADIUS + np.mean(np.sqrt((RADIUS + robot.FOOT_RADIUS)**2
                                           - d_sq))
        assert ref.z == pytest.approx(support + BODY_HEIGHT, abs=1e-12)
        np.testing.assert_allclose(_eval(system, context, "force_reference"),
                                   0.0, atol=1e-12)
        np.testing.assert_allclose(
            _eval(system, context, "ball_torque_reference"), 0.0, atol=1e-12)


@pytest.mark.parametrize("e_p", [(0.05, 0.0), (-0.02, 0.07), (0.1, -0.1)])
def test_force_and_torque_from_position_error(model, e_p):
    e_p = np.asarray(e_p)
    system = _system(_config())
    ball_xy = np.asarray(START_XY) - e_p        # e_p = p_ref - p_b
    x, ball = _states(model, ball_xy)
    context = _context(system, x, ball, 2.0)
    tau = _eval(system, context, "ball_torque_reference")
    drive = RHO * GAINS["kp_torque"] * e_p
    np.testing.assert_allclose(tau, [-drive[1], drive[0], 0.0], atol=1e-12)
    # The robot's momentum rate supplies that torque: f_ref = -(rho / H) a_pd
    # pushes the ball's top towards the reference.
    f = _eval(system, context, "force_reference")
    np.testing.assert_allclose(
        f, [*(-RHO / system.com_height * GAINS["kp_torque"] * e_p), 0.0],
        atol=1e-12)
    # That torque (about the ground point) spins the ball about tau, whose
    # centre then moves along tau x (R z): towards the reference.
    rolling = np.cross(tau, [0.0, 0.0, RADIUS])[:2]
    assert rolling @ e_p > 0
    np.testing.assert_allclose(rolling / np.linalg.norm(rolling),
                               e_p / np.linalg.norm(e_p), atol=1e-12)


def test_force_and_torque_from_velocity_error(model):
    system = _system(_config())
    v_ball = np.array([0.2, -0.1])
    e_p = np.array([0.03, 0.04])
    x, ball = _states(model, np.asarray(START_XY) - e_p, v_robot=v_ball,
                      v_ball=v_ball)
    context = _context(system, x, ball, 2.0)
    e_v = -v_ball                               # hold: v_ref = 0
    drive = RHO * (GAINS["kp_torque"] * e_p + GAINS["kd_torque"] * e_v)
    np.testing.assert_allclose(
        _eval(system, context, "ball_torque_reference"),
        [-drive[1], drive[0], 0.0], atol=1e-12)
    np.testing.assert_allclose(
        _eval(system, context, "force_reference")[:2],
        -RHO / system.com_height * (GAINS["kp_torque"] * e_p
                                    + GAINS["kd_torque"] * e_v), atol=1e-12)


def test_feedforward_acceleration_is_bounded(model):
    config = _config("ramp", acceleration=5.0, top_speed=3.0)
    config.speed = 0.0
    system = _system(config)
    t = 1.2
    point = make_path(config, START_XY, 0.0)(t)
    lean = system.lean_per_acceleration * np.array([MAX_ACCELERATION, 0.0])
    x, ball = _states(model, point.p, com_offset=lean, v_robot=point.v,
                      v_ball=point.v)
    context = _context(system, x, ball, t)
    np.testing.assert_allclose(path_acceleration(system, t), [5.0, 0.0],
                               atol=1e-9)
    np.testing.assert_allclose(
        _eval(system, context, "ball_torque_reference"),
        [0.0, RHO * MAX_ACCELERATION, 0.0], atol=1e-9)
    np.testing.assert_allclose(
        _eval(system, context, "force_reference"),
        [robot.TOTAL_MASS * MAX_ACCELERATION, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("bound", [2.0, 0.0])
def test_pd_acceleration_is_bounded(model, bound):
    """A far ball (1.5 m: kp e_p = 3.75 m/s^2) gets the PD's torque and
    force at the bound's length, along e_p; a bound of 0 leaves it whole."""
    config = _config()
    config.gains.max_pd_acceleration = bound
    system = _system(config)
    e_p = np.array([1.2, -0.9])                 # |e_p| = 1.5 m
    x, ball = _states(model, np.asarray(START_XY) - e_p)
    context = _context(system, x, ball, 2.0)
    a_pd = GAINS["kp_torque"] * e_p
    if bound:
        a_pd *= bound / np.linalg.norm(a_pd)
    np.testing.assert_allclose(
        _eval(system, context, "ball_torque_reference"),
        [-RHO * a_pd[1], RHO * a_pd[0], 0.0], atol=1e-12)
    np.testing.assert_allclose(
        _eval(system, context, "force_reference")[:2],
        -RHO / system.com_height * a_pd, atol=1e-12)


def test_ball_path_output_is_the_path_point(model):
    config = _config("line", heading=0.7)
    system = _system(config)
    path = make_path(config, START_XY, 0.0)
    x, ball = _states(model, START_XY)
    for t in (0.0, 0.9, 1.3, 1.8, 2.0, 4.5):
        context = _context(system, x, ball, t)
        out = BallPath(_eval(system, context, "ball_path"))
        point = path(t)
        np.testing.assert_allclose([out.x, out.y], point.p, atol=1e-12)
        np.testing.assert_allclose([out.vx, out.vy], point.v, atol=1e-12)
    # Sanity of the comparison: the path did move along its heading.
    u = np.array([np.cos(0.7), np.sin(0.7)])
    np.testing.assert_allclose(path(4.5).v, 0.3 * u, atol=1e-12)
    np.testing.assert_allclose(path(4.5).p - START_XY, 0.3 * 3.0 * u,
                               atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.8])
@pytest.mark.parametrize("d", [(0.04, 0.0), (-0.03, 0.05)])
def test_centre_of_mass_ahead_of_the_ball_is_pulled_back(model, yaw, d):
    d = np.asarray(d)
    system = _system(_config())
    x, ball = _states(model, START_XY, com_offset=d, yaw=yaw)
    context = _context(system, x, ball, 2.5)
    np.testing.assert_allclose(_velocity(system, context),
                               -GAINS["kp_velocity"] * d, atol=1e-9)
    # The package's centre-of-mass offset is the model's, at the stand pose.
    level, _ = _states(model, (0.0, 0.0))
    np.testing.assert_allclose(com_offset_in_trunk(),
                               _com(model, level) - level[4:7], atol=1e-9)


def test_relative_velocity_is_damped(model):
    system = _system(_config())
    v = np.array([0.15, -0.25])
    x, ball = _states(model, START_XY, v_robot=v)
    context = _context(system, x, ball, 2.5)
    np.testing.assert_allclose(_velocity(system, context),
                               -GAINS["kd_velocity"] * v, atol=1e-12)
    # Robot and ball moving together: no damping (the relative velocity is
    # zero; the paper's own-velocity damping would give -kd v).
    x, ball = _states(model, START_XY, v_robot=v, v_ball=v)
    context = _context(system, x, ball, 2.5)
    np.testing.assert_allclose(_velocity(system, context), 0.0, atol=1e-12)


@pytest.mark.parametrize("mass, radius, shell, harder",
                         [(1.05, 0.75, False, True),
                          (4.0, 1.2, False, False),
                          (2.0, 1.0, True, False)])
def test_relative_damping_follows_the_balls_rocking_frequency(
        model, mass, radius, shell, harder):
    # rho by hand; the rocking frequency sqrt(M g / rho) against the paper
    # ball's (rho 2.8 kg m) scales kd_velocity.
    inertia = (2 / 3 if shell else 0.4) * mass * radius**2
    rho = mass * radius + inertia / radius
    ball_parameters = BallParameters(radius=radius, mass=mass,
                                     inertia=inertia)
    v = np.array([0.15, -0.25])
    x, ball = _states(model, START_XY, v_robot=v, radius=radius)
    speeds = {}
    rocking_kd = GAINS["kd_velocity"] * np.sqrt(2.8 / rho)
    for schedule, kd in (("rocking", rocking_kd),
                         ("constant", GAINS["kd_velocity"])):
        system = BallReference(_config(kd_velocity_schedule=schedule),
                               ball=ball_parameters, body_height=BODY_HEIGHT,
                               period=PERIOD, start_xy=START_XY)
        velocity = _velocity(system, _context(system, x, ball, 2.5))
        np.testing.assert_allclose(velocity, -kd * v, atol=1e-12)
        speeds[schedule] = np.linalg.norm(velocity)
    # The light ball (rocking faster) is damped harder than with the
    # constant gain, the heavy one and the shell (slower) less.
    assert (speeds["rocking"] > speeds["constant"]) == harder


def test_update_integrates_the_robot_velocity(model):
    system = _system(_config())
    d = np.array([0.05, -0.02])
    x, ball = _states(model, START_XY, com_offset=d)
    context = _context(system, x, ball, 2.5)
    xy = context.get_discrete_state(0).value().copy()
    np.testing.assert_allclose(xy, x[4:6], atol=1e-12)
    v = _velocity(system, context)
    updated = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    np.testing.assert_allclose(updated, xy + PERIOD * v, atol=1e-12)
    # Held within the leash of the trunk.
    context.SetDiscreteState(0, x[4:6] + [0.5, -0.5])
    updated = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    np.testing.assert_allclose(updated, x[4:6] + [POSITION_LEASH,
                                                  -POSITION_LEASH],
                               atol=1e-12)


HEADING = 0.5
U = np.array([np.cos(HEADING), np.sin(HEADING)])


def _on_the_path(model, config, t):
    """Ball at the path point moving with it, the robot's centre of mass
    over the ball and moving with it: only the lean term is left."""
    point = make_path(config, START_XY, 0.0)(t)
    return _states(model, point.p, v_robot=point.v, v_ball=point.v), point


def test_no_lean_at_constant_path_speed(model):
    config = _config("line", heading=HEADING)
    system = _system(config)
    for t in (2.5, 4.0):
        np.testing.assert_allclose(path_acceleration(system, t), 0.0,
                                   atol=1e-12)
        (x, ball), point = _on_the_path(model, config, t)
        np.testing.assert_allclose(point.v, 0.3 * U, atol=1e-12)
        context = _context(system, x, ball, t)
        np.testing.assert_allclose(_velocity(system, context), point.v,
                                   atol=1e-9)
        for name in ("ball_torque_reference", "force_reference"):
            np.testing.assert_allclose(_eval(system, context, name), 0.0,
                                       atol=1e-9)


def test_torque_feedforward_of_an_accelerating_ball(model):
    """During the line's ease-in the path accelerates at speed/ramp_time.
    The ball rolling without slip needs, about its ground point G,
    (I_b + m_b R^2) alpha with alpha = a / R about z x a: by hand
    (0.8 + 2) / 1 * 0.3 = 0.84 N m."""
    config = _config("line", heading=HEADING)
    system = _system(config)
    a = 0.3 * U
    t = 1.4
    point = make_path(config, START_XY, 0.0)(t)
    x, ball = _states(model, point.p,
                      com_offset=system.lean_per_acceleration * a,
                      v_robot=point.v, v_ball=point.v)
    context = _context(system, x, ball, t)
    tau = _eval(system, context, "ball_torque_reference")
    expected = (0.4 * BALL_MASS * RADIUS**2 + BALL_MASS * RADIUS**2) / RADIUS
    np.testing.assert_allclose(tau, expected * np.array([-a[1], a[0], 0.0]),
                               atol=1e-9)
    assert np.linalg.norm(tau) == pytest.approx(0.84, abs=1e-9)
    # The robot accelerating with the ball needs M a on it ...
    np.testing.assert_allclose(_eval(system, context, "force_reference"),
                               [*(robot.TOTAL_MASS * a), 0.0], atol=1e-9)
    # ... and with its centre of mass `lean` ahead of G, at height H, its
    # weight and momentum rate put exactly tau on the ball:
    # tau = (c - p_G) x M (g - a) (moments about G, README).
    H = (2 * RADIUS + BODY_HEIGHT + com_offset_in_trunk()[2])
    assert system.com_height == pytest.approx(H)
    lean = system.lean_per_acceleration * a
    c_minus_g = np.array([lean[0], lean[1], H])
    M = robot.TOTAL_MASS
    on_ball = np.cross(c_minus_g, M * np.array([-a[0], -a[1], -9.81]))
    np.testing.assert_allclose(on_ball[:2], tau[:2], atol=1e-9)


@pytest.mark.parametrize("error", [(0.02, 0.0), (-0.01, 0.03)])
def test_lean_error_adds_its_weight_torque(model, error):
    """A centre of mass `error` off the lean the reference asks for puts
    M g z x error more on the ball: the torque reference includes it."""
    config = _config("line", heading=HEADING)
    system = _system(config)
    a = 0.3 * U
    t = 1.4
    point = make_path(config, START_XY, 0.0)(t)
    lean = system.lean_per_acceleration * a
    x, ball = _states(model, point.p, com_offset=lean + np.asarray(error),
                      v_robot=point.v, v_ball=point.v)
    context = _context(system, x, ball, t)
    extra = robot.TOTAL_MASS * 9.81 * np.asarray(error)
    np.testing.assert_allclose(
        _eval(system, context, "ball_torque_reference"),
        [-RHO * a[1] - extra[1], RHO * a[0] + extra[0], 0.0], atol=1e-9)
    # The force reference does not depend on the lean.
    np.testing.assert_allclose(_eval(system, context, "force_reference"),
                               [*(robot.TOTAL_MASS * a), 0.0], atol=1e-9)


def test_ablations_drop_the_lean_and_the_relative_damping(model):
    config = _config("line", heading=HEADING)
    t = 1.6
    (x, ball), point = _on_the_path(model, config, t)
    no_lean = _system(config, ablate=("lean_feedforward",))
    np.testing.assert_allclose(_velocity(no_lean, _context(no_lean, x, ball,
                                                           t)),
                               point.v, atol=1e-9)
    # One mechanism: the torque and force references are the whole
    # reference's, so they still agree with each other.
    whole = _system(config)
    for name in ("ball_torque_reference", "force_reference"):
        np.testing.assert_array_equal(
            _eval(no_lean, _context(no_lean, x, ball, t), name),
            _eval(whole, _context(whole, x, ball, t), name))
    own = _system(_config(), ablate=("relative_damping",))
    v = np.array([0.15, -0.25])
    x, ball = _states(model, START_XY, v_robot=v)
    np.testing.assert_allclose(_velocity(own, _context(own, x, ball, 2.5)),
                               -GAINS["kd_velocity"] * v, atol=1e-12)
    # The robot's own velocity is damped even when the ball moves with it.
    x, ball = _states(model, START_XY, v_robot=v, v_ball=v)
    np.testing.assert_allclose(_velocity(own, _context(own, x, ball, 2.5)),
                               -GAINS["kd_velocity"] * v, atol=1e-12)


def test_lean_during_the_ease_in(model):
    config = _config("line", heading=HEADING)
    system = _system(config)
    a = 0.3 / 1.0 * U                              # speed / ramp_time
    for t in (1.3, 1.6):
        np.testing.assert_allclose(path_acceleration(system, t), a,
                                   atol=1e-9)
        (x, ball), point = _on_the_path(model, config, t)
        context = _context(system, x, ball, t)
        lean = system.lean_per_acceleration * a
        assert np.linalg.norm(lean) > 0.05
        # v = v_b_cmd - kp_v (p_r - p_b - lean), p_r = p_b.
        np.testing.assert_allclose(
            _velocity(system, context),
            point.v + GAINS["kp_velocity"] * lean, atol=1e-9)
    # A centre of mass already at the lean position is given the path
    # velocity.
    t = 1.6
    point = make_path(config, START_XY, 0.0)(t)
    x, ball = _states(model, point.p,
                      com_offset=system.lean_per_acceleration * a,
                      v_robot=point.v, v_ball=point.v)
    context = _context(system, x, ball, t)
    np.testing.assert_allclose(_velocity(system, context), point.v,
                               atol=1e-9)


def test_lean_per_acceleration_formula(model):
    """lean / a = (rho + H M) / (M g), rho = R m_eff, H = 2 R + h,
    h = body_height + p_BCm_z: the centre of mass sits below the trunk
    origin (p_BCm_z < 0), so h is less than the body height."""
    system = _system(_config())
    g, M = 9.81, robot.TOTAL_MASS
    m_eff = BALL_MASS + 0.4 * BALL_MASS * RADIUS**2 / RADIUS**2
    # The stand-pose centre of mass relative to the feet, from the model.
    x, _ = _states(model, (0.0, 0.0))
    com = _com(model, x)
    feet = robot.feet_in_trunk(x[7:19])
    h_above_trunk_origin = com[2] - x[6]
    assert h_above_trunk_origin < 0
    h = BODY_HEIGHT + h_above_trunk_origin
    # Sanity: with the stand pose the feet are ~body_height under the trunk.
    assert -feet[:, 2].mean() == pytest.approx(BODY_HEIGHT, abs=0.005)
    expected = (RADIUS * m_eff + (2 * RADIUS + h) * M) / (M * g)
    assert system.lean_per_acceleration == pytest.approx(expected, rel=1e-9)


def _attitude(system, context):
    ref = BodyReference(_eval(system, context, "body_reference"))
    return ref.roll, ref.pitch, ref.yaw


@pytest.mark.parametrize("heading", [0.0, np.pi / 2])
def test_trunk_lean_tilts_the_trunk_by_the_lean(model, heading):
    """A line's ease-in accelerates the path at speed / ramp_time = 0.3
    m/s^2 along its heading, the robot facing +x (start yaw 0).  By hand:
    lean = 0.3 (rho + H M) / (M g), H = 2 R + h, h = 0.28 + p_BCm_z =
    0.2706 m, M = 8.912 kg: lean = 0.0790 m; forward (heading 0) the trunk
    pitches by atan(lean / h) = 0.284 rad (nose down, z_B ahead), to the
    left (heading pi/2) it rolls by -atan(lean / h).  com stays level."""
    t = 1.4
    a = 0.3 * np.array([np.cos(heading), np.sin(heading)])
    h = BODY_HEIGHT + com_offset_in_trunk()[2]
    tilt = {}
    for lean in ("com", "trunk"):
        config = _config("line", heading=heading, lean=lean)
        system = _system(config)
        np.testing.assert_allclose(path_acceleration(system, t), a,
                                   atol=1e-9)
        point = make_path(config, START_XY, 0.0)(t)
        x, ball = _states(model, point.p,
                          com_offset=system.lean_per_acceleration * a,
                          v_robot=point.v, v_ball=point.v)
        tilt[lean] = _attitude(system, _context(system, x, ball, t))
        # At constant speed (after the ease-in) no lean, no tilt.
        (x, ball), _ = _on_the_path(model, config, 4.0)
        assert _attitude(system, _context(system, x, ball, 4.0))[:2] == (
            pytest.approx((0.0, 0.0), abs=1e-9))
    lean = system.lean_per_acceleration * 0.3
    assert lean == pytest.approx(0.0790, abs=1e-4)
    assert np.arctan(lean / h) == pytest.approx(0.284, abs=1e-3)
    roll, pitch, yaw = tilt["trunk"]
    assert yaw == pytest.approx(0.0, abs=1e-12)
    if heading == 0.0:
        assert (roll, pitch) == pytest.approx((0.0, np.arctan(lean / h)),
                                              abs=1e-9)
    else:
        assert (roll, pitch) == pytest.approx((-np.arctan(lean / h), 0.0),
                                              abs=1e-9)
    # The trunk's z axis points from the feet to the centre of mass's
    # target, (lean, h).
    z_B = rpy_to_rotation([roll, pitch, yaw])[:, 2]
    np.testing.assert_allclose(z_B * h / z_B[2], [*(lean / 0.3 * a), h],
                               atol=1e-9)
    assert tilt["com"][:2] == (0.0, 0.0)


@pytest.mark.parametrize("radius", [1.0, 0.3, 0.15])
def test_support_height_is_the_mean_of_the_dropped_hips(radius):
    """support_height (on floats) is the mean height of the hips dropped
    onto the sphere by ball_model.drop_onto_sphere, for trunks anywhere
    over the ball, yawed; on the smaller balls some hips are beyond the
    sphere's extent and sit on its equator."""
    rng = np.random.default_rng(3)
    beyond = 0
    for _ in range(50):
        p_WC = np.array([*rng.normal(scale=0.5, size=2), radius])
        p_WB_xy = p_WC[:2] + rng.normal(scale=0.3 * radius, size=2)
        yaw = rng.uniform(-np.pi, np.pi)
        hips = p_WB_xy + robot.p_BF_nominal_xy @ rotation_z(yaw)[:2, :2].T
        feet = drop_onto_sphere(np.column_stack([hips, np.zeros(4)]), p_WC,
                                radius + robot.FOOT_RADIUS)
        beyond += np.sum(np.isclose(feet[:, 2], p_WC[2]))
        assert support_height(p_WB_xy, yaw, p_WC, radius) == pytest.approx(
            feet[:, 2].mean(), abs=1e-12)
    # The hips are 0.22 m from the trunk: always beyond the smallest
    # sphere's 0.17 m, never beyond the largest's.
    if radius < 0.2:
        assert beyond > 0
    if radius == 1.0:
        assert beyond == 0


@pytest.mark.parametrize("off", [(), ("acceleration_feedforward",),
                                 ("weight_torque",),
                                 ("acceleration_feedforward",
                                  "weight_torque")])
def test_torque_and_force_references_agree_part_by_part(model, off):
    """With and without the acceleration feed-forward and the weight
    torque: f_ref = M a_ff - (rho / H) a_pd and tau_b_ref = z x [rho (a_ff
    + a_pd) + w M g (d - lean(a_ff))], a_ff = a or 0, w = 1 or 0; without
    both, the paper's two PD terms (tau_b_ref = z x rho a_pd)."""
    config = _config("line", heading=HEADING)
    system = _system(config, ablate=off)
    t = 1.6
    point = make_path(config, START_XY, 0.0)(t)
    a = path_acceleration(system, t)
    assert np.linalg.norm(a) > 0.1
    # A robot 3 cm off its lean, the ball 4 cm behind its reference.
    e_p = np.array([0.04, -0.01])
    d = system.lean_per_acceleration * a + [0.03, -0.02]
    x, ball = _states(model, point.p - e_p, com_offset=d, v_robot=point.v,
                      v_ball=point.v)
    context = _context(system, x, ball, t)
    a_ff = np.zeros(2) if "acceleration_feedforward" in off else a
    w = 0.0 if "weight_torque" in off else 1.0
    ease = min(1.0, (t - config.start_time) / config.ramp_time)
    a_pd = ease * GAINS["kp_torque"] * e_p
    M, H = robot.TOTAL_MASS, system.com_height
    f = _eval(system, context, "force_reference")
    np.testing.assert_allclose(f[:2], M * a_ff - RHO / H * a_pd, atol=1e-9)
    c = _com(model, x)[:2] - ball[4:6]
    moment = RHO * (a_ff + a_pd) + w * M * 9.81 * (
        c - system.lean_per_acceleration * a_ff)
    tau = _eval(system, context, "ball_torque_reference")
    np.testing.assert_allclose(tau, [-moment[1], moment[0], 0.0], atol=1e-9)
    if w:
        # Agreement for the robot where it is: tau = z x (M g d - H f).
        np.testing.assert_allclose(
            tau[:2], [-(M * 9.81 * c[1] - H * f[1]),
                      M * 9.81 * c[0] - H * f[0]], atol=1e-9)
