"""Trunk orientation from the IMU: a complementary (Mahony) filter.

The gyro is integrated on SO(3); the accelerometer's specific force, which
points up in the trunk frame when the trunk does not accelerate, pulls roll
and pitch towards it with gain `tilt_gain` (1/s) and estimates the gyro's
roll and pitch bias with gain `bias_gain`.  Yaw has no such reference (no
magnetometer): it is integrated from the gyro and drifts with the gyro's
yaw bias, as MIT's does between resets.  Readings far from 1 g (a landing,
a push) are not trusted for tilt.

On a soft ball the trunk bounces on the sinking feet (|f| 10 +- 2.8 m/s^2
on the 1600 Pa yoga ball, a third of the readings outside the 1 g window)
and the readings that pass the window do not average to gravity: roll and
pitch settle 0.016 rad off, which tilts the legs' kinematics and puts
g 0.016 = 0.16 m/s^2 of false acceleration into the trunk filter.  There
the tilt reference is the accelerometer less the trunk's acceleration
(motion_tilt_correction): f_B - R_WB^T a_WB points up whatever the trunk
does, a_WB the trunk filter's, whose velocity the legs anchor.
"""

import numpy as np

from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.core.rotations import cross, exp_so3

TILT_WINDOW = 0.25  # accelerometer used for tilt only within 1 g +- this


def tilt_from_accelerometer(f_B, yaw):
    """R_WB with the given yaw whose up axis agrees with a specific force
    f_B measured at rest."""
    up_B = f_B / np.linalg.norm(f_B)
    roll = np.arctan2(up_B[1], up_B[2])
    pitch = np.arctan2(-up_B[0], np.hypot(up_B[1], up_B[2]))
    cr, sr, cp, sp = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def orthonormalize(R):
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def gravity_tilt_correction(R_WB, f_B):
    """The tilt error (B) that the specific force f_B shows if the trunk
    does not accelerate: up measured x up predicted, the rotation that
    turns the prediction towards the measurement; zero for a reading far
    from 1 g."""
    norm = np.linalg.norm(f_B)
    if abs(norm - GRAVITY) < TILT_WINDOW * GRAVITY:
        return cross(f_B / norm, R_WB[2])
    return np.zeros(3)


def motion_tilt_correction(R_WB, f_B, a_WB):
    """The tilt error (B) with the trunk accelerating at a_WB (W): then
    f_B - R_WB^T a_WB = -R_WB^T g is up.  Scaled by 1/g, not normalized:
    linear in a_WB, so that its noise (a velocity estimate's rate) averages
    out in the filter instead of biasing it."""
    up_B = (np.asarray(f_B) - R_WB.T @ a_WB) / GRAVITY
    return cross(up_B, R_WB[2])


def orientation_step(R_WB, gyro_bias, w_B_measured, f_B, dt, *, tilt_gain,
                     bias_gain, correction=None):
    """One filter step.

    Args:
        R_WB: current estimate; gyro_bias: current gyro bias estimate (B).
        w_B_measured, f_B: the gyro and accelerometer readings (B).
        dt: time since the last step (s).
        correction: the tilt error (B) to correct; None: the
            accelerometer's at rest (gravity_tilt_correction of f_B).
    Returns (R_WB, gyro_bias, w_B): the new estimate, bias and the
    bias-corrected angular velocity (B).
    """
    w_B = w_B_measured - gyro_bias
    if correction is None:
        correction = gravity_tilt_correction(R_WB, f_B)
    gyro_bias = gyro_bias - bias_gain * correction * dt
    R_WB = orthonormalize(R_WB @ exp_so3((w_B + tilt_gain * correction)
                                         * dt))
    return R_WB, gyro_bias, w_B
