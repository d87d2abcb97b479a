"""Kernels: the ball reference's tick (control/reference/ball_reference.py) in
one compiled call: the path's point and acceleration (paths_kernels.py), the
paper's PD terms with the lean (f_ref, tau_b_ref), the commanded robot
velocity, the desired trunk position on its leash, the support height
under the hips and (reference.lean trunk) the trunk's tilt.  The formulas
are those of ball_reference.py's docstring.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import trunk_rotation
from drake_ballbot.control.reference.paths_kernels import PATH, path_point
from drake_ballbot.core import jit, robot
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_VX,
    BALL_VY,
    BALL_X,
    BALL_Y,
    TRUNK_VX,
    TRUNK_VY,
    TRUNK_X,
    TRUNK_Y,
)

POSITION_LEASH = 0.1  # m
MAX_CORRECTION = 0.3  # m/s, bound on the path feedback velocity
MAX_INTEGRAL_CORRECTION = 0.1  # m/s, bound on its integral part
# The integral grows only while the ball is this close to its path: it is
# for a bias of centimetres, and wound up while a far start is joined it
# overshot the path (the yoga circle, true state: 0.15 m off at 7 s, 0.04
# without the integral).
INTEGRATION_BAND = 0.15  # m
MAX_ACCELERATION = 0.5  # m/s^2, bound on the feed-forward acceleration
FINITE_DIFFERENCE_STEP = 0.01  # s, for the path's acceleration

# The reference's numbers (BallReference builds them once), by name.
# The four part switches are 1.0 (on) or 0.0 (ball_reference.py's
# docstring, "Parts").
SETTINGS = ("start_time", "ramp_time", "kp_path", "kd_path", "ki_path",
            "kp_torque",
            "kd_torque", "max_pd_acceleration", "kp_velocity", "kd_velocity",
            "relative_damping", "lean_feedforward",
            "acceleration_feedforward", "weight_torque", "rho", "com_height",
            "lean_per_acceleration", "robot_mass", "gravity", "body_height",
            "unloaded_radius", "p_BCm_x", "p_BCm_y", "p_BCm_z", "trunk_lean",
            "tilt_height", "centre_height")
(START_TIME, RAMP_TIME, KP_PATH, KD_PATH, KI_PATH, KP_TORQUE, KD_TORQUE,
 MAX_PD,
 KP_VELOCITY, KD_VELOCITY, RELATIVE_DAMPING, LEAN_FEEDFORWARD,
 ACCELERATION_FEEDFORWARD, WEIGHT_TORQUE, RHO, COM_HEIGHT,
 LEAN_PER_ACCELERATION, ROBOT_MASS, GRAVITY, BODY_HEIGHT, UNLOADED_RADIUS,
 P_BCM_X, P_BCM_Y, P_BCM_Z, TRUNK_LEAN, TILT_HEIGHT,
 CENTRE_HEIGHT) = range(len(SETTINGS))

# The tick's outputs, one vector: BodyReference (12), BallPath (4),
# force_reference (3), ball_torque_reference (3), the desired trunk xy (2),
# the path error's integral in the path's frame (2).
OUTPUTS = (("body_reference", 0, 12), ("ball_path", 12, 16),
           ("force_reference", 16, 19), ("ball_torque_reference", 19, 22),
           ("xy", 22, 24), ("integral", 24, 26))
OUTPUT_SIZE = 26

_NOMINAL_HIPS = np.ascontiguousarray(robot.p_BF_nominal_xy, dtype=float)
_FOOT_RADIUS = robot.FOOT_RADIUS
# BodyReference's fields (signals.py): x y z roll pitch yaw vx vy . . . wz.
_X, _Y, _Z, _ROLL, _PITCH, _YAW, _VX, _VY, _WZ = 0, 1, 2, 3, 4, 5, 6, 7, 11


@jit.kernel(jit.F8_1D, jit.F8, jit.F8_1D, jit.F8)
def support_height(p_WB_xy, yaw, p_WC, radius):
    """Mean height of the foot centres on the sphere under the four hips
    of the trunk at p_WB_xy (xy) with `yaw`: the mean z of
    ball_model.drop_onto_sphere's points under the hips."""
    c, s = math.cos(yaw), math.sin(yaw)
    r_sq = (radius + _FOOT_RADIUS) ** 2
    total = 0.0
    for i in range(4):
        x, y = _NOMINAL_HIPS[i, 0], _NOMINAL_HIPS[i, 1]
        # The hip in W (xy), from the sphere's centre.
        dx = p_WB_xy[0] + (c * x - s * y) - p_WC[0]
        dy = p_WB_xy[1] + (s * x + c * y) - p_WC[1]
        # On the upper half; beyond the sphere's extent, on its equator.
        total += p_WC[2] + math.sqrt(max(r_sq - (dx * dx + dy * dy), 0.0))
    return total / 4


@jit.kernel(jit.F8, jit.F8, jit.F8)
def bounded(x, y, limit):
    """(x, y) scaled down to length `limit` if longer."""
    norm = math.hypot(x, y)
    if norm > limit:
        return x * (limit / norm), y * (limit / norm)
    return x, y


@jit.kernel(jit.F8_1D, jit.F8, jit.F8, jit.F8, jit.F8, jit.F8, jit.F8)
def path_integral(integral, dt, e_x, e_y, c, s, ki):
    """The ball's position error (W) integrated over dt in the path's
    frame (along its heading, at cos c and sin s, and across it): a bias
    that turns with the robot, as on a circle, stays put there.  Held
    while the error is beyond INTEGRATION_BAND and where its correction
    ki |I| reaches MAX_INTEGRAL_CORRECTION (no wind-up); zero when ki
    is."""
    if ki <= 0:
        return 0.0, 0.0
    if e_x * e_x + e_y * e_y > INTEGRATION_BAND * INTEGRATION_BAND:
        dt = 0.0
    ix = integral[0] + dt * (c * e_x + s * e_y)
    iy = integral[1] + dt * (c * e_y - s * e_x)
    return bounded(ix, iy, MAX_INTEGRAL_CORRECTION / ki)


@jit.kernel(jit.F8, jit.F8, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            PATH, jit.F8_1D)
def reference_tick(t, step, xy, integral, x_robot, x_ball, path, settings):
    """The reference at the tick t (OUTPUTS), the desired trunk xy moved
    `step` seconds along the commanded velocity from `xy`, and the path
    error's integral (along and across the path's heading, m s) carried
    `step` seconds on from `integral`.

    x_robot (37), x_ball (13): the plant states; path: paths_kernels.PATH
    (paths.Path.arrays); settings: SETTINGS."""
    S = settings
    out = np.zeros(OUTPUT_SIZE)
    # The ball: centre p_WC, its velocity (xy).
    px_b, py_b = x_ball[BALL_X], x_ball[BALL_Y]
    vx_b, vy_b = x_ball[BALL_VX], x_ball[BALL_VY]
    point = path_point(path, t)
    e_px, e_py = point[0] - px_b, point[1] - py_b
    e_vx, e_vy = point[2] - vx_b, point[3] - vy_b
    # The feedback fades in from start_time over ramp_time.
    since = t - S[START_TIME]
    ease = 0.0
    if since > 0:
        ease = 1.0 if S[RAMP_TIME] <= 0 else min(1.0, since / S[RAMP_TIME])
    # The path's acceleration: a central difference of its velocity
    # (one-sided at t = 0), bounded.
    h = FINITE_DIFFERENCE_STEP
    t_before = max(t - h, 0.0)
    after = path_point(path, t + h)
    before = path_point(path, t_before)
    ax, ay = bounded((after[2] - before[2]) / (t + h - t_before),
                     (after[3] - before[3]) / (t + h - t_before),
                     MAX_ACCELERATION)
    # d - lean: the centre of mass's offset from the ball beyond the lean
    # it needs (p_Cm = p_WB + R_WB p_BCm, xy).
    R_WB = trunk_rotation(x_robot)
    cm_x = x_robot[TRUNK_X] + (R_WB[0, 0] * S[P_BCM_X]
                               + R_WB[0, 1] * S[P_BCM_Y]
                               + R_WB[0, 2] * S[P_BCM_Z])
    cm_y = x_robot[TRUNK_Y] + (R_WB[1, 0] * S[P_BCM_X]
                               + R_WB[1, 1] * S[P_BCM_Y]
                               + R_WB[1, 2] * S[P_BCM_Z])
    # The lean for the path's acceleration, for the velocity command and
    # (with the acceleration feed-forward) for the torque.
    lean_x = S[LEAN_PER_ACCELERATION] * ax
    lean_y = S[LEAN_PER_ACCELERATION] * ay
    lean_error_x = (cm_x - px_b) - S[LEAN_FEEDFORWARD] * lean_x
    lean_error_y = (cm_y - py_b) - S[LEAN_FEEDFORWARD] * lean_y
    # v_r_ref = v_b_ref + sat(path feedback) - kp_v (d - lean) - kd_v v_rel.
    # The path's heading, for its frame here and the trunk's lean below.
    c, s = math.cos(point[4]), math.sin(point[4])
    ix, iy = path_integral(integral, step * ease, e_px, e_py, c, s,
                           S[KI_PATH])
    out[24], out[25] = ix, iy
    # Its correction back in W.
    cx, cy = bounded(
        ease * (S[KP_PATH] * e_px + S[KD_PATH] * e_vx)
        + S[KI_PATH] * (c * ix - s * iy),
        ease * (S[KP_PATH] * e_py + S[KD_PATH] * e_vy)
        + S[KI_PATH] * (s * ix + c * iy),
        MAX_CORRECTION)
    damped_x, damped_y = x_robot[TRUNK_VX], x_robot[TRUNK_VY]     # v_WB (xy)
    if S[RELATIVE_DAMPING] > 0:
        damped_x, damped_y = damped_x - vx_b, damped_y - vy_b
    vx = (point[2] + cx) - S[KP_VELOCITY] * lean_error_x - S[
        KD_VELOCITY] * damped_x
    vy = (point[3] + cy) - S[KP_VELOCITY] * lean_error_y - S[
        KD_VELOCITY] * damped_y
    # The PD as an acceleration, bounded in length.
    a_pd_x = ease * (S[KP_TORQUE] * e_px + S[KD_TORQUE] * e_vx)
    a_pd_y = ease * (S[KP_TORQUE] * e_py + S[KD_TORQUE] * e_vy)
    if S[MAX_PD] > 0:
        a_pd_x, a_pd_y = bounded(a_pd_x, a_pd_y, S[MAX_PD])
    # tau_b_ref = z x [rho (a_ff + a_pd) + M g (d - lean_ff)] (the weight
    # term with weight_torque); f_ref = M a_ff - (rho / H) a_pd; a_ff the
    # path's acceleration with the acceleration feed-forward, else zero.
    a_ff_x = S[ACCELERATION_FEEDFORWARD] * ax
    a_ff_y = S[ACCELERATION_FEEDFORWARD] * ay
    weight = S[WEIGHT_TORQUE] * S[ROBOT_MASS] * S[GRAVITY]
    wx = S[RHO] * (a_ff_x + a_pd_x) + weight * (
        (cm_x - px_b) - S[LEAN_PER_ACCELERATION] * a_ff_x)
    wy = S[RHO] * (a_ff_y + a_pd_y) + weight * (
        (cm_y - py_b) - S[LEAN_PER_ACCELERATION] * a_ff_y)
    out[19], out[20] = -wy, wx
    out[16] = S[ROBOT_MASS] * a_ff_x - S[RHO] / S[COM_HEIGHT] * a_pd_x
    out[17] = S[ROBOT_MASS] * a_ff_y - S[RHO] / S[COM_HEIGHT] * a_pd_y
    # The desired trunk xy, on its leash.
    x = min(max(xy[0] + step * vx, x_robot[TRUNK_X] - POSITION_LEASH),
            x_robot[TRUNK_X] + POSITION_LEASH)
    y = min(max(xy[1] + step * vy, x_robot[TRUNK_Y] - POSITION_LEASH),
            x_robot[TRUNK_Y] + POSITION_LEASH)
    out[22], out[23] = x, y
    # reference.lean trunk: the trunk's z axis along (lean, h), from the
    # feet to the centre of mass; the feet under the hips along it,
    # body_height lean / h behind the trunk.  com: level, feet under it.
    support_xy = out[22:24].copy()
    if S[TRUNK_LEAN] > 0:
        # The lean the velocity command asks for (none without the lean
        # feed-forward).
        tilt_x = S[LEAN_FEEDFORWARD] * lean_x
        tilt_y = S[LEAN_FEEDFORWARD] * lean_y
        h = S[TILT_HEIGHT]
        forward, left = c * tilt_x + s * tilt_y, c * tilt_y - s * tilt_x
        out[_PITCH] = math.atan2(forward, h)
        out[_ROLL] = -math.atan2(left, math.hypot(forward, h))
        support_xy[0] -= S[BODY_HEIGHT] * tilt_x / h
        support_xy[1] -= S[BODY_HEIGHT] * tilt_y / h
    # The support under the ball's centre as it is, or (centre_height > 0,
    # a ball that gives) at its loaded rest height, so that the trunk does
    # not follow the ball bouncing on the ground.
    p_WC = x_ball[BALL_POSITION].copy()
    if S[CENTRE_HEIGHT] > 0:
        p_WC[2] = S[CENTRE_HEIGHT]
    z = support_height(support_xy, point[4], p_WC,
                       S[UNLOADED_RADIUS]) + S[BODY_HEIGHT]
    out[_X], out[_Y], out[_Z], out[_YAW] = x, y, z, point[4]
    out[_VX], out[_VY], out[_WZ] = vx, vy, point[5]
    out[12:16] = point[0:4]
    return out
