"""The foothold planner's kernels (control/feet/footstep_kernels.py) against
plain computations on random inputs: points dropped onto spheres lie on
them (|p - c| = R), straight above or below the point when inside its
extent, on the equator towards it otherwise; the rolling ball's surface
velocity is w x (p - p_G); the heuristic footholds are the moving-support
Raibert formula of footstep.py's docstring written out with numpy and the
plant's feet (Drake), for tilted references too (the hips' pattern about
the point under the trunk along the reference's z axis); the tick adds
the QP's displacements, lands and gives the support's velocity; the
touch-down torque is sum r_b x (-f); and the foot placement QP's matrices
are the per-foot blocks."""

import math

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from drake_ballbot.control.feet import footstep_kernels as kernels
from drake_ballbot.control.feet.gait import Gait
from drake_ballbot.core import robot

from oracles.robot import RobotModel, rpy_to_rotation

RADIUS = 0.9
# The feet's surface radius and the landing radius, apart from the rolling
# radius RADIUS (a loaded inflated ball, ball_model.BallParameters) so that
# each use is checked.
SURFACE = 0.84
LANDING = 0.87
SCALE = 0.8   # the footholds pulled toward the ball's axis (a ball that gives)


@pytest.fixture(scope="module")
def model():
    return RobotModel()


def test_drop_onto_sphere_lands_on_it():
    rng = np.random.default_rng(51)
    points = rng.normal(scale=1.0, size=(200, 3))
    centres = rng.normal(scale=0.3, size=(200, 3))
    dropped = kernels.drop_onto_sphere(points, centres, 0.75)
    np.testing.assert_allclose(np.linalg.norm(dropped - centres, axis=1),
                               0.75, atol=1e-12)
    d = points[:, :2] - centres[:, :2]
    inside = np.linalg.norm(d, axis=1) < 0.75
    assert 20 < inside.sum() < 180
    np.testing.assert_allclose(dropped[inside, :2], points[inside, :2])
    assert np.all(dropped[inside, 2] >= centres[inside, 2])
    e = dropped[~inside, :2] - centres[~inside, :2]
    np.testing.assert_allclose(d[~inside, 0] * e[:, 1]
                               - d[~inside, 1] * e[:, 0], 0.0, atol=1e-12)
    assert np.all(np.sum(d[~inside] * e, axis=1) > 0)
    np.testing.assert_allclose(dropped[~inside, 2], centres[~inside, 2])


def test_surface_velocity_and_touchdown_torque():
    rng = np.random.default_rng(52)
    points, centres = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    w = rng.normal(size=3)
    p_G = centres - [0.0, 0.0, RADIUS]
    np.testing.assert_allclose(
        kernels.surface_velocity(points, centres, w, RADIUS),
        np.cross(w, points - p_G), atol=1e-14)
    f, r_b = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    np.testing.assert_allclose(kernels.touchdown_ball_torque(f, r_b),
                               np.cross(r_b, -f).sum(axis=0), atol=1e-14)


def _states(rng):
    x = np.zeros(37)
    R = rpy_to_rotation([*rng.normal(scale=0.1, size=2),
                         rng.uniform(-np.pi, np.pi)])
    x[:4] = RotationMatrix(R).ToQuaternion().wxyz()
    ball = np.zeros(13)
    ball[4:7] = [*rng.normal(scale=0.2, size=2), RADIUS]
    ball[7:10] = rng.normal(scale=0.4, size=3)
    ball[10:13] = [*rng.normal(scale=0.3, size=2), 0.0]
    # The trunk over the ball, its footholds within the sphere's extent.
    x[4:7] = [*(ball[4:6] + rng.normal(scale=0.05, size=2)),
              2 * RADIUS + 0.3]
    x[7:19] = (np.tile(robot.STAND_JOINT_ANGLES, 4)
               + rng.normal(scale=0.1, size=12))
    x[19:] = rng.normal(scale=0.3, size=18)
    reference = np.zeros(12)
    reference[[6, 7, 11]] = rng.normal(scale=0.3, size=3)
    # A tilted reference (reference.lean trunk) about any yaw.
    reference[3:6] = [*rng.normal(scale=0.2, size=2),
                      rng.uniform(-np.pi, np.pi)]
    return x, reference, ball, R


def _drop(points, centres, radius):
    """Onto the upper half: z from |p - c| = radius (inside the extent)."""
    out = points.copy()
    d = points[:, :2] - centres[:, :2]
    assert np.all(np.linalg.norm(d, axis=1) < radius)
    out[:, 2] = centres[:, 2] + np.sqrt(radius**2 - np.sum(d**2, axis=1))
    return out


def _raibert(model, gait, t, x, reference, ball, R, on_ball, moving,
             gain=0.03, limit=0.2):
    """The heuristic of footstep.py's docstring, leg by leg."""
    contact, phase = gait.schedule(t)
    T_st, T_sw = gait.stance_time, gait.swing_time
    t_td = np.where(contact, (1 - phase) * T_st + T_sw,
                    (1 - phase) * T_sw)
    yaw = math.atan2(R[1, 0], R[0, 0])
    v = np.array([x[22], x[23], 0.0])
    v_ref = np.array([reference[6], reference[7], 0.0])
    w_ref = np.array([0.0, 0.0, reference[11]])
    q = x[:19].copy()
    q[:4] /= np.linalg.norm(q[:4])
    model.update(q, x[19:])
    support = (model.foot_positions()[:, 2].mean() if on_ball
               else robot.FOOT_RADIUS)
    h = max(x[6] - support, 0.05)
    # Under the trunk along the reference's z axis, at the feet's height.
    z_B = rpy_to_rotation(reference[3:6])[:, 2]
    below = x[4:7] - np.array([*(h * z_B[:2] / z_B[2]), 0.0])
    footholds = np.zeros((4, 3))
    for i in range(4):
        turn = yaw + reference[11] * (t_td[i] + T_st[i] / 2)
        hip = (below + t_td[i] * v_ref
               + np.append(rpy_to_rotation([0, 0, turn])[:2, :2]
                           @ robot.p_BF_nominal_xy[i], 0.0))
        v_s = np.zeros(3)
        if on_ball and moving:
            c = ball[4:7] + t_td[i] * ball[10:13]
            under = _drop(hip[None], c[None], SURFACE + robot.FOOT_RADIUS)[0]
            v_s = np.cross(ball[7:10], under - (c - [0, 0, RADIUS]))
            v_s[2] = 0.0
        offset = ((v - v_s) * T_st[i] / 2 + gain * (v - v_ref)
                  + 0.5 * np.sqrt(h / 9.81) * np.cross(v, w_ref))
        offset[:2] = np.clip(offset[:2], -limit, limit)
        footholds[i] = hip + [offset[0], offset[1], 0.0]
    return footholds, contact, (1 - phase) * T_sw * ~contact


@pytest.mark.parametrize("on_ball, moving", [(False, False), (True, False),
                                             (True, True)])
def test_heuristic_and_tick_are_the_formula(model, on_ball, moving):
    gait = Gait.named("trot", 0.26, start=0.1)
    rng = np.random.default_rng(53)
    for _ in range(30):
        x, reference, ball, R = _states(rng)
        t = float(rng.uniform(0.0, 2.0))
        expected, contact, touchdown = _raibert(
            model, gait, t, x, reference, ball, R, on_ball, moving)
        c, phase, ttd = gait.contact_phase_touchdown(t)
        got = kernels.heuristic_footholds(
            x, reference, ball, c, phase, ttd, gait.stance_time,
            gait.swing_time, on_ball, moving, RADIUS, SURFACE, 0.03, 0.2)
        np.testing.assert_allclose(got, expected, atol=1e-12)
        # The tick: plus the displacements, landed, the support's velocity.
        dp = rng.normal(scale=0.02, size=12)
        footholds, velocities = kernels.footholds_tick(
            t, *gait.kernel_arguments(), x, reference, ball, dp, on_ball,
            moving, moving, RADIUS, SURFACE, LANDING, SCALE, 0.03, 0.2)
        moved = expected + dp.reshape(4, 3)
        centres = ball[4:7] + touchdown[:, None] * ball[10:13]
        if on_ball:
            moved[:, :2] = centres[:, :2] + SCALE * (moved[:, :2]
                                                     - centres[:, :2])
            landed = _drop(moved, centres, LANDING + robot.FOOT_RADIUS
                           - kernels.TOUCHDOWN_DEPTH)
        else:
            landed = moved.copy()
            landed[:, 2] = robot.FOOT_RADIUS - kernels.TOUCHDOWN_DEPTH
        np.testing.assert_allclose(footholds.reshape(4, 3), landed,
                                   atol=1e-12)
        expected_v = (np.cross(ball[7:10], landed - (centres
                                                     - [0, 0, RADIUS]))
                      if moving else np.zeros((4, 3)))
        np.testing.assert_allclose(velocities.reshape(4, 3), expected_v,
                                   atol=1e-12)


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


def test_foot_placement_qp_data_are_the_per_foot_blocks():
    rng = np.random.default_rng(54)
    for n in (1, 2, 3):
        f, r, r_b, p_b = (rng.normal(size=(n, 3)) for _ in range(4))
        tau_ref = rng.normal(size=3)
        weights = rng.uniform(0.1, 10.0, size=4)
        H, g, C, b = kernels.foot_placement_qp_data(
            f, r, r_b, p_b, tau_ref, *weights, 0.05)
        M_robot = np.hstack([-_skew(fi) for fi in f]
                            + [_skew(ri) for ri in r])
        M_ball = np.hstack([_skew(fi)[:2] for fi in f]
                           + [-_skew(ri)[:2] for ri in r_b])
        error = (tau_ref - np.cross(r_b, -f).sum(axis=0))[:2]
        expected_H = (2 * weights[0] * M_robot.T @ M_robot
                      + 2 * weights[1] * M_ball.T @ M_ball
                      + np.diag(np.r_[np.full(3 * n, 2 * weights[2]),
                                      np.full(3 * n, 2 * weights[3])]))
        np.testing.assert_allclose(H, expected_H, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g, -2 * weights[1] * M_ball.T @ error,
                                   rtol=1e-12, atol=1e-12)
        # Columns: tangency dp_i . p_bi, then dp >= -max, -dp >= -max.
        z = rng.normal(size=6 * n)
        dp = z[:3 * n].reshape(n, 3)
        np.testing.assert_allclose(
            C.T @ z, np.r_[np.sum(dp * p_b, axis=1), z[:3 * n], -z[:3 * n]],
            atol=1e-12)
        np.testing.assert_array_equal(b, np.r_[np.zeros(n),
                                               np.full(6 * n, -0.05)])


def test_foot_placement_problem_and_result_are_the_plain_ones():
    """The QP's legs (swing legs loaded somewhere in the plan), their
    forces at their first loaded step and their geometry at the landed
    heuristic footholds; then the displacements spread to the four legs
    and the touch-down torque errors before and after."""
    rng = np.random.default_rng(55)
    p_BCm = np.array([0.01, -0.005, -0.02])
    for _ in range(30):
        x, _, ball, R = _states(rng)
        contact = rng.integers(0, 2, size=4).astype(float)
        plan = rng.normal(size=(10, 4, 3))
        plan[rng.uniform(size=(10, 4)) < 0.6] = 0.0
        heuristic = x[4:7] + rng.normal(scale=0.15, size=(4, 3))
        ttd = rng.uniform(0.0, 0.2, size=4) * (1 - contact)
        legs, f, r, r_b, p_b, p_WG = kernels.foot_placement_problem(
            x, plan, contact, heuristic, ball, ttd, RADIUS, LANDING, p_BCm)
        loaded = np.abs(plan).sum(axis=2) > 0
        expected_legs = np.flatnonzero((contact == 0) & loaded.any(axis=0))
        np.testing.assert_array_equal(legs, expected_legs)
        centres = ball[4:7] + ttd[:, None] * ball[10:13]
        landed = _drop(heuristic, centres, LANDING + robot.FOOT_RADIUS
                       - kernels.TOUCHDOWN_DEPTH)
        ground = centres - [0.0, 0.0, RADIUS]
        p_WCm = x[4:7] + R @ p_BCm
        np.testing.assert_array_equal(
            f, plan[loaded.argmax(axis=0)[legs], legs])
        np.testing.assert_allclose(r, landed[legs] - p_WCm, atol=1e-12)
        np.testing.assert_allclose(r_b, landed[legs] - ground[legs],
                                   atol=1e-12)
        np.testing.assert_allclose(p_b, landed[legs] - centres[legs],
                                   atol=1e-12)
        np.testing.assert_allclose(p_WG, ground[legs], atol=1e-12)
        dp = rng.normal(scale=0.02, size=(len(legs), 3))
        tau_ref = rng.normal(size=3)
        displacements, before, after = kernels.foot_placement_result(
            heuristic, legs, dp, ball, ttd, LANDING, f, p_WG, tau_ref)
        expected_dp = np.zeros((4, 3))
        expected_dp[legs] = dp
        np.testing.assert_array_equal(displacements, expected_dp.ravel())
        adjusted = _drop(heuristic + expected_dp, centres, LANDING
                         + robot.FOOT_RADIUS - kernels.TOUCHDOWN_DEPTH)
        for footholds, error in ((landed, before), (adjusted, after)):
            tau = np.cross(footholds[legs] - p_WG, -f).sum(axis=0)
            assert error == pytest.approx(
                np.linalg.norm((tau - tau_ref)[:2]), abs=1e-12)
