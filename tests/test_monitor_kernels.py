"""The fall monitor's kernels (monitor_kernels.py) against the conditions
evaluated plainly on random states and flags: the trunk box's eight
corners against the ground clearance, the box's closest point to the
ball's centre (Drake's rotation of the state's quaternion), roll and pitch
from Drake's RollPitchYaw; the first contact flag in the documented order;
the off-ball time and non-finite states in fall_check."""

import itertools

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_ballbot.run import monitor_kernels as kernels
from drake_ballbot.core import robot

HALF = 0.5 * np.array(robot.TRUNK_COLLISION_BOX)
CLEARANCE, MAX_TILT, RADIUS = 0.005, 0.7, 1.0


def _plain_geometry(x, p_WC):
    R = RotationMatrix(Quaternion(x[:4] / np.linalg.norm(x[:4]))).matrix()
    corners = [x[4:7] + R @ (np.array(s) * HALF)
               for s in itertools.product((-1, 1), repeat=3)]
    if min(c[2] for c in corners) < CLEARANCE:
        return kernels.TRUNK_GROUND
    p_BC = R.T @ (p_WC - x[4:7])
    if np.linalg.norm(p_BC - np.clip(p_BC, -HALF, HALF)) < (RADIUS
                                                            + CLEARANCE):
        return kernels.TRUNK_BALL
    rpy = RollPitchYaw(RotationMatrix(R))
    if abs(rpy.roll_angle()) > MAX_TILT:
        return kernels.ROLL
    if abs(rpy.pitch_angle()) > MAX_TILT:
        return kernels.PITCH
    return kernels.NONE


def test_geometric_reason_is_the_box_and_the_tilt():
    rng = np.random.default_rng(81)
    seen = set()
    for _ in range(2000):
        x = np.zeros(37)
        x[:4] = rng.normal(size=4)
        x[4:7] = [*rng.normal(scale=0.5, size=2), rng.uniform(0.0, 2.6)]
        p_WC = np.array([*rng.normal(scale=0.3, size=2), RADIUS])
        expected = _plain_geometry(x, p_WC)
        seen.add(expected)
        assert kernels.geometric_reason(x, p_WC, True, RADIUS, CLEARANCE,
                                        MAX_TILT) == expected
    assert seen == {kernels.NONE, kernels.TRUNK_GROUND, kernels.TRUNK_BALL,
                    kernels.ROLL, kernels.PITCH}


def test_contact_reason_reports_the_first_flag():
    order = [(11, kernels.TRUNK_GROUND), (10, kernels.TRUNK_BALL),
             (8, kernels.LEG_BALL), (9, kernels.LEG_GROUND)]
    rng = np.random.default_rng(82)
    for _ in range(500):
        flags = (rng.uniform(size=12) < 0.2).astype(float)
        on_ball = bool(rng.integers(0, 2))
        expected = next((reason for index, reason in order if flags[index]),
                        kernels.NONE)
        if expected == kernels.NONE and on_ball and flags[4:8].any():
            expected = kernels.FOOT_GROUND
        assert kernels.contact_reason(flags, on_ball) == expected


def test_fall_check_off_the_ball_and_non_finite():
    x = np.zeros(37)
    x[0], x[6] = 1.0, 2.3
    ball = np.zeros(13)
    ball[4:7] = [0.0, 0.0, RADIUS]
    flags = np.zeros(12)
    args = (True, RADIUS, CLEARANCE, MAX_TILT, 0.26)
    # No foot on the ball: quiet up to off_ball_time, a fall after it.
    assert kernels.fall_check(1.2, 1.0, x, flags, ball, *args) == (0, 1.0)
    assert kernels.fall_check(1.3, 1.0, x, flags, ball, *args) == (
        kernels.OFF_BALL, 1.0)
    flags[2] = 1.0
    assert kernels.fall_check(1.3, 1.0, x, flags, ball, *args) == (0, 1.3)
    # Off the ball's scene the off-ball time does not count.
    assert kernels.fall_check(5.0, 0.0, x, np.zeros(12), ball, False,
                              *args[1:]) == (0, 0.0)
    for state in (x, ball):
        state[5] = np.nan
        assert kernels.fall_check(1.3, 1.0, x, flags, ball, *args) == (
            kernels.NON_FINITE, 1.0)
        state[5] = 0.0
    assert kernels.all_finite(np.array([0.0, np.inf])) is False
