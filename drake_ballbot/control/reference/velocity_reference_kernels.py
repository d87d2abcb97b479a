"""Kernels: the flat-ground velocity reference's tick
(control/reference/velocity_reference.py) in one compiled call: the command at
t, rotated into W with the measured yaw, the desired pose integrated on its
leash, and the body reference.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import trunk_rotation
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import TRUNK_X, TRUNK_Y

POSITION_LEASH = 0.1  # m, as MIT's ConvexMPCLocomotion

# The tick's outputs, one vector: the desired x, y, yaw (3) and the
# BodyReference (12).
OUTPUTS = (("pose", 0, 3), ("body_reference", 3, 15))
OUTPUT_SIZE = 15
# BodyReference's fields (signals.py) a level trunk fills, after the pose.
_X, _Y, _Z, _YAW, _VX, _VY, _WZ = 3, 4, 5, 8, 9, 10, 14


@jit.kernel(jit.F8, jit.F8_1D, jit.F8, jit.F8_2D)
def velocity_command(t, command, ramp_time, profile):
    """(vx, vy, yaw_rate) at time t: the profile rows [t, vx, vy, yaw_rate]
    (n x 4) interpolated, or with no rows the constant command (3) ramped
    up over `ramp_time`."""
    if profile.shape[0] > 0:
        times = np.ascontiguousarray(profile[:, 0])
        return (np.interp(t, times, np.ascontiguousarray(profile[:, 1])),
                np.interp(t, times, np.ascontiguousarray(profile[:, 2])),
                np.interp(t, times, np.ascontiguousarray(profile[:, 3])))
    scale = 1.0 if ramp_time <= 0 else min(1.0, t / ramp_time)
    return scale * command[0], scale * command[1], scale * command[2]


@jit.kernel(jit.F8, jit.F8, jit.F8_1D, jit.B1, jit.F8_1D, jit.F8_1D, jit.F8,
            jit.F8_2D, jit.F8)
def velocity_reference_tick(t, step, pose, from_state, x_robot, command,
                            ramp_time, profile, height):
    """OUTPUTS at the tick t: the desired pose (x, y, yaw) moved `step`
    seconds along the command from `pose` (from the measured trunk pose
    instead with `from_state`), held within POSITION_LEASH of the trunk,
    and its body reference at `height`."""
    out = np.zeros(OUTPUT_SIZE)
    R_WB = trunk_rotation(x_robot)
    yaw_measured = math.atan2(R_WB[1, 0], R_WB[0, 0])
    vx, vy, yaw_rate = velocity_command(t, command, ramp_time, profile)
    # Rz(yaw) (vx, vy, 0), its xy.
    c, s = math.cos(yaw_measured), math.sin(yaw_measured)
    vx_W, vy_W = c * vx - s * vy, s * vx + c * vy
    x, y, yaw = pose[0], pose[1], pose[2]
    if from_state:
        x, y, yaw = x_robot[TRUNK_X], x_robot[TRUNK_Y], yaw_measured
    x = min(max(x + step * vx_W, x_robot[TRUNK_X] - POSITION_LEASH),
            x_robot[TRUNK_X] + POSITION_LEASH)
    y = min(max(y + step * vy_W, x_robot[TRUNK_Y] - POSITION_LEASH),
            x_robot[TRUNK_Y] + POSITION_LEASH)
    yaw = yaw + step * yaw_rate
    out[0], out[1], out[2] = x, y, yaw
    out[_X], out[_Y], out[_Z], out[_YAW] = x, y, height, yaw
    out[_VX], out[_VY], out[_WZ] = vx_W, vy_W, yaw_rate
    return out
