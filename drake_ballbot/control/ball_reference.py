"""BallReference: the paper's ball reference trajectory and PD terms, made
into one consistent reference (README "Control design", 2).

From the ball path (paths.py) at time t, with e_p = p_b_ref - p_b and
e_v = v_b_ref - v_b (xy), the path's acceleration a (bounded by
MAX_ACCELERATION) and the paper's PD as an acceleration
a_pd = ease (kp_tau e_p + kd_tau e_v), bounded in length by the gains'
max_pd_acceleration (a far start, as on a wide circle, would otherwise ask
more torque than the robot's lean can give):

    lean      = a (rho + H M) / (M g)   (centre of mass ahead of the ground
                                         point G)
    tau_b_ref = z x [rho (a + a_pd) + M g (d - lean)]
                                        (torque on the ball about G, W)
    f_ref     = M a - (rho / H) a_pd    (horizontal force on the robot)
    v_b_cmd   = v_b_ref + sat(ease (kp_path e_p + kd_path e_v))
    v_r_ref   = v_b_cmd - kp_v (d - lean) - kd_v (v_r - v_b)

with d = p_Cm - p_b (xy) the offset of the robot's centre of mass from the
ball.  tau_b_ref is the torque that gives the ball the acceleration a + a_pd
with the robot where it is: at the reference lean its weight gives rho a,
and any lean error d - lean adds its weight's torque M g z x (d - lean),
which no controller can take off the ball (moments about G, README);
f_ref is then the horizontal force with which the robot's momentum rate
supplies the rest, since tau = z x M g d - H f_xy for a robot of constant
attitude.
rho = m_b R + I_b / R is the ball's rolling inertia about its ground point
(a torque tau about the ground point accelerates the centre at
(tau x z) / rho); the paper's PD gains kp_tau, kd_tau are taken per unit of
rho (1/s^2, 1/s), so that the same gains ask the same accelerations of any
ball (as torque gains, 10 N and 5 N s on the 2 kg, 1 m ball would be 8
times as brusque on a 0.5 kg, 0.5 m one); M the robot's mass, H the
height of its centre of mass above the ground point, p_Cm the robot's
centre of mass.  Why these agree: the robot and the ball accelerating
together at a need M a of horizontal force on the robot (f_ref), the
torque rho z x a on the ball (tau_b_ref), and
for the robot's weight and momentum rate to produce that torque about the
ground point, tau = (Cm - p_G) x M (g - a), its centre of mass must lead the
ground point by `lean`.  Without the lean error term, tracking tau_b_ref
would ask the robot to push against its own weight's torque whenever it
leans wrong, which on a 0.5 kg ball threw it off within a second.

Departures from the paper, measured on the ball (README "Control design"):
  * the damping term acts on the robot-ball relative velocity (the paper
    damps the robot's own velocity; without it the ball oscillates under a
    standing robot at sqrt(M g / (R m_eff)) rad/s, ~5.6 rad/s here), with
    a gain in proportion to that frequency (relative_damping_gain);
  * the paper prints tau_b_ref = z x (-kp e_p - kd e_v), which with its own
    definitions rolls the ball away from its reference; we use the sign that
    rolls it towards it;
  * the paper's f_ref is its own PD on the ball's errors; here it is the
    force consistent with tau_b_ref, which has the same PD form
    (-(rho / H)(kp e_p + kd e_v)) plus the robot's share M a of the path's
    acceleration.
`ease` fades the feedback in over `ramp_time` after `start_time`, so that a
path that starts away from the ball (the paper's circle) is joined gently;
`sat` bounds the path feedback at MAX_CORRECTION.  The robot's desired xy is
v_r_ref integrated (held within POSITION_LEASH of the trunk), its height the
support under the hips plus `body_height`, roll and pitch zero, yaw from the
path.  Every output is computed once per control tick and held
(control/ticks.py).  At 500 Hz numpy's ~1 us per call on these 2- and
3-vectors is most of the cost, so each term is computed once (the ease,
the lean, d - lean), the support height on floats, and no numpy function
whose Python wrapper costs more than its arithmetic (norm, clip) is used.

Ablations (`ablate`): "lean_feedforward" drops the lean from v_r_ref,
"relative_damping" damps the robot's own velocity (the paper's form).
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot import robot
from drake_ballbot.control.ball_model import BallParameters
from drake_ballbot.control.paths import make_path
from drake_ballbot.control.robot_model import (
    BALL_STATE_SIZE,
    ROBOT_STATE_SIZE,
    BallState,
    RobotState,
    com_offset_in_trunk,
)
from drake_ballbot.control.signals import planar_body_reference
from drake_ballbot.control.ticks import (
    counted,
    declare_staged_update,
    tick_time,
)

POSITION_LEASH = 0.1  # m
MAX_CORRECTION = 0.3  # m/s, bound on the path feedback velocity
MAX_ACCELERATION = 0.5  # m/s^2, bound on the feed-forward acceleration
ROBOT_MASS = robot.TOTAL_MASS
GRAVITY = 9.81
FINITE_DIFFERENCE_STEP = 0.01  # s, for the path's acceleration


_NOMINAL_HIPS = [tuple(p) for p in robot.p_BF_nominal_xy.tolist()]


def _bounded(v, limit):
    """v (2) scaled down to length `limit` if longer."""
    norm = math.hypot(v[0], v[1])
    return v * (limit / norm) if norm > limit else v


def z_cross(v):
    """z x v for a horizontal vector v (2) -> (3)."""
    return np.array([-v[1], v[0], 0.0])


def support_height(p_WB_xy, yaw, p_WC, radius):
    """Mean height of the foot centres on the sphere under the four hips:
    the mean z of ball_model.drop_onto_sphere's points under the hips of
    the trunk at p_WB_xy (xy) with `yaw`, on floats (four points are too
    few for numpy to pay)."""
    c, s = math.cos(yaw), math.sin(yaw)
    x_B, y_B = float(p_WB_xy[0]), float(p_WB_xy[1])
    x_C, y_C, z_C = float(p_WC[0]), float(p_WC[1]), float(p_WC[2])
    r_sq = (radius + robot.FOOT_RADIUS) ** 2
    total = 0.0
    for x, y in _NOMINAL_HIPS:
        # The hip in W (xy), from the sphere's centre.
        dx = x_B + (c * x - s * y) - x_C
        dy = y_B + (s * x + c * y) - y_C
        # On the upper half; beyond the sphere's extent, on its equator.
        total += z_C + math.sqrt(max(r_sq - (dx * dx + dy * dy), 0.0))
    return total / 4


def rolling_inertia(ball):
    """rho = m_b R + I_b / R: torque about the ground point per unit
    acceleration of the ball's centre (kg m)."""
    return ball.mass * ball.radius + ball.inertia / ball.radius


# The paper's ball, 2 kg, 1 m, solid (I = 2/5 m R^2): rho = 2.8 kg m.
PAPER_BALL_ROLLING_INERTIA = rolling_inertia(
    BallParameters(radius=1.0, mass=2.0, inertia=0.4 * 2.0 * 1.0**2))


def relative_damping_gain(kd_velocity, rho, schedule):
    """The gain on the robot-ball relative velocity for a ball of rolling
    inertia rho.  The ball under the robot rocks at about sqrt(M g / rho);
    "rocking" keeps kd in proportion to that frequency, kd_velocity being
    the paper ball's value, "constant" uses kd_velocity as it is."""
    if schedule == "constant":
        return kd_velocity
    return kd_velocity * np.sqrt(PAPER_BALL_ROLLING_INERTIA / rho)


class BallReference(LeafSystem):
    """Reference for the robot balancing on the ball and rolling it.

    Input ports:
        robot_state (37), ball_state (13): from the plant.
    State (discrete): the robot's desired trunk x, y (2) and the held
        outputs.
    Output ports (held, computed once per tick, control/ticks.py):
        body_reference (12): BodyReference for MPC, WBIC and footholds.
        ball_path (4): BallPath, the ball's reference point and velocity.
        force_reference (3): f_ref, total force on the robot (W).
        ball_torque_reference (3): tau_b_ref about the ground point (W).
    """

    def __init__(self, config, *, ball, body_height, period, start_xy=(0, 0),
                 start_yaw=0.0, waypoints=None, duration=600.0, ablate=()):
        super().__init__()
        self.config = config
        self.gains = config.gains
        self.ball = ball
        self.body_height = body_height
        self.lean_feedforward = "lean_feedforward" not in ablate
        self.relative_damping = "relative_damping" not in ablate
        self.path = make_path(config, start_xy, start_yaw, waypoints,
                              duration=duration)
        self._period = period
        self._p_BCm = com_offset_in_trunk()
        self.rho = rolling_inertia(ball)
        self.kd_velocity = relative_damping_gain(
            config.gains.kd_velocity, self.rho, config.kd_velocity_schedule)
        # H: the centre of mass above the ground point.
        self.com_height = 2 * ball.radius + body_height + self._p_BCm[2]
        self.lean_per_acceleration = (
            (self.rho + self.com_height * ROBOT_MASS) / (ROBOT_MASS * GRAVITY))
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._ball = self.DeclareVectorInputPort("ball_state",
                                                 BALL_STATE_SIZE)
        self._xy = self.DeclareDiscreteState(2)
        self._held = {name: self.DeclareDiscreteState(size) for name, size in
                      (("body_reference", 12), ("ball_path", 4),
                       ("force_reference", 3), ("ball_torque_reference", 3))}
        declare_staged_update(self, period, "reference", self._update,
                              initialize=self._initialize)
        for name, index in self._held.items():
            self.DeclareStateOutputPort(name, index)

    # The terms, as functions of the plant state.
    def _ease(self, t):
        """Feedback fades in from start_time over ramp_time."""
        tau = t - self.config.start_time
        if tau <= 0:
            return 0.0
        ramp = self.config.ramp_time
        return 1.0 if ramp <= 0 else min(1.0, tau / ramp)

    def path_acceleration(self, t):
        """The path's acceleration at t, a central difference of its
        velocity (one-sided at t = 0)."""
        h = FINITE_DIFFERENCE_STEP
        t_before = max(t - h, 0.0)
        return (self.path(t + h).v - self.path(t_before).v) / (
            t + h - t_before)

    def lean(self, a):
        """Where the centre of mass must lead the ball (2) to accelerate
        with it at a."""
        return (self.lean_per_acceleration * a if self.lean_feedforward
                else np.zeros(2))

    def references(self, a, a_pd, lean_error):
        """(tau_b_ref (3), f_ref (3)) for the path's acceleration a, the PD
        acceleration a_pd and the lean error d - lean (2) of the robot's
        centre of mass where it is."""
        tau = z_cross(self.rho * (a + a_pd)
                      + ROBOT_MASS * GRAVITY * lean_error)
        f_x, f_y = (ROBOT_MASS * a - self.rho / self.com_height * a_pd
                    ).tolist()
        return tau, np.array([f_x, f_y, 0.0])

    def centre_of_mass_xy(self, state):
        """p_Cm (xy): the trunk's origin plus R_WB p_BCm's first rows."""
        return state.p_WB[:2] + state.R_WB[:2] @ self._p_BCm

    def robot_velocity(self, state, v_ball, v_path, correction, lean_error):
        """v_r_ref (2) from the path velocity, the path feedback
        (unbounded) and the lean error d - lean."""
        v_ball_cmd = v_path + _bounded(correction, MAX_CORRECTION)
        damped = (state.v_WB[:2] - v_ball if self.relative_damping
                  else state.v_WB[:2])
        return (v_ball_cmd - self.gains.kp_velocity * lean_error
                - self.kd_velocity * damped)

    def _initialize(self, context, discrete_state):
        state = RobotState.from_vector(self._robot.Eval(context))
        self._compute(context, discrete_state, state.p_WB[:2], step=0.0)

    def _update(self, context, discrete_state):
        self._compute(context, discrete_state,
                      context.get_discrete_state(self._xy).value(),
                      step=self._period)

    @counted
    def _compute(self, context, discrete_state, xy, step):
        t = tick_time(context.get_time(), self._period)
        state = RobotState.from_vector(self._robot.Eval(context))
        ball = BallState.from_vector(self._ball.Eval(context))
        p_ball, v_ball = ball.p_WC[:2], ball.v_WC[:2]
        point = self.path(t)
        e_p, e_v = point.p - p_ball, point.v - v_ball
        ease = self._ease(t)
        g = self.gains
        a = _bounded(self.path_acceleration(t), MAX_ACCELERATION)
        # d - lean: the centre of mass's offset from the ball beyond the
        # lean it needs.
        lean_error = (self.centre_of_mass_xy(state) - p_ball) - self.lean(a)
        v = self.robot_velocity(
            state, v_ball, point.v,
            ease * (g.kp_path * e_p + g.kd_path * e_v), lean_error)
        a_pd = ease * (g.kp_torque * e_p + g.kd_torque * e_v)
        if g.max_pd_acceleration > 0:
            a_pd = _bounded(a_pd, g.max_pd_acceleration)
        tau_ref, f_ref = self.references(a, a_pd, lean_error)
        # On the leash: np.clip's bounds, without its Python wrapper.
        p_WB_xy = state.p_WB[:2]
        xy = np.minimum(np.maximum(xy + step * v, p_WB_xy - POSITION_LEASH),
                        p_WB_xy + POSITION_LEASH)
        z = support_height(xy, point.yaw, ball.p_WC,
                           self.ball.radius) + self.body_height
        (x, y), (vx, vy) = xy.tolist(), v.tolist()
        ref = planar_body_reference(x, y, z, point.yaw, vx, vy,
                                    point.yaw_rate)
        discrete_state.set_value(self._xy, xy)
        for name, value in (
                ("body_reference", ref),
                # BallPath's layout: x, y, vx, vy.
                ("ball_path", np.concatenate([point.p, point.v])),
                ("force_reference", f_ref),
                ("ball_torque_reference", tau_ref)):
            discrete_state.set_value(self._held[name], value)
