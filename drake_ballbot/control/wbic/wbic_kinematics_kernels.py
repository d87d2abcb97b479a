"""The WBIC tick's kinematics, compiled (control/wbic/wbic.py): the feet
(feet_kernels.feet_kinematics: positions, velocities, the 3x18
translational Jacobians and their bias accelerations Jdot v, in Drake's
v = [w_WB (W), v_WBo (W), joint rates] ordering), the body orientation
error and the joint targets from closed-form leg IK (robot.py's formulas,
one leg at a time).  `tick_kinematics` is the stage.

Written in loops and scalars rather than numpy's array expressions: at
these sizes numba's `@` costs ~0.6 us a call where the arithmetic takes
~0.05 us, each temporary array an allocation, and numpy's heavier
functions seconds of compilation each.
"""

import math

import numpy as np

from drake_ballbot.control.feet.feet_kernels import (
    L1,
    L2,
    L3,
    L4,
    P_BA,
    SIDE_SIGN,
    cross,
    feet_kinematics,
    quaternion_rotation,
)
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import X_JOINTS, X_QUATERNION

# -- 3-vectors and rotations -------------------------------------------------

@jit.kernel(jit.F8_2D, jit.F8_1D, jit.B1)
def mat3_vec(M, v, transposed):
    """M v (or M^T v) for a 3x3 M."""
    out = np.zeros(3)
    for i in range(3):
        for k in range(3):
            out[i] += (M[k, i] if transposed else M[i, k]) * v[k]
    return out


@jit.kernel(jit.F8_1D)
def rpy_rotation(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    R = np.empty((3, 3))
    R[0, 0], R[0, 1], R[0, 2] = (cy * cp, cy * sp * sr - sy * cr,
                                 cy * sp * cr + sy * sr)
    R[1, 0], R[1, 1], R[1, 2] = (sy * cp, sy * sp * sr + cy * cr,
                                 sy * sp * cr - cy * sr)
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    return R


@jit.kernel(jit.F8_2D, jit.F8_2D)
def rotation_error(R_des, R):
    """Rotation vector e (in W) with R_des = exp([e]x) R."""
    R_err = np.zeros((3, 3))  # R_des R^T
    for i in range(3):
        for j in range(3):
            for k in range(3):
                R_err[i, j] += R_des[i, k] * R[j, k]
    trace = R_err[0, 0] + R_err[1, 1] + R_err[2, 2]
    angle = math.acos(min(max((trace - 1.0) / 2.0, -1.0), 1.0))
    axis = np.empty(3)
    axis[0] = R_err[2, 1] - R_err[1, 2]
    axis[1] = R_err[0, 2] - R_err[2, 0]
    axis[2] = R_err[1, 0] - R_err[0, 1]
    if angle < 1e-6:
        return 0.5 * axis
    if angle > np.pi - 1e-3:
        # Near a half turn sin(angle) ~ 0: take the axis from the column k
        # of R_err + I with the largest diagonal.
        k = 0
        for i in range(1, 3):
            if R_err[i, i] > R_err[k, k]:
                k = i
        column = R_err[:, k].copy()
        column[k] += 1.0
        return angle / math.sqrt(column[0] ** 2 + column[1] ** 2
                                 + column[2] ** 2) * column
    return angle / (2.0 * math.sin(angle)) * axis

# -- Legs: closed-form kinematics (robot.py's, one leg at a time) -----------

@jit.kernel(jit.F8_1D, jit.F8)
def leg_inverse_kinematics(p, side):
    """Joint angles (abad, hip, knee >= 0) putting the foot at p (leg
    frame), and whether p is in reach (robot._inverse_kinematics)."""
    d = (L1 + L4) * side
    reach_sq = p[1] * p[1] + p[2] * p[2] - d * d
    reach = math.sqrt(max(reach_sq, 0.0))
    # Solve [d, reach; -reach, d] [c1; s1] = [p_y; p_z] for the abad angle.
    norm = d * d + reach * reach
    c1 = (d * p[1] - reach * p[2]) / norm
    s1 = (reach * p[1] + d * p[2]) / norm
    cos_knee = (p[0] * p[0] + reach * reach - L2 * L2 - L3 * L3) / (
        2 * L2 * L3)
    reachable = reach_sq > 0 and abs(cos_knee) <= 1.0
    q3 = math.acos(min(max(cos_knee, -1.0), 1.0))
    q = np.empty(3)
    q[0] = math.atan2(s1, c1)
    q[1] = math.atan2(p[0], reach) - math.atan2(L3 * math.sin(q3),
                                                L2 + L3 * math.cos(q3))
    q[2] = q3
    return q, reachable


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8)
def leg_joint_velocities(q, v_leg, side):
    """Joint rates moving the foot at v_leg (leg frame) at angles q, and
    whether that is solvable (zero rates when |reach * l2 l3 sin q3| <=
    1e-6).  Turned back by the abad angle, the foot's yz velocity is
    [q1' reach, q1' d - reach'], and hip and knee make p_x' and reach'
    through a 2x2 block of determinant -l2 l3 sin q3."""
    d = (L1 + L4) * side
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    s23, c23 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
    reach = L2 * c2 + L3 * c23
    block_det = -L2 * L3 * math.sin(q[2])
    if not abs(reach * block_det) > 1e-6:
        return np.zeros(3), False
    # Turned back by the abad angle, the foot's yz velocity is
    # [q1' reach, q1' d - reach']; hip and knee make p_x' and reach'.
    w0 = c1 * v_leg[1] + s1 * v_leg[2]
    w1 = -s1 * v_leg[1] + c1 * v_leg[2]
    qd1 = w0 / reach
    reach_rate = qd1 * d - w1
    qd = np.empty(3)
    qd[0] = qd1
    qd[1] = (-L3 * s23 * v_leg[0] - L3 * c23 * reach_rate) / block_det
    qd[2] = ((L2 * s2 + L3 * s23) * v_leg[0] + reach * reach_rate) / block_det
    return qd, True


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D,
            jit.F8_2D)
def joint_targets(x, reference, swing, contact, p_WF, v_WF):
    """Joint position and velocity targets (24) from closed-form leg IK:
    stance feet stay where they are (p_WF, v_WF) relative to the desired
    trunk pose (the BodyReference `reference`), swing feet go to their
    swing reference (positions swing[0:12], velocities swing[12:24]).  An
    unreachable target holds the measured angles, at rest."""
    R_des = rpy_rotation(reference[3:6])
    targets = np.zeros(24)
    r = np.empty(3)  # the foot target from the desired trunk origin (W)
    v_rel = np.empty(3)  # its velocity relative to the desired trunk (W)
    for leg in range(4):
        stance = contact[leg] > 0.5
        for i in range(3):
            r[i] = ((p_WF[leg, i] if stance else swing[3 * leg + i])
                    - reference[i])
        w_x_r = cross(reference[9:12], r)
        for i in range(3):
            v_rel[i] = ((v_WF[leg, i] if stance else swing[12 + 3 * leg + i])
                        - reference[6 + i] - w_x_r[i])
        p_leg = mat3_vec(R_des, r, True)
        for i in range(3):
            p_leg[i] -= P_BA[leg, i]
        q_leg, reachable = leg_inverse_kinematics(p_leg, SIDE_SIGN[leg])
        qd_leg = np.zeros(3)
        if reachable:
            qd_leg = leg_joint_velocities(q_leg, mat3_vec(R_des, v_rel, True),
                                          SIDE_SIGN[leg])[0]
        for i in range(3):
            targets[3 * leg + i] = (q_leg[i] if reachable
                                    else x[X_JOINTS.start + 3 * leg + i])
            targets[12 + 3 * leg + i] = qd_leg[i]
    return targets


# -- The stage ---------------------------------------------------------------

@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D)
def tick_kinematics(x, reference, swing, contact):
    """The tick's kinematics at robot state x (37): the feet (p_WF, v_WF,
    J, Jdot v as feet_kinematics), the rotation vector e_R taking the trunk
    to the reference's orientation (R_des = exp([e_R]x) R_WB) and the
    joint targets (24, joint_targets)."""
    p_WF, v_WF, J_feet, Jdv_feet = feet_kinematics(x)
    e_R = rotation_error(rpy_rotation(reference[3:6]),
                         quaternion_rotation(x[X_QUATERNION]))
    targets = joint_targets(x, reference, swing, contact, p_WF, v_WF)
    return p_WF, v_WF, J_feet, Jdv_feet, e_R, targets
