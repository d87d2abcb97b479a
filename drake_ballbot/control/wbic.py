"""Whole-body impulse control (Kim et al. 2019), and its ball variant.

Every tick:
  1. Task accelerations with dynamically consistent null-space projections,
     priority contact > body orientation > body position > swing feet.
  2. A small QP over the floating-base acceleration relaxation d_fb and the
     reaction-force relaxation d_f:
        min  w_fb |d_fb|^2 + w_rf |f - f_mpc|^2
        s.t. floating-base rows of  A (qdd + [d_fb; 0]) + nle = J_c^T f,
             friction pyramid about each foot's normal, f.n <= f_max,
     solved with quadprog (Goldfarb-Idnani, the MIT stack's QP method).
  3. tau = joint rows of A qdd + nle - J_c^T f, clipped to the effort limits,
     sent with joint position/velocity targets from closed-form leg IK.

Flat ground and the baseline controller: stance feet are pinned in world
(J_c qdd + Jdot_c v = 0) and f = f_mpc + d_f.

The proposed controller on the ball (`equivalent_mass=True`) replaces A by
the equivalent generalized mass A~ in the null-space projections, and treats
the stance feet as points of the rolling ball (our choice, README "Control
design", 4):
  * contact task: only the foot accelerations the ball cannot produce are
    forbidden, P (J_c qdd + Jdot_c v - Jdot_b w_b) = 0, P the projector
    onto null(J_b^T); the three directions in range(J_b) follow the ball.
  * with the planned ball contact (`planned_ball_contact`), a last task
    asks the ball to turn as the MPC's forces would turn it,
    J_b^+ (J_c qdd + Jdot_c v - Jdot_b w_b) = alpha_mpc with
    A_b alpha_mpc = -J_b^T f_mpc, as far as the tasks above leave room, so
    that the planned tangential forces are applied; otherwise the ball's
    reaction follows from the body tasks alone.
  * forces: f = P (f_mpc + d_f) + f_par, with P the projector onto
    null(J_b^T) (forces the ground takes through the ball) and f_par = -K
    (J_c qdd + Jdot_c v - Jdot_b w_b) what the ball pushes back with when the
    feet accelerate it (K from A_b); with the contact task met, f_par is the
    torque-producing part of f_mpc.  Hence the floating-base rows above
    equal the paper's S_f (A~ qdd + b + g) = S_f J^T f_perp, and the
    friction cone applies to the whole force.
"""

import time

import numpy as np
from pydrake.systems.framework import LeafSystem
import quadprog

from drake_ballbot import robot
from drake_ballbot.control import ball_model
from drake_ballbot.control.mpc import friction_pyramids
from drake_ballbot.control.robot_model import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    BallState,
    RobotModel,
    RobotState,
    cross_rows,
    rpy_to_rotation,
)
from drake_ballbot.control.signals import WbicDiagnostics
from drake_ballbot.control.ticks import counted

PINV_RCOND = 1e-4
EFFORT_LIMITS = np.tile([17.0, 17.0, 26.0], 4)
NV = 18


def rotation_error(R_des, R):
    """Rotation vector e (in W) with R_des = exp([e]x) R."""
    R_err = R_des @ R.T
    cos_angle = np.clip((np.trace(R_err) - 1.0) / 2.0, -1.0, 1.0)
    angle = np.arccos(cos_angle)
    axis = np.array([R_err[2, 1] - R_err[1, 2], R_err[0, 2] - R_err[2, 0],
                     R_err[1, 0] - R_err[0, 1]])
    if angle < 1e-6:
        return 0.5 * axis
    if angle > np.pi - 1e-3:
        # Near a half turn sin(angle) ~ 0: take the axis from R_err + I.
        k = int(np.argmax(np.diag(R_err)))
        column = (R_err + np.eye(3))[:, k]
        return angle * column / np.linalg.norm(column)
    return angle / (2.0 * np.sin(angle)) * axis


def prioritized_accelerations(A, contact_J, contact_bias, tasks):
    """Kim 2019's acceleration pass, without its recursion.

    Kim's recursion (dynamically consistent pseudo-inverses J^bar = A^-1
    J^T (J A^-1 J^T)^-1 and null-space projectors, one level at a time) is,
    in the coordinates y = L^T qdd with A = L L^T, the orthogonal hierarchy
    of the stacked rows M = J L^-T.  With M^T = Q R, level k's task in the
    null space of the levels above is R_kk^T Q_k^T, and R^T is the
    Cholesky factor of G = J A^-1 J^T.  When no level is degenerate (judged
    on |diag R_kk| as Kim judges each level's J A^-1 J^T), every level is
    met exactly and the pass is the minimum-norm solution of the stacked
    tasks, qdd = A^-1 J^T G^-1 b: one factorization, not one per level.  A
    degenerate level (never seen in the scenarios: the smallest ratio there
    is ~0.1) takes the level-by-level path (`_hierarchical_solve`).

    Args:
        A: generalized mass used for the projections (18x18, SPD).
        contact_J, contact_bias: contact task (rows may be 0); the task holds
            contact_J qdd + contact_bias = 0.
        tasks: list of (J, Jdot_v, xdd_cmd), highest priority first.
    Returns qdd (18).
    """
    J = np.vstack([contact_J, *(task[0] for task in tasks)])
    b = np.concatenate([-contact_bias,
                        *(xdd - Jdv for _, Jdv, xdd in tasks)])
    sizes = [contact_J.shape[0], *(task[0].shape[0] for task in tasks)]
    ends = np.cumsum(sizes)
    A_inv = np.linalg.inv(A)
    AJt = A_inv @ J.T
    G = J @ AJt
    try:
        diagonal = np.diag(np.linalg.cholesky(G))
    except np.linalg.LinAlgError:
        return _hierarchical_solve(A, J, b, ends)
    starts = (ends - sizes)[np.asarray(sizes) > 0]
    if not _well_conditioned(diagonal, starts, _rounding_floor(diagonal)):
        return _hierarchical_solve(A, J, b, ends)
    return AJt @ np.linalg.solve(G, b)


def _rounding_floor(diagonal):
    """Directions this small against the whole stack's are rounding: left
    in, their inverse would swamp every other level."""
    return 1e-9 * np.abs(diagonal).max()


def _well_conditioned(diagonal, starts, floor):
    """Kim's test of each level (starting at `starts` along `diagonal`, the
    Cholesky diagonal of J A^-1 J^T, i.e. |diag R|): its J A^-1 J^T in the
    null space above has smallest over largest squared above PINV_RCOND,
    and its smallest above `floor`."""
    d = np.abs(diagonal)
    low = np.minimum.reduceat(d, starts)
    high = np.maximum.reduceat(d, starts)
    return bool(np.all((low > floor) & (low * low > PINV_RCOND * high * high)))


def _hierarchical_solve(A, J, b, ends):
    """The pass level by level in y = L^T qdd, through M^T = Q R: R^T w = b
    block by block, a degenerate block (or one beyond the 18 directions) by
    its pseudo-inverse; the levels below then lose the directions it
    leaves unused."""
    L = np.linalg.cholesky(A)
    Q, R = np.linalg.qr(np.linalg.solve(L, J.T))
    rank = R.shape[0]
    diagonal = np.diag(R)
    floor = _rounding_floor(diagonal)
    w = np.zeros(rank)
    start = 0
    for end in ends:
        if start >= rank:
            break
        if end == start:
            continue
        top = min(end, rank)
        block = R[start:top, start:end].T
        residual = b[start:end] - R[:start, start:end].T @ w[:start]
        if end <= rank and _well_conditioned(diagonal[start:end], [0],
                                             floor):
            w[start:top] = np.linalg.solve(block, residual)
        else:
            w[start:top] = _truncated_pinv(block, floor) @ residual
        start = end
    return np.linalg.solve(L.T, Q @ w)


def _truncated_pinv(block, floor):
    """Pseudo-inverse dropping singular values below PINV_RCOND's relative
    cut (that of Kim's J A^-1 J^T, squared) or below `floor`."""
    U, sigma, Vt = np.linalg.svd(block, full_matrices=False)
    if sigma.size == 0:
        return np.zeros(block.shape[::-1])
    keep = sigma > max(sigma[0] * PINV_RCOND**0.5, floor)
    return (Vt[keep].T / sigma[keep]) @ U[:, keep].T


def solve_force_qp(H, g, E, e, C, c):
    """min 1/2 z'Hz + g'z  s.t.  E z = e,  C z >= c   (quadprog)."""
    meq = E.shape[0]
    constraints = np.vstack([E, C]).T
    bounds = np.concatenate([e, c])
    return quadprog.solve_qp(H, -g, constraints, bounds, meq)[0]


class Wbic(LeafSystem):
    """Turns the MPC forces and the body/swing references into torques.

    Input ports:
        robot_state (37): the robot's plant state.
        contact (4): scheduled stance legs.
        forces (12): MPC forces on the robot at each foot (W).
        body_reference (12): BodyReference.
        swing_reference (36): desired foot position (12), velocity (12) and
            acceleration (12), W, used for swing legs.
        ball_state (13): only with a ball.
    Output ports:
        actuation (12): feed-forward joint torques.
        desired_state (24): joint position and velocity targets for the
            plant's joint PD.
        forces (12): the contact forces the WBIC commands (W, on the robot).
        diagnostics (4): WbicDiagnostics.
    """

    def __init__(self, config, *, mu, ball=None, equivalent_mass=False,
                 planned_ball_contact=False):
        super().__init__()
        self.config = config
        self.mu = mu
        self.ball = ball
        self.equivalent_mass = equivalent_mass and ball is not None
        self.planned_ball_contact = (planned_ball_contact
                                     and self.equivalent_mass)
        self.model = RobotModel()
        self.evaluations, self.compute_seconds = 0, 0.0
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._contact = self.DeclareVectorInputPort("contact", 4)
        self._forces = self.DeclareVectorInputPort("forces", 12)
        self._reference = self.DeclareVectorInputPort("body_reference", 12)
        self._swing = self.DeclareVectorInputPort("swing_reference", 36)
        self._ball = (self.DeclareVectorInputPort("ball_state",
                                                  BALL_STATE_SIZE)
                      if ball is not None else None)
        self._command = self.DeclareDiscreteState(36)
        self._wbic_forces = self.DeclareDiscreteState(12)
        self._diag = self.DeclareDiscreteState(len(WbicDiagnostics._fields))
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(config.period, 0.0,
                                                self._update)
        ticket = {self.discrete_state_ticket(self._command)}
        self.DeclareVectorOutputPort(
            "actuation", 12,
            lambda ctx, out: out.SetFromVector(
                ctx.get_discrete_state(self._command).value()[:12]),
            prerequisites_of_calc=ticket)
        self.DeclareVectorOutputPort(
            "desired_state", 24,
            lambda ctx, out: out.SetFromVector(
                ctx.get_discrete_state(self._command).value()[12:]),
            prerequisites_of_calc=ticket)
        self.DeclareStateOutputPort("forces", self._wbic_forces)
        self.DeclareStateOutputPort("diagnostics", self._diag)
        self._kp_ori = np.asarray(config.kp_orientation)
        self._kd_ori = np.asarray(config.kd_orientation)
        self._kp_pos = np.asarray(config.kp_position)
        self._kd_pos = np.asarray(config.kd_position)
        self._kp_foot = np.asarray(config.kp_foot)
        self._kd_foot = np.asarray(config.kd_foot)
        self._zero3 = np.zeros(3)
        self._J_ori = np.hstack([np.eye(3), np.zeros((3, NV - 3))])
        self._J_pos = np.hstack([np.zeros((3, 3)), np.eye(3),
                                 np.zeros((3, NV - 6))])

    @counted
    def _update(self, context, discrete_state):
        state = RobotState.from_vector(self._robot.Eval(context))
        contact = self._contact.Eval(context) > 0.5
        ref = self._body_reference(self._reference.Eval(context))
        swing = self._swing.Eval(context).reshape(3, 4, 3)
        f_mpc_all = self._forces.Eval(context).reshape(4, 3)
        ball = (BallState.from_vector(self._ball.Eval(context))
                if self._ball is not None else None)
        # Timed from here: the inputs above are other systems' work.
        start = time.perf_counter()

        m = self.model
        m.update(state.q, state.v)
        A = m.mass_matrix()
        nle = m.nonlinear_terms()
        stance = np.flatnonzero(contact)
        swing_legs = np.flatnonzero(~contact)
        J_feet = np.array([m.foot_jacobian(i) for i in range(4)])
        Jdv_feet = np.array([m.foot_bias_acceleration(i) for i in range(4)])
        J_c = J_feet[stance].reshape(-1, NV)
        Jdv_c = Jdv_feet[stance].ravel()
        # The feet from the model evaluated anyway (the same points as
        # RobotState's closed-form kinematics, to rounding).
        p_WF, v_WF = m.foot_positions(), J_feet @ state.v

        coupling = None
        A_task = A
        contact_J, contact_bias = J_c, Jdv_c
        if self.equivalent_mass and stance.size:
            coupling = ball_model.BallCoupling.compute(
                self.ball, ball.p_WC, ball.v_WC, ball.w_WC,
                p_WF[stance], v_WF[stance])
            A_task = ball_model.equivalent_generalized_mass(A, J_c, coupling)
            # N^T (...) = 0 is P (...) = 0 with independent rows.
            contact_J = coupling.N.T @ J_c
            contact_bias = coupling.N.T @ (Jdv_c - coupling.bias)

        tasks = self._tasks(state, ref, swing, swing_legs, (p_WF, v_WF),
                            J_feet, Jdv_feet)
        if coupling is not None and self.planned_ball_contact:
            tasks.append(self._ball_task(coupling, J_c, Jdv_c,
                                         f_mpc_all[stance].ravel()))
        qdd = prioritized_accelerations(A_task, contact_J, contact_bias,
                                       tasks)

        f_mpc = f_mpc_all[stance].ravel()
        normals = self._normals(p_WF, ball, stance)
        qdd_cmd, f, qp_active = self._relax(A, nle, J_c, Jdv_c, qdd, f_mpc,
                                            normals, coupling)
        tau = (A @ qdd_cmd + nle - J_c.T @ f)[6:]
        tau = np.maximum(np.minimum(tau, EFFORT_LIMITS), -EFFORT_LIMITS)

        forces = np.zeros((4, 3))
        forces[stance] = f.reshape(-1, 3)
        q_des, v_des = self._joint_targets(state, ref, swing, contact,
                                           (p_WF, v_WF))
        command = np.concatenate([tau, q_des, v_des])
        diag = WbicDiagnostics(context.get_discrete_state(self._diag)
                               .value().copy())
        # One sum: any NaN or infinity in either makes it non-finite.
        if not np.isfinite(command.sum() + forces.sum()):
            # Never send NaN to the plant: no feed-forward, hold the joints
            # where they are (the joint PD damps), and count the failure.
            diag.failures += 1
            command = np.concatenate([np.zeros(12), state.q_joints,
                                      np.zeros(12)])
            forces = np.zeros((4, 3))
        discrete_state.set_value(self._command, command)
        discrete_state.set_value(self._wbic_forces, forces.ravel())
        diag.ticks += 1
        diag.qp_active = float(qp_active)
        diag.tick_ms = 1e3 * (time.perf_counter() - start)
        discrete_state.set_value(self._diag, diag[:])

    @staticmethod
    def _body_reference(vector):
        """(p_des, R_des, v_des, w_des) of a signals.BodyReference vector: its
        position, roll-pitch-yaw, linear and angular velocity blocks."""
        return (vector[0:3], rpy_to_rotation(vector[3:6]), vector[6:9],
                vector[9:12])

    def _tasks(self, state, ref, swing, swing_legs, feet, J_feet, Jdv_feet):
        p_des, R_des, v_des, w_des = ref
        xdd_ori = (self._kp_ori * rotation_error(R_des, state.R_WB)
                   + self._kd_ori * (w_des - state.w_WB))
        xdd_pos = (self._kp_pos * (p_des - state.p_WB)
                   + self._kd_pos * (v_des - state.v_WB))
        tasks = [(self._J_ori, self._zero3, xdd_ori),
                 (self._J_pos, self._zero3, xdd_pos)]
        if swing_legs.size:
            p_ref, v_ref, a_ref = swing[:, swing_legs]
            p_WF, v_WF = feet[0][swing_legs], feet[1][swing_legs]
            xdd = (self._kp_foot * (p_ref - p_WF)
                   + self._kd_foot * (v_ref - v_WF) + a_ref)
            tasks.append((J_feet[swing_legs].reshape(-1, NV),
                          Jdv_feet[swing_legs].ravel(), xdd.ravel()))
        return tasks

    @staticmethod
    def _ball_task(coupling, J_c, Jdv_c, f_mpc):
        """Lowest-priority task: the ball turns as the MPC's forces would
        turn it, alpha_mpc, read through the stance feet,
        alpha = J_b^+ (J_c qdd + Jdot_c v - Jdot_b w_b)."""
        return (coupling.J_b_pinv @ J_c,
                coupling.J_b_pinv @ (Jdv_c - coupling.bias),
                coupling.ball_acceleration(f_mpc))

    def _normals(self, p_WF, ball, stance):
        if ball is None:
            return np.tile([0.0, 0.0, 1.0], (stance.size, 1))
        n = p_WF[stance] - ball.p_WC
        return n / np.sqrt(np.einsum("ij,ij->i", n, n))[:, None]

    def _relax(self, A, nle, J_c, Jdv_c, qdd, f_mpc, normals, coupling):
        """The QP; returns (qdd + [d_fb; 0], f, whether a bound was active)."""
        nc3 = J_c.shape[0]
        if nc3 == 0:
            # Flight: the floating base follows from the dynamics alone.
            d_fb = np.linalg.solve(A[:6, :6], -(A[:6] @ qdd + nle[:6]))
            qdd_cmd = qdd.copy()
            qdd_cmd[:6] += d_fb
            return qdd_cmd, np.zeros(0), False
        cfg = self.config
        nz = 6 + nc3
        J_fb = J_c[:, :6]
        # f(z) = f0 + F z with z = [d_fb (6), d_f (nc3)].
        F = np.zeros((nc3, nz))
        if coupling is None:
            f0 = f_mpc
            F[:, 6:] = np.eye(nc3)
        else:
            a_feet = J_c @ qdd + Jdv_c - coupling.bias
            f0 = coupling.P @ f_mpc - coupling.K @ a_feet
            F[:, :6] = -coupling.K @ J_fb
            F[:, 6:] = coupling.P
        # Floating-base rows: A_fb (qdd + S d_fb) + nle_fb - J_fb^T f(z) = 0.
        E = -(J_fb.T @ F)
        E[:, :6] += A[:6, :6]
        e = J_fb.T @ f0 - A[:6] @ qdd - nle[:6]
        # Cost w_fb |d_fb|^2 + w_rf |f(z) - f_mpc|^2 (+ 1e-9 I for quadprog).
        H = (2.0 * cfg.reaction_force_weight) * (F.T @ F)
        H.flat[::nz + 1] += 1e-9
        H.flat[:6 * (nz + 1):nz + 1] += 2.0 * cfg.floating_base_weight
        g = (2.0 * cfg.reaction_force_weight) * (F.T @ (f0 - f_mpc))
        # Per foot: friction pyramid (4 rows), f.n >= 0 and -f.n >= -f_max.
        rows = friction_pyramids(normals, self.mu)
        rows = np.concatenate([rows, -rows[:, 4:]], axis=1)
        nc = len(normals)
        C = np.einsum("kij,kjz->kiz", rows,
                      F.reshape(nc, 3, nz)).reshape(6 * nc, nz)
        c = -np.einsum("kij,kj->ki", rows, f0.reshape(nc, 3))
        c[:, 5] -= cfg.f_max
        c = c.ravel()
        # Unconstrained (equality-only) optimum first; the QP only when a
        # bound is violated.
        z = self._equality_qp(H, g, E, e)
        qp_active = z is None or np.any(C @ z < c - 1e-9)
        if qp_active:
            try:
                z = solve_force_qp(H, g, E, e, C, c)
            except ValueError:
                # Infeasible: keep the equality-only optimum, or nothing.
                if z is None:
                    z = np.zeros(nz)
        qdd_cmd = qdd.copy()
        qdd_cmd[:6] += z[:6]
        return qdd_cmd, f0 + F @ z, qp_active

    @staticmethod
    def _equality_qp(H, g, E, e):
        n, m = H.shape[0], E.shape[0]
        KKT = np.zeros((n + m, n + m))
        KKT[:n, :n] = H
        KKT[:n, n:] = E.T
        KKT[n:, :n] = E
        try:
            sol = np.linalg.solve(KKT, np.concatenate([-g, e]))
        except np.linalg.LinAlgError:
            return None
        return sol[:n]

    def _joint_targets(self, state, ref, swing, contact, feet):
        """Joint targets from closed-form leg IK: stance feet stay where they
        are relative to the desired trunk pose, swing feet go to their swing
        reference."""
        p_des, R_des, v_body, w_body = ref
        stance = np.asarray(contact, bool)[:, None]
        p_W = np.where(stance, feet[0], swing[0])
        v_W = np.where(stance, feet[1], swing[1])
        r = p_W - p_des
        # Rows: R_des^T (.) for each foot is (.) @ R_des.
        p_B = r @ R_des
        v_B = (v_W - v_body - cross_rows(w_body, r)) @ R_des
        q_legs, reachable = robot.legs_inverse_kinematics(p_B - robot.p_BA)
        # An unreachable target holds the measured angles, at rest.
        q_legs[~reachable] = state.q_joints.reshape(4, 3)[~reachable]
        v_legs, _ = robot.legs_joint_velocities(q_legs, v_B)
        v_legs[~reachable] = 0.0
        return q_legs.ravel(), v_legs.ravel()
