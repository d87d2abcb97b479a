"""Convex single-rigid-body MPC (Di Carlo 2018) and the paper's R-MPC.

State x = [roll, pitch, yaw, p_WCm (3), w_WB (3), v_WCm (3)], all in W, Cm
the robot's centre of mass; input u = the 12 foot forces on the robot, in W.
Per step k of the horizon

    x(k+1) = A x(k) + B(k) u(k) + c

is the exact zero-order-hold discretization of the linearized model (yaw
frozen at its current value, lever arms r_i(k) from the foot that bears load
at step k to the reference centre of mass; with a moving support the loaded
feet are carried along by the rolling ball).  The condensed QP over the
forces alone is

    min  sum_k |x(k+1) - x_ref(k+1)|_Q^2 + |u(k) - u_ref(k)|_R^2
    s.t. friction pyramid of each foot in its own contact frame (t1, t2, n),
         0 <= f_i . n <= f_max for stance feet, = 0 for swing feet,

built with MathematicalProgram's matrix API (one program per contact
pattern, built on first use) and solved with OsqpSolver.

u_ref shares the reference force among the stance feet of each step: its
vertical part is the weight m g, its horizontal part the paper's f_ref (zero
for the baseline).  R = alpha I (MIT's alpha = 4e-5), plus w_ref on the
horizontal components for the R-MPC.  MIT penalizes |u|^2 instead; against
u_ref the optimum at the reference state is exactly the weight support,
rather than forces that taper off towards the end of the horizon (which made
the first step carry ~9 % more than m g).

The R-MPC also tracks the reference ball torque: the torque the planned
forces put on the ball about its ground point G,

    tau_b(k) = sum_i (p_i(k) - p_G(k)) x (-u_i(k))      (the paper's Fig. 4)

enters the cost as w_tau |tau_b,xy(k) - tau_b_ref,xy|^2 at every step, with
the loaded feet p_i(k) and the ground point carried along by the rolling
ball.  With w_ref = w_tau = 0 and normals along world z this is the
baseline MPC.
"""

import functools
import time

import numpy as np
from pydrake.solvers import MathematicalProgram, OsqpSolver, SolverOptions
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.ball_model import surface_velocity
from drake_ballbot.control.robot_model import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    BallState,
    RobotState,
    com_offset_in_trunk,
    cross,
    cross_rows,
    rotation_z,
    rpy_to_rotation,
    skews,
)
from drake_ballbot.control.signals import BodyReference, MpcDiagnostics
from drake_ballbot.control.ticks import counted

GRAVITY = 9.81
NX = 12
NU = 12
ROWS_PER_FOOT = 5


def contact_frame(normal):
    """Tangents t1, t2 and normal n (rows of a 3x3) of a contact normal."""
    return contact_frames(np.asarray(normal, float)[None])[0]


def contact_frames(normals):
    """contact_frame of each of n normals, (n, 3, 3): t1 is world x (world
    y where the normal is along x) made tangent, t2 = n x t1."""
    n = normals / np.linalg.norm(normals, axis=1, keepdims=True)
    t1 = _E_X - n[:, :1] * n
    length = np.linalg.norm(t1, axis=1, keepdims=True)
    along_x = length[:, 0] < 1e-6
    if along_x.any():
        t1[along_x] = _E_Y - n[along_x, 1:2] * n[along_x]
        length = np.linalg.norm(t1, axis=1, keepdims=True)
    t1 /= length
    return np.stack([t1, cross_rows(n, t1), n], axis=1)


_E_X, _E_Y = np.eye(3)[0], np.eye(3)[1]


def friction_pyramid_rows(normal, mu):
    """5x3 rows W with W f >= 0 for the pyramid (|f.t| <= mu f.n) and f.n."""
    return friction_pyramids(np.asarray(normal, float)[None], mu)[0]


def friction_pyramids(normals, mu):
    """friction_pyramid_rows of each of n normals, (n, 5, 3)."""
    frames = contact_frames(normals)
    t1, t2, n = frames[:, 0], frames[:, 1], frames[:, 2]
    mu_n = mu * n
    return np.stack([mu_n - t1, mu_n + t1, mu_n - t2, mu_n + t2, n], axis=1)


class SrbModel:
    """The single-rigid-body model's discrete matrices."""

    def __init__(self, mass, inertia_diag, dt):
        self.mass = mass
        self.I_B = np.diag(inertia_diag)
        # I_B is diagonal: its inverse is the reciprocal of the diagonal.
        self._I_B_inv = np.diag(1.0 / np.asarray(inertia_diag, float))
        self.dt = dt
        # The force rows of B_c (dv/du_i = I / m for each foot i) do not
        # depend on the state: B_d's translational rows, [p; v] += [dt^2/2;
        # dt] u / m, are the same at every step.
        self._B_d_constant = np.zeros((NX, 4, 3))
        self._B_d_constant[3:6] = (np.eye(3) / mass * (dt * dt / 2))[:, None]
        self._B_d_constant[9:12] = (np.eye(3) / mass * dt)[:, None]

    def continuous(self, yaw, r):
        """A_c (12x12) and B_c (12x12) for lever arms r (4x3)."""
        return self._state_matrix(yaw), self._input_matrix(
            self._world_inertia_inv(yaw), r)

    def _world_inertia_inv(self, yaw):
        """I_W^-1 = (Rz I_B Rz^T)^-1 = Rz I_B^-1 Rz^T."""
        Rz = rotation_z(yaw)
        return Rz @ self._I_B_inv @ Rz.T

    @staticmethod
    def _state_matrix(yaw):
        A = np.zeros((NX, NX))
        A[0:3, 6:9] = rotation_z(yaw).T
        A[3:6, 9:12] = np.eye(3)
        return A

    def _input_matrix(self, I_W_inv, r):
        B = np.zeros((NX, 4, 3))
        B[6:9] = (I_W_inv @ skews(r)).transpose(1, 0, 2)
        B[9:12] = (np.eye(3) / self.mass)[:, None]
        return B.reshape(NX, NU)

    def discrete(self, yaw, r):
        """A_d, B_d, c_d for lever arms r (4x3)."""
        A_d, (B_d,), c_d = self.discrete_horizon(yaw, r[None])
        return A_d, B_d, c_d

    def discrete_horizon(self, yaw, lever_arms):
        """A_d, B_d(k) stacked (N, 12, 12), c_d for lever arms (N, 4, 3),
        yaw frozen.

        A_c^2 = 0 and A_c^2 B_c = 0 for this model, so A_d = I + A_c dt and
        B_d = B_c dt + A_c B_c dt^2/2 is the exact zero-order hold.  B_c's
        only state-dependent rows are the angular ones, w_dot = I_W^-1
        [r_i]x u_i, and A_c carries them into the orientation rows through
        Rz^T; the translational rows are constant (_B_d_constant)."""
        dt = self.dt
        A = self._state_matrix(yaw)
        A_d = np.eye(NX) + A * dt
        N = len(lever_arms)
        # dw_dot/du_i = I_W^-1 [r_i(k)]x of every step and foot, (N, 4, 3, 3).
        w_dot = self._world_inertia_inv(yaw) @ skews(lever_arms)
        # B_d(k) laid out as (row, foot, column) per step.
        B = np.empty((N, NX, 4, 3))
        B[:] = self._B_d_constant
        B[:, 0:3] = ((A[0:3, 6:9] @ w_dot) * (dt * dt / 2)).transpose(
            0, 2, 1, 3)
        B[:, 6:9] = (w_dot * dt).transpose(0, 2, 1, 3)
        c_d = np.zeros(NX)
        c_d[5] = -GRAVITY * dt * dt / 2
        c_d[11] = -GRAVITY * dt
        return A_d, B.reshape(N, NX, NU), c_d

    def prediction(self, yaw, lever_arms):
        """condense(*discrete_horizon(yaw, lever_arms)), with the powers of
        A_d in closed form: A_c^2 = 0, so A_d^m = I + m A_c dt."""
        A_d, B_d, c_d = self.discrete_horizon(yaw, lever_arms)
        steps = np.arange(len(B_d) + 1)[:, None, None]
        powers = np.eye(NX) + steps * (A_d - np.eye(NX))
        return _stacked_prediction(powers, B_d, c_d)


def condense(A_d, B_d, c_d):
    """Stacked prediction X = Aqp x0 + Bqp U + Cqp for X = [x(1); ...; x(N)],
    B_d the B_d(k) (N, 12, 12)."""
    N = len(B_d)
    powers = [np.eye(NX)]
    for _ in range(N):
        powers.append(A_d @ powers[-1])
    return _stacked_prediction(np.array(powers), B_d, c_d)


def _stacked_prediction(powers, B_d, c_d):
    """condense's Aqp, Bqp, Cqp from the powers A_d^0..A_d^N (N+1, 12, 12).

    Block (k, j) of Bqp is A_d^(k-j) B_d(j) for j <= k: all of them in one
    batched product of the powers, indexed by the lag k - j, with the
    B_d(j)."""
    B_d = np.asarray(B_d)
    N = len(B_d)
    Aqp = powers[1:].reshape(NX * N, NX)
    lag, later = _lags(N)
    blocks = powers[lag] @ B_d[None]          # (k, j, 12, 12)
    blocks[later] = 0.0                       # u(j) does not move x(k <= j)
    Bqp = blocks.transpose(0, 2, 1, 3).reshape(NX * N, NU * N)
    # x(k+1) = A_d x(k) + c_d from 0: sum over m <= k of A_d^m c_d.
    Cqp = np.cumsum(powers[:N] @ c_d, axis=0).ravel()
    return Aqp, Bqp, Cqp


@functools.lru_cache(maxsize=None)
def _lags(N):
    """The lag k - j of each block (k, j) of an N-step prediction (clipped
    at 0), and where j > k."""
    lag = np.subtract.outer(np.arange(N), np.arange(N))
    clipped, later = np.maximum(lag, 0), lag < 0
    clipped.setflags(write=False)
    later.setflags(write=False)
    return clipped, later


class _PatternProgram:
    """The QP for one contact pattern: variables for stance feet only."""

    def __init__(self, contact, mu):
        self.active_feet = np.argwhere(np.asarray(contact) > 0.5)  # (k, i)
        # Plan entries of the variables: (step k, foot i, component j).
        self.index = (NU * self.active_feet[:, :1]
                      + 3 * self.active_feet[:, 1:] + np.arange(3)).ravel()
        n = self.index.size
        self.is_xy = np.tile([True, True, False], len(self.active_feet))
        self.prog = MathematicalProgram()
        self.u = self.prog.NewContinuousVariables(n, "f")
        self.cost = self.prog.AddQuadraticCost(np.eye(n), np.zeros(n), self.u,
                                               is_convex=True)
        rows = ROWS_PER_FOOT * len(self.active_feet)
        # Column-major, as LinearConstraint.UpdateCoefficients takes it: a
        # row-major A misses that overload's first (no-conversion) pass, and
        # pybind11 then tries the scipy.sparse overload, which imports
        # scipy.sparse (a failed import, ~0.2 ms, at every update).
        self.A = np.zeros((rows, n), order="F")
        # Where the m-th stance foot's pyramid (5x3) goes in A.
        m = np.arange(len(self.active_feet))[:, None, None]
        self._pyramid_rows = (ROWS_PER_FOOT * m
                              + np.arange(ROWS_PER_FOOT)[:, None])
        self._pyramid_cols = 3 * m + np.arange(3)
        self.lb = np.zeros(rows)
        self.ub = np.full(rows, np.inf)
        self.mu = mu
        self.normals = None
        self.constraint = self.prog.AddLinearConstraint(
            self.A, self.lb, self.ub, self.u)

    def set_constraints(self, normals, f_max):
        """Friction pyramid about each stance foot's normal, 0 <= f.n <=
        f_max; the matrix is only rebuilt when the normals change."""
        active = normals[self.active_feet[:, 0], self.active_feet[:, 1]]
        if self.normals is not None and np.array_equal(active, self.normals):
            return
        self.A[self._pyramid_rows, self._pyramid_cols] = friction_pyramids(
            active, self.mu)
        self.ub[ROWS_PER_FOOT - 1::ROWS_PER_FOOT] = f_max
        self.constraint.evaluator().UpdateCoefficients(self.A, self.lb,
                                                       self.ub)
        self.normals = active


class MpcProblem:
    """The condensed QP.  One program per contact pattern over the horizon
    is built on first use (a gait has at most ~10) with variables for the
    stance feet only, as MIT eliminates swing feet; `solve` updates its
    coefficients and calls OSQP."""

    def __init__(self, config):
        self.config = config
        self.N = config.horizon
        self.model = SrbModel(config.mass, config.inertia, config.period)
        self.n = NU * self.N
        self.S = np.tile(np.asarray(config.state_weights, float), self.N)
        self._programs = {}
        self.solver = OsqpSolver()
        self.options = SolverOptions()
        for name, value in (("eps_abs", config.eps_abs),
                            ("eps_rel", config.eps_rel),
                            ("max_iter", config.max_iter),
                            ("polishing", 0), ("verbose", 0),
                            ("adaptive_rho_interval", 25)):
            self.options.SetOption(OsqpSolver.id(), name, value)
        self.last_prediction = None

    def program(self, contact):
        key = (np.asarray(contact) > 0.5).tobytes()
        if key not in self._programs:
            self._programs[key] = _PatternProgram(contact, self.config.mu)
        return self._programs[key]

    def solve(self, x0, x_ref, lever_arms, contact, normals,
              force_reference=None, force_reference_weight=0.0,
              ball_torque=None, initial_guess=None):
        """Solves for the force plan.

        Args:
            x0: current state (12).
            x_ref: reference states x_ref(1..N), shape (N, 12).
            lever_arms: r_i(k), shape (N, 4, 3).
            contact: 0/1 table, shape (N, 4).
            normals: contact normals, shape (N, 4, 3).
            force_reference: total horizontal force reference (3) or None.
            force_reference_weight: w_ref, extra weight on its horizontal
                components.
            ball_torque: None, or (r_b (N, 4, 3): loaded feet relative to
                the ball's ground point, tau_ref (3), w_tau) for the torque
                tracking term.
            initial_guess: a plan (N*12) to start from, or None.
        Returns:
            (plan (N, 12) or None on failure, MathematicalProgramResult or
            None when no foot is on the ground over the horizon)
        """
        cfg = self.config
        qp = self.program(contact)
        idx = qp.index
        if idx.size == 0:
            # No foot on the ground over the whole horizon: nothing to plan.
            return np.zeros((self.N, NU)), None
        Aqp, Bqp, Cqp = self.model.prediction(x0[2], lever_arms)
        free = Aqp @ x0 + Cqp - x_ref.ravel()
        B_a = Bqp[:, idx]
        SB = B_a * self.S[:, None]
        u_ref = self.force_reference_plan(contact, force_reference)[idx]
        r_diag = np.where(qp.is_xy, cfg.force_weight + force_reference_weight,
                          cfg.force_weight)
        H = 2.0 * (B_a.T @ SB)
        H.flat[::idx.size + 1] += 2.0 * r_diag
        g = 2.0 * SB.T @ free - 2.0 * r_diag * u_ref
        if ball_torque is not None and ball_torque[2] > 0:
            r_b, tau_ref, w_tau = ball_torque
            T = ball_torque_map(r_b)[:, idx]
            H += 2.0 * w_tau * (T.T @ T)
            g -= 2.0 * w_tau * T.T @ np.tile(np.asarray(tau_ref)[:2],
                                             self.N)
        # OSQP's tolerances are absolute on the cost's gradient; normalizing
        # the Hessian's diagonal to ~1 makes eps mean the same at any weight.
        scale = 1.0 / np.diag(H).mean()
        qp.cost.evaluator().UpdateCoefficients(scale * H, scale * g,
                                               is_convex=True)
        qp.set_constraints(normals, cfg.f_max)
        guess = (np.asarray(initial_guess)[idx] if initial_guess is not None
                 else np.full(idx.size, np.nan))
        result = self.solver.Solve(qp.prog, guess, self.options)
        if not result.is_success():
            return None, result
        u = np.zeros(self.n)
        u[idx] = result.get_x_val()
        if not np.all(np.isfinite(u)):
            return None, result
        self.last_prediction = (Aqp @ x0 + Bqp @ u + Cqp).reshape(self.N, NX)
        return u.reshape(self.N, NU), result

    def force_reference_plan(self, contact, force_reference=None):
        """u_ref (N*12): m g and f_ref,xy shared among each step's stance
        feet."""
        total = np.array([0.0, 0.0, self.config.mass * GRAVITY])
        if force_reference is not None:
            total[:2] = np.asarray(force_reference)[:2]
        contact = np.asarray(contact)
        n_stance = contact.sum(axis=1)
        share = total / np.maximum(n_stance, 1.0)[:, None]   # (N, 3)
        return np.where((contact > 0)[:, :, None], share[:, None],
                        0.0).ravel()


def ball_torque_map(r_b):
    """T (2N x 12N) with T U = the xy torque sum_i r_b,i(k) x (-u_i(k)) on
    the ball at each step, r_b (N, 4, 3) the feet relative to the ball's
    ground point: block (k, foot i) is -[r_b,i(k)]x's first two rows,

        [[0, r_z, -r_y], [-r_z, 0, r_x]],

    scattered into T at once (_torque_map_index)."""
    N = r_b.shape[0]
    T = np.zeros((2 * N, NU * N))
    rows, cols = _torque_map_index(N)
    T[rows, cols] = r_b[:, :, [2, 1, 2, 0]] * [1.0, -1.0, -1.0, 1.0]
    return T


@functools.lru_cache(maxsize=None)
def _torque_map_index(N):
    """Rows and columns (N, 4, 4) in ball_torque_map's T of the entries
    r_z, -r_y (row x) and -r_z, r_x (row y) of each step k and foot i."""
    k = np.arange(N)[:, None, None]
    i = np.arange(4)[None, :, None]
    rows = 2 * k + np.array([0, 0, 1, 1])
    cols = NU * k + 3 * i + np.array([1, 2, 0, 2])
    rows, cols = np.broadcast_arrays(rows, cols)
    rows, cols = rows.copy(), cols.copy()
    rows.setflags(write=False)
    cols.setflags(write=False)
    return rows, cols


def mpc_state(state, p_BCm=np.zeros(3)):
    """The MPC's 12-vector from a RobotState: the body's orientation and
    angular velocity, and its centre of mass Cm (at p_BCm in the trunk
    frame) position and velocity."""
    p_BCm_W = state.R_WB @ p_BCm
    return np.concatenate([state.rpy, state.p_WB + p_BCm_W, state.w_WB,
                           state.v_WB + cross(state.w_WB, p_BCm_W)])


def unwrap_to(angle, near):
    """`angle` shifted by a multiple of 2 pi to be within pi of `near`."""
    return near + np.mod(angle - near + np.pi, 2 * np.pi) - np.pi


def reference_trajectory(reference, x0, horizon, dt, p_BCm=np.zeros(3)):
    """x_ref(1..N) (N, 12) extrapolated from the body reference at time t
    (a reference for the trunk origin, turned into one for the centre of
    mass at p_BCm)."""
    ref = BodyReference(np.asarray(reference))
    roll, pitch, wz = ref.roll, ref.pitch, ref.wz
    tau = np.arange(1, horizon + 1) * dt
    yaw = unwrap_to(ref.yaw, x0[2]) + wz * tau
    # R_WB p_BCm = Rz(yaw) (Ry(pitch) Rx(roll) p_BCm): only yaw moves along
    # the horizon.
    q = rpy_to_rotation([roll, pitch, 0.0]) @ p_BCm
    c, s = np.cos(yaw), np.sin(yaw)
    x_ref = np.empty((horizon, NX))
    x_ref[:, 0], x_ref[:, 1], x_ref[:, 2] = roll, pitch, yaw
    x_ref[:, 3] = ref.x + ref.vx * tau + (c * q[0] - s * q[1])
    x_ref[:, 4] = ref.y + ref.vy * tau + (s * q[0] + c * q[1])
    x_ref[:, 5] = ref.z + q[2]
    x_ref[:, 6:] = [ref.wx, ref.wy, wz, ref.vx, ref.vy, ref.vz]
    return x_ref


def loaded_feet_over_horizon(p_WF, footholds, contact, dt=None,
                             support_velocity=None):
    """Where each foot bears load at each step, shape (N, 4, 3).

    A leg in stance now keeps its current foot until its first scheduled
    swing inside the horizon; after that (or if it swings now) it is at its
    planned foothold.  With a moving support (`support_velocity(points)`
    giving the surface velocity at points (n, 3), e.g. on the ball) each
    loaded foot is carried along from the time it is on the support: the
    current feet from now, the footholds from their touch-down step."""
    N = contact.shape[0]
    swung = np.cumsum(contact == 0, axis=0) > 0
    feet = np.where(swung[:, :, None], footholds[None], p_WF[None])
    if support_velocity is None:
        return feet
    t_mid = (np.arange(N) + 0.5) * dt
    # Touch-down step of each leg's next stance (N if none in the horizon).
    landed = swung & (contact > 0)
    touchdown = np.where(landed.any(axis=0), landed.argmax(axis=0), N)
    t_on = np.where(swung, (touchdown * dt)[None, :], 0.0)
    v_now = support_velocity(p_WF)
    v_next = support_velocity(footholds)
    v = np.where(swung[:, :, None], v_next[None], v_now[None])
    return feet + v * np.maximum(t_mid[:, None] - t_on, 0.0)[:, :, None]


class ConvexMpc(LeafSystem):
    """Plans the feet's forces every `config.period` seconds.

    Input ports:
        robot_state (37): the robot's plant state.
        body_reference (12): BodyReference.
        contact_table (4 * horizon): the scheduled contacts over the horizon.
        footholds (12): each leg's next touch-down point (W).
        force_reference (3): total horizontal force reference f_ref on the
            robot (R-MPC: `use_force_reference`; ignored otherwise).
        ball_torque_reference (3): tau_b_ref on the ball about its ground
            point (R-MPC: `track_ball_torque`, with a ball whose rolling
            inertia is given; ignored otherwise).
        ball_state (13): only with a ball (`ball_radius` given): contact
            normals point from the ball centre through each foot, and with
            `moving_support` the loaded feet are carried by the rolling
            surface over the horizon (otherwise they stay put, as MIT's).
    Output ports:
        forces (12): first step of the plan, force on the robot at each
            foot, in W (zero for swing feet).
        force_plan (12 * horizon): the whole plan.
        diagnostics (5): MpcDiagnostics of the last solve.

    A failed solve (OSQP not converged, non-finite result) is counted and the
    previous plan, shifted by one step and with swing feet zeroed, is used.
    `failure_rate` (faults.mpc_failure_rate) makes that fraction of solves
    count as failed, at random: solve k fails when a uniform draw seeded by
    (failure_seed, k) is below the rate, so the run stays reproducible.
    """

    def __init__(self, config, *, ball_radius=None, ball_rolling_inertia=None,
                 use_force_reference=False, track_ball_torque=False,
                 moving_support=False, failure_rate=0.0, failure_seed=0):
        super().__init__()
        self._failure_rate = failure_rate
        self._failure_seed = failure_seed
        has_ball = ball_radius is not None
        self._ball_radius = ball_radius
        self._moving_support = moving_support and has_ball
        # The single rigid body sits at the robot's centre of mass (7 mm
        # behind and 9 mm below the trunk origin at the stand pose), not at
        # the trunk origin as in MIT's MPC: that offset alone tilts the
        # trunk nose-up when the plan balances moments about the origin.
        self._p_BCm = com_offset_in_trunk()
        self.config = config
        self.problem = MpcProblem(config)
        self.evaluations, self.compute_seconds = 0, 0.0
        self._use_force_reference = use_force_reference
        # A light ball turns fast under a small torque: the torque term is
        # weighted by rho / (m g), the square of the ball's time scale, so
        # that on it the plan stays free to move the ball under the robot.
        self._torque_weight = (config.torque_weight * ball_rolling_inertia
                               / (config.mass * GRAVITY)
                               if ball_rolling_inertia else 0.0)
        self._track_ball_torque = (track_ball_torque and has_ball
                                   and self._torque_weight > 0)
        N = config.horizon
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._reference = self.DeclareVectorInputPort("body_reference", 12)
        self._table = self.DeclareVectorInputPort("contact_table", 4 * N)
        self._footholds = self.DeclareVectorInputPort("footholds", 12)
        self._force_ref = self.DeclareVectorInputPort("force_reference", 3)
        self._torque_ref = self.DeclareVectorInputPort(
            "ball_torque_reference", 3)
        self._ball = (self.DeclareVectorInputPort("ball_state",
                                                  BALL_STATE_SIZE)
                      if has_ball else None)
        self._plan = self.DeclareDiscreteState(NU * N)
        self._diag = self.DeclareDiscreteState(len(MpcDiagnostics._fields))
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0,
                                                self._update)
        self.DeclareVectorOutputPort("forces", NU, self._calc_forces,
                                     prerequisites_of_calc={
                                         self.discrete_state_ticket(
                                             self._plan)})
        self.DeclareStateOutputPort("force_plan", self._plan)
        self.DeclareStateOutputPort("diagnostics", self._diag)

    def _calc_forces(self, context, output):
        plan = context.get_discrete_state(self._plan).value()
        output.SetFromVector(plan[:NU])

    @counted
    def _update(self, context, discrete_state):
        cfg = self.config
        N = cfg.horizon
        state = RobotState.from_vector(self._robot.Eval(context))
        reference = self._reference.Eval(context)
        table = self._table.Eval(context).reshape(N, 4)
        footholds = self._footholds.Eval(context).reshape(4, 3)
        force_reference = (self._force_ref.Eval(context)
                           if self._use_force_reference else None)
        torque_reference = (self._torque_ref.Eval(context)
                            if self._track_ball_torque else None)
        ball = (BallState.from_vector(self._ball.Eval(context))
                if self._ball is not None else None)
        # Timed from here: the inputs above are other systems' work.
        start = time.perf_counter()
        x0 = mpc_state(state, self._p_BCm)
        x_ref = reference_trajectory(reference, x0, N, cfg.period,
                                     self._p_BCm)
        feet = loaded_feet_over_horizon(
            state.p_WF, footholds, table, cfg.period,
            self._surface_velocity(ball) if self._moving_support else None)
        r = feet - x_ref[:, None, 3:6]
        normals = self._normals(ball, feet)
        previous = context.get_discrete_state(self._plan).value()
        diag = MpcDiagnostics(
            context.get_discrete_state(self._diag).value().copy())
        # The previous plan, one step later, is the initial guess.
        guess = (np.concatenate([previous[NU:], previous[-NU:]])
                 if diag.solves > 0 else None)
        ball_torque = None
        if torque_reference is not None:
            ball_torque = (feet - self._ground_points(ball),
                           torque_reference, self._torque_weight)
        plan, result = self.problem.solve(
            x0, x_ref, r, table, normals,
            force_reference=force_reference,
            force_reference_weight=(cfg.force_reference_weight
                                    if self._use_force_reference else 0.0),
            ball_torque=ball_torque, initial_guess=guess)
        if plan is not None and self.injected_failure(int(diag.solves)):
            plan = None  # a fault: this solve counts as failed
        if plan is None:
            diag.failures += 1
            plan = self._fallback(previous, table)
            diag.success = 0.0
        else:
            diag.success = 1.0
        diag.solves += 1
        diag.iterations = (0 if result is None else
                           getattr(result.get_solver_details(), "iter", 0))
        diag.solve_ms = 1e3 * (time.perf_counter() - start)
        discrete_state.set_value(self._plan, plan.ravel())
        discrete_state.set_value(self._diag, diag[:])

    def _ground_points(self, ball):
        """The ball's ground contact point at each step's middle (N, 1, 3),
        carried along with the ball's velocity."""
        cfg = self.config
        t_mid = (np.arange(cfg.horizon) + 0.5) * cfg.period
        p_WG = ball.p_WC - np.array([0.0, 0.0, self._ball_radius])
        return (p_WG + np.outer(t_mid, ball.v_WC))[:, None, :]

    def injected_failure(self, solve_index):
        """Whether faults.mpc_failure_rate fails solve `solve_index`."""
        if self._failure_rate <= 0.0:
            return False
        draw = np.random.default_rng(
            [*np.atleast_1d(self._failure_seed).tolist(), solve_index])
        return draw.random() < self._failure_rate

    def _surface_velocity(self, ball):
        """v(points) of the ball's surface, rolling without slip."""
        def velocity(points):
            return surface_velocity(points, ball.p_WC, ball.w_WC,
                                    self._ball_radius)
        return velocity

    @staticmethod
    def _normals(ball, feet):
        """Contact normals at the loaded feet (N, 4, 3): world z on flat
        ground, from the ball centre through the foot on the ball."""
        if ball is None:
            return np.tile([0.0, 0.0, 1.0], feet.shape[:2] + (1,))
        n = feet - ball.p_WC
        return n / np.linalg.norm(n, axis=2, keepdims=True)

    def _fallback(self, previous, table):
        N = self.config.horizon
        plan = np.asarray(previous).reshape(N, NU).copy()
        plan[:-1] = plan[1:]
        mask = np.repeat(table, 3, axis=1)
        if not plan.any():
            # No earlier plan: share the weight among the stance feet.
            for k in range(N):
                stance = np.flatnonzero(table[k])
                for i in stance:
                    plan[k, 3 * i + 2] = (self.config.mass * GRAVITY
                                          / stance.size)
        return plan * mask
