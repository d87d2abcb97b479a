"""BallReference: the paper's ball reference trajectory and PD terms.

From the ball path (paths.py) at time t, with e_p = p_b_ref - p_b and
e_v = v_b_ref - v_b (xy):

    v_b_cmd  = v_b_ref + sat(kp_path e_p + kd_path e_v)       ball velocity
    v_r_ref  = v_b_cmd - kp_v (p_r - p_b - lean) - kd_v (v_r - v_b)
                                                             robot velocity
    f_ref    = -kp_f e_p - kd_f e_v                            force on robot
    tau_b_ref = z x (kp_tau e_p + kd_tau e_v)                  torque on ball

p_r is the robot's centre of mass.  Two departures from the paper, both
found necessary on a light ball (README "Control design"):
  * the damping term acts on the robot-ball relative velocity (the paper
    damps the robot's own velocity ṗ_r); without it the ball oscillates
    under a standing robot at sqrt(M g / (R m_eff)) rad/s, ~5.6 rad/s here.
  * `lean` is where the centre of mass must be, ahead of the ball centre,
    for the pair to accelerate at a_cmd: a robot pushing the ball's top
    backwards with M a while its weight rolls the ball forward needs
    lean = a_cmd (R m_eff + (2R + h) M) / (M g), m_eff = m_b + I_b/R^2, h the
    centre of mass's height above the feet.  a_cmd = a_b_ref + ka_path
    (v_b_cmd - v_b), bounded by MAX_ACCELERATION.  The paper prints the last line as
z x (-kp e_p - kd e_v); with its own definitions (tau_b is the torque the
feet put on the ball about the ground contact point, e_p = p_ref - p_b) that
sign would roll the ball away from its reference, so we use the sign that
rolls it towards it.  `sat` bounds the path feedback at MAX_CORRECTION, and
the feedback fades in over `ramp_time` after `start_time`.
The robot's desired xy is v_r_ref integrated (held within POSITION_LEASH of
the trunk), its height the support under the hips plus `body_height`, roll
and pitch zero, yaw from the path.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot import robot
from drake_ballbot.control.ball_model import drop_onto_sphere
from drake_ballbot.control.paths import make_path
from drake_ballbot.control.robot_model import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    BallState,
    RobotState,
    com_offset_in_trunk,
    cross,
    rotation_z,
)
from drake_ballbot.control.signals import BodyReference

POSITION_LEASH = 0.1  # m
MAX_CORRECTION = 0.3  # m/s, bound on the path feedback velocity
MAX_ACCELERATION = 0.5  # m/s^2, bound on the commanded ball acceleration
ROBOT_MASS = robot.TOTAL_MASS
GRAVITY = 9.81
FINITE_DIFFERENCE_STEP = 0.01  # s, for the path's acceleration
Z = np.array([0.0, 0.0, 1.0])


def _bounded(v, limit):
    norm = np.linalg.norm(v)
    return v * (limit / norm) if norm > limit else v


def support_height(p_WB_xy, yaw, p_WC, radius):
    """Mean height of the foot centres on the sphere under the four hips."""
    hips = p_WB_xy + robot.p_BF_nominal_xy @ rotation_z(yaw)[:2, :2].T
    feet = drop_onto_sphere(np.column_stack([hips, np.zeros(4)]), p_WC,
                            radius + robot.FOOT_RADIUS)
    return np.mean(feet[:, 2])


class BallReference(LeafSystem):
    """Reference for the robot balancing on the ball and rolling it.

    Input ports:
        robot_state (37), ball_state (13): from the plant.
    State (discrete, 2): the robot's desired trunk x, y.
    Output ports:
        body_reference (12): BodyReference for MPC, WBIC and footholds.
        ball_path (4): BallPath, the ball's reference point and velocity.
        force_reference (3): f_ref, total force on the robot (W).
        ball_torque_reference (3): tau_b_ref about the ground point (W).
    """

    def __init__(self, config, *, ball, body_height, period, start_xy=(0, 0),
                 start_yaw=0.0, waypoints=None, duration=600.0):
        super().__init__()
        self.config = config
        self.gains = config.gains
        self.ball = ball
        self.body_height = body_height
        self.path = make_path(config, start_xy, start_yaw, waypoints,
                              duration=duration)
        self._period = period
        self._p_BCm = com_offset_in_trunk()
        m_eff = ball.mass + ball.inertia / ball.radius**2
        com_height = body_height + self._p_BCm[2]  # p_BCm[2] < 0: below
        self.lean_per_acceleration = (
            (ball.radius * m_eff + (2 * ball.radius + com_height) * ROBOT_MASS)
            / (ROBOT_MASS * GRAVITY))
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._ball = self.DeclareVectorInputPort("ball_state",
                                                 BALL_STATE_SIZE)
        self._state = self.DeclareDiscreteState(2)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._integrate)
        self.DeclareVectorOutputPort("body_reference", 12, self._calc_body)
        self.DeclareVectorOutputPort("ball_path", 4, self._calc_path)
        self.DeclareVectorOutputPort("force_reference", 3, self._calc_force)
        self.DeclareVectorOutputPort("ball_torque_reference", 3,
                                     self._calc_torque)

    # The PD terms, as functions of the plant state.
    def _inputs(self, context):
        state = RobotState.from_vector(self._robot.Eval(context))
        ball = BallState.from_vector(self._ball.Eval(context))
        point = self.path(context.get_time())
        e_p = point.p - ball.p_WC[:2]
        e_v = point.v - ball.v_WC[:2]
        return state, ball, point, e_p, e_v

    def _ease(self, t):
        """Path feedback fades in from start_time over ramp_time, so that a
        path that starts away from the ball (the paper's circle) is joined
        gently."""
        tau = t - self.config.start_time
        if tau <= 0:
            return 0.0
        ramp = self.config.ramp_time
        return 1.0 if ramp <= 0 else min(1.0, tau / ramp)

    def path_acceleration(self, t):
        h = FINITE_DIFFERENCE_STEP
        return (self.path(t + h).v - self.path(max(t - h, 0.0)).v) / (
            t + h - max(t - h, 0.0))

    def robot_velocity(self, state, ball, point, e_p, e_v, t):
        g = self.gains
        correction = self._ease(t) * (g.kp_path * e_p + g.kd_path * e_v)
        correction = _bounded(correction, MAX_CORRECTION)
        v_ball_cmd = point.v + correction
        a_cmd = _bounded(self.path_acceleration(t) + self._ease(t)
                         * g.ka_path * (v_ball_cmd - ball.v_WC[:2]),
                         MAX_ACCELERATION)
        lean = self.lean_per_acceleration * a_cmd
        p_com = state.p_WB + state.R_WB @ self._p_BCm
        return (v_ball_cmd
                - g.kp_velocity * (p_com[:2] - ball.p_WC[:2] - lean)
                - g.kd_velocity * (state.v_WB[:2] - ball.v_WC[:2]))

    def _initialize(self, context, discrete_state):
        state = RobotState.from_vector(self._robot.Eval(context))
        discrete_state.set_value(self._state, state.p_WB[:2])

    def _integrate(self, context, discrete_state):
        state, ball, point, e_p, e_v = self._inputs(context)
        p = (context.get_discrete_state(self._state).value()
             + self._period * self.robot_velocity(state, ball, point, e_p,
                                                  e_v, context.get_time()))
        p = np.clip(p, state.p_WB[:2] - POSITION_LEASH,
                    state.p_WB[:2] + POSITION_LEASH)
        discrete_state.set_value(self._state, p)

    def _calc_body(self, context, output):
        state, ball, point, e_p, e_v = self._inputs(context)
        xy = context.get_discrete_state(self._state).value()
        v = self.robot_velocity(state, ball, point, e_p, e_v,
                                context.get_time())
        ref = BodyReference(np.zeros(12))
        ref.x, ref.y = xy
        ref.z = support_height(xy, point.yaw, ball.p_WC,
                               self.ball.radius) + self.body_height
        ref.yaw, ref.wz = point.yaw, point.yaw_rate
        ref.vx, ref.vy = v
        output.SetFromVector(ref[:])

    def _calc_path(self, context, output):
        point = self.path(context.get_time())
        output.SetFromVector(np.concatenate([point.p, point.v]))

    def _calc_force(self, context, output):
        _, _, _, e_p, e_v = self._inputs(context)
        g = self.gains
        f = -g.kp_force * e_p - g.kd_force * e_v
        output.SetFromVector([f[0], f[1], 0.0])

    def _calc_torque(self, context, output):
        _, _, _, e_p, e_v = self._inputs(context)
        g = self.gains
        drive = g.kp_torque * e_p + g.kd_torque * e_v
        output.SetFromVector(cross(Z, [drive[0], drive[1], 0.0]))

