"""What a WBIC tick asks for, compiled (control/wbic.py): the feet, the
ball coupling, the stacked tasks and the joint targets.

One call, `tick_tasks`, turns the tick's inputs into what the solve
(wbic_solve_kernels.py) needs.  The feet come from closed-form leg
kinematics (robot.py's formulas): positions, velocities, the 3x18
translational Jacobians and their bias accelerations Jdot v, in Drake's
v = [w_WB (W), v_WBo (W), joint rates] ordering.  The kernels it calls are
kernels of their own, each tested against an independent computation
(Drake's Jacobians, the numpy model, the plain formulas).

3-vectors and 3x3 matrices are multiplied by explicit loops: numba's `@`
costs ~0.6 us a call at that size, the arithmetic ~0.05 us.  The robot's
geometry (robot.py) is frozen into the compiled code, and numba's cache
only sees this file's changes: clear the cache after changing it.
"""

import math

import numpy as np

from drake_ballbot import jit, robot

NV = 18
# ball_model.PINV_RCOND: singular values of J_b below this (relative) are
# zero (one foot cannot turn the ball about the line through itself and
# the ground point).
BALL_PINV_RCOND = 1e-6
# One-sided Jacobi: columns count as orthogonal at this relative product.
JACOBI_TOLERANCE = 1e-15

L1 = robot.ABAD_LINK_LENGTH
L2 = robot.HIP_LINK_LENGTH
L3 = robot.KNEE_LINK_LENGTH
L4 = robot.KNEE_LINK_Y_OFFSET
P_BA = robot.p_BA.copy()
SIDE_SIGN = robot.SIDE_SIGN.copy()


# -- 3-vectors and rotations -------------------------------------------------

@jit.kernel(jit.F8_1D, jit.F8_1D)
def cross(a, b):
    """a x b."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.B1)
def mat3_vec(M, v, transposed):
    """M v (or M^T v) for a 3x3 M."""
    out = np.zeros(3)
    for i in range(3):
        for k in range(3):
            out[i] += (M[k, i] if transposed else M[i, k]) * v[k]
    return out


@jit.kernel(jit.F8_1D)
def quaternion_rotation(wxyz):
    """R_WB of a (not necessarily unit) quaternion (w, x, y, z)."""
    norm = math.sqrt(wxyz[0] ** 2 + wxyz[1] ** 2 + wxyz[2] ** 2
                     + wxyz[3] ** 2)
    w, x, y, z = (wxyz[0] / norm, wxyz[1] / norm, wxyz[2] / norm,
                  wxyz[3] / norm)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


@jit.kernel(jit.F8_1D)
def rpy_rotation(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(rpy[0]), math.sin(rpy[0])
    cp, sp = math.cos(rpy[1]), math.sin(rpy[1])
    cy, sy = math.cos(rpy[2]), math.sin(rpy[2])
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


@jit.kernel(jit.F8_2D, jit.F8_2D)
def rotation_error(R_des, R):
    """Rotation vector e (in W) with R_des = exp([e]x) R."""
    R_err = np.zeros((3, 3))  # R_des R^T
    for i in range(3):
        for j in range(3):
            for k in range(3):
                R_err[i, j] += R_des[i, k] * R[j, k]
    cos_angle = min(max((np.trace(R_err) - 1.0) / 2.0, -1.0), 1.0)
    angle = math.acos(cos_angle)
    axis = np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0],
                     R_err[1, 0] - R_err[0, 1]])
    if angle < 1e-6:
        return 0.5 * axis
    if angle > np.pi - 1e-3:
        # Near a half turn sin(angle) ~ 0: take the axis from R_err + I.
        k = int(np.argmax(np.diag(R_err)))
        column = R_err[:, k].copy()
        column[k] += 1.0
        return angle * column / math.sqrt(np.sum(column * column))
    return angle / (2.0 * math.sin(angle)) * axis


# -- Legs: closed-form kinematics (robot.py's, one leg at a time) -----------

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
    p = np.array([L3 * s23 + L2 * s2, d * c1 + s1 * reach,
                  d * s1 - c1 * reach])
    J = np.array([
        [0.0, L3 * c23 + L2 * c2, L3 * c23],
        [-d * s1 + c1 * reach, s1 * dreach_dq2, s1 * dreach_dq3],
        [d * c1 + s1 * reach, -c1 * dreach_dq2, -c1 * dreach_dq3]])
    # Rates of the abad angle, the hip angle and the shank's angle q2 + q3.
    a, b, bc = qd[0], qd[1], qd[1] + qd[2]
    reach_rate = -L2 * s2 * b - L3 * s23 * bc
    reach_accel = -L2 * c2 * b * b - L3 * c23 * bc * bc
    Jdot_qd = np.array([
        -L3 * s23 * bc * bc - L2 * s2 * b * b,
        (-d * c1 - s1 * reach) * a * a + 2.0 * c1 * a * reach_rate
        + s1 * reach_accel,
        (-d * s1 + c1 * reach) * a * a + 2.0 * s1 * a * reach_rate
        - c1 * reach_accel])
    return p, J, Jdot_qd


@jit.kernel(jit.F8_1D)
def feet_kinematics(x):
    """The four foot points of the robot's plant state x (37): p_WF and
    v_WF (4x3), the translational Jacobians J (4x3x18) with v_WF = J v, and
    the bias accelerations Jdot v (4x3), all in W.

    With r = R_WB p_BF (the foot from the trunk origin, in W) and
    u = R_WB J_leg qd_leg (its velocity relative to the trunk):
        v_WF = v_WBo + w_WB x r + u,  J = [-[r]x, I, R_WB J_leg],
        Jdot v = w x (w x r) + 2 w x u + R_WB (Jdot_leg qd_leg)."""
    q, v = x[:19], x[19:37]
    R_WB = quaternion_rotation(q[0:4])
    w_WB = v[0:3].copy()
    p_WF = np.empty((4, 3))
    v_WF = np.empty((4, 3))
    J = np.zeros((4, 3, NV))
    Jdv = np.empty((4, 3))
    for leg in range(4):
        joints = 6 + 3 * leg
        qd_leg = v[joints:joints + 3].copy()
        p_leg, J_leg, Jdot_qd = leg_kinematics(
            q[7 + 3 * leg:10 + 3 * leg].copy(), qd_leg, SIDE_SIGN[leg])
        r = mat3_vec(R_WB, P_BA[leg] + p_leg, False)
        u = mat3_vec(R_WB, mat3_vec(J_leg, qd_leg, False), False)
        w_x_r = cross(w_WB, r)
        p_WF[leg] = q[4:7] + r
        v_WF[leg] = v[3:6] + w_x_r + u
        Jdv[leg] = (cross(w_WB, w_x_r) + 2.0 * cross(w_WB, u)
                    + mat3_vec(R_WB, Jdot_qd, False))
        # -[r]x, I, R_WB J_leg.
        J[leg, 0, 1], J[leg, 0, 2] = r[2], -r[1]
        J[leg, 1, 0], J[leg, 1, 2] = -r[2], r[0]
        J[leg, 2, 0], J[leg, 2, 1] = r[1], -r[0]
        for i in range(3):
            J[leg, i, 3 + i] = 1.0
            for j in range(3):
                for k in range(3):
                    J[leg, i, joints + j] += R_WB[i, k] * J_leg[k, j]
    return p_WF, v_WF, J, Jdv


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
    q2 = math.atan2(p[0], reach) - math.atan2(L3 * math.sin(q3),
                                              L2 + L3 * math.cos(q3))
    return np.array([math.atan2(s1, c1), q2, q3]), reachable


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8)
def leg_joint_velocities(q, v_leg, side):
    """Joint rates moving the foot at v_leg (leg frame) at angles q, and
    whether that is solvable (robot.legs_joint_velocities: zero rates when
    |reach * l2 l3 sin q3| <= 1e-6)."""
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
    qd2 = (-L3 * s23 * v_leg[0] - L3 * c23 * reach_rate) / block_det
    qd3 = ((L2 * s2 + L3 * s23) * v_leg[0] + reach * reach_rate) / block_det
    return np.array([qd1, qd2, qd3]), True


@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D,
            jit.F8_2D)
def joint_targets(x, reference, swing, contact, p_WF, v_WF):
    """Joint position and velocity targets (24) from closed-form leg IK:
    stance feet stay where they are (p_WF, v_WF) relative to the desired
    trunk pose (the BodyReference `reference`), swing feet go to their
    swing reference (positions swing[0:12], velocities swing[12:24]).  An
    unreachable target holds the measured angles, at rest."""
    p_des, v_body, w_body = reference[0:3], reference[6:9], reference[9:12]
    R_des = rpy_rotation(reference[3:6])
    targets = np.zeros(24)
    for leg in range(4):
        if contact[leg] > 0.5:
            p_W, v_W = p_WF[leg], v_WF[leg]
        else:
            p_W = swing[3 * leg:3 * leg + 3]
            v_W = swing[12 + 3 * leg:15 + 3 * leg]
        r = p_W - p_des
        p_B = mat3_vec(R_des, r, True)
        v_B = mat3_vec(R_des, v_W - v_body - cross(w_body, r), True)
        q_leg, reachable = leg_inverse_kinematics(p_B - P_BA[leg],
                                                  SIDE_SIGN[leg])
        if reachable:
            targets[12 + 3 * leg:15 + 3 * leg] = leg_joint_velocities(
                q_leg, v_B, SIDE_SIGN[leg])[0]
        else:
            q_leg = x[7 + 3 * leg:10 + 3 * leg].copy()
        targets[3 * leg:3 * leg + 3] = q_leg
    return targets


# -- The ball ----------------------------------------------------------------

@jit.kernel(jit.F8_2D)
def thin_svd(M):
    """M = U diag(sigma) V^T for M (m x k, m >= k): U (m x k), sigma
    (descending), V (k x k), by one-sided Jacobi rotations of M's columns
    (Hestenes) until they are orthogonal; a column of U with sigma = 0 is
    zero."""
    m, k = M.shape
    W = M.copy()
    V = np.eye(k)
    for _ in range(30):
        rotated = False
        for p in range(k - 1):
            for q in range(p + 1, k):
                alpha = np.sum(W[:, p] * W[:, p])
                beta = np.sum(W[:, q] * W[:, q])
                gamma = np.sum(W[:, p] * W[:, q])
                if abs(gamma) <= JACOBI_TOLERANCE * math.sqrt(alpha * beta):
                    continue
                rotated = True
                # The rotation making columns p and q orthogonal.
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta)
                                                + math.sqrt(1 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for X in (W, V):
                    for i in range(X.shape[0]):
                        x_p, x_q = X[i, p], X[i, q]
                        X[i, p] = c * x_p - s * x_q
                        X[i, q] = s * x_p + c * x_q
        if not rotated:
            break
    norms = np.sqrt(np.sum(W * W, axis=0))
    order = np.argsort(-norms)
    U = np.zeros((m, k))
    for j in range(k):
        if norms[order[j]] > 0.0:
            U[:, j] = W[:, order[j]] / norms[order[j]]
    return U, norms[order].copy(), np.ascontiguousarray(V[:, order])


@jit.kernel(jit.F8_2D, jit.I8)
def complement_basis(U, rank):
    """An orthonormal basis (m x (m - rank)) of the orthogonal complement
    of U's first `rank` (orthonormal) columns: the last columns of the
    Householder QR's Q of those columns."""
    m = U.shape[0]
    R = np.ascontiguousarray(U[:, :rank]).copy()
    reflectors = np.zeros((rank, m))
    for j in range(rank):
        v = R[j:, j].copy()
        v[0] += math.copysign(math.sqrt(np.sum(v * v)), v[0])
        v /= math.sqrt(np.sum(v * v))
        reflectors[j, j:] = v
        for c in range(j, rank):
            R[j:, c] -= 2.0 * np.sum(v * R[j:, c]) * v
    N = np.zeros((m, m - rank))
    for c in range(m - rank):
        N[rank + c, c] = 1.0
    # Q = H_0 H_1 ... H_(rank-1): its last columns, Q e_(rank + c).
    for j in range(rank - 1, -1, -1):
        v = reflectors[j, j:]
        for c in range(m - rank):
            N[j:, c] -= 2.0 * np.sum(v * N[j:, c]) * v
    return N


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8,
            jit.F8, jit.F8)
def ball_coupling(p_WF, v_WF, p_WC, v_WC, w_WC, radius, mass, inertia):
    """ball_model.BallCoupling.compute for stance feet at p_WF, v_WF
    (n x 3, n >= 1): J_b (3n x 3, stacked -[p_F - p_G]x), J_b^+ (3 x 3n),
    N (3n x (3n - rank), orthonormal basis of null(J_b^T)), P = N N^T,
    K = (J_b^T)^+ A_b J_b^+, the bias Jdot_b w_b = w_b x (v_F - v_C) (3n)
    and the diagonal of A_b = I_b I + m_b [R z]x^T [R z]x, which is
    diag(I_b + m_b R^2, I_b + m_b R^2, I_b)."""
    n = p_WF.shape[0]
    J_b = np.zeros((3 * n, 3))
    bias = np.empty(3 * n)
    for k in range(n):
        r = p_WF[k] - p_WC
        r[2] += radius  # from the ground point p_G
        J_b[3 * k, 1], J_b[3 * k, 2] = r[2], -r[1]
        J_b[3 * k + 1, 0], J_b[3 * k + 1, 2] = -r[2], r[0]
        J_b[3 * k + 2, 0], J_b[3 * k + 2, 1] = r[1], -r[0]
        bias[3 * k:3 * k + 3] = cross(w_WC, v_WF[k] - v_WC)
    U, sigma, V = thin_svd(J_b)
    rank = 0
    for s in sigma:
        if s > BALL_PINV_RCOND * sigma[0]:
            rank += 1
    J_b_pinv = np.zeros((3, 3 * n))
    for i in range(rank):
        J_b_pinv += np.outer(V[:, i] / sigma[i], U[:, i])
    N = complement_basis(U, rank)
    A_b = np.array([inertia + mass * radius * radius,
                    inertia + mass * radius * radius, inertia])
    K = J_b_pinv.T @ (A_b.reshape(3, 1) * J_b_pinv)
    return J_b, J_b_pinv, N, N @ N.T, K, bias, A_b


# -- The tick's task stack ---------------------------------------------------

@jit.kernel(jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_1D,
            jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.B1, jit.B1)
def tick_tasks(x, contact, forces, reference, swing, ball, gains,
               ball_parameters, equivalent_mass, planned_ball_contact):
    """Everything of a WBIC tick that the solve needs.

    Args:
        x: robot plant state (37).  contact (4): stance where > 0.5.
        forces (12): MPC forces on the robot at each foot.
        reference (12): BodyReference.  swing (36): swing-foot positions,
            velocities, accelerations (W).
        ball (13): the ball's plant state (any values without a ball).
        gains (6x3): kp, kd of orientation, position, swing foot.
        ball_parameters: radius, mass, inertia (unused without a ball).
        equivalent_mass: the ball variant (A~, the rolling contact task);
        planned_ball_contact: with its last task (the ball turns as the MPC
            forces would turn it).
    Returns:
        J (m x 18), b (m), levels (sizes, highest priority first): the
            stacked tasks, J qdd = b at each level (wbic.py's docstring):
            contact, body orientation, body position, swing feet, ball.
        J_c (3n x 18), a_c (3n): the stance feet's Jacobian and their bias
            Jdot_c v, less Jdot_b w_b on the ball.
        P, K (3n x 3n), coupled: the ball coupling (zeros when not).
        f_mpc (3n): the stance feet's MPC forces; normals (n x 3).
        targets (24): the joint position and velocity targets.
    """
    p_WF, v_WF, J_feet, Jdv_feet = feet_kinematics(x)
    stance = np.flatnonzero(contact > 0.5)
    swing_legs = np.flatnonzero(contact <= 0.5)
    n, n_swing = stance.size, swing_legs.size
    J_c = np.empty((3 * n, NV))
    a_c = np.empty(3 * n)
    f_mpc = np.empty(3 * n)
    normals = np.zeros((n, 3))
    p_c = np.empty((n, 3))
    v_c = np.empty((n, 3))
    for k in range(n):
        leg = stance[k]
        J_c[3 * k:3 * k + 3] = J_feet[leg]
        a_c[3 * k:3 * k + 3] = Jdv_feet[leg]
        f_mpc[3 * k:3 * k + 3] = forces[3 * leg:3 * leg + 3]
        p_c[k], v_c[k] = p_WF[leg], v_WF[leg]
        if equivalent_mass:
            normal = p_WF[leg] - ball[4:7]
            normals[k] = normal / math.sqrt(np.sum(normal * normal))
        else:
            normals[k, 2] = 1.0

    # The contact task: feet pinned, or (the ball variant) only the
    # accelerations the rolling ball cannot produce forbidden.
    coupled = equivalent_mass and n > 0
    with_ball_task = coupled and planned_ball_contact
    P = np.zeros((3 * n, 3 * n))
    K = np.zeros((3 * n, 3 * n))
    contact_J, contact_b = J_c, -a_c
    J_b, J_b_pinv, A_b = np.zeros((3 * n, 3)), np.zeros((3, 3 * n)), np.ones(3)
    if coupled:
        J_b, J_b_pinv, N, P, K, bias, A_b = ball_coupling(
            p_c, v_c, ball[4:7].copy(), ball[10:13].copy(),
            ball[7:10].copy(), ball_parameters[0], ball_parameters[1],
            ball_parameters[2])
        a_c = a_c - bias
        # N^T (...) = 0 is P (...) = 0 with independent rows.
        contact_J = np.ascontiguousarray(N.T) @ J_c
        contact_b = -(np.ascontiguousarray(N.T) @ a_c)

    m0 = contact_J.shape[0]
    m = m0 + 6 + 3 * n_swing + (3 if with_ball_task else 0)
    J = np.zeros((m, NV))
    b = np.empty(m)
    levels = np.zeros(3 + min(n_swing, 1) + (1 if with_ball_task else 0),
                      dtype=np.int64)
    J[:m0] = contact_J
    b[:m0] = contact_b
    levels[0], levels[1], levels[2] = m0, 3, 3
    # Body orientation and position: J = [I 0 0] and [0 I 0], Jdot v = 0.
    q, v = x[:19], x[19:37]
    e_R = rotation_error(rpy_rotation(reference[3:6]),
                         quaternion_rotation(q[0:4]))
    for i in range(3):
        J[m0 + i, i] = 1.0
        J[m0 + 3 + i, 3 + i] = 1.0
        b[m0 + i] = (gains[0, i] * e_R[i]
                     + gains[1, i] * (reference[9 + i] - v[i]))
        b[m0 + 3 + i] = (gains[2, i] * (reference[i] - q[4 + i])
                         + gains[3, i] * (reference[6 + i] - v[3 + i]))
    # Swing feet: PD on the swing reference plus its acceleration.
    row = m0 + 6
    for k in range(n_swing):
        leg = swing_legs[k]
        J[row:row + 3] = J_feet[leg]
        for i in range(3):
            j = 3 * leg + i
            b[row + i] = (gains[4, i] * (swing[j] - p_WF[leg, i])
                          + gains[5, i] * (swing[12 + j] - v_WF[leg, i])
                          + swing[24 + j] - Jdv_feet[leg, i])
        row += 3
    if n_swing:
        levels[3] = 3 * n_swing
    if with_ball_task:
        # The ball turns as the MPC's forces would turn it, read through
        # the stance feet: J_b^+ (J_c qdd + a_c) = alpha_mpc with
        # A_b alpha_mpc = -J_b^T f_mpc (A_b diagonal).
        alpha_mpc = -(np.ascontiguousarray(J_b.T) @ f_mpc) / A_b
        J[row:row + 3] = J_b_pinv @ J_c
        b[row:row + 3] = alpha_mpc - J_b_pinv @ a_c
        levels[-1] = 3
    targets = joint_targets(x, reference, swing, contact, p_WF, v_WF)
    return J, b, levels, J_c, a_c, P, K, coupled, f_mpc, normals, targets
