"""Kernels: the fall monitor's check (monitor.py) in one compiled call.

The conditions, in the order they are reported: a non-finite plant state;
the contact flags (contact_forces.ContactFlags: trunk on the ground, on the
ball, a leg on the ball, on the ground, and on the ball's scene a foot on
the ground); the geometry (the trunk's collision box within the clearance
of the ground or of the ball, roll or pitch beyond max_tilt); on the ball,
no foot on it for longer than off_ball_time.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import trunk_rotation
from drake_ballbot.core import jit, robot
from drake_ballbot.core.layouts import BALL_POSITION, X_POSITION

FALL_REASONS = ("", "trunk touched the ground", "trunk touched the ball",
                "roll beyond limit", "pitch beyond limit",
                "no foot on the ball", "leg touched the ball",
                "leg touched the ground", "foot on the ground",
                "non-finite state")
(NONE, TRUNK_GROUND, TRUNK_BALL, ROLL, PITCH, OFF_BALL, LEG_BALL, LEG_GROUND,
 FOOT_GROUND, NON_FINITE) = range(len(FALL_REASONS))

# ContactFlags' layout: foot_ball_* (4), foot_ground_* (4), leg_ball,
# leg_ground, trunk_ball, trunk_ground.
_FOOT_BALL, _FOOT_GROUND = 0, 4
_LEG_BALL, _LEG_GROUND, _TRUNK_BALL, _TRUNK_GROUND = 8, 9, 10, 11

_HALF_BOX = 0.5 * np.array(robot.TRUNK_COLLISION_BOX, dtype=float)


@jit.kernel(jit.F8_1D)
def all_finite(x):
    """Whether every entry of x is finite."""
    for value in x:
        if not math.isfinite(value):
            return False
    return True


@jit.kernel(jit.F8_1D, jit.B1)
def contact_reason(flags, on_ball_scene):
    """The first fall read from the contact flags (ContactFlags), 0 if
    none."""
    if flags[_TRUNK_GROUND] > 0.5:
        return TRUNK_GROUND
    if flags[_TRUNK_BALL] > 0.5:
        return TRUNK_BALL
    if flags[_LEG_BALL] > 0.5:
        return LEG_BALL
    if flags[_LEG_GROUND] > 0.5:
        return LEG_GROUND
    if on_ball_scene:
        for i in range(4):
            if flags[_FOOT_GROUND + i] > 0.5:
                return FOOT_GROUND
    return NONE


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.B1, jit.F8, jit.F8, jit.F8)
def geometric_reason(x_robot, p_WC, on_ball_scene, ball_radius,
                     trunk_clearance, max_tilt):
    """The first condition read from the robot's state (37) alone, with the
    ball's centre p_WC on the ball's scene: trunk clearance to the ground
    and the ball, then tilt; 0 if none."""
    R_WB = trunk_rotation(x_robot)
    p_WB = x_robot[X_POSITION]
    # The collision box's lowest corner: p_WB_z + sum_c |R_zc| half_c.
    lowest = p_WB[2]
    for c in range(3):
        lowest -= abs(R_WB[2, c]) * _HALF_BOX[c]
    if lowest < trunk_clearance:
        return TRUNK_GROUND
    if on_ball_scene:
        # The ball's centre in B, and its distance to the box.
        distance_sq = 0.0
        for c in range(3):
            p_BC = 0.0
            for r in range(3):
                p_BC += R_WB[r, c] * (p_WC[r] - p_WB[r])
            beyond = abs(p_BC) - _HALF_BOX[c]
            if beyond > 0:
                distance_sq += beyond * beyond
        if math.sqrt(distance_sq) < ball_radius + trunk_clearance:
            return TRUNK_BALL
    roll = math.atan2(R_WB[2, 1], R_WB[2, 2])
    pitch = math.asin(min(max(-R_WB[2, 0], -1.0), 1.0))
    if abs(roll) > max_tilt:
        return ROLL
    if abs(pitch) > max_tilt:
        return PITCH
    return NONE


@jit.kernel(jit.F8, jit.F8, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.B1, jit.F8,
            jit.F8, jit.F8, jit.F8)
def fall_check(t, last_on_ball, x_robot, flags, x_ball, on_ball_scene,
               ball_radius, trunk_clearance, max_tilt, off_ball_time):
    """(reason (index into FALL_REASONS, 0 if none), the updated last time
    a foot was on the ball) at time t."""
    if not all_finite(x_robot) or (on_ball_scene and not all_finite(x_ball)):
        return NON_FINITE, last_on_ball
    reason = contact_reason(flags, on_ball_scene)
    if reason == NONE:
        reason = geometric_reason(x_robot, x_ball[BALL_POSITION],
                                  on_ball_scene,
                                  ball_radius, trunk_clearance, max_tilt)
    if on_ball_scene:
        on_ball = False
        for i in range(4):
            on_ball = on_ball or flags[_FOOT_BALL + i] > 0.5
        if on_ball or t == 0:
            last_on_ball = t
        elif reason == NONE and t - last_on_ball > off_ball_time:
            reason = OFF_BALL
    return reason, last_on_ball
