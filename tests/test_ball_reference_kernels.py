"""The ball reference's tick kernel
(control/reference/ball_reference_kernels.py) against the formulas of
ball_reference.py's docstring evaluated here with numpy, on random robot and
ball states, desired positions and times along a circle (its closed form): the
path's acceleration by central differences, the lean, tau_b_ref, f_ref, the
commanded robot velocity, the leash, and the height from the hips dropped onto
the sphere; the robot's centre of mass from Drake's plant.  With and without
the ablations, and with reference.lean trunk: the trunk's z axis along (lean,
h), h the centre of mass's height above the feet, and the height from the hips
body_height lean / h behind the trunk."""

import dataclasses as dc

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from drake_ballbot.control.ball_model import BallParameters, drop_onto_sphere
from drake_ballbot.control.reference import ball_reference_kernels as kernels
from drake_ballbot.control.reference.ball_reference import BallReference
from drake_ballbot.core import robot
from drake_ballbot.scenario import ReferenceConfig

from oracles.robot import RobotModel, rpy_to_rotation

BALL = BallParameters(radius=0.8, mass=1.5, inertia=0.4 * 1.5 * 0.8**2)
BODY_HEIGHT = 0.28
START = np.array([0.2, -0.1])
M, G = robot.TOTAL_MASS, 9.81


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def _circle(config, t):
    """Point and velocity (xy) and yaw, yaw rate of the circle at t."""
    tau = max(t - config.start_time, 0.0)
    ramp = config.ramp_time
    s, rate = ((0.0, 0.0) if tau <= 0 else
               (tau - ramp / 2, 1.0) if tau >= ramp else
               (tau**2 / (2 * ramp), tau / ramp))
    r, w = config.radius, config.speed / config.radius
    theta = w * s
    p = START + r * np.array([np.sin(theta), -np.cos(theta)])
    v = config.speed * rate * np.array([np.cos(theta), np.sin(theta)])
    return p, v, theta, w * rate


def _bounded(v, limit):
    norm = np.linalg.norm(v)
    return v * limit / norm if norm > limit else v


def _expected(system, model, t, step, xy, x, ball,
              integral_in=(0.0, 0.0)):
    config, g = system.config, system.gains
    p, v_path, yaw, yaw_rate = _circle(config, t)
    p_b, v_b = ball[4:6], ball[10:12]
    e_p, e_v = p - p_b, v_path - v_b
    ease = float(np.clip((t - config.start_time) / config.ramp_time, 0, 1))
    h = kernels.FINITE_DIFFERENCE_STEP
    a = _bounded((_circle(config, t + h)[1] - _circle(config, max(
        t - h, 0.0))[1]) / (t + h - max(t - h, 0.0)),
        kernels.MAX_ACCELERATION)
    model.update(x[:19], x[19:])
    p_Cm = model.plant.CalcCenterOfMassPositionInWorld(model.context)[:2]
    rho = BALL.mass * BALL.radius + BALL.inertia / BALL.radius
    H = 2 * BALL.radius + BODY_HEIGHT + system._p_BCm[2]
    on = system.parts
    lean_of = (rho + H * M) / (M * G)
    lean = lean_of * a if on["lean_feedforward"] else 0 * a
    lean_error = p_Cm - p_b - lean
    relative = x[22:24] - v_b if on["relative_damping"] else x[22:24]
    # The integral in the path's frame (rows: along, across the heading).
    R_path = rpy_to_rotation([0, 0, yaw])[:2, :2]
    integral = np.zeros(2)
    if g.ki_path > 0:
        near = np.linalg.norm(e_p) <= kernels.INTEGRATION_BAND
        integral = _bounded(np.asarray(integral_in) + step * ease * near
                            * R_path.T @ e_p,
                            kernels.MAX_INTEGRAL_CORRECTION / g.ki_path)
    v = (v_path + _bounded(ease * (g.kp_path * e_p + g.kd_path * e_v)
                           + g.ki_path * R_path @ integral,
                           kernels.MAX_CORRECTION)
         - g.kp_velocity * lean_error - system.kd_velocity * relative)
    a_pd = _bounded(ease * (g.kp_torque * e_p + g.kd_torque * e_v),
                    g.max_pd_acceleration)
    a_ff = a if on["acceleration_feedforward"] else 0 * a
    weight = M * G if on["weight_torque"] else 0.0
    torque = np.cross([0, 0, 1], [*(rho * (a_ff + a_pd) + weight * (
        p_Cm - p_b - lean_of * a_ff)), 0])
    force = np.array([*(M * a_ff - rho / H * a_pd), 0.0])
    xy = np.clip(xy + step * v, x[4:6] - kernels.POSITION_LEASH,
                 x[4:6] + kernels.POSITION_LEASH)
    roll = pitch = 0.0
    under = xy
    if config.lean == "trunk":
        # The trunk's z axis along (lean, h), in the path's yaw frame b:
        # b = (sin p cos r, -sin r, cos p cos r).
        h = BODY_HEIGHT + system._p_BCm[2]
        z_B = np.array([*lean, h]) / np.linalg.norm([*lean, h])
        b = rpy_to_rotation([0, 0, yaw]).T @ z_B
        roll, pitch = -np.arcsin(b[1]), np.arctan2(b[0], b[2])
        np.testing.assert_allclose(rpy_to_rotation([roll, pitch, yaw])[:, 2],
                                   z_B, atol=1e-12)
        under = xy - BODY_HEIGHT * lean / h
    hips = under + robot.p_BF_nominal_xy @ rpy_to_rotation([0, 0, yaw])[
        :2, :2].T
    z = drop_onto_sphere(np.column_stack([hips, np.zeros(4)]), ball[4:7],
                         BALL.radius + robot.FOOT_RADIUS)[:, 2].mean()
    reference = np.zeros(12)
    reference[[0, 1, 2, 3, 4, 5, 6, 7, 11]] = [
        *xy, z + BODY_HEIGHT, roll, pitch, yaw, *v, yaw_rate]
    return np.concatenate([reference, p, v_path, force, torque, xy,
                           integral])


def _random_states(rng):
    x = np.zeros(37)
    R = rpy_to_rotation([*rng.normal(scale=0.1, size=2),
                         rng.uniform(-np.pi, np.pi)])
    x[:4] = RotationMatrix(R).ToQuaternion().wxyz()
    x[4:7] = [*(START + rng.normal(scale=0.3, size=2)), 2 * BALL.radius
              + 0.3]
    x[7:19] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    x[19:25] = rng.normal(scale=0.3, size=6)
    ball = np.zeros(13)
    ball[0] = 1.0
    ball[4:7] = [*(START + rng.normal(scale=0.3, size=2)), BALL.radius]
    ball[7:10] = rng.normal(scale=0.5, size=3)
    ball[10:13] = [*rng.normal(scale=0.3, size=2), 0.0]
    return x, ball


@pytest.mark.parametrize("ablate, lean, ki", [
    ((), "com", 0.0), (("lean_feedforward",), "com", 0.0),
    (("relative_damping",), "com", 0.0), (("rocking_schedule",), "com", 0.0),
    (("acceleration_feedforward",), "com", 0.0),
    (("weight_torque",), "com", 0.0),
    (("acceleration_feedforward", "weight_torque", "lean_feedforward",
      "relative_damping", "rocking_schedule"), "com", 0.0),
    ((), "trunk", 0.0), (("lean_feedforward",), "trunk", 0.0),
    ((), "com", 0.4), ((), "trunk", 4.0)])
def test_reference_tick_is_the_formulas(model, ablate, lean, ki):
    config = dc.replace(ReferenceConfig(), kind="circle", start_time=1.0,
                        ramp_time=2.0, radius=0.7, speed=0.3, lean=lean)
    config = dc.replace(config, gains=dc.replace(
        config.gains, kp_path=0.5, kd_path=0.2, ki_path=ki))
    system = BallReference(config, ball=BALL, body_height=BODY_HEIGHT,
                           period=0.002, start_xy=START,
                           parts=dict.fromkeys(ablate, False))
    rng = np.random.default_rng(41)
    for _ in range(40):
        x, ball = _random_states(rng)
        t = float(rng.choice([0.0, 0.004, rng.uniform(0.0, 12.0)]))
        step = float(rng.choice([0.0, 0.002]))
        xy = x[4:6] + rng.normal(scale=0.1, size=2)
        # An integral within its bound, or (ki 4) beyond it.
        integral = rng.normal(scale=0.05, size=2)
        got = kernels.reference_tick(t, step, xy, integral, x, ball,
                                     system.path.arrays(), system._settings)
        np.testing.assert_allclose(
            got, _expected(system, model, t, step, xy, x, ball, integral),
            rtol=1e-10, atol=1e-10)


def test_support_height_beyond_the_sphere_is_on_the_equator():
    """A trunk far off a small ball: every hip lies beyond the sphere's
    extent, the height is the centre's."""
    p_WC = np.array([0.3, 0.2, 0.15])
    assert kernels.support_height(np.array([2.0, 2.0]), 0.3, p_WC,
                                  0.1) == pytest.approx(0.15, abs=1e-15)


def test_a_ball_that_gives_holds_the_support_at_its_rest_height():
    """With centre_height (the loaded inflated ball's r_g), the tick is
    the tick of the ball's centre at that height, wherever the ball's
    centre bounces (every output)."""
    config = dc.replace(ReferenceConfig(), kind="circle", radius=0.7,
                        speed=0.3)
    given = dc.replace(BALL, centre_height=0.77)
    system = BallReference(config, ball=given, body_height=BODY_HEIGHT,
                           period=0.002, start_xy=START)
    plain = BallReference(config, ball=BALL, body_height=BODY_HEIGHT,
                          period=0.002, start_xy=START)
    rng = np.random.default_rng(43)
    for _ in range(10):
        x, ball = _random_states(rng)
        t = float(rng.uniform(0.0, 12.0))
        xy = x[4:6]
        got = kernels.reference_tick(t, 0.002, xy, np.zeros(2), x, ball,
                                     system.path.arrays(), system._settings)
        at_rest = ball.copy()
        at_rest[6] = 0.77
        expected = kernels.reference_tick(t, 0.002, xy, np.zeros(2), x,
                                          at_rest,
                                          plain.path.arrays(),
                                          plain._settings)
        assert ball[6] != 0.77
        np.testing.assert_array_equal(got, expected)


def test_the_path_integral_turns_with_the_heading_and_does_not_wind_up():
    """The error integrated in the path's frame: an error to the left of a
    path heading along +y is along -x in W, and its part across the path
    grows; beyond INTEGRATION_BAND it is held; it is bounded where its
    correction reaches MAX_INTEGRAL_CORRECTION; zero without the gain."""
    ki, dt = 0.2, 0.5
    along, across = kernels.path_integral(np.zeros(2), dt, -0.1, 0.0,
                                          np.cos(np.pi / 2),
                                          np.sin(np.pi / 2), ki)
    assert (along, across) == pytest.approx((0.0, 0.05), abs=1e-15)
    far = kernels.INTEGRATION_BAND * 1.01
    assert kernels.path_integral(np.array([0.01, 0.02]), dt, far, 0.0,
                                 np.cos(0.3), np.sin(0.3),
                                 ki) == pytest.approx((0.01, 0.02))
    bound = kernels.MAX_INTEGRAL_CORRECTION / ki
    held = kernels.path_integral(np.array([bound, 0.0]), dt, 0.1, 0.0,
                                 1.0, 0.0, ki)
    assert held == pytest.approx((bound, 0.0))
    assert kernels.path_integral(np.ones(2), dt, 0.1, 0.1, 1.0, 0.0,
                                 0.0) == (0.0, 0.0)
