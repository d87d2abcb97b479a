"""The convex MPC's models and QP pieces in numpy, by their definitions
(control/mpc/)."""

import numpy as np

from drake_ballbot.control.mpc import mpc_horizon_kernels as horizon_kernels
from drake_ballbot.control.mpc import mpc_kernels as kernels
from drake_ballbot.control.mpc import mpc_program
from drake_ballbot.control.mpc.mpc_kernels import NU, NX, yaw_rotation
from drake_ballbot.control.mpc.mpc_program import (
    contact_frames,
    floats,
    friction_pyramids,
)
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.core.rotations import rotation_z

from oracles.robot import skews


class SrbModel(mpc_program.SrbModel):
    """The single-rigid-body model's matrices (discrete ones as
    mpc_kernels had them compiled)."""

    def continuous(self, yaw, r):
        """A_c (12x12) and B_c (12x12) for lever arms r (4x3)."""
        Rz = rotation_z(yaw)
        A = np.zeros((NX, NX))
        A[0:3, 6:9] = Rz.T
        A[3:6, 9:12] = np.eye(3)
        I_W_inv = Rz @ np.diag(1.0 / self.inertia) @ Rz.T
        B = np.zeros((NX, 4, 3))
        B[6:9] = (I_W_inv @ skews(r)).transpose(1, 0, 2)
        B[9:12] = (np.eye(3) / self.mass)[:, None]
        return A, B.reshape(NX, NU)

    def discrete(self, yaw, r):
        """A_d, B_d, c_d for lever arms r (4x3)."""
        A_d, B_d, c_d = self.discrete_horizon(yaw, np.reshape(r, (1, 4, 3)))
        return A_d, B_d[0], c_d

    def discrete_horizon(self, yaw, lever_arms):
        """A_d, B_d(k) stacked (N, 12, 12), c_d for lever arms (N, 4, 3),
        yaw frozen (discrete_horizon)."""
        return discrete_horizon(float(yaw), floats(lever_arms),
                                        self.dt, self.mass, self.inertia)

    def prediction(self, yaw, lever_arms):
        """Aqp, Bqp, Cqp of the stacked prediction X = Aqp x0 + Bqp U + Cqp
        (condensed_prediction)."""
        return condensed_prediction(float(yaw), floats(lever_arms),
                                            self.dt, self.mass, self.inertia)


def discrete_horizon(yaw, lever_arms, dt, mass, inertia):
    """(A_d, B_d(k) (N, 12, 12), c_d): the exact zero-order hold of the
    linearized model with yaw frozen, for the lever arms r_i(k) (N, 4, 3).

    A_c's only blocks are rpy_dot = Rz^T w and p_dot = v, so A_c^2 = 0:
    A_d = I + A_c dt and B_d = B_c dt + A_c B_c dt^2 / 2.  B_c's rows are
    w_dot = I_W^-1 [r_i]x u_i (I_W^-1 = Rz I_B^-1 Rz^T) and v_dot = u_i / m,
    which A_c carries into the orientation and position rows."""
    N = lever_arms.shape[0]
    Rz = yaw_rotation(yaw)
    I_W_inv = np.zeros((3, 3))
    for a in range(3):
        for b in range(3):
            for m in range(3):
                I_W_inv[a, b] += Rz[a, m] * Rz[b, m] / inertia[m]
    A_d = np.eye(NX)
    for a in range(3):
        for b in range(3):
            A_d[a, 6 + b] = Rz[b, a] * dt        # Rz^T dt
        A_d[3 + a, 9 + a] = dt
    B_d = np.zeros((N, NX, NU))
    half_dt2 = dt * dt / 2
    w_dot = np.empty((3, 3))       # dw_dot/du_i = I_W^-1 [r_i]x
    for k in range(N):
        for i in range(4):
            rx, ry, rz = (lever_arms[k, i, 0], lever_arms[k, i, 1],
                          lever_arms[k, i, 2])
            for a in range(3):
                w_dot[a, 0] = I_W_inv[a, 1] * rz - I_W_inv[a, 2] * ry
                w_dot[a, 1] = I_W_inv[a, 2] * rx - I_W_inv[a, 0] * rz
                w_dot[a, 2] = I_W_inv[a, 0] * ry - I_W_inv[a, 1] * rx
            for a in range(3):
                for b in range(3):
                    B_d[k, 6 + a, 3 * i + b] = w_dot[a, b] * dt
                    # Rz^T carries w_dot into the orientation rows.
                    B_d[k, a, 3 * i + b] = (
                        Rz[0, a] * w_dot[0, b] + Rz[1, a] * w_dot[1, b]
                        + Rz[2, a] * w_dot[2, b]) * half_dt2
                B_d[k, 3 + a, 3 * i + a] = half_dt2 / mass
                B_d[k, 9 + a, 3 * i + a] = dt / mass
    c_d = np.zeros(NX)
    c_d[5] = -GRAVITY * half_dt2
    c_d[11] = -GRAVITY * dt
    return A_d, B_d, c_d


def condensed_prediction(yaw, lever_arms, dt, mass, inertia):
    """(Aqp (12N, 12), Bqp (12N, 12N), Cqp (12N)) with X = Aqp x0 + Bqp U +
    Cqp.  A_c^2 = 0, so A_d^m = I + m A_c dt: block (k, j) of Bqp is B_d(j)
    + (k - j) D(j) with D(j) = A_c dt B_d(j), zero for j > k."""
    A_d, B_d, c_d = discrete_horizon(yaw, lever_arms, dt, mass, inertia)
    N = lever_arms.shape[0]
    A_c_dt = A_d - np.eye(NX)
    Aqp = np.empty((NX * N, NX))
    Bqp = np.zeros((NX * N, NU * N))
    Cqp = np.empty(NX * N)
    x_free = np.zeros(NX)      # x(k+1) = A_d x(k) + c_d from 0
    for k in range(N):
        Aqp[NX * k:NX * (k + 1)] = np.eye(NX) + (k + 1) * A_c_dt
        x_free = A_d @ x_free + c_d
        Cqp[NX * k:NX * (k + 1)] = x_free
    for j in range(N):
        B = np.ascontiguousarray(B_d[j])
        D = A_c_dt @ B
        for k in range(j, N):
            Bqp[NX * k:NX * (k + 1), NU * j:NU * (j + 1)] = B + (k - j) * D
    return Aqp, Bqp, Cqp


def condense(A_d, B_d, c_d):
    """Stacked prediction X = Aqp x0 + Bqp U + Cqp for X = [x(1); ...; x(N)],
    B_d the B_d(k) (N, 12, 12), by its definition: block (k, j) of Bqp is
    A_d^(k-j) B_d(j), Cqp's block k the sum of A_d^m c_d over m <= k."""
    N = len(B_d)
    powers = [np.eye(NX)]
    for _ in range(N):
        powers.append(A_d @ powers[-1])
    Aqp = np.vstack(powers[1:])
    Bqp = np.zeros((NX * N, NU * N))
    for k in range(N):
        for j in range(k + 1):
            Bqp[NX * k:NX * (k + 1), NU * j:NU * (j + 1)] = (
                powers[k - j] @ B_d[j])
    Cqp = np.cumsum([p @ c_d for p in powers[:N]], axis=0).ravel()
    return Aqp, Bqp, Cqp


def ball_torque_map(r_b):
    """T (2N x 12N) with T U = the xy torque sum_i r_b,i(k) x (-u_i(k)) on
    the ball at each step, r_b (N, 4, 3) the feet relative to the ball's
    ground point: block (k, foot i) is -[r_b,i(k)]x's first two rows."""
    N = r_b.shape[0]
    T = np.zeros((2 * N, NU * N))
    for k in range(N):
        for i in range(4):
            T[2 * k:2 * k + 2, NU * k + 3 * i:NU * k + 3 * i + 3] = -skews(
                r_b[k, i])[:2]
    return T


def contact_frame(normal):
    """Tangents t1, t2 and normal n (rows of a 3x3) of a contact normal."""
    return contact_frames(np.reshape(normal, (1, 3)))[0]


def friction_pyramid_rows(normal, mu):
    """5x3 rows W with W f >= 0 for the pyramid (|f.t| <= mu f.n) and f.n."""
    return friction_pyramids(np.reshape(normal, (1, 3)), mu)[0]


def set_constraints(program, normals, f_max):
    """Friction pyramid about each stance foot's normal (normals (N, 4,
    3)), 0 <= f.n <= f_max."""
    program.set_pyramids(
        *kernels.pyramid_columns(normals, program.index, program.mu), f_max)


def last_prediction(problem):
    """The states x(1..N) (N, 12) the last successful plan predicts."""
    if problem._last_solution is None:
        return None
    x0, lever_arms, u = problem._last_solution
    model = SrbModel(problem.model.mass, problem.model.inertia,
                     problem.model.dt)
    Aqp, Bqp, Cqp = model.prediction(x0[2], lever_arms)
    return (Aqp @ x0 + Bqp @ u + Cqp).reshape(problem.N, NX)


def reference_trajectory(reference, x0, horizon, dt, p_BCm=np.zeros(3)):
    """x_ref(1..N) (N, 12) extrapolated from the body reference at time t
    (a reference for the trunk origin, turned into one for the centre of
    mass at p_BCm; mpc_horizon_kernels.reference_states)."""
    return horizon_kernels.reference_states(floats(reference), float(x0[2]),
                                    int(horizon), float(dt), floats(p_BCm))


def loaded_feet_over_horizon(p_WF, footholds, contact, dt=0.0,
                             ball_centre=None, ball_spin=None,
                             ball_radius=0.0):
    """Where each foot bears load at each step, shape (N, 4, 3)
    (mpc_horizon_kernels.loaded_feet): on a rolling ball (its centre, angular
    velocity and radius given) the loaded feet are carried along."""
    if ball_centre is None:
        ball_centre, ball_spin, ball_radius = np.zeros(3), np.zeros(3), 0.0
    return horizon_kernels.loaded_feet(floats(p_WF), floats(footholds),
                               floats(contact), float(dt), floats(ball_centre),
                               floats(ball_spin), float(ball_radius))
