"""How a WBIC tick meets its tasks, compiled (control/wbic.py): Kim 2019's
prioritized acceleration pass, the relaxation QP and the torques.

One call, `solve_tick`, takes the task stack of wbic_kernels.tick_tasks,
runs the prioritized pass, builds the relaxation QP over
z = [d_fb (6), d_f (3 n_c)], solves it with its equality constraints only
(a KKT system), checks the friction pyramids and force bounds there and
turns that optimum into torques and forces.  Only when a bound is violated
does the caller build the QP again (`force_qp`), solve it in full
(quadprog) and call `relaxed_command` with its optimum.

The prioritized pass.  Kim's recursion (dynamically consistent
pseudo-inverses J^bar = A^-1 J^T (J A^-1 J^T)^-1 and null-space projectors,
one level at a time) is, in the coordinates y = L^T qdd with A = L L^T, the
orthogonal hierarchy of the stacked rows M = J L^-T.  With M^T = Q R, level
k's task in the null space of the levels above is R_kk^T Q_k^T, and R^T is
the Cholesky factor of G = J A^-1 J^T = M M^T.  When no level is degenerate
(judged on |diag R_kk| as Kim judges each level's J A^-1 J^T), every level
is met exactly and the pass is the minimum-norm solution of the stacked
tasks, qdd = A^-1 J^T G^-1 b: one factorization, not one per level.  A
degenerate level (never seen in the scenarios: the smallest ratio there is
~0.1) takes the level-by-level path (`hierarchical_pass`).

Small factorizations are loops here: numba's LAPACK wrappers cost ~10-20
us a call at these sizes (18 to 24), several times the arithmetic.
"""

import math

import numpy as np

from drake_ballbot import jit

NV = 18
# Kim's per-level test: a level's J A^-1 J^T in the null space above has
# smallest over largest eigenvalue above PINV_RCOND.
PINV_RCOND = 1e-4
# Directions this small against the whole stack's (|diag R|) are rounding:
# left in, their inverse would swamp every other level.
ROUNDING_FLOOR = 1e-9
# A Cholesky pivot whose square is below CANCELLATION times its diagonal
# entry is rounding too: its row lies in the span of the rows above.  (A
# Cholesky leaves ~sqrt(eps) of such a row where a QR leaves ~eps, so
# ROUNDING_FLOOR alone cannot tell.)  Such stacks take the level-by-level
# path.
CANCELLATION = 1e-12
# quadprog wants a positive definite H: a small regularization of z.
H_REGULARIZATION = 1e-9
# Tolerance of the bound check on the equality-only optimum.
BOUND_TOLERANCE = 1e-9


# -- Small dense linear algebra ----------------------------------------------

@jit.kernel(jit.F8_2D)
def cholesky(M):
    """Lower-triangular L with M = L L^T, and whether M is positive
    definite beyond rounding (every pivot^2 > CANCELLATION M_jj)."""
    n = M.shape[0]
    L = np.zeros((n, n))
    for j in range(n):
        pivot_sq = M[j, j]
        for k in range(j):
            pivot_sq -= L[j, k] * L[j, k]
        if not pivot_sq > CANCELLATION * abs(M[j, j]):
            return L, False
        L[j, j] = math.sqrt(pivot_sq)
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= L[i, k] * L[j, k]
            L[i, j] = s / L[j, j]
    return L, True


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.B1)
def solve_triangular(L, B, transposed):
    """L^-1 B (or L^-T B) for lower-triangular L, B (n x m)."""
    n, m = B.shape
    X = np.empty((n, m))
    for c in range(m):
        if transposed:  # back substitution with the columns of L
            for i in range(n - 1, -1, -1):
                s = B[i, c]
                for k in range(i + 1, n):
                    s -= L[k, i] * X[k, c]
                X[i, c] = s / L[i, i]
        else:  # forward substitution
            for i in range(n):
                s = B[i, c]
                for k in range(i):
                    s -= L[i, k] * X[k, c]
                X[i, c] = s / L[i, i]
    return X


@jit.kernel(jit.F8_2D, jit.F8_1D)
def cholesky_solve(L, y):
    """(L L^T)^-1 y."""
    Y = np.ascontiguousarray(y).reshape(-1, 1)
    X = solve_triangular(L, solve_triangular(L, Y, False), True)
    return X[:, 0].copy()


@jit.kernel(jit.F8_2D, jit.F8_1D)
def lu_solve(M, y):
    """M^-1 y by Gaussian elimination with partial pivoting, and whether M
    was regular (no exactly zero pivot, as LAPACK's gesv judges)."""
    n = M.shape[0]
    LU = M.copy()
    x = y.copy()
    for k in range(n):
        p = k + np.argmax(np.abs(LU[k:, k]))
        if LU[p, k] == 0.0:
            return np.zeros(n), False
        if p != k:
            for j in range(n):
                LU[k, j], LU[p, j] = LU[p, j], LU[k, j]
            x[k], x[p] = x[p], x[k]
        for i in range(k + 1, n):
            f = LU[i, k] / LU[k, k]
            for j in range(k + 1, n):
                LU[i, j] -= f * LU[k, j]
            x[i] -= f * x[k]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            x[i] -= LU[i, j] * x[j]
        x[i] /= LU[i, i]
    return x, True


# -- The prioritized pass ----------------------------------------------------

@jit.kernel(jit.F8_1D, jit.F8)
def well_conditioned(diagonal, floor):
    """Kim's test of one level from its |diag R| entries: smallest over
    largest squared above PINV_RCOND, and smallest above `floor`."""
    low = np.abs(diagonal).min()
    high = np.abs(diagonal).max()
    return low > floor and low * low > PINV_RCOND * high * high


@jit.kernel(jit.F8_2D, jit.F8)
def truncated_pinv(block, floor):
    """Pseudo-inverse dropping singular values below PINV_RCOND's relative
    cut (that of Kim's J A^-1 J^T, squared) or below `floor`."""
    U, sigma, Vt = np.linalg.svd(block, full_matrices=False)
    pinv = np.zeros((block.shape[1], block.shape[0]))
    cut = max(sigma[0] * math.sqrt(PINV_RCOND), floor)
    for i in range(sigma.size):
        if sigma[i] > cut:
            pinv += np.outer(Vt[i] / sigma[i], U[:, i])
    return pinv


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.I8_1D)
def hierarchical_pass(L, M_T, b, levels):
    """The pass level by level in y = L^T qdd, through M^T = L^-1 J^T =
    Q R: R^T w = b block by block, a degenerate block (or one beyond the
    18 directions) by its truncated pseudo-inverse; the levels below then
    lose the directions it leaves unused.  Returns qdd = L^-T Q w."""
    Q, R = np.linalg.qr(M_T)
    rank = R.shape[0]
    diagonal = np.abs(np.diag(R))
    floor = ROUNDING_FLOOR * diagonal.max()
    w = np.zeros(rank)
    start = 0
    for size in levels:
        end = start + size
        if start >= rank:
            break
        if size == 0:
            continue
        top = min(end, rank)
        block = np.ascontiguousarray(R[start:top, start:end].T)
        residual = b[start:end].copy()
        if start > 0:
            above = np.ascontiguousarray(R[:start, start:end].T)
            residual -= above @ w[:start]
        if end <= rank and well_conditioned(diagonal[start:end], floor):
            w[start:top] = lu_solve(block, residual)[0]
        else:
            w[start:top] = truncated_pinv(block, floor) @ residual
        start = end
    y = (np.ascontiguousarray(Q) @ w).reshape(-1, 1)
    return solve_triangular(L, y, True)[:, 0].copy()


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.I8_1D)
def prioritized_pass(A, J, b, levels):
    """qdd (18) of the prioritized tasks J qdd = b (rows stacked level by
    level, sizes `levels`, highest priority first; a size may be 0) with
    the projections in the metric of A (18x18, SPD).  NaN when A is not
    positive definite (the WBIC's NaN guard takes it from there)."""
    L, positive = cholesky(A)
    if not positive:
        return np.full(NV, np.nan)
    M_T = solve_triangular(L, np.ascontiguousarray(J.T), False)
    # More rows than the 18 directions: G is singular by construction.
    if J.shape[0] <= NV:
        L_G, positive = cholesky(M_T.T @ M_T)
        if positive:
            diagonal = np.diag(L_G)
            floor = ROUNDING_FLOOR * diagonal.max()
            start = 0
            for size in levels:
                if size > 0 and not well_conditioned(
                        diagonal[start:start + size], floor):
                    positive = False
                start += size
        if positive:
            y = cholesky_solve(L_G, b).reshape(-1, 1)
            return solve_triangular(L, M_T @ y, True)[:, 0].copy()
    return hierarchical_pass(L, M_T, b, levels)


# -- The relaxation QP and the torques ---------------------------------------

@jit.kernel(jit.F8_2D, jit.F8)
def friction_rows(normals, mu):
    """Per foot (n x 6 x 3), rows W with W f >= [0, 0, 0, 0, 0, -f_max]:
    the friction pyramid about the normal n in its contact frame (t1, t2,
    n) as mpc.friction_pyramids builds it (t1 world x made tangent, world y
    where n is along x; t2 = n x t1), f.n >= 0 and -f.n >= -f_max."""
    rows = np.empty((normals.shape[0], 6, 3))
    for k in range(normals.shape[0]):
        n = normals[k] / math.sqrt(np.sum(normals[k] * normals[k]))
        t1 = -n[0] * n
        t1[0] += 1.0
        if math.sqrt(np.sum(t1 * t1)) < 1e-6:
            t1 = -n[1] * n
            t1[1] += 1.0
        t1 = t1 / math.sqrt(np.sum(t1 * t1))
        t2 = np.array([n[1] * t1[2] - n[2] * t1[1],
                       n[2] * t1[0] - n[0] * t1[2],
                       n[0] * t1[1] - n[1] * t1[0]])
        rows[k, 0], rows[k, 1] = mu * n - t1, mu * n + t1
        rows[k, 2], rows[k, 3] = mu * n - t2, mu * n + t2
        rows[k, 4], rows[k, 5] = n, -n
    return rows


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_2D, jit.F8_1D,
            jit.F8_2D, jit.F8_2D, jit.B1, jit.F8_1D, jit.F8_2D, jit.F8,
            jit.F8, jit.F8, jit.F8)
def force_qp(A, nle, qdd, J_c, a_c, P, K, coupled, f_mpc, normals, mu,
             f_max, w_fb, w_rf):
    """The relaxation QP  min 1/2 z'Hz + g'z  s.t.  E z = e,  C z >= c,
    with the stance forces f(z) = f0 + F z (n_c >= 1 stance feet):

        flat:      f0 = f_mpc,                   F = [0, I]
        the ball:  f0 = P f_mpc - K a_F,         F = [-K J_fb, P],
                   a_F = J_c qdd + a_c (a_c = Jdot_c v - Jdot_b w_b);
        E z = e:   A_fb (qdd + [d_fb; 0]) + nle_fb = J_fb^T f(z);
        cost:      w_fb |d_fb|^2 + w_rf |f(z) - f_mpc|^2 (+ 1e-9 |z|^2);
        C z >= c:  friction_rows of each foot on f(z).

    Returns H, g, E, e, C, c, f0, F."""
    A = np.ascontiguousarray(A)
    J_c = np.ascontiguousarray(J_c)
    qdd = np.ascontiguousarray(qdd)
    f_mpc = np.ascontiguousarray(f_mpc)
    n3 = J_c.shape[0]
    nz = 6 + n3
    J_fb = np.ascontiguousarray(J_c[:, :6])
    F = np.zeros((n3, nz))
    if coupled:
        K_c = np.ascontiguousarray(K)
        f0 = np.ascontiguousarray(P) @ f_mpc - K_c @ (J_c @ qdd + a_c)
        F[:, :6] = -(K_c @ J_fb)
        F[:, 6:] = P
    else:
        f0 = f_mpc.copy()
        for i in range(n3):
            F[i, 6 + i] = 1.0
    E = -(J_fb.T @ F)
    E[:, :6] += A[:6, :6]
    e = J_fb.T @ f0 - np.ascontiguousarray(A[:6]) @ qdd - nle[:6]
    H = (2.0 * w_rf) * (F.T @ F)
    for i in range(nz):
        H[i, i] += H_REGULARIZATION + (2.0 * w_fb if i < 6 else 0.0)
    g = (2.0 * w_rf) * (F.T @ (f0 - f_mpc))
    rows = friction_rows(normals, mu)
    C = np.zeros((2 * n3, nz))
    c = np.zeros(2 * n3)
    for k in range(n3 // 3):
        for i in range(6):
            for j in range(3):
                C[6 * k + i] += rows[k, i, j] * F[3 * k + j]
                c[6 * k + i] -= rows[k, i, j] * f0[3 * k + j]
        c[6 * k + 5] -= f_max
    return H, g, E, e, C, c, f0, F


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_2D, jit.F8_1D)
def equality_optimum(H, g, E, e):
    """argmin 1/2 z'Hz + g'z s.t. E z = e from its KKT system, and whether
    that system was regular (z = 0 otherwise)."""
    n, m = H.shape[0], E.shape[0]
    KKT = np.zeros((n + m, n + m))
    KKT[:n, :n] = H
    KKT[:n, n:] = E.T
    KKT[n:, :n] = E
    rhs = np.empty(n + m)
    rhs[:n] = -g
    rhs[n:] = e
    solution, regular = lu_solve(KKT, rhs)
    return solution[:n].copy(), regular


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_1D, jit.F8_2D,
            jit.F8_1D, jit.F8_2D, jit.F8_1D, jit.F8_1D)
def relaxed_command(A, nle, contact, qdd, J_c, f0, F, z, limits):
    """Torques tau = joint rows of A (qdd + [d_fb; 0]) + nle - J_c^T f,
    clipped to +-limits, with f = f0 + F z; and the forces per foot (12,
    zero for swing feet)."""
    qdd_cmd = qdd.copy()
    qdd_cmd[:6] += z[:6]
    f = f0.copy()
    for i in range(f.size):
        for j in range(z.size):
            f[i] += F[i, j] * z[j]
    generalized = np.ascontiguousarray(A) @ qdd_cmd + nle
    for i in range(f.size):
        generalized -= J_c[i] * f[i]
    tau = np.minimum(np.maximum(generalized[6:], -limits), limits)
    forces = np.zeros(12)
    k = 0
    for leg in range(4):
        if contact[leg] > 0.5:
            forces[3 * leg:3 * leg + 3] = f[3 * k:3 * k + 3]
            k += 1
    return tau, forces


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.F8_1D, jit.F8_2D, jit.F8_1D,
            jit.I8_1D, jit.F8_2D, jit.F8_1D, jit.F8_2D, jit.F8_2D, jit.B1,
            jit.F8_1D, jit.F8_2D, jit.F8, jit.F8, jit.F8, jit.F8, jit.F8_1D)
def solve_tick(A, nle, contact, J, b, levels, J_c, a_c, P, K, coupled,
               f_mpc, normals, mu, f_max, w_fb, w_rf, limits):
    """The tick's solve after wbic_kernels.tick_tasks (whose outputs are
    the arguments J ... normals): the prioritized pass with A, or on the
    ball A~ = A + J_c^T K J_c; the relaxation QP at its equality-only
    optimum; the torques and forces that gives (relaxed_command).

    In flight (no stance foot) the floating base follows from the
    dynamics alone: d_fb = -A_fb,fb^-1 (A_fb qdd + nle_fb).

    Returns tau (12), forces (12), whether a bound is violated at the
    equality-only optimum (or its KKT system was singular: then z = 0),
    qdd and that optimum z, for the caller's full QP."""
    A = np.ascontiguousarray(A)
    A_task = A.copy()
    if coupled:
        J_c_ = np.ascontiguousarray(J_c)
        A_task += J_c_.T @ (np.ascontiguousarray(K) @ J_c_)
    qdd = prioritized_pass(A_task, J, b, levels)
    if J_c.shape[0] == 0:
        z = lu_solve(np.ascontiguousarray(A[:6, :6]),
                     -(np.ascontiguousarray(A[:6]) @ qdd + nle[:6]))[0]
        tau, forces = relaxed_command(A, nle, contact, qdd, J_c,
                                      np.zeros(0), np.zeros((0, 6)), z,
                                      limits)
        return tau, forces, False, qdd, z
    H, g, E, e, C, c, f0, F = force_qp(A, nle, qdd, J_c, a_c, P, K,
                                       coupled, f_mpc, normals, mu, f_max,
                                       w_fb, w_rf)
    z, regular = equality_optimum(H, g, E, e)
    violated = not regular or np.any(C @ z < c - BOUND_TOLERANCE)
    tau, forces = relaxed_command(A, nle, contact, qdd, J_c, f0, F, z,
                                  limits)
    return tau, forces, violated, qdd, z
