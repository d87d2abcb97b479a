"""StateEstimator: the robot's and the ball's state from the sensors, behind
the same `robot_state` / `ball_state` layout the controller reads from the
plant.

Every controller tick (just before it, see noise.SAMPLE_LEAD):
  1. orientation and angular velocity from the IMU (orientation_filter.py;
     with estimation.tilt_reference motion, a soft ball's default, its
     tilt is corrected by the accelerometer less the trunk filter's
     acceleration at the previous tick);
  2. the trunk's position and velocity from MIT's stance-foot Kalman
     filter, the stance feet carried by the ball's rolling surface, with
     the ball's centre and velocity in the same filter, measured by the
     tracker's frames and by the stance legs (trunk_filter.py); the ball's
     spin from rolling and, about the vertical, from the frames'
     orientations (ball_filter.py);
  3. joint angles and rates straight from the encoders.
Contact is the gait's schedule (no contact sensing, as MIT).

At the start the estimator knows what an operator would: the heading it is
placed at (yaw is measured from there, as MIT zeroes yaw at start) and the
ball's nominal place; roll and pitch come from the accelerometer, and the
trunk is first put with its feet centred on the ball, however far off it
really stands: the feet on the sphere pull it to where it is.  On a soft
ball the stance feet stand sunk into it by the schedule's share of the
weight (sinkage.py), from the start (the robot starts standing in its
dimples).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.core import robot
from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_QUATERNION,
    BALL_SPIN,
    BALL_STATE_SIZE,
    BALL_VELOCITY,
    FRAME_POSITION,
    FRAME_QUATERNION,
    FRAME_SIZE,
    FRAME_STAMP,
    FRAME_VALID,
    IMU_ACCEL,
    IMU_GYRO,
    IMU_SIZE,
    ROBOT_STATE_SIZE,
    X_ANGULAR,
    X_JOINTS,
    X_JOINT_RATES,
    X_LINEAR,
    X_POSITION,
    X_QUATERNION,
)
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.core.rotations import (
    quaternion_to_rotation,
    rotation_to_quaternion,
    skew,
)
from drake_ballbot.core.ticks import SAMPLE_LEAD
from drake_ballbot.estimation.ball_filter import (
    N_STATE as SPIN_STATE_SIZE,
    SpinState,
    new_frame,
    spin_step,
)
from drake_ballbot.estimation.orientation_filter import (
    motion_tilt_correction,
    orientation_step,
    tilt_from_accelerometer,
)
from drake_ballbot.estimation.sinkage import sinkage_step
from drake_ballbot.estimation.trunk_filter import (
    NX_TRUNK,
    P_B,
    P_C,
    V_B,
    V_C,
    Support,
    TrunkNoise,
    ball_spin,
    heading_axis,
    initial_covariance,
    stance_trust,
    state_size,
    tracker_update,
    trunk_step,
)

GRAVITY_W = np.array([0.0, 0.0, -GRAVITY])
BALL_POSITION_VARIANCE0 = 1e-4   # m^2: the ball's nominal place, +- 1 cm
BALL_VELOCITY_VARIANCE0 = 1e-4   # (m/s)^2: at rest
# The ball's spin about the vertical changes only under the feet's yaw
# torque: a slow rate (angular acceleration spectral density, rad^2/s^3).
SPIN_PROCESS_NOISE = 0.01


def feet_relative(R_WB, q_joints, v_joints, w_WB):
    """Feet relative to the trunk origin, r = R_WB p_BF (4 x 3, W), and
    their rates w x r + R_WB J qdot, from the joint readings."""
    p_leg, J = robot.legs_forward_kinematics(q_joints)
    r_WF = (robot.p_BA + p_leg) @ R_WB.T
    v_leg = (J @ np.asarray(v_joints).reshape(4, 3, 1))[:, :, 0]
    return r_WF, r_WF @ skew(w_WB).T + v_leg @ R_WB.T


def shank_angular_velocity(R_WB, q_joints, v_joints, w_WB):
    """Each shank's (and foot sphere's) angular velocity in W (4 x 3): the
    ab/ad turns about the trunk's x, hip and knee about -y of the ab/ad
    link."""
    q = np.asarray(q_joints).reshape(4, 3)
    v = np.asarray(v_joints).reshape(4, 3)
    c, s = np.cos(q[:, 0]), np.sin(q[:, 0])
    w_B = np.column_stack([v[:, 0], -(v[:, 1] + v[:, 2]) * c,
                           -(v[:, 1] + v[:, 2]) * s])
    return w_WB + w_B @ R_WB.T


class StateEstimator(LeafSystem):
    """Estimates the robot's (and the ball's) state from the sensors.

    Input ports:
        imu (6): ImuSensor's [w_B, f_B].
        joints (24): JointEncoders' [q_joints, v_joints].
        ball_measurement (9): BallSensor's newest frame (with a ball only).
    Output ports:
        robot_state (37): the estimate, in the plant's layout (quaternion
            wxyz, p_WB, joints; w_WB, v_WB in W, joint rates).
        ball_state (13): the ball's estimate, in the plant's layout (with a
            ball only); its orientation is the last frame's (the
            controller does not use it).

    Args:
        config: the scenario's `estimation` section.
        period: the controller's tick (s).
        gait: the controller's Gait (None: every foot always in stance).
        ball_radius: the ball's radius (None: flat ground); on a soft
            ball its unloaded radius R.
        sinkage: a soft ball's FootSinkage (None: rigid).
        ball_position_variance, ball_orientation_variance: the tracker's
            noise variances (from `sensors.ball`), for the ball filter.
        initial_yaw: the heading the robot starts at.
        guess_robot_state, guess_ball_state: the estimate before the first
            readings (what the controller's initialization sees).
        start_xy: on flat ground, where the robot starts (the frame's
            origin; position is not observable there).
    """

    def __init__(self, config, *, period, gait=None, ball_radius=None,
                 sinkage=None, ball_position_variance=1e-6,
                 ball_orientation_variance=1e-5,
                 initial_yaw=0.0, guess_robot_state, guess_ball_state=None,
                 start_xy=(0.0, 0.0)):
        super().__init__()
        self.config = config
        self.period = period
        self.gait = gait
        self.ball_radius = ball_radius
        self.sinkage = sinkage
        self.noise = TrunkNoise(
            process_ball=config.ball_process_noise**2,
            tracker=max(ball_position_variance, 1e-10))
        self._orientation_variance = max(ball_orientation_variance, 1e-10)
        has_ball = ball_radius is not None
        # On a soft ball the feet's creep is in the state too.
        self.nx = state_size(Support(robot.FOOT_RADIUS, has_ball=has_ball),
                             creep=sinkage is not None)
        self._yaw0 = initial_yaw
        self._start_xy = np.asarray(start_xy, float)
        self._imu = self.DeclareVectorInputPort("imu", IMU_SIZE)
        self._joints = self.DeclareVectorInputPort("joints", 24)
        self._frame = (self.DeclareVectorInputPort("ball_measurement",
                                                   FRAME_SIZE)
                       if has_ball else None)
        guess_robot_state = np.asarray(guess_robot_state, float)
        self._robot = self.DeclareDiscreteState(guess_robot_state)
        self._ball = (self.DeclareDiscreteState(np.asarray(
            guess_ball_state, float)) if has_ball else None)
        # [R_WB (9), gyro bias (3), time of the last step (1), the tilt
        # error for the next step (3, with estimation.tilt_reference
        # motion)].
        self._orientation = self.DeclareDiscreteState(16)
        self._trunk = self.DeclareDiscreteState(self.nx * (1 + self.nx))
        self._spin = (self.DeclareDiscreteState(SPIN_STATE_SIZE)
                      if has_ball else None)
        self._depth = (self.DeclareDiscreteState(4) if sinkage is not None
                       else None)
        self._guess_ball = (np.asarray(guess_ball_state, float) if has_ball
                            else None)
        self.DeclareInitializationDiscreteUpdateEvent(self._initialize)
        self.DeclarePeriodicDiscreteUpdateEvent(period, period - SAMPLE_LEAD,
                                                self._step)
        self.DeclareStateOutputPort("robot_state", self._robot)
        if has_ball:
            self.DeclareStateOutputPort("ball_state", self._ball)

    # ---------------------------------------------------------------
    def contact_and_trust(self, t):
        """Scheduled contact and the filter's trust in each leg at t."""
        gait = self.gait
        if gait is None or t < gait.start:
            return np.ones(4), np.ones(4)
        in_stance, phase = gait.schedule(t)
        contact = in_stance.astype(float)
        trust = stance_trust(contact, phase)
        # A leg that never swings is always trusted.
        trust = np.where(np.asarray(gait.durations) >= 1.0, 1.0, trust)
        return contact, trust

    def _support(self, spin, depth=None, sink_rate=None, R_WB=None):
        if spin is None:
            return Support(foot_radius=robot.FOOT_RADIUS)
        return Support(foot_radius=robot.FOOT_RADIUS, has_ball=True,
                       radius=self.ball_radius, w_z=spin.w_z,
                       moving=self.config.moving_support, depth=depth,
                       sink_rate=sink_rate,
                       creep_axis=(heading_axis(R_WB) if self.sinkage
                                   is not None else None),
                       contact_fraction=(self.sinkage.contact_fraction
                                         if self.sinkage else 0.0))

    def _initial_depth(self):
        """The feet's depth in the ball at the start (4; 0 on a rigid
        ball)."""
        if self.sinkage is None:
            return np.zeros(4)
        return np.full(4, self.sinkage.initial_depth)

    def _read_frame(self, context):
        frame = self._frame.Eval(context)
        return (frame[FRAME_VALID] > 0, frame[FRAME_STAMP],
                frame[FRAME_POSITION],
                quaternion_to_rotation(frame[FRAME_QUATERNION])
                if frame[FRAME_VALID] > 0 else np.eye(3))

    def _initialize(self, context, discrete_state):
        t = context.get_time()
        imu = self._imu.Eval(context)
        joints = self._joints.Eval(context)
        R_WB = tilt_from_accelerometer(imu[IMU_ACCEL], self._yaw0)
        r_WF, _ = feet_relative(R_WB, joints[:12], joints[12:], np.zeros(3))
        P = initial_covariance(self.noise, self.nx)
        spin = None
        if self._spin is not None:
            spin = SpinState.initial()
            frame = self._read_frame(context)
            p_WC = (frame[2] if new_frame(spin, frame)
                    else self._guess_ball[BALL_POSITION])
            spin = spin_step(spin, dt=0.0, t=t, frame=frame,
                             process_noise=self._spin_process_noise(),
                             orientation_variance=self._orientation_variance)
            # Feet centred on the ball, each on its sphere (less its
            # dimple).
            p_WB = p_WC - r_WF.mean(axis=0)
            reach = (self.ball_radius + robot.FOOT_RADIUS
                     - self._initial_depth())
            d_sq = np.sum((p_WB[:2] + r_WF[:, :2] - p_WC[:2])**2, axis=1)
            z_feet = p_WC[2] + np.sqrt(np.maximum(reach**2 - d_sq, 0.0))
            p_WB[2] = np.mean(z_feet - r_WF[:, 2])
            # The ball at rest, the feet not creeping.
            ball_part = np.zeros(self.nx - NX_TRUNK)
            ball_part[:3] = p_WC
            P[P_C, P_C] = np.eye(3) * BALL_POSITION_VARIANCE0
            P[V_C, V_C] = np.eye(3) * BALL_VELOCITY_VARIANCE0
        else:
            p_WB = np.array([*self._start_xy,
                             robot.FOOT_RADIUS - r_WF[:, 2].mean()])
            ball_part = np.zeros(0)
        x = np.concatenate([p_WB, np.zeros(3), (p_WB + r_WF).ravel(),
                            ball_part])
        self._store(discrete_state, t, R_WB, np.zeros(3), x, P, spin,
                    joints, np.zeros(3), np.zeros(3))
        if self._depth is not None:
            discrete_state.set_value(self._depth, self._initial_depth())

    @staticmethod
    def _spin_process_noise():
        return SPIN_PROCESS_NOISE

    def _step(self, context, discrete_state):
        t = context.get_time()
        orientation = context.get_discrete_state(self._orientation).value()
        R_WB = orientation[:9].reshape(3, 3)
        bias = orientation[9:12]
        dt = t - orientation[12]
        imu = self._imu.Eval(context)
        joints = self._joints.Eval(context)
        cfg = self.config
        motion_tilt = cfg.tilt_reference == "motion"
        R_WB, bias, w_B = orientation_step(
            R_WB, bias, imu[IMU_GYRO], imu[IMU_ACCEL], dt,
            tilt_gain=cfg.tilt_gain, bias_gain=cfg.gyro_bias_gain,
            correction=orientation[13:16] if motion_tilt else None)
        w_WB = R_WB @ w_B
        a_W = R_WB @ imu[IMU_ACCEL] + GRAVITY_W

        spin = frame = None
        fresh = False
        if self._spin is not None:
            spin = SpinState(context.get_discrete_state(self._spin).value())
            frame = self._read_frame(context)
            fresh = new_frame(spin, frame)
            spin = spin_step(spin, dt=dt, t=t, frame=frame,
                             process_noise=self._spin_process_noise(),
                             orientation_variance=self._orientation_variance)

        r_WF, rdot_WF = feet_relative(R_WB, joints[:12], joints[12:], w_WB)
        contact, trust = self.contact_and_trust(t + SAMPLE_LEAD)
        depth = sink_rate = None
        if self._depth is not None:
            depth, sink_rate = sinkage_step(
                self.sinkage, context.get_discrete_state(self._depth).value(),
                contact, dt)
            discrete_state.set_value(self._depth, depth)
        n = self.nx
        trunk = context.get_discrete_state(self._trunk).value()
        x, P = trunk_step(trunk[:n], trunk[n:].reshape(n, n), dt=dt,
                          a_W=a_W, r_WF=r_WF, rdot_WF=rdot_WF,
                          contact=contact, trust=trust,
                          support=self._support(spin, depth, sink_rate,
                                                R_WB),
                          w_WS=shank_angular_velocity(
                              R_WB, joints[:12], joints[12:], w_WB),
                          noise=self.noise)
        if fresh:
            x, P = tracker_update(x, P, frame[2], max(t - frame[1], 0.0),
                                  self.noise)
        tilt = np.zeros(3)
        if motion_tilt and dt > 0.0:
            # The trunk's acceleration is its velocity estimate's rate.
            tilt = motion_tilt_correction(R_WB, imu[IMU_ACCEL],
                                          (x[V_B] - trunk[V_B]) / dt)
        self._store(discrete_state, t, R_WB, bias, x, P, spin, joints, w_WB,
                    tilt)

    def _store(self, discrete_state, t, R_WB, bias, x, P, spin, joints,
               w_WB, tilt):
        discrete_state.set_value(self._orientation, np.concatenate(
            [R_WB.ravel(), bias, [t], tilt]))
        discrete_state.set_value(self._trunk, np.concatenate(
            [x, P.ravel()]))
        robot_state = np.zeros(ROBOT_STATE_SIZE)
        robot_state[X_QUATERNION] = rotation_to_quaternion(R_WB)
        robot_state[X_POSITION] = x[P_B]
        robot_state[X_JOINTS] = joints[:12]
        robot_state[X_ANGULAR] = w_WB
        robot_state[X_LINEAR] = x[V_B]
        robot_state[X_JOINT_RATES] = joints[12:]
        discrete_state.set_value(self._robot, robot_state)
        if spin is not None:
            discrete_state.set_value(self._spin, spin.vector())
            ball_state = np.zeros(BALL_STATE_SIZE)
            ball_state[BALL_QUATERNION] = rotation_to_quaternion(spin.last_R)
            ball_state[BALL_POSITION] = x[P_C]
            ball_state[BALL_SPIN] = ball_spin(x[P_C], x[V_C], spin.w_z)
            ball_state[BALL_VELOCITY] = x[V_C]
            discrete_state.set_value(self._ball, ball_state)
