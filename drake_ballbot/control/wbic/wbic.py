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

Flat ground, the baseline and the paper's controller: stance feet are
pinned in world (J_c qdd + Jdot_c v = 0) and f = f_mpc + d_f.  The paper's
controller (its only change to Kim's WBIC) and the proposed one replace A
by the equivalent generalized mass A~ in the null-space projections
(`equivalent_mass`).  The proposed controller also treats the stance feet
as points of the rolling ball (our choice, docs/design.md "Control
design", 4), in three more parts, each switched on its own (`parts`):
  * rolling_contact: only the foot accelerations the ball cannot produce
    are forbidden, P (J_c qdd + Jdot_c v - Jdot_b w_b) = 0, P the projector
    onto null(J_b^T); the three directions in range(J_b) follow the ball.
  * ball_task (on this ball's mode, `planned_ball_contact`): a last task
    asks the ball to turn as the MPC's forces would turn it,
    J_b^+ (J_c qdd + Jdot_c v - Jdot_b w_b) = alpha_mpc with
    A_b alpha_mpc = -J_b^T f_mpc, as far as the tasks above leave room, so
    that the planned tangential forces are applied; otherwise the ball's
    reaction follows from the body tasks alone.
  * equivalent_mass without force_split (the paper's controller): A~ also
    in the QP's floating-base rows and in the torques, as the paper writes
    S_f (A~ qdd + b + g) = S_f J^T f.  With pinned feet, A~ = A +
    J_c^T K J_c leaves the prioritized pass as it is (the contact task's
    dynamically consistent inverse and the null space below it are the
    same under A and A~: Woodbury), so this is where it acts.
  * force_split: f = P (f_mpc + d_f) + f_par, with P the projector onto
    null(J_b^T) (forces the ground takes through the ball) and f_par = -K
    (J_c qdd + Jdot_c v - Jdot_b w_b) what the ball pushes back with when the
    feet accelerate it (K from A_b); with the contact task met, f_par is the
    torque-producing part of f_mpc.  Hence the floating-base rows above
    equal the paper's S_f (A~ qdd + b + g) = S_f J^T f_perp, and the
    friction cone applies to the whole force.

The numerics are compiled kernels (numba), one call per tick
(wbic_kernels.wbic_tick) over four stages: wbic_kinematics_kernels (the
feet from closed-form leg kinematics, the orientation error, the joint
targets), wbic_task_kernels (the ball coupling and the task stack),
wbic_priority_kernels (the prioritized pass) and wbic_qp_kernels (the
relaxation QP at its equality-only optimum and the torques).  Drake gives
the mass matrix and the bias terms; quadprog solves the QP when a bound is
active there.  This system gathers the inputs, calls the kernels and writes
the outputs.
"""

import time

import numpy as np
from pydrake.systems.framework import LeafSystem
import quadprog

from drake_ballbot.control.robot_model import RobotModel
from drake_ballbot.control.signals import WbicDiagnostics
from drake_ballbot.control.wbic import (
    wbic_kernels,
    wbic_kinematics_kernels,
    wbic_priority_kernels,
    wbic_qp_kernels,
    wbic_task_kernels,
)
from drake_ballbot.core.layouts import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    X_JOINTS,
)
from drake_ballbot.core.robot import EFFORT_LIMITS
from drake_ballbot.core.ticks import counted

PINV_RCOND = wbic_priority_kernels.PINV_RCOND
# WbicDiagnostics' fields by index: the namedview's attribute access costs
# more than the rest of a tick's bookkeeping.
_TICK_MS, _QP_ACTIVE, _TICKS, _FAILURES = (
    WbicDiagnostics.get_fields().index(name)
    for name in ("tick_ms", "qp_active", "ticks", "failures"))


def rotation_error(R_des, R):
    """Rotation vector e (in W) with R_des = exp([e]x) R."""
    return wbic_kinematics_kernels.rotation_error(
        np.array(R_des, dtype=float), np.array(R, dtype=float))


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

    def __init__(self, config, *, mu, ball=None, parts=None,
                 planned_ball_contact=False):
        super().__init__()
        self.config = config
        self.mu = mu
        self.ball = ball
        # The ball variant's mechanisms (wbic_task_kernels.BALL_PARTS):
        # `parts` says which are on (none by default, the flat stack); the
        # ball task also needs planned_ball_contact (this ball's mode).
        parts = {} if parts is None else dict(parts)
        parts["ball_task"] = (parts.get("ball_task", False)
                              and planned_ball_contact)
        self.parts = {name: bool(parts.get(name, False)) and ball is not None
                      for name in wbic_task_kernels.BALL_PARTS}
        self._ball_parts = np.array(
            [self.parts[name] for name in wbic_task_kernels.BALL_PARTS])
        # MIT's stance-leg Cartesian damping (N s/m), part stance_damping.
        self._stance_kd = (float(config.stance_damping)
                           if bool((parts or {}).get("stance_damping"))
                           else 0.0)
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
        # The kernels' parameters: gains (kp, kd of orientation, position,
        # swing foot), the ball's radius, mass and inertia.
        self._gains = np.array([
            np.broadcast_to(np.asarray(gain, float), 3)
            for gain in (config.kp_orientation, config.kd_orientation,
                         config.kp_position, config.kd_position,
                         config.kp_foot, config.kd_foot)])
        # ... and its numbers (wbic_task_kernels.SETTINGS): the ball's
        # radius, mass and inertia, the relaxation's friction, bound and
        # weights, the stance damping.
        self._settings = wbic_task_kernels.make_settings(
            on_ball=ball is not None,
            **({} if ball is None else dict(
                ball_radius=ball.radius, ball_mass=ball.mass,
                ball_inertia=ball.inertia)),
            mu=mu, f_max=config.f_max,
            floating_base_weight=config.floating_base_weight,
            reaction_force_weight=config.reaction_force_weight,
            stance_kd=self._stance_kd)
        self._no_ball = np.zeros(BALL_STATE_SIZE)

    @counted
    def _update(self, context, discrete_state):
        x = self._robot.Eval(context)
        contact = self._contact.Eval(context)
        forces = self._forces.Eval(context)
        reference = self._reference.Eval(context)
        swing = self._swing.Eval(context)
        ball = (self._ball.Eval(context) if self._ball is not None
                else self._no_ball)
        # Timed from here: the inputs above are other systems' work.
        start = time.perf_counter()
        diag = context.get_discrete_state(self._diag).value().copy()
        command, wbic_forces, qp_active = self._compute(
            x, contact, forces, reference, swing, ball)
        # One sum: any NaN or infinity in either makes it non-finite.
        if not np.isfinite(command.sum() + wbic_forces.sum()):
            # Never send NaN to the plant: no feed-forward, hold the joints
            # where they are (the joint PD damps), and count the failure.
            diag[_FAILURES] += 1
            command = np.concatenate([np.zeros(12), x[X_JOINTS],
                                      np.zeros(12)])
            wbic_forces = np.zeros(12)
        discrete_state.set_value(self._command, command)
        discrete_state.set_value(self._wbic_forces, wbic_forces)
        diag[_TICKS] += 1
        diag[_QP_ACTIVE] = qp_active
        diag[_TICK_MS] = 1e3 * (time.perf_counter() - start)
        discrete_state.set_value(self._diag, diag)

    def _compute(self, x, contact, forces, reference, swing, ball):
        """(command (36): torques and joint targets, forces (12), whether
        the QP had an active bound) of one tick: one kernel call, and the
        rare cases stage by stage."""
        A, nle = self.model.dynamics(x)
        settings = self._settings
        inputs = (contact, forces, reference, swing, ball)
        command, wbic_forces, status, qdd = wbic_kernels.wbic_tick(
            x, A, nle, inputs, self._gains, settings, self._ball_parts,
            EFFORT_LIMITS)
        if status == wbic_kernels.SOLVED:
            return command, wbic_forces, False
        # The tick's task stack again, for the rare cases.
        *feet, _ = wbic_kinematics_kernels.tick_kinematics(
            x, reference, swing, contact)
        J_feet = feet[2]
        (J, b, levels, J_c, a_c, P, K, with_mass, with_split, f_mpc,
         normals) = wbic_task_kernels.tick_tasks(
            x, inputs, self._gains, settings, self._ball_parts,
            tuple(feet))
        A_task = wbic_priority_kernels.task_mass(A, J_c, K, with_mass)
        nle = wbic_kernels.dynamics_bias(nle, J_c, K, a_c, with_mass,
                                         with_split)
        A = wbic_kernels.dynamics_mass(A, A_task, with_mass, with_split)
        if status == wbic_kernels.DEGENERATE:
            # A degenerate level: the pass level by level, then the QP at
            # its equality-only optimum.
            qdd = wbic_priority_kernels.hierarchical_accelerations(
                A_task, J, b, levels)
            command[:12], wbic_forces, bound_violated, _ = (
                wbic_qp_kernels.relaxation(
                    A, nle, contact, qdd, J_c, a_c, P, K, with_split, f_mpc,
                    normals, settings, EFFORT_LIMITS))
            if not bound_violated:
                command[:12] = wbic_kernels.add_stance_damping(
                    x, contact, J_feet, self._stance_kd, command[:12],
                    EFFORT_LIMITS)
                return command, wbic_forces, False
        # A bound is violated at the equality-only optimum (or that was
        # singular): the full QP.
        H, g, E, e, C, c, f0, F = wbic_qp_kernels.force_qp(
            A, nle, qdd, J_c, a_c, P, K, with_split, f_mpc, normals,
            settings)
        try:
            z = solve_force_qp(H, g, E, e, C, c)
        except ValueError:
            # Infeasible: keep the equality-only optimum's command.
            return command, wbic_forces, True
        command[:12], wbic_forces = wbic_qp_kernels.relaxed_command(
            A, nle, contact, qdd, J_c, f0, F, z, EFFORT_LIMITS)
        command[:12] = wbic_kernels.add_stance_damping(
            x, contact, J_feet, self._stance_kd, command[:12], EFFORT_LIMITS)
        return command, wbic_forces, True
