"""The WBIC tick's task stack, compiled (control/wbic/wbic.py): the ball
coupling of the stance feet and the stacked tasks, contact > body
orientation > body position > swing feet (> the ball's turn).

`tick_tasks` is the stage; it takes the feet from
wbic_kinematics_kernels.tick_kinematics.  Loops rather than numpy's array
expressions, for the reasons given there; `matmul` and `matvec` are this
module's own since numba's cache cannot follow calls into other files.
"""

import math

import numpy as np
from numba import types

from drake_ballbot.core import jit
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_SPIN,
    BALL_VELOCITY,
    NV,
    Q_POSITION,
    V_ANGULAR,
    V_LINEAR,
    X_Q,
    X_V,
)

# Singular values of J_b below this (relative) are zero (one foot cannot
# turn the ball about the line through itself and the ground point).
BALL_PINV_RCOND = 1e-6
# One-sided Jacobi: columns count as orthogonal at this relative product.
JACOBI_TOLERANCE = 1e-15


# -- Small dense linear algebra ----------------------------------------------

@jit.kernel(jit.F8_2D, jit.F8_2D)
def matmul(A, B):
    """A B (the products here are small: loops beat numba's `@`)."""
    n, k = A.shape
    C = np.zeros((n, B.shape[1]))
    for i in range(n):
        for h in range(k):
            for j in range(B.shape[1]):
                C[i, j] += A[i, h] * B[h, j]
    return C


@jit.kernel(jit.F8_2D, jit.I8, jit.I8, jit.F8_2D)
def place(D, row, col, S):
    """D[row:, col:] (S's shape) = S."""
    for i in range(S.shape[0]):
        for j in range(S.shape[1]):
            D[row + i, col + j] = S[i, j]


@jit.kernel(jit.F8_2D, jit.F8_1D)
def matvec(A, x):
    """A x."""
    y = np.zeros(A.shape[0])
    for i in range(A.shape[0]):
        for k in range(A.shape[1]):
            y[i] += A[i, k] * x[k]
    return y

@jit.kernel(jit.F8_2D, jit.I8, jit.I8, jit.F8, jit.F8)
def rotate_columns(X, p, q, c, s):
    """Columns p, q of X <- (c x_p - s x_q, s x_p + c x_q), in place."""
    for i in range(X.shape[0]):
        x_p, x_q = X[i, p], X[i, q]
        X[i, p] = c * x_p - s * x_q
        X[i, q] = s * x_p + c * x_q


@jit.kernel(jit.F8_2D)
def thin_svd(M):
    """M = U diag(sigma) V^T for M (m x k, m >= k): U (m x k), sigma
    (descending), V (k x k), by one-sided Jacobi rotations of M's columns
    (Hestenes) until they are orthogonal; a column of U with sigma = 0 is
    zero."""
    m, k = M.shape
    W = np.ascontiguousarray(M).copy()
    V = np.zeros((k, k))
    for i in range(k):
        V[i, i] = 1.0
    for _ in range(30):
        rotated = False
        for p in range(k - 1):
            for q in range(p + 1, k):
                alpha = beta = gamma = 0.0
                for i in range(m):
                    alpha += W[i, p] * W[i, p]
                    beta += W[i, q] * W[i, q]
                    gamma += W[i, p] * W[i, q]
                if abs(gamma) <= JACOBI_TOLERANCE * math.sqrt(alpha * beta):
                    continue
                rotated = True
                # The rotation making columns p and q orthogonal.
                zeta = (beta - alpha) / (2.0 * gamma)
                t = math.copysign(1.0, zeta) / (abs(zeta)
                                                + math.sqrt(1 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                rotate_columns(W, p, q, c, c * t)
                rotate_columns(V, p, q, c, c * t)
        if not rotated:
            break
    norms = np.zeros(k)
    for i in range(m):
        for j in range(k):
            norms[j] += W[i, j] * W[i, j]
    # Columns by decreasing norm (insertion sort: k is 3).
    order = np.arange(k)
    for i in range(1, k):
        j = i
        while j > 0 and norms[order[j - 1]] < norms[order[j]]:
            order[j - 1], order[j] = order[j], order[j - 1]
            j -= 1
    U = np.zeros((m, k))
    sigma = np.empty(k)
    V_sorted = np.empty((k, k))
    for j in range(k):
        column = order[j]
        sigma[j] = math.sqrt(norms[column])
        for i in range(m):
            if sigma[j] > 0.0:
                U[i, j] = W[i, column] / sigma[j]
        for i in range(k):
            V_sorted[i, j] = V[i, column]
    return U, sigma, V_sorted


@jit.kernel(jit.F8_1D, jit.F8_1D)
def _dot(a, b):
    """a . b."""
    total = 0.0
    for i in range(a.size):
        total += a[i] * b[i]
    return total


@jit.kernel(jit.F8_1D, jit.F8_1D)
def _reflect(v, y):
    """y <- (I - 2 v v^T) y, in place."""
    twice_dot = 2.0 * _dot(v, y)
    for i in range(y.size):
        y[i] -= twice_dot * v[i]


@jit.kernel(jit.F8_2D, jit.I8)
def complement_basis(U, rank):
    """An orthonormal basis (m x (m - rank)) of the orthogonal complement
    of U's first `rank` (orthonormal) columns: the last columns of the
    Householder QR's Q of those columns."""
    m = U.shape[0]
    R = np.ascontiguousarray(U[:, :rank]).copy()
    # Householder vectors v_j (zero above j): H_j = I - 2 v_j v_j^T.
    reflectors = np.zeros((rank, m))
    for j in range(rank):
        v = reflectors[j]
        for i in range(j, m):
            v[i] = R[i, j]
        v[j] += math.copysign(math.sqrt(_dot(v, v)), v[j])
        v /= math.sqrt(_dot(v, v))
        for c in range(j, rank):
            _reflect(v, R[:, c])
    N = np.zeros((m, m - rank))
    for c in range(m - rank):
        N[rank + c, c] = 1.0
        # Q = H_0 H_1 ... H_(rank-1): its last columns, Q e_(rank + c).
        for j in range(rank - 1, -1, -1):
            _reflect(reflectors[j], N[:, c])
    return N


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8,
            jit.F8, jit.F8)
def ball_coupling(p_WF, v_WF, p_WC, v_WC, w_WC, radius, mass, inertia):
    """The rolling ball's coupling (control/ball_model.py) to stance feet
    at p_WF, v_WF
    (n x 3, n >= 1): J_b (3n x 3, stacked -[p_F - p_G]x), J_b^+ (3 x 3n),
    N (3n x (3n - rank), orthonormal basis of null(J_b^T)), P = N N^T,
    K = (J_b^T)^+ A_b J_b^+, the bias Jdot_b w_b = w_b x (v_F - v_C) (3n)
    and the diagonal of A_b = I_b I + m_b [R z]x^T [R z]x, which is
    diag(I_b + m_b R^2, I_b + m_b R^2, I_b)."""
    n = p_WF.shape[0]
    J_b = np.zeros((3 * n, 3))
    bias = np.empty(3 * n)
    r = np.empty(3)  # the foot from the ground point p_G
    for k in range(n):
        for i in range(3):
            r[i] = p_WF[k, i] - p_WC[i]
        r[2] += radius
        J_b[3 * k, 1], J_b[3 * k, 2] = r[2], -r[1]
        J_b[3 * k + 1, 0], J_b[3 * k + 1, 2] = -r[2], r[0]
        J_b[3 * k + 2, 0], J_b[3 * k + 2, 1] = r[1], -r[0]
        # w_b x (v_F - v_C).
        for i in range(3):
            j, h = (i + 1) % 3, (i + 2) % 3
            bias[3 * k + i] = (w_WC[j] * (v_WF[k, h] - v_WC[h])
                               - w_WC[h] * (v_WF[k, j] - v_WC[j]))
    U, sigma, V = thin_svd(J_b)
    rank = 0
    for s in sigma:
        if s > BALL_PINV_RCOND * sigma[0]:
            rank += 1
    J_b_pinv = np.zeros((3, 3 * n))
    for i in range(rank):
        for row in range(3):
            for col in range(3 * n):
                J_b_pinv[row, col] += V[row, i] / sigma[i] * U[col, i]
    N = complement_basis(U, rank)
    A_b = np.empty(3)
    A_b[0] = A_b[1] = inertia + mass * radius * radius
    A_b[2] = inertia
    A_b_J_b_pinv = J_b_pinv.copy()
    for row in range(3):
        for col in range(3 * n):
            A_b_J_b_pinv[row, col] *= A_b[row]
    K = matmul(J_b_pinv.T, A_b_J_b_pinv)
    return J_b, J_b_pinv, N, matmul(N, N.T), K, bias, A_b

# -- The tick's task stack ---------------------------------------------------

# The ball variant's mechanisms, in the order of tick_tasks' ball_parts.
BALL_PARTS = ("equivalent_mass", "rolling_contact", "force_split",
              "ball_task", "zero_torque_projection", "ball_bias")
(EQUIVALENT_MASS, ROLLING_CONTACT, FORCE_SPLIT, BALL_TASK,
 ZERO_TORQUE_PROJECTION, BALL_BIAS) = range(len(BALL_PARTS))

# The WBIC's numbers (Wbic builds them once), by name: whether the contact
# normals point away from the ball's centre (1.0) or along world z (0.0),
# the ball's radius, mass and inertia (unused without a ball), the
# relaxation QP's friction coefficient, force bound and weights
# (wbic_qp_kernels.force_qp) and MIT's stance-leg damping
# (wbic_kernels.add_stance_damping; 0: none).
SETTINGS = ("on_ball", "ball_radius", "ball_mass", "ball_inertia", "mu",
            "f_max", "floating_base_weight", "reaction_force_weight",
            "stance_kd")
(ON_BALL, BALL_RADIUS, BALL_MASS, BALL_INERTIA, MU, F_MAX, W_FB, W_RF,
 STANCE_KD) = range(len(SETTINGS))
# The tick's inputs (the Wbic's input ports, in this order): contact (4),
# forces (12), body_reference (12), swing_reference (36), ball_state (13).
INPUTS = types.UniTuple(jit.F8_1D, 5)
# The feet and the orientation error (tick_kinematics): p_WF, v_WF (4 x 3),
# J_feet (4 x 3 x 18), Jdv_feet (4 x 3), e_R (3).
FEET = types.Tuple((jit.F8_2D, jit.F8_2D, jit.F8_3D, jit.F8_2D, jit.F8_1D))


def make_settings(*, on_ball, ball_radius=0.0, ball_mass=0.0, ball_inertia=0.0,
             mu, f_max, floating_base_weight, reaction_force_weight,
             stance_kd=0.0):
    """The SETTINGS vector."""
    values = dict(on_ball=float(bool(on_ball)), ball_radius=ball_radius,
                  ball_mass=ball_mass, ball_inertia=ball_inertia, mu=mu,
                  f_max=f_max, floating_base_weight=floating_base_weight,
                  reaction_force_weight=reaction_force_weight,
                  stance_kd=stance_kd)
    return np.array([float(values[name]) for name in SETTINGS])


@jit.kernel(jit.F8_1D, INPUTS, jit.F8_2D, jit.F8_1D, jit.B1_1D, FEET)
def tick_tasks(x, inputs, gains, settings, ball_parts, feet):
    """Everything of a WBIC tick that the solve needs.

    Args:
        x: robot plant state (37).
        inputs (INPUTS): contact (4): stance where > 0.5; forces (12): MPC
            forces on the robot at each foot; reference (12):
            BodyReference; swing (36): swing-foot positions, velocities,
            accelerations (W); ball (13): the ball's plant state (any
            values without a ball).
        gains (6x3): kp, kd of orientation, position, swing foot.
        settings (SETTINGS): on_ball (the contact normals point away from
            the ball's centre, world z otherwise) and the ball's radius,
            mass and inertia are read here.
        ball_parts (BALL_PARTS): the ball variant's mechanisms, each on
            its own: A~ in place of A (equivalent_mass), the contact task
            of the rolling ball (rolling_contact), the ball's reaction
            carried in the forces rather than in A~ (force_split), the last
            task turning the ball as the MPC forces would (ball_task), the
            forces projected onto zero torque about the ball's ground point
            (zero_torque_projection) and the velocity-product term of the
            ball's reaction (ball_bias).
        feet (FEET): the feet and the orientation error (tick_kinematics).
    Returns:
        J (m x 18), b (m), levels (sizes, highest priority first): the
            stacked tasks, J qdd = b at each level (wbic.py's docstring):
            contact, body orientation, body position, swing feet, ball.
        J_c (3n x 18), a_c (3n): the stance feet's Jacobian and the
            velocity-product term of the ball's reaction, Jdot_c v -
            Jdot_b w_b (with ball_bias; zeros otherwise).
        P (3n x 3n): the projector the forces pass through (onto
            null(J_b^T) with zero_torque_projection, else the identity);
            K (3n x 3n): the ball's reaction (zeros when not computed);
        with_mass, with_split: A~ and the force split are used.
        f_mpc (3n): the stance feet's MPC forces; normals (n x 3).
    """
    contact, forces, reference, swing, ball = inputs
    p_WF, v_WF, J_feet, Jdv_feet, e_R = feet
    on_ball = settings[ON_BALL] > 0.5
    n = 0
    for leg in range(4):
        n += contact[leg] > 0.5
    stance = np.empty(n, dtype=np.int64)
    swing_legs = np.empty(4 - n, dtype=np.int64)
    k = 0
    for leg in range(4):
        if contact[leg] > 0.5:
            stance[k] = leg
            k += 1
        else:
            swing_legs[leg - k] = leg
    n_swing = 4 - n
    J_c = np.empty((3 * n, NV))
    a_c = np.empty(3 * n)
    f_mpc = np.empty(3 * n)
    normals = np.zeros((n, 3))
    p_c = np.empty((n, 3))
    v_c = np.empty((n, 3))
    for k in range(n):
        leg = stance[k]
        place(J_c, 3 * k, 0, J_feet[leg])
        for i in range(3):
            a_c[3 * k + i] = Jdv_feet[leg, i]
            f_mpc[3 * k + i] = forces[3 * leg + i]
            p_c[k, i], v_c[k, i] = p_WF[leg, i], v_WF[leg, i]
            normals[k, i] = p_WF[leg, i] - ball[BALL_POSITION.start + i]
        if on_ball:
            norm = math.sqrt(_dot(normals[k], normals[k]))
            for i in range(3):
                normals[k, i] /= norm
        else:
            normals[k, 0], normals[k, 1], normals[k, 2] = 0.0, 0.0, 1.0

    # The contact task: feet pinned, or (rolling_contact) only the
    # accelerations the rolling ball cannot produce forbidden.
    on = n > 0 and on_ball
    with_mass = on and ball_parts[EQUIVALENT_MASS]
    with_rolling = on and ball_parts[ROLLING_CONTACT]
    with_split = on and ball_parts[FORCE_SPLIT]
    with_ball_task = on and ball_parts[BALL_TASK]
    with_projection = on and ball_parts[ZERO_TORQUE_PROJECTION]
    with_bias = on and ball_parts[BALL_BIAS]
    P = np.eye(3 * n)
    K = np.zeros((3 * n, 3 * n))
    contact_J, contact_b = J_c, -a_c
    J_b, J_b_pinv, A_b = np.zeros((3 * n, 3)), np.zeros((3, 3 * n)), np.ones(3)
    if (with_mass or with_rolling or with_split or with_ball_task
            or with_projection):
        J_b, J_b_pinv, N, P_ball, K, bias, A_b = ball_coupling(
            p_c, v_c, ball[BALL_POSITION], ball[BALL_VELOCITY],
            ball[BALL_SPIN], settings[BALL_RADIUS], settings[BALL_MASS],
            settings[BALL_INERTIA])
        if with_projection:
            P = P_ball
        # The feet's accelerations relative to the turning ball (the pinned
        # task keeps contact_b, taken before this).
        for i in range(3 * n):
            a_c[i] -= bias[i]
        if with_rolling:
            # N^T (...) = 0 is P (...) = 0 with independent rows.
            contact_J = matmul(N.T, J_c)
            contact_b = -matvec(N.T, a_c)

    m0 = contact_J.shape[0]
    m = m0 + 6 + 3 * n_swing + (3 if with_ball_task else 0)
    J = np.zeros((m, NV))
    b = np.empty(m)
    levels = np.zeros(3 + min(n_swing, 1) + (1 if with_ball_task else 0),
                      dtype=np.int64)
    place(J, 0, 0, contact_J)
    for i in range(m0):
        b[i] = contact_b[i]
    levels[0], levels[1], levels[2] = m0, 3, 3
    # Body orientation and position: J = [I 0 0] and [0 I 0], Jdot v = 0.
    q, v = x[X_Q], x[X_V]
    for i in range(3):
        J[m0 + i, i] = 1.0
        J[m0 + 3 + i, 3 + i] = 1.0
        b[m0 + i] = (gains[0, i] * e_R[i] + gains[1, i]
                     * (reference[9 + i] - v[V_ANGULAR.start + i]))
        b[m0 + 3 + i] = (gains[2, i]
                         * (reference[i] - q[Q_POSITION.start + i])
                         + gains[3, i]
                         * (reference[6 + i] - v[V_LINEAR.start + i]))
    # Swing feet: PD on the swing reference plus its acceleration.
    row = m0 + 6
    for k in range(n_swing):
        leg = swing_legs[k]
        place(J, row, 0, J_feet[leg])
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
        alpha_mpc = matvec(J_b.T, f_mpc)
        J_b_pinv_a_c = matvec(J_b_pinv, a_c)
        place(J, row, 0, matmul(J_b_pinv, J_c))
        for i in range(3):
            b[row + i] = -alpha_mpc[i] / A_b[i] - J_b_pinv_a_c[i]
        levels[-1] = 3
    # The ball's reaction -K (J_c qdd + a_c) keeps a_c only with ball_bias
    # (the paper's A~ has no velocity-product term).
    a_reaction = a_c if with_bias else np.zeros(3 * n)
    return (J, b, levels, J_c, a_reaction, P, K, with_mass, with_split,
            f_mpc, normals)
