"""A cheap synthetic trajectory for the estimator tests: a level trunk
riding a ball that rolls at constant velocity, trotting with its stance
feet on the ball: each foot sphere rolls without slip on the ball's
surface as its shank turns (integrated every millisecond), its swing feet move
back to where they land.  `TrajectorySource` plays it through the ports the
sensors read from the plant."""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.control.feet.gait import Gait
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import skew

from oracles.robot import leg_jacobian

RADIUS = 1.0
SPEED = 0.3          # ball centre, along world x (m/s)
STANCE_HEIGHT = 0.28
SWING_HEIGHT = 0.05
STEP = 0.001         # s, the stance feet's integration step


def _rotation_y(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _shank_map(q_leg):
    """A with w_shank = A qdot (level trunk, W = B)."""
    c, s = np.cos(q_leg[0]), np.sin(q_leg[0])
    return np.column_stack([[1.0, 0.0, 0.0], [0.0, -c, -s], [0.0, -c, -s]])


class RollingTrot:
    """The trajectory as a function of time."""

    def __init__(self, speed=SPEED, radius=RADIUS, cycle=0.26,
                 ):
        self.speed = speed
        self.radius = radius
        self.gait = Gait.named("trot", cycle=cycle, start=0.0)
        self.w_WC = np.array([0.0, speed / radius, 0.0])
        reach = radius + robot.FOOT_RADIUS
        d_sq = np.sum(robot.p_BF_nominal_xy**2, axis=1)
        foot_z = radius + np.sqrt(reach**2 - d_sq)
        self.height = foot_z.mean() + STANCE_HEIGHT
        # Feet relative to the ball centre at mid-stance, on the sphere.
        self._mid = np.column_stack([robot.p_BF_nominal_xy,
                                     foot_z - radius])
        self._stances = {}

    def p_WC(self, t):
        return np.array([self.speed * t, 0.0, self.radius])

    def p_WB(self, t):
        return self.p_WC(t) + [0.0, 0.0, self.height - self.radius]

    def _stance_window(self, i, t):
        """(touch-down, lift-off) of leg i's stance or swing around t."""
        g = self.gait
        phi = np.mod((t - g.start) / g.cycle - g.offsets[i], 1.0)
        start = t - phi * g.cycle
        return start, start + g.stance_time[i], phi * g.cycle < (
            g.stance_time[i])

    def _touchdown_point(self, i, t_touchdown):
        """Where leg i lands: the mid-stance point turned back with the
        ball by half a stance."""
        half = 0.5 * self.gait.stance_time[i]
        return self.p_WC(t_touchdown) + _rotation_y(
            -self.w_WC[1] * half) @ self._mid[i]

    def _foot_velocity(self, i, t, p_WF):
        """v_F of a stance foot sphere rolling on the ball: the ball's
        surface under it plus (w_shank - w_b) x (r_foot n), w_shank from
        the joint rates that this v_F itself asks for (solved)."""
        p_WC = self.p_WC(t)
        n = (p_WF - p_WC) / np.linalg.norm(p_WF - p_WC)
        v_WC = np.array([self.speed, 0.0, 0.0])
        v_WB = v_WC
        q_leg = robot.leg_inverse_kinematics(p_WF - self.p_WB(t)
                                             - robot.p_BA[i], i)
        M = _shank_map(q_leg) @ np.linalg.inv(leg_jacobian(q_leg, i))
        rn = robot.FOOT_RADIUS * n
        # v = v_C + w_b x (R n) - w_b x rn + (M (v - v_B)) x rn
        rhs = (v_WC + np.cross(self.w_WC, self.radius * n)
               - np.cross(self.w_WC, rn) + skew(rn) @ M @ v_WB)
        return np.linalg.solve(np.eye(3) + skew(rn) @ M, rhs)

    def _stance(self, i, t_touchdown):
        """Leg i's stance from t_touchdown: foot positions every STEP
        (forward Euler of the rolling velocity; between two, the foot moves
        at the constant slope, so positions and velocities agree)."""
        key = (i, round(t_touchdown / STEP))
        if key not in self._stances:
            n = int(round(self.gait.stance_time[i] / STEP)) + 1
            p = np.zeros((n + 1, 3))
            p[0] = self._touchdown_point(i, t_touchdown)
            for k in range(n):
                p[k + 1] = p[k] + STEP * self._foot_velocity(
                    i, t_touchdown + k * STEP, p[k])
            self._stances[key] = p
        return self._stances[key]

    def _stance_foot(self, i, t_touchdown, t):
        path = self._stance(i, t_touchdown)
        k = min(int(np.floor((t - t_touchdown) / STEP)), len(path) - 2)
        slope = (path[k + 1] - path[k]) / STEP
        return path[k] + slope * (t - t_touchdown - k * STEP), slope

    def feet(self, t):
        """p_WF and v_WF (4 x 3) at time t."""
        g = self.gait
        p = np.zeros((4, 3))
        v = np.zeros((4, 3))
        for i in range(4):
            start, lift, stance = self._stance_window(i, t)
            if stance:
                p[i], v[i] = self._stance_foot(i, start, t)
                continue
            # Swing, in the trunk frame, from lift-off to next touch-down.
            t_land = start + g.cycle
            a = self._stance(i, start)[-1] - self.p_WB(lift)
            b = self._touchdown_point(i, t_land) - self.p_WB(t_land)
            s = (t - lift) / (t_land - lift)
            ds = 1.0 / (t_land - lift)
            blend = (1.0 - np.cos(np.pi * s)) / 2.0
            dblend = np.pi * np.sin(np.pi * s) / 2.0 * ds
            lift_z = np.array([0.0, 0.0, SWING_HEIGHT * np.sin(np.pi * s)])
            dlift = np.array([0.0, 0.0, SWING_HEIGHT * np.pi
                              * np.cos(np.pi * s) * ds])
            p[i] = self.p_WB(t) + a + (b - a) * blend + lift_z
            v[i] = [self.speed, 0.0, 0.0] + (b - a) * dblend + dlift
        return p, v

    def robot_state(self, t):
        p_WF, v_WF = self.feet(t)
        p_WB = self.p_WB(t)
        v_WB = np.array([self.speed, 0.0, 0.0])
        q_joints = robot.stance_joint_angles(p_WF - p_WB)
        v_joints = np.concatenate([
            np.linalg.solve(leg_jacobian(q_joints[3 * i:3 * i + 3], i),
                            v_WF[i] - v_WB) for i in range(4)])
        x = np.zeros(37)
        x[0] = 1.0
        x[4:7] = p_WB
        x[7:19] = q_joints
        x[22:25] = v_WB
        x[25:] = v_joints
        return x

    def ball_state(self, t):
        x = np.zeros(13)
        angle = self.w_WC[1] * t
        x[:4] = [np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0]
        x[4:7] = self.p_WC(t)
        x[7:10] = self.w_WC
        x[10:13] = [self.speed, 0.0, 0.0]
        return x


class TrajectorySource(LeafSystem):
    """Output ports: robot_state (37), generalized_acceleration (18, zero:
    the trunk does not accelerate), ball_state (13)."""

    def __init__(self, trajectory):
        super().__init__()
        self.trajectory = trajectory
        self.DeclareVectorOutputPort("robot_state", 37, self._robot)
        self.DeclareVectorOutputPort("generalized_acceleration", 18,
                                     lambda c, o: o.SetZero())
        self.DeclareVectorOutputPort("ball_state", 13, self._ball)

    def _robot(self, context, output: BasicVector):
        output.SetFromVector(self.trajectory.robot_state(context.get_time()))

    def _ball(self, context, output: BasicVector):
        output.SetFromVector(self.trajectory.ball_state(context.get_time()))


def run_estimator(trajectory, *, duration=2.0, moving_support=True, seed=0,
                  sensors=None, dropout_rate=0.0, period=0.002):
    """Plays `trajectory` through the sensors into a StateEstimator;
    returns (times, true robot states, estimates, true ball, ball
    estimates), one row per controller tick."""
    import dataclasses as dc

    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    from drake_ballbot.world.sensors.ball_sensor import BallSensor
    from drake_ballbot.world.sensors.encoders import JointEncoders
    from drake_ballbot.estimation.estimator import StateEstimator
    from drake_ballbot.world.sensors.imu import ImuSensor
    from drake_ballbot.scenario import EstimationConfig, SensorsConfig

    sensors = sensors or SensorsConfig()
    config = dc.replace(EstimationConfig(kind="estimator"),
                        moving_support=moving_support)
    builder = DiagramBuilder()
    source = builder.AddSystem(TrajectorySource(trajectory))
    imu = builder.AddSystem(ImuSensor(sensors.imu, period=period, seed=seed))
    joints = builder.AddSystem(JointEncoders(sensors.joints, period=period,
                                             seed=seed))
    tracker = builder.AddSystem(BallSensor(sensors.ball,
                                           dropout_rate=dropout_rate,
                                           seed=seed))
    guess = trajectory.robot_state(0.0)
    guess[22:25] = 0.0   # the estimator does not know the robot moves
    ball_guess = trajectory.ball_state(0.0)
    estimator = builder.AddSystem(StateEstimator(
        config, period=period, gait=trajectory.gait,
        ball_radius=trajectory.radius,
        ball_position_variance=sensors.ball.position_noise**2,
        ball_orientation_variance=sensors.ball.orientation_noise**2,
        guess_robot_state=guess, guess_ball_state=ball_guess))
    builder.Connect(source.GetOutputPort("robot_state"),
                    imu.GetInputPort("robot_state"))
    builder.Connect(source.GetOutputPort("generalized_acceleration"),
                    imu.GetInputPort("generalized_acceleration"))
    builder.Connect(source.GetOutputPort("robot_state"),
                    joints.GetInputPort("robot_state"))
    builder.Connect(source.GetOutputPort("ball_state"),
                    tracker.GetInputPort("ball_state"))
    builder.Connect(imu.get_output_port(), estimator.GetInputPort("imu"))
    builder.Connect(joints.get_output_port(),
                    estimator.GetInputPort("joints"))
    builder.Connect(tracker.get_output_port(),
                    estimator.GetInputPort("ball_measurement"))
    logs = [LogVectorOutput(port, builder, period) for port in (
        source.GetOutputPort("robot_state"),
        estimator.GetOutputPort("robot_state"),
        source.GetOutputPort("ball_state"),
        estimator.GetOutputPort("ball_state"))]
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(duration)
    context = simulator.get_context()
    data = [log.FindLog(context) for log in logs]
    return (data[0].sample_times(), *[d.data().T for d in data])
