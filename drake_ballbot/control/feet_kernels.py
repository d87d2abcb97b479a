"""Kernels: the robot's plant state unpacked inside compiled code.

x_robot is the robot's plant state (37), in Drake's order (robot_model.py):
q = [quaternion wxyz, p_WB, 12 joint angles], v = [w_WB (in W), v_WB (in
W), 12 joint rates].  The foot points come from MIT's closed-form leg
kinematics (robot.py `_leg_kinematics`), written here loop by loop so that
the foothold planner's and the swing's kernels get the feet in the same
compiled call as the rest of their tick.
"""

import math

import numpy as np

from drake_ballbot import jit, robot

# The leg geometry (robot.py), frozen into the compiled code.
_P_BA = np.ascontiguousarray(robot.p_BA, dtype=float)    # ab/ad pivots in B
_SIDE_SIGN = np.ascontiguousarray(robot.SIDE_SIGN, dtype=float)
_L1 = robot.ABAD_LINK_LENGTH
_L2 = robot.HIP_LINK_LENGTH
_L3 = robot.KNEE_LINK_LENGTH
_L4 = robot.KNEE_LINK_Y_OFFSET
_NQ = 19


@jit.kernel(jit.F8_1D)
def trunk_rotation(x_robot):
    """R_WB (3 x 3) from the state's (not necessarily unit) quaternion."""
    w, x, y, z = x_robot[0], x_robot[1], x_robot[2], x_robot[3]
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    R_WB = np.empty((3, 3))
    R_WB[0, 0] = 1 - 2 * (y * y + z * z)
    R_WB[0, 1] = 2 * (x * y - w * z)
    R_WB[0, 2] = 2 * (x * z + w * y)
    R_WB[1, 0] = 2 * (x * y + w * z)
    R_WB[1, 1] = 1 - 2 * (x * x + z * z)
    R_WB[1, 2] = 2 * (y * z - w * x)
    R_WB[2, 0] = 2 * (x * z - w * y)
    R_WB[2, 1] = 2 * (y * z + w * x)
    R_WB[2, 2] = 1 - 2 * (x * x + y * y)
    return R_WB


@jit.kernel(jit.F8_1D)
def feet_in_world(x_robot):
    """(p_WF, v_WF): the four foot points and their velocities (4 x 3
    each, W)."""
    R_WB = trunk_rotation(x_robot)
    p_WB, w_WB, v_WB = x_robot[4:7], x_robot[_NQ:_NQ + 3], x_robot[
        _NQ + 3:_NQ + 6]
    p_WF = np.empty((4, 3))
    v_WF = np.empty((4, 3))
    p_leg = np.empty(3)      # foot in the leg frame (aligned with B)
    v_leg = np.empty(3)      # its velocity from the joint rates (in B)
    p_BF_W = np.empty(3)     # the foot from the trunk origin, in W
    for i in range(4):
        q1, q2, q3 = x_robot[7 + 3 * i], x_robot[8 + 3 * i], x_robot[
            9 + 3 * i]
        qd1, qd2, qd3 = (x_robot[_NQ + 6 + 3 * i], x_robot[_NQ + 7 + 3 * i],
                         x_robot[_NQ + 8 + 3 * i])
        d = (_L1 + _L4) * _SIDE_SIGN[i]
        s1, c1 = math.sin(q1), math.cos(q1)
        s2, c2 = math.sin(q2), math.cos(q2)
        s23, c23 = math.sin(q2 + q3), math.cos(q2 + q3)
        reach = _L2 * c2 + _L3 * c23
        dreach_dq2 = -_L2 * s2 - _L3 * s23
        dreach_dq3 = -_L3 * s23
        p_leg[0] = _L3 * s23 + _L2 * s2
        p_leg[1] = d * c1 + s1 * reach
        p_leg[2] = d * s1 - c1 * reach
        # The leg Jacobian times the joint rates.
        v_leg[0] = (_L3 * c23 + _L2 * c2) * qd2 + _L3 * c23 * qd3
        v_leg[1] = ((-d * s1 + c1 * reach) * qd1 + s1 * dreach_dq2 * qd2
                    + s1 * dreach_dq3 * qd3)
        v_leg[2] = ((d * c1 + s1 * reach) * qd1 - c1 * dreach_dq2 * qd2
                    - c1 * dreach_dq3 * qd3)
        for r in range(3):
            p_BF_W[r] = 0.0
            v_leg_W = 0.0        # the leg's own velocity, in W
            for c in range(3):
                p_BF_W[r] += R_WB[r, c] * (_P_BA[i, c] + p_leg[c])
                v_leg_W += R_WB[r, c] * v_leg[c]
            p_WF[i, r] = p_WB[r] + p_BF_W[r]
            v_WF[i, r] = v_WB[r] + v_leg_W
        # v_WF = v_WB + w_WB x p_BF_W + R_WB v_leg.
        v_WF[i, 0] += w_WB[1] * p_BF_W[2] - w_WB[2] * p_BF_W[1]
        v_WF[i, 1] += w_WB[2] * p_BF_W[0] - w_WB[0] * p_BF_W[2]
        v_WF[i, 2] += w_WB[0] * p_BF_W[1] - w_WB[1] * p_BF_W[0]
    return p_WF, v_WF
