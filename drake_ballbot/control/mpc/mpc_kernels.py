"""Kernels of the convex MPC (control/mpc/mpc.py): the single rigid body's
discrete model, the condensed prediction, and the QP's numbers (cost
Hessian and gradient, friction pyramids) in one compiled call
(mpc_horizon_kernels.py has the horizon's data from the MPC's inputs).

Notation as in mpc.py: state x = [rpy, p_WCm, w_WB, v_WCm] (12), input u =
the 12 foot forces on the robot in W, N steps of dt; a plan U = [u(0); ...;
u(N-1)] (12 N) and its prediction X = [x(1); ...; x(N)] (12 N).
"""

import math

import numpy as np
from numba import types

from drake_ballbot.core import jit
from drake_ballbot.core.physics import GRAVITY

NX = 12
NU = 12
ROWS_PER_FOOT = 5

# The QP's fixed numbers (MpcProblem builds them once), by name: the step,
# the single rigid body's mass and diagonal inertia (body frame), the force
# weight alpha and the friction coefficient.
SETTINGS = ("dt", "mass", "inertia_x", "inertia_y", "inertia_z",
            "force_weight", "mu")
(DT, MASS, INERTIA_X, INERTIA_Y, INERTIA_Z, FORCE_WEIGHT,
 MU) = range(len(SETTINGS))
INERTIA = slice(INERTIA_X, INERTIA_Z + 1)
# A tick's force reference: (the total force shared among the stance feet
# (3), the extra weight on its horizontal part); and the ball-torque term:
# (r_b (N, 4, 3) the loaded feet about the ball's ground point, tau_ref
# (3), its weight w_tau).
FORCE_REFERENCE = types.Tuple((jit.F8_1D, jit.F8))
BALL_TORQUE = types.Tuple((jit.F8_3D, jit.F8_1D, jit.F8))


def make_settings(*, dt, mass, inertia, force_weight, mu):
    """The SETTINGS vector."""
    return np.array([dt, mass, *np.asarray(inertia, float), force_weight,
                     mu], dtype=float)


@jit.kernel(jit.F8)
def yaw_rotation(yaw):
    """Rz(yaw) (3 x 3), filled entry by entry (a nested list costs ~15x
    more in compiled code)."""
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.zeros((3, 3))
    Rz[0, 0], Rz[0, 1] = c, -s
    Rz[1, 0], Rz[1, 1] = s, c
    Rz[2, 2] = 1.0
    return Rz


@jit.kernel(jit.F8_2D)
def contact_frames(normals):
    """Rows t1, t2, n of each contact normal's frame (n, 3, 3): t1 is world
    x (world y where the normal is along x) made tangent, t2 = n x t1."""
    frames = np.empty((normals.shape[0], 3, 3))
    for m in range(normals.shape[0]):
        nx, ny, nz = normals[m, 0], normals[m, 1], normals[m, 2]
        norm = math.sqrt(nx * nx + ny * ny + nz * nz)
        nx, ny, nz = nx / norm, ny / norm, nz / norm
        t1x, t1y, t1z = 1.0 - nx * nx, -nx * ny, -nx * nz
        length = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
        if length < 1e-6:
            t1x, t1y, t1z = -ny * nx, 1.0 - ny * ny, -ny * nz
            length = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
        t1x, t1y, t1z = t1x / length, t1y / length, t1z / length
        frames[m, 0, 0], frames[m, 0, 1], frames[m, 0, 2] = t1x, t1y, t1z
        frames[m, 1, 0] = ny * t1z - nz * t1y
        frames[m, 1, 1] = nz * t1x - nx * t1z
        frames[m, 1, 2] = nx * t1y - ny * t1x
        frames[m, 2, 0], frames[m, 2, 1], frames[m, 2, 2] = nx, ny, nz
    return frames


@jit.kernel(jit.F8_2D, jit.F8)
def friction_pyramids(normals, mu):
    """Rows W (n, 5, 3) with W f >= 0 for the friction pyramid about each
    normal (|f.t| <= mu f.n): mu n - t1, mu n + t1, mu n - t2, mu n + t2,
    n."""
    frames = contact_frames(normals)
    rows = np.empty((normals.shape[0], ROWS_PER_FOOT, 3))
    for m in range(normals.shape[0]):
        for c in range(3):
            t1, t2, mu_n = frames[m, 0, c], frames[m, 1, c], mu * frames[
                m, 2, c]
            rows[m, 0, c] = mu_n - t1
            rows[m, 1, c] = mu_n + t1
            rows[m, 2, c] = mu_n - t2
            rows[m, 3, c] = mu_n + t2
            rows[m, 4, c] = frames[m, 2, c]
    return rows


@jit.kernel(jit.F8_2D, jit.F8_1D)
def force_reference_plan(contact, total):
    """u_ref (N * 12): the total force (3) shared among each step's stance
    feet."""
    N = contact.shape[0]
    u_ref = np.zeros(N * NU)
    for k in range(N):
        stance = 0.0
        for i in range(4):
            stance += contact[k, i] > 0
        for i in range(4):
            if contact[k, i] > 0:
                for c in range(3):
                    u_ref[NU * k + 3 * i + c] = total[c] / stance
    return u_ref


@jit.kernel(jit.F8_3D, jit.I8_1D, jit.F8)
def pyramid_columns(normals, index, mu):
    """The friction pyramid of each stance foot (3 consecutive entries of
    `index`) about its normal, in its 5 rows: column 3 m + j holds rows
    5 m .. 5 m + 4; in compressed columns without exact zeros."""
    n = index.shape[0]
    feet = n // 3
    foot_normals = np.empty((feet, 3))
    for m in range(feet):
        k, i = index[3 * m] // NU, (index[3 * m] % NU) // 3
        foot_normals[m] = normals[k, i]
    pyramids = friction_pyramids(foot_normals, mu)
    data = np.empty(ROWS_PER_FOOT * n)
    rows = np.empty(ROWS_PER_FOOT * n, np.int32)
    starts = np.empty(n + 1, np.int32)
    nnz = 0
    for m in range(feet):
        for j in range(3):
            starts[3 * m + j] = nnz
            for r in range(ROWS_PER_FOOT):
                value = pyramids[m, r, j]
                if value != 0.0:
                    data[nnz] = value
                    rows[nnz] = ROWS_PER_FOOT * m + r
                    nnz += 1
    starts[n] = nnz
    return data[:nnz], rows[:nnz], starts


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.F8_3D, jit.F8_2D, jit.I8_1D,
            jit.F8_1D, jit.F8_1D, FORCE_REFERENCE, BALL_TORQUE)
def qp_cost(x0, x_ref, lever_arms, contact, index, state_weights, settings,
            force_reference, ball_torque):
    """The condensed QP's cost 1/2 U_a^T H U_a + g^T U_a over the plan
    entries `index` (n, those of the stance feet, foot by foot: 12 k + 3 i
    + j): up to a constant and one positive scale,

        sum_k |x(k+1) - x_ref(k+1)|_S^2 + sum_c R_c (U_c - u_ref,c)^2
          + w_tau sum_k |tau_b,xy(k) - tau_ref,xy|^2,

    S = diag(state_weights) at every step, R_c = force_weight (settings,
    SETTINGS) (+ force_reference_weight on x, y), u_ref the total force
    shared among the stance feet (force_reference = (total_force,
    force_reference_weight)); with ball_torque = (r_b, tau_ref, w_tau),
    tau_b(k) = sum_i r_b,i(k) x (-u_i(k)) the torque on the ball about its
    ground point.  H and g are scaled so that H's mean
    diagonal is 1 (OSQP's absolute tolerances then mean the same at any
    weight).

    The prediction is a double integrator (A_c^2 = 0): force u_c = the
    component j of foot i's force at step s moves x(k+1), k >= s, by

        rpy: (k - s + 1/2) dt^2 o_c,  p: (k - s + 1/2) dt^2 e_j / m,
        w:   dt w_c,                  v: dt e_j / m,

    w_c = I_W^-1 (r_i(s) x e_j), o_c = Rz^T w_c: so H and g are sums over
    the steps of products of these 3-vectors, never the 12N x 12N Bqp.

    Returns (H (n, n), g (n))."""
    dt, mass = settings[DT], settings[MASS]
    inertia, force_weight = settings[INERTIA], settings[FORCE_WEIGHT]
    total_force, force_reference_weight = force_reference
    r_b, tau_ref, torque_weight = ball_torque
    N = lever_arms.shape[0]
    n = index.shape[0]
    Rz = yaw_rotation(x0[2])
    I_W_inv = np.zeros((3, 3))
    for a in range(3):
        for b in range(3):
            for m in range(3):
                I_W_inv[a, b] += Rz[a, m] * Rz[b, m] / inertia[m]
    # The free response x(k+1) = A_d x(k) + c_d from x0, and its error.
    error = np.empty((N, NX))
    x = x0.copy()
    for k in range(N):
        for a in range(3):
            x[a] += dt * (Rz[0, a] * x[6] + Rz[1, a] * x[7]
                          + Rz[2, a] * x[8])
            x[3 + a] += dt * x[9 + a]
        x[5] -= GRAVITY * dt * dt / 2
        x[11] -= GRAVITY * dt
        error[k] = x - x_ref[k]
    # Per step s, the weighted errors ahead that a force at s meets:
    # E_pose = sum_{k >= s} (k - s + 1/2) S e(k) over the rpy and p rows,
    # E_twist = sum_{k >= s} S e(k) over the w and v rows.
    E_pose = np.zeros((N, 6))
    E_twist = np.zeros((N, 6))
    for step in range(N):
        for k in range(step, N):
            lag = k - step + 0.5
            for a in range(6):
                E_pose[step, a] += lag * state_weights[a] * error[k, a]
                E_twist[step, a] += state_weights[6 + a] * error[k, 6 + a]
    # lagged[s, t] = sum_{k >= max(s, t)} (k - s + 1/2)(k - t + 1/2), and
    # ahead[s, t] the number of those steps.
    lagged = np.zeros((N, N))
    ahead = np.zeros((N, N))
    for st in range(N):
        for t in range(N):
            for k in range(max(st, t), N):
                lagged[st, t] += (k - st + 0.5) * (k - t + 0.5)
            ahead[st, t] = N - max(st, t)
    # Each entry's step, component, and 3-vectors w_c, o_c.
    step_of = index // NU
    axis_of = index % 3
    w = np.empty((n, 3))
    o = np.empty((n, 3))
    r_x_e = np.empty(3)
    for col in range(n):
        k, i, j = step_of[col], (index[col] % NU) // 3, axis_of[col]
        rx, ry, rz = (lever_arms[k, i, 0], lever_arms[k, i, 1],
                      lever_arms[k, i, 2])
        if j == 0:
            r_x_e[0], r_x_e[1], r_x_e[2] = 0.0, rz, -ry
        elif j == 1:
            r_x_e[0], r_x_e[1], r_x_e[2] = -rz, 0.0, rx
        else:
            r_x_e[0], r_x_e[1], r_x_e[2] = ry, -rx, 0.0
        for a in range(3):
            w[col, a] = (I_W_inv[a, 0] * r_x_e[0] + I_W_inv[a, 1] * r_x_e[1]
                         + I_W_inv[a, 2] * r_x_e[2])
        for a in range(3):
            o[col, a] = Rz[0, a] * w[col, 0] + Rz[1, a] * w[col, 1] + Rz[
                2, a] * w[col, 2]
    dt2, inv_m2 = dt * dt, 1.0 / (mass * mass)
    # The weights folded into one side of each product: S o_c 2 dt^4 and
    # S w_c 2 dt^2.
    o_S = np.empty((n, 3))
    w_S = np.empty((n, 3))
    for col in range(n):
        for a in range(3):
            o_S[col, a] = 2.0 * dt2 * dt2 * state_weights[a] * o[col, a]
            w_S[col, a] = 2.0 * dt2 * state_weights[6 + a] * w[col, a]
    H = np.empty((n, n))
    g = np.empty(n)
    u_ref = force_reference_plan(contact, total_force)
    for col in range(n):
        sc, jc = step_of[col], axis_of[col]
        for d in range(col, n):
            sd = step_of[d]
            pose = (o_S[col, 0] * o[d, 0] + o_S[col, 1] * o[d, 1]
                    + o_S[col, 2] * o[d, 2])
            twist = (w_S[col, 0] * w[d, 0] + w_S[col, 1] * w[d, 1]
                     + w_S[col, 2] * w[d, 2])
            if jc == axis_of[d]:       # e_j / m in the p and v rows
                pose += 2.0 * dt2 * dt2 * state_weights[3 + jc] * inv_m2
                twist += 2.0 * dt2 * state_weights[9 + jc] * inv_m2
            H[col, d] = lagged[sc, sd] * pose + ahead[sc, sd] * twist
        weight = force_weight + (force_reference_weight if jc < 2 else 0.0)
        H[col, col] += 2.0 * weight
        gradient = (
            dt2 * (o[col, 0] * E_pose[sc, 0] + o[col, 1] * E_pose[sc, 1]
                   + o[col, 2] * E_pose[sc, 2] + E_pose[sc, 3 + jc] / mass)
            + dt * (w[col, 0] * E_twist[sc, 0] + w[col, 1] * E_twist[sc, 1]
                    + w[col, 2] * E_twist[sc, 2]
                    + E_twist[sc, 3 + jc] / mass))
        g[col] = 2.0 * gradient - 2.0 * weight * u_ref[index[col]]
    if torque_weight > 0:
        # Column c of tau_b,xy(k): -(r_b,i(k) x e_j)_xy of its force.
        t = np.zeros((n, 2))
        for col in range(n):
            k, i, j = step_of[col], (index[col] % NU) // 3, axis_of[col]
            rx, ry, rz = r_b[k, i, 0], r_b[k, i, 1], r_b[k, i, 2]
            if j == 0:
                t[col, 1] = -rz
            elif j == 1:
                t[col, 0] = rz
            else:
                t[col, 0], t[col, 1] = -ry, rx
        for col in range(n):
            for d in range(col, n):
                if step_of[d] != step_of[col]:
                    break      # entries are in step order
                H[col, d] += 2.0 * torque_weight * (t[col, 0] * t[d, 0]
                                                    + t[col, 1] * t[d, 1])
            g[col] -= 2.0 * torque_weight * (t[col, 0] * tau_ref[0]
                                             + t[col, 1] * tau_ref[1])
    trace = 0.0
    for col in range(n):
        trace += H[col, col]
    scale = n / trace
    for col in range(n):
        g[col] *= scale
        for d in range(col, n):
            H[col, d] *= scale
            H[d, col] = H[col, d]
    return H, g


@jit.kernel(jit.F8_1D, jit.F8_2D, jit.F8_3D, jit.F8_3D, jit.F8_2D,
            jit.I8_1D, jit.F8_1D, jit.F8_1D, FORCE_REFERENCE, BALL_TORQUE)
def qp_data(x0, x_ref, lever_arms, normals, contact, index, state_weights,
            settings, force_reference, ball_torque):
    """qp_cost and pyramid_columns (settings' mu) in one call: (H, g, the
    pyramids' data, row indices, column starts)."""
    H, g = qp_cost(x0, x_ref, lever_arms, contact, index, state_weights,
                   settings, force_reference, ball_torque)
    data, rows, starts = pyramid_columns(normals, index, settings[MU])
    return H, g, data, rows, starts
