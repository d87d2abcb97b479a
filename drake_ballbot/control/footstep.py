"""FootholdPlanner: where each foot lands next.

Raibert heuristic with the moving support (README "Control design", 3): a
foot landing at p_td is carried by the support at v_s during the stance
T_st, so that it is under its hip at mid-stance when

    p_td = p_hip(t_td) + (v - v_s) T_st / 2 + k (v - v_ref)
           + 1/2 sqrt(h/g) v x w_ref,

with p_hip(t_td) the hip predicted at touch-down under the reference
velocity and yaw rate.  On flat ground v_s = 0 (Di Carlo 2018); on the ball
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

import functools
import math
import time

import numpy as np
from pydrake.systems.framework import LeafSystem
import quadprog

from drake_ballbot import robot
from drake_ballbot.control.ball_model import drop_onto_sphere, surface_velocity
from drake_ballbot.control.mpc import GRAVITY
from drake_ballbot.control.robot_model import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    BallState,
    RobotState,
    com_offset_in_trunk,
    cross,
    cross_rows,
    skews,
)
from drake_ballbot.control.signals import (
    BodyReference,
    FootPlacementDiagnostics,
)
from drake_ballbot.control.ticks import (
    counted,
    declare_staged_update,
    tick_time,
)

# Footholds aim this far into the support so that the foot really lands.
TOUCHDOWN_DEPTH = 0.003


def touchdown_ball_torque(f, r_b):
    """Torque (3) the forces f (n x 3, on the robot) at points r_b (n x 3,
    relative to the ball's ground point) put on the ball."""
    return np.sum(cross_rows(r_b, -np.asarray(f)), axis=0)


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
    n = len(f)
    # z = [dp_1..dp_n, df_1..df_n]; each objective term is |M z - m|^2.
    # d tau_r = dp x f + r x df: blocks -[f_i]x, then [r_i]x; the xy change
    # of tau_b = dp x (-f) + r_b x (-df): the first two rows of [f_i]x,
    # then of -[r_b,i]x.
    f_x = skews(f)
    M_robot = _side_by_side(np.concatenate([-f_x, skews(r)]))
    M_ball = _side_by_side(np.concatenate([f_x, -skews(r_b)])[:, :2])
    error = (np.asarray(tau_ref) - touchdown_ball_torque(f, r_b))[:2]
    H = 2.0 * (config.robot_torque_weight * M_robot.T @ M_robot
               + config.ball_torque_weight * M_ball.T @ M_ball)
    H[np.diag_indices(3 * n)] += 2.0 * config.displacement_weight
    H[3 * n + np.arange(3 * n), 3 * n + np.arange(3 * n)] += (
        2.0 * config.force_weight)
    g = -2.0 * config.ball_torque_weight * M_ball.T @ error
    # Tangency dp_i . p_bi = 0 (equalities first), then the box on dp.
    C = _box_constraints(n).copy()
    C[np.arange(n)[:, None], 3 * np.arange(n)[:, None] + np.arange(3)] = p_b
    b = np.concatenate([np.zeros(n),
                        np.full(6 * n, -config.max_displacement)])
    z = quadprog.solve_qp(H + 1e-12 * np.eye(6 * n), -g, C.T, b, n)[0]
    return z[:3 * n].reshape(n, 3), z[3 * n:].reshape(n, 3)


def _side_by_side(blocks):
    """The blocks (m, rows, 3) as one matrix (rows, 3 m), left to right."""
    m, rows, _ = blocks.shape
    return blocks.transpose(1, 0, 2).reshape(rows, 3 * m)


@functools.lru_cache(maxsize=None)
def _box_constraints(n):
    """foot_placement_qp's constraint rows for n feet, the tangency rows
    (the first n) left zero: dp >= -max, -dp >= -max."""
    selection = np.hstack([np.eye(3 * n), np.zeros((3 * n, 3 * n))])
    C = np.vstack([np.zeros((n, 6 * n)), selection, -selection])
    C.setflags(write=False)
    return C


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
    Output ports (held, computed once per tick, control/ticks.py):
        footholds (12): next touch-down point of each leg (W).
        foothold_velocities (12): the support's velocity at each foothold at
            touch-down (W; zero on flat ground), for the swing to land with.
        foot_placement_diagnostics (3): FootPlacementDiagnostics of the last
            QP (zeros without QP).
    """

    def __init__(self, gait, swing_config, *, period=0.002, ball=None,
                 mpc_config=None, foot_placement=None, moving_support=False):
        super().__init__()
        self.moving_support = moving_support and ball is not None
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
        self._dp = self.DeclareDiscreteState(12)
        self._fp_diag = self.DeclareDiscreteState(
            len(FootPlacementDiagnostics._fields))
        self._footholds = self.DeclareDiscreteState(12)
        self._velocities = self.DeclareDiscreteState(12)
        if self.qp is not None:
            self._horizon = mpc_config.horizon
            self._p_BCm = com_offset_in_trunk()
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
        """The contact schedule (control/gait.py Gait)."""
        return self._gait

    @gait.setter
    def gait(self, gait):
        self._gait = gait
        # Constant for a gait: its stance and swing durations, read once.
        self._stance_time, self._swing_time = gait.stance_time, gait.swing_time
        self._schedule_t, self._schedule_value = None, None

    def _schedule(self, t):
        """The gait's contact, phase and time to touch-down (4 each) at t.
        A tick asks for them several times: they are kept for the last t."""
        if self._schedule_t != t:
            in_stance, phase = self._gait.schedule(t)
            value = (in_stance.astype(float), phase,
                     self._gait.touchdown_in(in_stance, phase))
            for array in value:
                array.setflags(write=False)   # shared by the tick's callers
            self._schedule_t, self._schedule_value = t, value
        return self._schedule_value

    def heuristic_footholds(self, t, state, ref, ball):
        """Footholds (4x3) of the moving-support Raibert heuristic."""
        contact, phase, time_to_touchdown = self._schedule(t)
        T_st = self._stance_time
        # Time to the next touch-down; a leg in stance lands again after the
        # rest of its stance and a swing.
        t_td = np.where(contact > 0, (1.0 - phase) * T_st + self._swing_time,
                        time_to_touchdown)
        v_ref = np.array([ref.vx, ref.vy, 0.0])
        v = np.array([state.v_WB[0], state.v_WB[1], 0.0])
        height = max(state.p_WB[2] - self._support_height(state, ball), 0.05)
        # Hips at touch-down, turned by the reference yaw rate so that each
        # foot is under its hip at mid-stance.
        turn = state.rpy[2] + ref.wz * (t_td + T_st / 2)
        c, s = np.cos(turn), np.sin(turn)
        hx, hy = robot.p_BF_nominal_xy[:, 0], robot.p_BF_nominal_xy[:, 1]
        p_hip = state.p_WB + t_td[:, None] * v_ref
        p_hip[:, 0] += c * hx - s * hy
        p_hip[:, 1] += s * hx + c * hy
        v_support = np.zeros((4, 3))
        if ball is not None and self.moving_support:
            # The surface velocity at the point under each hip.
            centres = ball.p_WC + t_td[:, None] * ball.v_WC
            under_hips = drop_onto_sphere(
                p_hip, centres, self.ball.radius + robot.FOOT_RADIUS)
            v_support = surface_velocity(under_hips, centres, ball.w_WC,
                                         self.ball.radius)
            v_support[:, 2] = 0.0
        centrifugal = 0.5 * math.sqrt(height / GRAVITY) * cross(
            v, [0.0, 0.0, ref.wz])
        offset = ((v - v_support) * (T_st / 2)[:, None]
                  + self.swing.velocity_gain * (v - v_ref) + centrifugal)
        limit = self.swing.max_offset
        # min/max: np.clip's wrapper costs more than the clipping here.
        offset[:, :2] = np.maximum(np.minimum(offset[:, :2], limit), -limit)
        offset[:, 2] = 0.0
        return p_hip + offset

    def _support_height(self, state, ball):
        if ball is None:
            return robot.FOOT_RADIUS
        return state.p_WF[:, 2].mean()

    def _land(self, footholds, t, ball):
        """Puts footholds on the support, TOUCHDOWN_DEPTH into it."""
        if ball is None:
            out = footholds.copy()
            out[:, 2] = robot.FOOT_RADIUS - TOUCHDOWN_DEPTH
            return out
        # drop_onto_sphere works on a copy.
        return drop_onto_sphere(
            footholds, self._ball_at_touchdown(t, ball),
            self.ball.radius + robot.FOOT_RADIUS - TOUCHDOWN_DEPTH)

    def _ball_at_touchdown(self, t, ball):
        """The ball's centre at each leg's next touch-down (4x3), carried
        along with its velocity."""
        return ball.p_WC + self._schedule(t)[2][:, None] * ball.v_WC

    def _inputs(self, context):
        state = RobotState.from_vector(self._robot.Eval(context))
        ref = BodyReference(self._reference.Eval(context))
        ball = (BallState.from_vector(self._ball.Eval(context))
                if self._ball is not None else None)
        return state, ref, ball

    @counted
    def _hold(self, context, discrete_state):
        """Computes the footholds and their velocities once per tick."""
        t = tick_time(context.get_time(), self._period)
        state, ref, ball = self._inputs(context)
        footholds = self.heuristic_footholds(t, state, ref, ball)
        footholds += context.get_discrete_state(self._dp).value().reshape(4,
                                                                          3)
        footholds = self._land(footholds, t, ball)
        discrete_state.set_value(self._footholds, footholds.ravel())
        discrete_state.set_value(
            self._velocities,
            self._support_velocities(footholds, t, ball).ravel())

    def _support_velocities(self, footholds, t, ball):
        if not self.moving_support:
            return np.zeros((4, 3))
        return surface_velocity(footholds, self._ball_at_touchdown(t, ball),
                                ball.w_WC, self.ball.radius)

    # ------------------------------------------------------------------- QP
    def _solve_qp(self, context, discrete_state):
        start = time.perf_counter()
        self._solve_qp_at(context, discrete_state)
        self.qp_seconds += time.perf_counter() - start

    def _solve_qp_at(self, context, discrete_state):
        t = context.get_time()
        state, ref, ball = self._inputs(context)
        contact = self._schedule(t)[0] > 0.5
        plan = self._plan.Eval(context).reshape(self._horizon, 4, 3)
        dp_all = np.zeros((4, 3))
        # The force planned for each swing leg's next stance: its first
        # loaded step in the plan (swing steps carry exactly zero); legs
        # with none in the horizon are left out.
        loaded = np.abs(plan).sum(axis=2) > 0.0            # (step, leg)
        legs = np.flatnonzero(~contact & loaded.any(axis=0))
        diag = FootPlacementDiagnostics(
            context.get_discrete_state(self._fp_diag).value().copy())
        if legs.size:
            forces = plan[loaded.argmax(axis=0)[legs], legs]
            heuristic = self.heuristic_footholds(t, state, ref, ball)
            landed = self._land(heuristic, t, ball)[legs]
            # The ball's centre and ground point at each leg's touch-down.
            centres = self._ball_at_touchdown(t, ball)[legs]
            p_WG = centres - np.array([0.0, 0.0, self.ball.radius])
            p_WCm = state.p_WB + state.R_WB @ self._p_BCm
            tau_ref = self._tau_ref.Eval(context)
            dp, _ = foot_placement_qp(
                f=forces, r=landed - p_WCm, r_b=landed - p_WG,
                p_b=landed - centres, tau_ref=tau_ref, config=self.qp)
            dp_all[legs] = dp
            adjusted = self._land(heuristic + dp_all, t, ball)[legs]
            diag.heuristic_error = np.linalg.norm(
                (touchdown_ball_torque(forces, landed - p_WG) - tau_ref)[:2])
            diag.adjusted_error = np.linalg.norm(
                (touchdown_ball_torque(forces, adjusted - p_WG)
                 - tau_ref)[:2])
            diag.solves += 1
        discrete_state.set_value(self._dp, dp_all.ravel())
        discrete_state.set_value(self._fp_diag, diag[:])
