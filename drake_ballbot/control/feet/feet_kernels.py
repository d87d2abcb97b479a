"""Kernels: the robot's kinematics inside compiled code, one home for every
stage that needs the trunk's rotation or the feet (the foothold planner, the
swing, the MPC's horizon, the WBIC, the fall monitor).

x_robot is the robot's plant state (37), in Drake's order (robot_model.py):
q = [quaternion wxyz, p_WB, 12 joint angles], v = [w_WB (in W), v_WB (in
W), 12 joint rates].  The feet come from MIT's closed-form leg kinematics
(robot.py `_leg_kinematics`), written in loops and scalars: at these sizes
numba's `@` costs ~0.6 us a call where the arithmetic takes ~0.05 us, and
each temporary array is an allocation.  The leg geometry is read from
robot.py and frozen into the compiled code; jit.kernel's cache stamp covers
robot.py, so a change there compiles these again.
"""

import math

import numpy as np

from drake_ballbot.core import jit, robot
from drake_ballbot.core.layouts import (
    NV,
    Q_JOINTS,
    Q_POSITION,
    Q_QUATERNION,
    V_ANGULAR,
    X_Q,
    X_QUATERNION,
    X_V,
)

P_BA = np.ascontiguousarray(robot.p_BA, dtype=float)  # ab/ad pivots in B
SIDE_SIGN = np.ascontiguousarray(robot.SIDE_SIGN, dtype=float)
L1 = robot.ABAD_LINK_LENGTH
L2 = robot.HIP_LINK_LENGTH
L3 = robot.KNEE_LINK_LENGTH
L4 = robot.KNEE_LINK_Y_OFFSET


@jit.kernel(jit.F8_1D, jit.F8_1D)
def cross(a, b):
    """a x b."""
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@jit.kernel(jit.F8_1D)
def quaternion_rotation(wxyz):
    """R_WB of a (not necessarily unit) quaternion (w, x, y, z)."""
    norm = math.sqrt(wxyz[0] ** 2 + wxyz[1] ** 2 + wxyz[2] ** 2
                     + wxyz[3] ** 2)
    w, x, y, z = (wxyz[0] / norm, wxyz[1] / norm, wxyz[2] / norm,
                  wxyz[3] / norm)
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = (1 - 2 * (y * y + z * z),
                                 2 * (x * y - w * z), 2 * (x * z + w * y))
    R[1, 0], R[1, 1], R[1, 2] = (2 * (x * y + w * z),
                                 1 - 2 * (x * x + z * z), 2 * (y * z - w * x))
    R[2, 0], R[2, 1], R[2, 2] = (2 * (x * z - w * y), 2 * (y * z + w * x),
                                 1 - 2 * (x * x + y * y))
    return R


@jit.kernel(jit.F8_1D)
def trunk_rotation(x_robot):
    """R_WB (3 x 3) from the state's (not necessarily unit) quaternion."""
    return quaternion_rotation(x_robot[X_QUATERNION])


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8)
def leg_kinematics(q, qd, side):
    """Foot point p (3) in the leg frame, its Jacobian J (3x3) wrt
    (abad, hip, knee) and Jdot qd (3), for joint angles q and rates qd:

        p_x = l3 sin(q2 + q3) + l2 sin q2
        p_y = d cos q1 + sin q1 reach,   reach = l2 cos q2 + l3 cos(q2 + q3)
        p_z = d sin q1 - cos q1 reach,   d = (l1 + l4) side

    Jdot qd is p's second time derivative at zero joint accelerations."""
    d = (L1 + L4) * side
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    reach = L2 * c2 + L3 * c23
    dreach_dq2 = -L2 * s2 - L3 * s23
    dreach_dq3 = -L3 * s23
    p = np.empty(3)
    p[0], p[1], p[2] = (L3 * s23 + L2 * s2, d * c1 + s1 * reach,
                        d * s1 - c1 * reach)
    J = np.empty((3, 3))
    J[0, 0], J[0, 1], J[0, 2] = 0.0, L3 * c23 + L2 * c2, L3 * c23
    J[1, 0], J[1, 1], J[1, 2] = (-d * s1 + c1 * reach, s1 * dreach_dq2,
                                 s1 * dreach_dq3)
    J[2, 0], J[2, 1], J[2, 2] = (d * c1 + s1 * reach, -c1 * dreach_dq2,
                                 -c1 * dreach_dq3)
    # Rates of the abad angle, the hip angle and the shank's angle q2 + q3.
    a, b, bc = qd[0], qd[1], qd[1] + qd[2]
    reach_rate = -L2 * s2 * b - L3 * s23 * bc
    reach_accel = -L2 * c2 * b * b - L3 * c23 * bc * bc
    Jdot_qd = np.empty(3)
    Jdot_qd[0] = -L3 * s23 * bc * bc - L2 * s2 * b * b
    Jdot_qd[1] = ((-d * c1 - s1 * reach) * a * a
                  + 2.0 * c1 * a * reach_rate + s1 * reach_accel)
    Jdot_qd[2] = ((-d * s1 + c1 * reach) * a * a
                  + 2.0 * s1 * a * reach_rate - c1 * reach_accel)
    return p, J, Jdot_qd


@jit.kernel(jit.F8_1D)
def feet_kinematics(x_robot):
    """The four foot points of the robot's plant state: p_WF and v_WF
    (4x3), the translational Jacobians J (4x3x18) with v_WF = J v, and the
    bias accelerations Jdot v (4x3), all in W.

    With r = R_WB p_BF (the foot from the trunk origin, in W) and
    u = R_WB J_leg qd_leg (its velocity relative to the trunk):
        v_WF = v_WBo + w_WB x r + u,  J = [-[r]x, I, R_WB J_leg],
        Jdot v = w x (w x r) + 2 w x u + R_WB (Jdot_leg qd_leg)."""
    q, v = x_robot[X_Q], x_robot[X_V]
    R_WB = quaternion_rotation(q[Q_QUATERNION])
    w_WB = v[V_ANGULAR]
    p_WF = np.empty((4, 3))
    v_WF = np.empty((4, 3))
    J = np.zeros((4, 3, NV))
    Jdv = np.empty((4, 3))
    r = np.empty(3)  # R_WB p_BF
    u = np.empty(3)  # R_WB J_leg qd_leg
    a = np.empty(3)  # R_WB Jdot_leg qd_leg
    for leg in range(4):
        joints = 6 + 3 * leg
        p_leg, J_leg, Jdot_qd = leg_kinematics(
            q[Q_JOINTS.start + 3 * leg:Q_JOINTS.start + 3 * leg + 3],
            v[joints:joints + 3],
            SIDE_SIGN[leg])
        for i in range(3):
            r[i] = u[i] = a[i] = 0.0
            for k in range(3):
                r[i] += R_WB[i, k] * (P_BA[leg, k] + p_leg[k])
                a[i] += R_WB[i, k] * Jdot_qd[k]
                for j in range(3):
                    R_J = R_WB[i, k] * J_leg[k, j]
                    J[leg, i, joints + j] += R_J
                    u[i] += R_J * v[joints + j]
        w_x_r = cross(w_WB, r)
        w_x_u = cross(w_WB, u)
        w_x_w_x_r = cross(w_WB, w_x_r)
        for i in range(3):
            p_WF[leg, i] = q[Q_POSITION.start + i] + r[i]
            v_WF[leg, i] = v[3 + i] + w_x_r[i] + u[i]
            Jdv[leg, i] = w_x_w_x_r[i] + 2.0 * w_x_u[i] + a[i]
            J[leg, i, 3 + i] = 1.0
        # -[r]x in the angular velocity's columns.
        J[leg, 0, 1], J[leg, 0, 2] = r[2], -r[1]
        J[leg, 1, 0], J[leg, 1, 2] = -r[2], r[0]
        J[leg, 2, 0], J[leg, 2, 1] = r[1], -r[0]
    return p_WF, v_WF, J, Jdv


@jit.kernel(jit.F8_1D)
def feet_in_world(x_robot):
    """(p_WF, v_WF): the four foot points and their velocities (4 x 3
    each, W), those of feet_kinematics."""
    p_WF, v_WF, _, _ = feet_kinematics(x_robot)
    return p_WF, v_WF
