"""The swing kernels (control/feet/swing_kernels.py) against plain evaluations
on random knots, durations, heights and phases: the curve is the cubic
Hermite polynomial (horizontal) and the two smoothstep halves (height)
written out here, its velocity and acceleration the finite differences of
its position in time; the tick latches the stance feet (Drake's plant
feet, bounded horizontal velocities) and gives each swing leg the curve
from its latched lift-off to its foothold."""

import numpy as np
import pytest
from pydrake.math import RotationMatrix

from drake_ballbot.control.feet.swing_kernels import (
    MAX_LIFTOFF_SPEED,
    swing_curve,
    swing_tick,
)
from drake_ballbot.core import robot

from oracles.robot import RobotModel, rpy_to_rotation


def _plain(knots, phi, T, h):
    """Position of the swing at phase phi, by its formulas."""
    phi = min(max(phi, 0.0), 1.0)
    p0, m0, pf, mf = knots
    xy = ((2 * phi**3 - 3 * phi**2 + 1) * p0 + (phi**3 - 2 * phi**2 + phi)
          * m0 + (-2 * phi**3 + 3 * phi**2) * pf + (phi**3 - phi**2) * mf)
    apex = max(p0[2], pf[2]) + h
    start, end, s = ((p0[2], apex, 2 * phi) if phi < 0.5
                     else (apex, pf[2], 2 * phi - 1))
    z = start + (end - start) * (3 * s**2 - 2 * s**3)
    return np.array([xy[0], xy[1], z])


def _random_swing(rng):
    T = float(rng.uniform(0.08, 0.3))
    knots = np.array([rng.normal(size=3), T * rng.normal(size=3),
                      rng.normal(size=3), T * rng.normal(size=3)])
    knots[[1, 3], 2] = 0.0
    return knots, T, float(rng.uniform(0.02, 0.1))


def test_curve_is_the_polynomials_and_their_derivatives():
    rng = np.random.default_rng(61)
    dt = 1e-6
    for _ in range(20):
        knots, T, h = _random_swing(rng)
        for phi in rng.uniform(0.01, 0.99, size=20):
            if abs(phi - 0.5) < 0.01:
                continue      # the vertical acceleration jumps at the apex
            p, v, a = swing_curve(knots, phi, T, h)
            np.testing.assert_allclose(p, _plain(knots, phi, T, h),
                                       atol=1e-12)
            t = phi * T
            plus, minus = (_plain(knots, (t + s) / T, T, h)
                           for s in (dt, -dt))
            np.testing.assert_allclose(v, (plus - minus) / (2 * dt),
                                       rtol=1e-5, atol=1e-5)
            v_plus, v_minus = (swing_curve(knots, (t + s) / T, T, h)[1]
                               for s in (dt, -dt))
            np.testing.assert_allclose(a, (v_plus - v_minus) / (2 * dt),
                                       rtol=1e-5, atol=1e-3)
        # Clamped outside [0, 1].
        np.testing.assert_allclose(swing_curve(knots, -0.2, T, h)[0],
                                   knots[0], atol=1e-12)
        np.testing.assert_allclose(swing_curve(knots, 1.3, T, h)[0],
                                   knots[2], atol=1e-12)


@pytest.mark.parametrize("match_support", [False, True])
def test_tick_latches_and_swings(match_support):
    model = RobotModel()
    rng = np.random.default_rng(62)
    swing_time = np.array([0.13, 0.13, 0.15, 0.11])
    for _ in range(10):
        x = np.zeros(37)
        R = rpy_to_rotation(rng.normal(scale=0.2, size=3))
        x[:4] = RotationMatrix(R).ToQuaternion().wxyz()
        x[4:7] = rng.normal(size=3)
        x[7:19] = (np.tile(robot.STAND_JOINT_ANGLES, 4)
                   + rng.normal(scale=0.2, size=12))
        x[19:] = rng.normal(scale=3.0, size=18)
        contact = rng.integers(0, 2, size=4).astype(float)
        phase = rng.uniform(0, 1, size=4)
        footholds, velocities = rng.normal(size=12), rng.normal(size=12)
        liftoff = rng.normal(size=24)
        latched, reference = swing_tick(x, contact, phase, footholds,
                                        velocities, liftoff, swing_time,
                                        0.06, match_support)
        model.update(x[:19], x[19:])
        previous = liftoff.reshape(2, 4, 3)
        latched, reference = latched.reshape(2, 4, 3), reference.reshape(
            3, 4, 3)
        for i in range(4):
            if contact[i]:
                p_WF = model.foot_positions()[i]
                np.testing.assert_allclose(latched[0, i], p_WF, atol=1e-12)
                v_WF = model.foot_jacobian(i) @ x[19:]
                expected_v = (np.r_[np.clip(v_WF[:2], -MAX_LIFTOFF_SPEED,
                                            MAX_LIFTOFF_SPEED), 0.0]
                              if match_support else previous[1, i])
                np.testing.assert_allclose(latched[1, i], expected_v,
                                           atol=1e-12)
                np.testing.assert_allclose(reference[0, i], p_WF,
                                           atol=1e-12)
                np.testing.assert_array_equal(reference[1:, i], 0.0)
                continue
            np.testing.assert_array_equal(latched[:, i], previous[:, i])
            T = swing_time[i]
            v_land = velocities[3 * i:3 * i + 3] if match_support else 0
            knots = np.array([previous[0, i], T * previous[1, i],
                              footholds[3 * i:3 * i + 3],
                              T * v_land * np.ones(3)])
            np.testing.assert_allclose(
                reference[0, i], _plain(knots, phase[i], T, 0.06),
                atol=1e-12)


def test_a_leg_without_swing_time_stays_where_it_stands():
    """The stand gait has no swing (swing_time 0): a leg the schedule reads
    unloaded is held at its foot, not divided by its zero duration."""
    model = RobotModel()
    x = np.zeros(37)
    x[0] = 1.0
    x[6] = 0.3
    x[7:19] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    latched, reference = swing_tick(
        x, np.zeros(4), np.full(4, 0.5), np.ones(12), np.zeros(12),
        np.zeros(24), np.zeros(4), 0.06, True)
    model.update(x[:19], x[19:])
    np.testing.assert_allclose(reference.reshape(3, 4, 3)[0],
                               model.foot_positions(), atol=1e-12)
    np.testing.assert_array_equal(reference.reshape(3, 4, 3)[1:], 0.0)
    np.testing.assert_allclose(latched.reshape(2, 4, 3)[0],
                               model.foot_positions(), atol=1e-12)
