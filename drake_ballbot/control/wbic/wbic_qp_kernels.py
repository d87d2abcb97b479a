"""The WBIC's force relaxation and torques, compiled (control/wbic/wbic.py).

`relaxation` is the stage: from the prioritized pass's qdd it builds the
relaxation QP over z = [d_fb (6), d_f (3 n_c)] (`force_qp`), solves it
with its equality constraints only (a KKT system), checks the friction
pyramids and force bounds there and turns that optimum into torques and
forces (`relaxed_command`).  Only when a bound is violated does the caller
solve the QP in full (quadprog) and call `relaxed_command` with its
optimum.  Loops rather than numpy's array expressions, as in
wbic_kinematics_kernels.py; `matmul` and `matvec` are this module's own
since numba's cache cannot follow calls into other files.
"""

import math

import numpy as np

from drake_ballbot.control.wbic.wbic_task_kernels import (
    F_MAX,
    MU,
    W_FB,
    W_RF,
    matmul,
    matvec,
)
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import NV, V_FLOATING

# quadprog wants a positive definite H: a small regularization of z.
H_REGULARIZATION = 1e-9
# Tolerance of the bound check on the equality-only optimum.
BOUND_TOLERANCE = 1e-9


# -- Small dense linear algebra ----------------------------------------------

@jit.kernel(jit.F8_2D, jit.I8, jit.I8, jit.F8_2D, jit.F8)
def place(D, row, col, S, scale):
    """D[row:, col:] (S's shape) = scale S."""
    for i in range(S.shape[0]):
        for j in range(S.shape[1]):
            D[row + i, col + j] = scale * S[i, j]


@jit.kernel(jit.F8_2D, jit.F8_1D)
def lu_solve(M, y):
    """M^-1 y by Gaussian elimination with partial pivoting, and whether M
    was regular (no exactly zero pivot, as LAPACK's gesv judges)."""
    n = M.shape[0]
    LU = np.ascontiguousarray(M).copy()
    x = np.ascontiguousarray(y).copy()
    for k in range(n):
        p = k
        for i in range(k + 1, n):
            if abs(LU[i, k]) > abs(LU[p, k]):
                p = i
        if LU[p, k] == 0.0:
            return np.zeros(n), False
        if p != k:
            for j in range(k, n):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = LU[i, k] / LU[k, k]
            for j in range(k, n):
                LU[i, j] -= f * LU[k, j]
            x[i] -= f * x[k]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]
    return x, True


# -- The relaxation QP and the torques ---------------------------------------

@jit.kernel(jit.F8_2D, jit.F8)
def friction_rows(normals, mu):
    """Per foot (n x 6 x 3), rows W with W f >= [0, 0, 0, 0, 0, -f_max]:
    the friction pyramid about the normal n in its contact frame (t1, t2,
    n) as mpc.friction_pyramids builds it (t1 world x made tangent, world y
    where n is along x; t2 = n x t1), f.n >= 0 and -f.n >= -f_max."""
    rows = np.empty((normals.shape[0], 6, 3))
    n, t1, t2 = np.empty(3), np.empty(3), np.empty(3)
    for k in range(normals.shape[0]):
        norm = math.sqrt(normals[k, 0] ** 2 + normals[k, 1] ** 2
                         + normals[k, 2] ** 2)
        for i in range(3):
            n[i] = normals[k, i] / norm
        axis = 0  # world x made tangent, or world y
        for _ in range(2):
            for i in range(3):
                t1[i] = -n[axis] * n[i]
            t1[axis] += 1.0
            length = math.sqrt(t1[0] ** 2 + t1[1] ** 2 + t1[2] ** 2)
            if length >= 1e-6:
                break
            axis = 1
        for i in range(3):
            t1[i] /= length
        t2[0] = n[1] * t1[2] - n[2] * t1[1]
        t2[1] = n[2] * t1[0] - n[0] * t1[2]
        t2[2] = n[0] * t1[1] - n[1] * t1[0]
        for i in range(3):
            rows[k, 0, i] = mu * n[i] - t1[i]
            rows[k, 1, i] = mu * n[i] + t1[i]
            rows[k, 2, i] = mu * n[i] - t2[i]
            rows[k, 3, i] = mu * n[i] + t2[i]
            rows[k, 4, i] = n[i]
            rows[k, 5, i] = -n[i]
    return rows


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_2D, jit.F8_1D,
            jit.F8_2D, jit.F8_2D, jit.B1, jit.F8_1D, jit.F8_2D, jit.F8_1D)
def force_qp(A, nle, qdd, J_c, a_c, P, K, coupled, f_mpc, normals,
             settings):
    """The relaxation QP  min 1/2 z'Hz + g'z  s.t.  E z = e,  C z >= c,
    with the stance forces f(z) = f0 + F z (n_c >= 1 stance feet):

        A in the dynamics (A~ or flat ground):
                   f0 = P f_mpc,                 F = [0, P]
        the split: f0 = P f_mpc - K a_F,         F = [-K J_fb, P],
                   a_F = J_c qdd + a_c (a_c = Jdot_c v - Jdot_b w_b, or
                   zero without the ball's bias term);
        P the projector onto zero torque about the ball's ground point, or
        the identity;
        E z = e:   A_fb (qdd + [d_fb; 0]) + nle_fb = J_fb^T f(z);
        cost:      w_fb |d_fb|^2 + w_rf |f(z) - f_mpc|^2 (+ 1e-9 |z|^2);
        C z >= c:  friction_rows of each foot on f(z);
        mu, f_max, w_fb, w_rf from settings (wbic_task_kernels.SETTINGS).

    Returns H, g, E, e, C, c, f0, F."""
    mu, f_max = settings[MU], settings[F_MAX]
    w_fb, w_rf = settings[W_FB], settings[W_RF]
    n3 = J_c.shape[0]
    nz = 6 + n3
    J_fb = J_c[:, :6]
    F = np.zeros((n3, nz))
    if coupled:
        a_F = matvec(J_c, qdd)
        for i in range(n3):
            a_F[i] += a_c[i]
        f0 = matvec(P, f_mpc) - matvec(K, a_F)
        place(F, 0, 0, matmul(K, J_fb), -1.0)
        place(F, 0, 6, P, 1.0)
    else:
        f0 = matvec(P, f_mpc)
        place(F, 0, 6, P, 1.0)
    E = -matmul(J_fb.T, F)
    e = matvec(J_fb.T, f0) - matvec(A[V_FLOATING], qdd)
    for i in range(6):
        e[i] -= nle[i]
        for j in range(6):
            E[i, j] += A[i, j]
    H = matmul(F.T, F)
    f_offset = f0 - f_mpc
    g = matvec(F.T, f_offset)
    for i in range(nz):
        g[i] *= 2.0 * w_rf
        for j in range(nz):
            H[i, j] *= 2.0 * w_rf
        H[i, i] += H_REGULARIZATION + (2.0 * w_fb if i < 6 else 0.0)
    rows = friction_rows(normals, mu)
    C = np.zeros((2 * n3, nz))
    c = np.zeros(2 * n3)
    for k in range(n3 // 3):
        for i in range(6):
            for j in range(3):
                W_ij = rows[k, i, j]
                for col in range(nz):
                    C[6 * k + i, col] += W_ij * F[3 * k + j, col]
                c[6 * k + i] -= W_ij * f0[3 * k + j]
        c[6 * k + 5] -= f_max
    return H, g, E, e, C, c, f0, F


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_2D, jit.F8_1D)
def equality_optimum(H, g, E, e):
    """argmin 1/2 z'Hz + g'z s.t. E z = e from its KKT system, and whether
    that system was regular (z = 0 otherwise)."""
    n, m = H.shape[0], E.shape[0]
    KKT = np.zeros((n + m, n + m))
    place(KKT, 0, 0, H, 1.0)
    place(KKT, 0, n, E.T, 1.0)
    place(KKT, n, 0, E, 1.0)
    rhs = np.empty(n + m)
    for i in range(n):
        rhs[i] = -g[i]
    for i in range(m):
        rhs[n + i] = e[i]
    solution, regular = lu_solve(KKT, rhs)
    return solution[:n].copy(), regular


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D,
            jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.F8_1D)
def relaxed_command(A, nle, contact, qdd, J_c, f0, F, z, limits):
    """Torques tau = joint rows of A (qdd + [d_fb; 0]) + nle - J_c^T f,
    clipped to +-limits, with f = f0 + F z; and the forces per foot (12,
    zero for swing feet)."""
    qdd_cmd = qdd.copy()
    for i in range(6):
        qdd_cmd[i] += z[i]
    f = f0.copy()
    for i in range(f.size):
        for j in range(z.size):
            f[i] += F[i, j] * z[j]
    tau = np.empty(12)
    for joint in range(12):
        row = 6 + joint
        generalized = nle[row]
        for j in range(NV):
            generalized += A[row, j] * qdd_cmd[j]
        for i in range(f.size):
            generalized -= J_c[i, row] * f[i]
        # Clipped (a NaN stays NaN, for the WBIC's guard).
        if generalized > limits[joint]:
            generalized = limits[joint]
        elif generalized < -limits[joint]:
            generalized = -limits[joint]
        tau[joint] = generalized
    forces = np.zeros(12)
    k = 0
    for leg in range(4):
        if contact[leg] > 0.5:
            for i in range(3):
                forces[3 * leg + i] = f[3 * k + i]
            k += 1
    return tau, forces


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D,
            jit.F8_1D, jit.F8_2D, jit.F8_2D, jit.B1, jit.F8_1D, jit.F8_2D,
            jit.F8_1D, jit.F8_1D)
def relaxation(A, nle, contact, qdd, J_c, a_c, P, K, coupled, f_mpc,
               normals, settings, limits):
    """The relaxation QP (force_qp) at its equality-only optimum, and the
    torques and forces that optimum gives (relaxed_command).

    In flight (no stance foot) the floating base follows from the
    dynamics alone: d_fb = -A_fb,fb^-1 (A_fb qdd + nle_fb).

    Returns tau (12), forces (12), whether a bound is violated at that
    optimum (or its KKT system was singular: then z = 0), and z."""
    if J_c.shape[0] == 0:
        z = lu_solve(A[V_FLOATING, V_FLOATING],
                     -(matvec(A[V_FLOATING], qdd) + nle[V_FLOATING]))[0]
        tau, forces = relaxed_command(A, nle, contact, qdd, J_c,
                                      np.zeros(0), np.zeros((0, 6)), z,
                                      limits)
        return tau, forces, False, z
    H, g, E, e, C, c, f0, F = force_qp(A, nle, qdd, J_c, a_c, P, K,
                                       coupled, f_mpc, normals, settings)
    z, regular = equality_optimum(H, g, E, e)
    violated = not regular  # singular: the full QP decides
    slack = matvec(C, z)
    for i in range(c.size):
        violated = violated or slack[i] < c[i] - BOUND_TOLERANCE
    tau, forces = relaxed_command(A, nle, contact, qdd, J_c, f0, F, z,
                                  limits)
    return tau, forces, violated, z
