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
    v_b_cmd   = v_b_ref + sat(ease (kp_path e_p + kd_path e_v)
                              + ki_path R_path I)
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
`sat` bounds the path feedback at MAX_CORRECTION.  I is the eased position
error integrated in the path's frame (R_path turns it by the path's
heading: a bias fixed in the robot's frame, as on a circle, is a constant
there), only while the ball is within INTEGRATION_BAND of its path, its
part bounded at MAX_INTEGRAL_CORRECTION (ball_reference_kernels.py;
ki_path 0 by default, 0.2 for the proposed controller on a small inflated
ball).  The robot's desired xy is
v_r_ref integrated (held within POSITION_LEASH of the trunk), its height the
support under the hips plus `body_height`, yaw from the path, and roll and
pitch from `reference.lean` (config.lean):

  * com (the default): zero.  The level trunk slides over its feet until
    its centre of mass is `lean` ahead of G; the feet, put under the hips,
    go along with it.
  * trunk: the trunk's vertical axis tilts onto the line from the feet to
    where the centre of mass must be,

        z_B = (lean_x, lean_y, h) / |(lean_x, lean_y, h)|,   h = body_height
                                                                + p_BCm_z

    (h: the centre of mass's height above the feet), that is, with lean
    split into its forward and left parts l_f, l_l in the path's yaw,

        pitch = atan(l_f / h),   roll = -atan(l_l / sqrt(l_f^2 + h^2)),

    and the foothold planner puts the feet under the hips along z_B
    (footstep_kernels.heuristic_footholds), body_height lean / h behind the
    trunk (the support height is taken there too).  The robot then leans
    over feet that stay round the ball's top, its legs in their stand pose
    relative to the trunk and its height above the support unchanged.  The
    lean itself, the centre of mass's target, is the same in both: only
    the CoM's offset from G puts the weight's torque on the ball (a steady
    tilt adds no angular-momentum rate), so the tilt is how the robot gets
    its CoM there instead of sliding the trunk over its feet, not a lean
    added to it; the xy loop (v_r_ref) still closes on the measured centre
    of mass.  The
    tilt's rate is not fed forward (wx, wy zero: exact for a steady lean
    turning with the yaw, as on a circle).  MPC and WBIC take the trunk's
    orientation reference from body_reference (mpc_horizon_kernels,
    wbic_kinematics_kernels).

Every output is computed once per control tick and held
(core/ticks.py), by one compiled call (ball_reference_kernels.py: at
500 Hz numpy's ~1 us per call on these 2- and 3-vectors was most of the
cost).

Parts (`parts`, scenario/controller.py PARTS), each one mechanism:
  * lean_feedforward: the lean in v_r_ref (off: v_r_ref = v_b_cmd
    - kp_v d - kd_v (...); f_ref and tau_b_ref unchanged);
  * relative_damping: kd_v on v_r - v_b (off: on v_r, the paper's form);
  * rocking_schedule: kd_v from relative_damping_gain's "rocking" (off:
    kd_velocity as it is);
  * acceleration_feedforward: the path's acceleration a in f_ref (M a) and
    in tau_b_ref (rho a, with the lean that a needs): off, a_ff = 0 in
    both, so that f_ref = -(rho / H) a_pd;
  * weight_torque: the term M g (d - lean) of tau_b_ref.
Without the last two, f_ref = -(rho / H) a_pd and tau_b_ref = z x rho a_pd:
the paper's two PD terms (with the sign that rolls the ball towards its
reference, and k_f = (rho / H) k_tau), which agree with each other for a
robot at its reference lean.  With weight_torque, tau_b_ref =
z x (M g d - H f_ref) whatever the robot's offset d: the pair agrees
for the robot where it is.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.ball_model import BallParameters
from drake_ballbot.control.reference import ball_reference_kernels as kernels
from drake_ballbot.control.reference.ball_reference_kernels import (  # noqa: F401
    FINITE_DIFFERENCE_STEP,
    MAX_ACCELERATION,
    MAX_CORRECTION,
    POSITION_LEASH,
    support_height,
)
from drake_ballbot.control.reference.paths import make_path
from drake_ballbot.control.robot_model import RobotState, com_offset_in_trunk
from drake_ballbot.core import robot
from drake_ballbot.core.layouts import BALL_STATE_SIZE, ROBOT_STATE_SIZE
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.core.ticks import counted, declare_staged_update, tick_time
from drake_ballbot.scenario.controller import REFERENCE_PARTS

ROBOT_MASS = robot.TOTAL_MASS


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
    Output ports (held, computed once per tick, core/ticks.py):
        body_reference (12): BodyReference for MPC, WBIC and footholds.
        ball_path (4): BallPath, the ball's reference point and velocity.
        force_reference (3): f_ref, total force on the robot (W).
        ball_torque_reference (3): tau_b_ref about the ground point (W).
    """

    def __init__(self, config, *, ball, body_height, period, start_xy=(0, 0),
                 start_yaw=0.0, waypoints=None, duration=600.0,
                 parts=None):
        super().__init__()
        self.config = config
        self.gains = config.gains
        self.ball = ball
        self.body_height = body_height
        parts = {} if parts is None else parts
        # Each part on unless `parts` says it is off.
        self.parts = {name: bool(parts.get(name, True))
                      for name in REFERENCE_PARTS}
        self.path = make_path(config, start_xy, start_yaw, waypoints,
                              duration=duration)
        self._period = period
        self._p_BCm = com_offset_in_trunk()
        self.rho = rolling_inertia(ball)
        schedule = (config.kd_velocity_schedule
                    if self.parts["rocking_schedule"] else "constant")
        self.kd_velocity = relative_damping_gain(
            config.gains.kd_velocity, self.rho, schedule)
        # H: the centre of mass above the ground point.
        # (the centre above the ground, the feet above the centre.)
        self.com_height = (ball.radius + ball.unloaded_radius + body_height
                           + self._p_BCm[2])
        self.lean_per_acceleration = (
            (self.rho + self.com_height * ROBOT_MASS) / (ROBOT_MASS * GRAVITY))
        self._settings = self._kernel_settings()
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._ball = self.DeclareVectorInputPort("ball_state",
                                                 BALL_STATE_SIZE)
        self._xy = self.DeclareDiscreteState(2)
        self._integral = self.DeclareDiscreteState(2)
        self._held = {name: self.DeclareDiscreteState(size) for name, size in
                      (("body_reference", 12), ("ball_path", 4),
                       ("force_reference", 3), ("ball_torque_reference", 3))}
        # Where each held vector sits in the kernel's output.
        indices = dict(self._held, xy=self._xy, integral=self._integral)
        self._outputs = [(indices[name], (start, end))
                         for name, start, end in kernels.OUTPUTS]
        declare_staged_update(self, period, "reference", self._update,
                              initialize=self._initialize)
        for name, index in self._held.items():
            self.DeclareStateOutputPort(name, index)

    def _kernel_settings(self):
        """The numbers of ball_reference_kernels.reference_tick (SETTINGS).
        """
        g = self.gains
        settings = dict(
            start_time=self.config.start_time,
            ramp_time=self.config.ramp_time, kp_path=g.kp_path,
            kd_path=g.kd_path, ki_path=g.ki_path, kp_torque=g.kp_torque,
            kd_torque=g.kd_torque,
            max_pd_acceleration=g.max_pd_acceleration,
            kp_velocity=g.kp_velocity, kd_velocity=self.kd_velocity,
            relative_damping=float(self.parts["relative_damping"]),
            lean_feedforward=float(self.parts["lean_feedforward"]),
            acceleration_feedforward=float(
                self.parts["acceleration_feedforward"]),
            weight_torque=float(self.parts["weight_torque"]), rho=self.rho,
            com_height=self.com_height,
            lean_per_acceleration=self.lean_per_acceleration,
            robot_mass=ROBOT_MASS, gravity=GRAVITY,
            body_height=self.body_height,
            unloaded_radius=self.ball.unloaded_radius,
            p_BCm_x=self._p_BCm[0], p_BCm_y=self._p_BCm[1],
            p_BCm_z=self._p_BCm[2],
            trunk_lean=float(self.config.lean == "trunk"),
            tilt_height=self.body_height + self._p_BCm[2],
            centre_height=self.ball.centre_height or 0.0)
        return np.array([settings[name] for name in kernels.SETTINGS],
                        dtype=float)

    def _initialize(self, context, discrete_state):
        state = RobotState.from_vector(self._robot.Eval(context))
        self._compute(context, discrete_state, state.p_WB[:2], np.zeros(2),
                      step=0.0)

    def _update(self, context, discrete_state):
        self._compute(context, discrete_state,
                      context.get_discrete_state(self._xy).value(),
                      context.get_discrete_state(self._integral).value(),
                      step=self._period)

    @counted
    def _compute(self, context, discrete_state, xy, integral, step):
        t = tick_time(context.get_time(), self._period)
        # The kernel evaluates the path up to t + FINITE_DIFFERENCE_STEP.
        self.path.cover(t + FINITE_DIFFERENCE_STEP)
        out = kernels.reference_tick(
            t, step, np.array(xy, dtype=float),
            np.array(integral, dtype=float), self._robot.Eval(context),
            self._ball.Eval(context), self.path.arrays(), self._settings)
        for index, (start, end) in self._outputs:
            discrete_state.set_value(index, out[start:end])
