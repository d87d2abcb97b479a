"""FootholdPlanner: where each foot lands next.

Raibert heuristic with the moving support (README "Control design", 3): a
foot landing at p_td is carried by the support at v_s during the stance
T_st, so that it is under its hip at mid-stance when

    p_td = p_hip(t_td) + (v - v_s) T_st / 2 + k (v - v_ref)
           + 1/2 sqrt(h/g) v x w_ref,

with p_hip(t_td) the hip predicted at touch-down under the reference
velocity and yaw rate, below the trunk along the reference's vertical
axis z_B: the trunk's origin less h (z_B,xy / z_B,z), h its height above
the feet, with the hips' pattern turned by the yaw about that point
(straight down for a level reference; reference.lean trunk tilts it,
ball_reference.py).  On flat ground v_s = 0 (Di Carlo 2018); on the ball
with `moving_support` v_s = w_b x (p_td - p_G), the surface velocity at the
foothold (without it v_s = 0, the flat-ground heuristic); on the ball the
foothold is projected onto the ball predicted at touch-down.

The proposed controller adds the paper's foot placement QP, solved right
after each R-MPC solve: for the swing feet, displacements dp_i and force
slacks df_i minimizing

    |d tau_r|_Qr^2 + |tau_b_ref - tau_b|_Qb^2 + |dp|_Rdp^2 + |df|_Rdf^2
    s.t. dp_i . p_bi = 0   (tangent to the sphere; the paper prints
                            dp_i x p_bi = 0, README "Control design", 6),
         |dp_i,j| <= max_displacement,

with d tau_r = sum dp_i x f_i + r_i x df_i and
tau_b = sum (r_bi + dp_i) x (-f_i) + r_bi x (-df_i), f_i the R-MPC's force
for foot i at its next stance (only the xy torque on the ball counts: its
spin about the vertical does not move it).  It is a small dense QP, solved
with quadprog.  The slack df is discarded, so its weight R_df is set high
and R_dp low: the displacement, not the slack, makes the torque.  The
result is added to the heuristic foothold and dropped back onto the sphere.
"""

import time

import numpy as np
from pydrake.systems.framework import LeafSystem
import quadprog

from drake_ballbot.control.feet import footstep_kernels as kernels
from drake_ballbot.control.feet.footstep_kernels import (  # noqa: F401
    TOUCHDOWN_DEPTH,
    touchdown_ball_torque,
)
from drake_ballbot.control.feet.gait_kernels import schedule
from drake_ballbot.control.robot_model import com_offset_in_trunk
from drake_ballbot.control.signals import FootPlacementDiagnostics
from drake_ballbot.core.layouts import BALL_STATE_SIZE, ROBOT_STATE_SIZE
from drake_ballbot.core.ticks import counted, declare_staged_update, tick_time

# FootPlacementDiagnostics' entries.
_HEURISTIC_ERROR, _ADJUSTED_ERROR, _SOLVES = (
    FootPlacementDiagnostics._fields.index(name)
    for name in ("heuristic_error", "adjusted_error", "solves"))


def foot_placement_qp(f, r, r_b, p_b, tau_ref, config):
    """The paper's foot placement QP for n feet.

    Args:
        f: planned forces on the robot (n x 3).
        r: footholds relative to the robot's centre of mass (n x 3).
        r_b: feet relative to the ball's ground contact point (n x 3).
        p_b: feet relative to the ball centre (n x 3).
        tau_ref: commanded torque on the ball about its ground point (3).
        config: FootPlacementConfig.
    Returns:
        dp (n x 3), df (n x 3).
    """
    f, r, r_b, p_b = (np.array(x, dtype=float).reshape(-1, 3)
                      for x in (f, r, r_b, p_b))
    n = len(f)
    H, g, C, b = kernels.foot_placement_qp_data(
        f, r, r_b, p_b, np.array(tau_ref, dtype=float),
        config.robot_torque_weight, config.ball_torque_weight,
        config.displacement_weight, config.force_weight,
        config.max_displacement)
    # Tangency (the first n constraints) as equalities, then the box.
    z = quadprog.solve_qp(H + 1e-12 * np.eye(6 * n), -g, C, b, n)[0]
    return z[:3 * n].reshape(n, 3), z[3 * n:].reshape(n, 3)


class FootholdPlanner(LeafSystem):
    """Next touch-down point of each leg.

    Input ports:
        robot_state (37): the robot's plant state.
        body_reference (12): BodyReference.
        ball_state (13): only with a ball.
        force_plan (12 * horizon), ball_torque_reference (3): only with the
            foot placement QP.
    The contact schedule comes from the `gait` given at construction (the
    same object the GaitScheduler publishes).
    State (discrete): the QP's foothold displacements (12, zero without
        QP), the QP's diagnostics (3), and the held outputs.
    Output ports (held, computed once per tick, core/ticks.py):
        footholds (12): next touch-down point of each leg (W).
        foothold_velocities (12): the support's velocity at each foothold at
            touch-down (W; zero on flat ground), for the swing to land with.
        foot_placement_diagnostics (3): FootPlacementDiagnostics of the last
            QP (zeros without QP).
    The footholds follow the state every tick (one compiled call, about as
    much as a port evaluation or two): held between R-MPC solves and
    contact changes instead, the ball scenarios tracked differently by a
    few percent (ball position RMSE 0.7 to 3.4 % worse on the circle, the
    hold and the line, better on the bound; issue 18's report).
    """

    def __init__(self, gait, swing_config, *, period=0.002, ball=None,
                 mpc_config=None, foot_placement=None, surface_raibert=False,
                 landing_velocity=False):
        super().__init__()
        # The two parts of the moving support that live here (the Raibert
        # foothold relative to the surface; the surface's velocity at the
        # foothold for the swing to land with).
        self.surface_raibert = surface_raibert and ball is not None
        self.landing_velocity = landing_velocity and ball is not None
        self._on_ball = ball is not None
        self.gait = gait
        self.swing = swing_config
        self.ball = ball
        self.qp = foot_placement if (foot_placement is not None and
                                     foot_placement.enabled and
                                     ball is not None) else None
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._reference = self.DeclareVectorInputPort("body_reference", 12)
        self._ball = (self.DeclareVectorInputPort("ball_state",
                                                  BALL_STATE_SIZE)
                      if ball is not None else None)
        # The kernels' ball numbers (a dummy ball state off the ball).
        self._radius = ball.radius if ball is not None else 0.0
        self._surface_radius = (ball.surface_radius if ball is not None
                                else 0.0)
        self._landing_radius = (ball.unloaded_radius if ball is not None
                                else 0.0)
        self._foothold_scale = (ball.foothold_scale if ball is not None
                                else 1.0)
        self._no_ball = np.zeros(BALL_STATE_SIZE)
        self._dp = self.DeclareDiscreteState(12)
        self._fp_diag = self.DeclareDiscreteState(
            len(FootPlacementDiagnostics._fields))
        self._footholds = self.DeclareDiscreteState(12)
        self._velocities = self.DeclareDiscreteState(12)
        if self.qp is not None:
            self._horizon = mpc_config.horizon
            self._p_BCm = np.array(com_offset_in_trunk(), dtype=float)
            self._plan = self.DeclareVectorInputPort(
                "force_plan", 12 * self._horizon)
            self._tau_ref = self.DeclareVectorInputPort(
                "ball_torque_reference", 3)
            # One control tick after each R-MPC solve, so that the QP uses the
            # fresh force plan and the next R-MPC the new footholds.
            self.DeclarePeriodicDiscreteUpdateEvent(
                mpc_config.period, min(0.002, mpc_config.period / 2),
                self._solve_qp)
        self._period = period
        self.qp_seconds = 0.0
        declare_staged_update(self, period, "footholds", self._hold)
        self.DeclareStateOutputPort("footholds", self._footholds)
        self.DeclareStateOutputPort("foothold_velocities", self._velocities)
        self.DeclareStateOutputPort("foot_placement_diagnostics",
                                    self._fp_diag)

    # ----------------------------------------------------------------- Raibert
    @property
    def gait(self):
        """The contact schedule (control/feet/gait.py Gait)."""
        return self._gait

    @gait.setter
    def gait(self, gait):
        self._gait = gait
        # Constant for a gait: its arrays for the kernels, its stance and
        # swing durations.
        self._gait_arrays = gait.kernel_arguments()
        self._stance_time, self._swing_time = gait.stance_time, gait.swing_time

    def _inputs(self, context):
        """(robot state (37), body reference (12), ball state (13, zeros
        off the ball)) as the kernels read them."""
        return (self._robot.Eval(context), self._reference.Eval(context),
                self._ball.Eval(context) if self._ball is not None
                else self._no_ball)

    def heuristic_footholds(self, t, x_robot, reference, x_ball):
        """Footholds (4x3) of the moving-support Raibert heuristic at t,
        and the gait's time to touch-down (4)."""
        contact, phase, time_to_touchdown = schedule(t, *self._gait_arrays)
        footholds = kernels.heuristic_footholds(
            x_robot, reference, x_ball, contact, phase, time_to_touchdown,
            self._stance_time, self._swing_time, self._on_ball,
            self.surface_raibert, self._radius, self._surface_radius,
            self.swing.velocity_gain, self.swing.max_offset)
        return footholds, contact, time_to_touchdown

    @counted
    def _hold(self, context, discrete_state):
        """Computes the footholds and their velocities once per tick, in
        one compiled call."""
        t = tick_time(context.get_time(), self._period)
        footholds, velocities = kernels.footholds_tick(
            t, *self._gait_arrays, *self._inputs(context),
            context.get_discrete_state(self._dp).value(), self._on_ball,
            self.surface_raibert, self.landing_velocity, self._radius,
            self._surface_radius, self._landing_radius, self._foothold_scale,
            self.swing.velocity_gain, self.swing.max_offset)
        discrete_state.set_value(self._footholds, footholds)
        discrete_state.set_value(self._velocities, velocities)

    # ------------------------------------------------------------------- QP
    def _solve_qp(self, context, discrete_state):
        start = time.perf_counter()
        self._solve_qp_at(context, discrete_state)
        self.qp_seconds += time.perf_counter() - start

    def _solve_qp_at(self, context, discrete_state):
        t = context.get_time()
        x_robot, reference, x_ball = self._inputs(context)
        heuristic, contact, time_to_touchdown = self.heuristic_footholds(
            t, x_robot, reference, x_ball)
        plan = self._plan.Eval(context).reshape(self._horizon, 4, 3)
        # The swing legs loaded in the plan, their forces and geometry.
        legs, forces, r, r_b, p_b, p_WG = kernels.foot_placement_problem(
            x_robot, plan, contact, heuristic, x_ball, time_to_touchdown,
            self._radius, self._landing_radius, self._p_BCm)
        diag = context.get_discrete_state(self._fp_diag).value().copy()
        displacements = np.zeros(12)
        if legs.size:
            tau_ref = self._tau_ref.Eval(context)
            dp, _ = foot_placement_qp(f=forces, r=r, r_b=r_b, p_b=p_b,
                                      tau_ref=tau_ref, config=self.qp)
            displacements, heuristic_error, adjusted_error = (
                kernels.foot_placement_result(
                    heuristic, legs, dp, x_ball, time_to_touchdown,
                    self._landing_radius, forces, p_WG, tau_ref))
            diag[_HEURISTIC_ERROR] = heuristic_error
            diag[_ADJUSTED_ERROR] = adjusted_error
            diag[_SOLVES] += 1
        discrete_state.set_value(self._dp, displacements)
        discrete_state.set_value(self._fp_diag, diag)
