"""Kim 2019's prioritized acceleration pass, compiled (control/wbic/wbic.py).

Kim's recursion (dynamically consistent pseudo-inverses
J^bar = A^-1 J^T (J A^-1 J^T)^-1 and null-space projectors, one level at a
time) is, in the coordinates y = L^T qdd with A = L L^T, the orthogonal
hierarchy of the stacked rows M = J L^-T.  With M^T = Q R, level k's task
in the null space of the levels above is R_kk^T Q_k^T, and R^T is the
Cholesky factor of G = J A^-1 J^T = M M^T.  When no level is degenerate
(judged on |diag R_kk| as Kim judges each level's J A^-1 J^T), every level
is met exactly and the pass is the minimum-norm solution of the stacked
tasks, qdd = A^-1 J^T G^-1 b: one factorization, not one per level
(`prioritized_pass`).  A degenerate level (never seen in the scenarios:
the smallest ratio there is ~0.1) takes the level-by-level path
(`hierarchical_accelerations`), a call of its own.

The factorizations are loops: numba's LAPACK wrappers cost ~10-20 us a call
at these sizes (18 to 24), several times the arithmetic, and seconds of
compilation each.
"""

import math

import numpy as np

from drake_ballbot.control.wbic.wbic_task_kernels import thin_svd
from drake_ballbot.core import jit
from drake_ballbot.core.layouts import NV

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
    """L^-1 B (or L^-T B) for lower-triangular L, B (n x m); row by row,
    each row of X a combination of rows already solved."""
    n, m = B.shape
    L = np.ascontiguousarray(L)
    X = np.ascontiguousarray(B).copy()
    for step in range(n):
        i = n - 1 - step if transposed else step
        # Back substitution with the columns of L, or forward with its rows.
        for k in range(i + 1, n) if transposed else range(i):
            factor = L[k, i] if transposed else L[i, k]
            for c in range(m):
                X[i, c] -= factor * X[k, c]
        for c in range(m):
            X[i, c] /= L[i, i]
    return X


@jit.kernel(jit.F8_2D, jit.F8_1D, jit.B1)
def solve_triangular_vector(L, y, transposed):
    """L^-1 y (or L^-T y) for lower-triangular L."""
    return solve_triangular(L, np.ascontiguousarray(y).reshape(-1, 1),
                            transposed)[:, 0].copy()


# -- The pass ----------------------------------------------------------------

@jit.kernel(jit.F8_1D, jit.F8)
def well_conditioned(diagonal, floor):
    """Kim's test of one level from its |diag R| entries: smallest over
    largest squared above PINV_RCOND, and smallest above `floor`."""
    low, high = abs(diagonal[0]), abs(diagonal[0])
    for d in diagonal:
        low, high = min(low, abs(d)), max(high, abs(d))
    return low > floor and low * low > PINV_RCOND * high * high


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_2D, jit.B1)
def task_mass(A, J_c, K, coupled):
    """The metric of the projections: A, or on the ball the equivalent
    generalized mass A~ = A + J_c^T K J_c."""
    A_task = np.ascontiguousarray(A).copy()
    if coupled:
        K_J_c = np.zeros(J_c.shape)
        for i in range(K.shape[0]):
            for k in range(K.shape[1]):
                for j in range(NV):
                    K_J_c[i, j] += K[i, k] * J_c[k, j]
        for i in range(NV):
            for k in range(J_c.shape[0]):
                for j in range(NV):
                    A_task[i, j] += J_c[k, i] * K_J_c[k, j]
    return A_task


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.I8_1D)
def prioritized_pass(A, J, b, levels):
    """qdd (18) of the prioritized tasks J qdd = b (rows stacked level by
    level, sizes `levels`, highest priority first; a size may be 0) with
    the projections in the metric of A (18x18, SPD), and whether that was
    it: False when a level is degenerate (then `hierarchical_accelerations`
    gives qdd).  qdd is NaN when A is not positive definite (the WBIC's NaN
    guard takes it from there)."""
    L, positive = cholesky(A)
    if not positive:
        return np.full(NV, np.nan), True
    m = J.shape[0]
    # More rows than the 18 directions: G is singular by construction.
    if m > NV:
        return np.zeros(NV), False
    M_T = solve_triangular(L, J.T, False)
    G = np.zeros((m, m))
    for i in range(m):
        for j in range(i + 1):
            for k in range(NV):
                G[i, j] += M_T[k, i] * M_T[k, j]
            G[j, i] = G[i, j]
    L_G, positive = cholesky(G)
    if not positive:
        return np.zeros(NV), False
    floor = 0.0
    for i in range(m):
        floor = max(floor, ROUNDING_FLOOR * L_G[i, i])
    start = 0
    for size in levels:
        diagonal = np.empty(size)
        for i in range(size):
            diagonal[i] = L_G[start + i, start + i]
        if size > 0 and not well_conditioned(diagonal, floor):
            return np.zeros(NV), False
        start += size
    # qdd = A^-1 J^T G^-1 b = L^-T M^T G^-1 b.
    y = solve_triangular_vector(L_G, solve_triangular_vector(L_G, b, False),
                                True)
    M_T_y = np.zeros(NV)
    for k in range(NV):
        for i in range(m):
            M_T_y[k] += M_T[k, i] * y[i]
    return solve_triangular_vector(L, M_T_y, True), True


@jit.kernel(jit.F8_2D, jit.I8, jit.F8_2D, jit.I8)
def reflect(V, j, X, c):
    """Column c of X (rows j on) times H_j = I - 2 v_j v_j^T, in place; v_j
    is row j of V, zero before its j-th entry."""
    dot = 0.0
    for i in range(j, X.shape[0]):
        dot += V[j, i] * X[i, c]
    for i in range(j, X.shape[0]):
        X[i, c] -= 2.0 * dot * V[j, i]


@jit.kernel(jit.F8_2D)
def householder_qr(M):
    """Reduced QR of M (n x m): Q (n x k) with orthonormal columns, R
    (k x m) upper trapezoidal, k = min(n, m); Householder reflections
    H_j = I - 2 v_j v_j^T as LAPACK's geqrf makes them."""
    n, m = M.shape
    k = min(n, m)
    R = np.ascontiguousarray(M).copy()
    V = np.zeros((k, n))
    for j in range(k):
        norm_sq = 0.0
        for i in range(j, n):
            V[j, i] = R[i, j]
            norm_sq += R[i, j] * R[i, j]
        V[j, j] += math.copysign(math.sqrt(norm_sq), R[j, j])
        length = math.sqrt(norm_sq - R[j, j] ** 2 + V[j, j] ** 2)
        if length == 0.0:
            continue  # a zero column: nothing to reflect
        for i in range(j, n):
            V[j, i] /= length
        for c in range(j, m):
            reflect(V, j, R, c)
    Q = np.zeros((n, k))
    for c in range(k):
        # Q e_c = H_0 H_1 ... H_(k-1) e_c.
        Q[c, c] = 1.0
        for j in range(k - 1, -1, -1):
            reflect(V, j, Q, c)
    R_k = np.zeros((k, m))
    for i in range(k):
        for c in range(i, m):
            R_k[i, c] = R[i, c]
    return Q, R_k


@jit.kernel(jit.F8_2D, jit.F8)
def truncated_pinv(block, floor):
    """Pseudo-inverse dropping singular values below PINV_RCOND's relative
    cut (that of Kim's J A^-1 J^T, squared) or below `floor`, from the thin
    SVD (wbic_task_kernels.thin_svd) of the block or its transpose,
    whichever is tall: B^+ = sum over the kept i of V_i U_i^T / sigma_i."""
    tall = block.shape[0] >= block.shape[1]
    U, sigma, V = thin_svd(np.ascontiguousarray(block if tall else block.T))
    m, k = U.shape
    pinv = np.zeros((k, m))  # of the tall one
    if k > 0:
        cut = max(sigma[0] * math.sqrt(PINV_RCOND), floor)
        for j in range(k):
            if sigma[j] > cut:
                for r in range(k):
                    for col in range(m):
                        pinv[r, col] += V[r, j] * U[col, j] / sigma[j]
    return pinv if tall else np.ascontiguousarray(pinv.T)


@jit.kernel(jit.F8_2D, jit.F8_2D, jit.F8_1D, jit.I8_1D)
def hierarchical_accelerations(A, J, b, levels):
    """The pass level by level (prioritized_pass's arguments), in
    y = L^T qdd through M^T = L^-1 J^T = Q R: R^T w = b block by block, a
    degenerate block (or one beyond the 18 directions) by its truncated
    pseudo-inverse; the levels below then lose the directions it leaves
    unused.  Returns qdd = L^-T Q w (NaN when A is not positive definite).
    """
    L, positive = cholesky(A)
    if not positive:
        return np.full(NV, np.nan)
    Q, R = householder_qr(solve_triangular(L, J.T, False))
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
        for i in range(size):
            for h in range(start):
                residual[i] -= R[h, start + i] * w[h]
        if end <= rank and well_conditioned(diagonal[start:end], floor):
            w_k = solve_triangular_vector(block, residual, False)
        else:
            pinv = truncated_pinv(block, floor)
            w_k = np.zeros(top - start)
            for i in range(top - start):
                for h in range(size):
                    w_k[i] += pinv[i, h] * residual[h]
        for i in range(top - start):
            w[start + i] = w_k[i]
        start = end
    Q_w = np.zeros(NV)
    for i in range(NV):
        for h in range(rank):
            Q_w[i] += Q[i, h] * w[h]
    return solve_triangular_vector(L, Q_w, True)
