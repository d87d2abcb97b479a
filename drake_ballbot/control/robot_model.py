"""What the controllers know about the robot: state unpacking, closed-form
foot kinematics, and a controller-side robot-only MultibodyPlant.

Drake's floating base uses v = [w_WB (3, expressed in W), v_WBo (3, in W),
joint rates (12)] and q = [quaternion wxyz, p_WBo, joint angles]; every
controller in this package works with those coordinates directly, so no
body-frame conversion happens anywhere (design note 6).
"""

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_ballbot import robot

NQ = 19
NV = 18
ROBOT_STATE_SIZE = NQ + NV
BALL_STATE_SIZE = 13


def quaternion_to_rotation(wxyz):
    """R_WB from a (not necessarily unit) quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(wxyz) / np.linalg.norm(wxyz)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotation_to_rpy(R):
    """Roll, pitch, yaw (ZYX Euler) of R_WB."""
    pitch = np.arcsin(np.clip(-R[2, 0], -1.0, 1.0))
    roll = np.arctan2(R[2, 1], R[2, 2])
    yaw = np.arctan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def rpy_to_rotation(rpy):
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (np.cos(r), np.sin(r), np.cos(p), np.sin(p),
                              np.cos(y), np.sin(y))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def rotation_z(yaw):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(v):
    """[v]x such that skew(v) @ u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


@dc.dataclass
class RobotState:
    """The robot's state unpacked into named, world-frame quantities."""
    q: np.ndarray          # 19, Drake order
    v: np.ndarray          # 18, Drake order
    R_WB: np.ndarray       # 3x3
    rpy: np.ndarray        # roll, pitch, yaw
    p_WB: np.ndarray       # trunk origin
    w_WB: np.ndarray       # angular velocity, in W
    v_WB: np.ndarray       # trunk origin velocity, in W
    q_joints: np.ndarray   # 12
    v_joints: np.ndarray   # 12
    p_WF: np.ndarray       # 4x3 foot points
    v_WF: np.ndarray       # 4x3 foot point velocities

    @classmethod
    def from_vector(cls, x):
        x = np.asarray(x)
        q, v = x[:NQ], x[NQ:]
        R_WB = quaternion_to_rotation(q[:4])
        p_WB = q[4:7]
        w_WB, v_WB = v[:3], v[3:6]
        q_joints, v_joints = q[7:], v[6:]
        p_WF = np.empty((4, 3))
        v_WF = np.empty((4, 3))
        for i in range(4):
            q_leg = q_joints[3 * i:3 * i + 3]
            p_BF = robot.p_BA[i] + robot.leg_forward_kinematics(q_leg, i)
            p_BF_W = R_WB @ p_BF
            p_WF[i] = p_WB + p_BF_W
            v_WF[i] = (v_WB + np.cross(w_WB, p_BF_W) + R_WB
                       @ robot.leg_jacobian(q_leg, i)
                       @ v_joints[3 * i:3 * i + 3])
        return cls(q=q, v=v, R_WB=R_WB, rpy=rotation_to_rpy(R_WB), p_WB=p_WB,
                   w_WB=w_WB, v_WB=v_WB, q_joints=q_joints,
                   v_joints=v_joints, p_WF=p_WF, v_WF=v_WF)


@dc.dataclass
class BallState:
    """The ball's centre position and velocity and its angular velocity."""
    p_WC: np.ndarray   # centre
    v_WC: np.ndarray
    w_WC: np.ndarray

    @classmethod
    def from_vector(cls, x):
        x = np.asarray(x)
        return cls(p_WC=x[4:7].copy(), v_WC=x[10:13].copy(),
                   w_WC=x[7:10].copy())


class RobotModel:
    """A robot-only continuous MultibodyPlant with its own context.

    Call `update(q, v)` once per control tick, then ask for the dynamics
    terms and the feet's Jacobians.
    """

    def __init__(self):
        self.plant = MultibodyPlant(time_step=0.0)
        self.instance = robot.add_mini_cheetah(self.plant)
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self.world = self.plant.world_frame()
        self.foot_frames = [self.plant.GetBodyByName(f"{leg}_foot").body_frame()
                            for leg in robot.LEGS]
        self.trunk_frame = self.plant.GetBodyByName("body").body_frame()
        # Selection of actuated rows (generalized velocities of the joints).
        self.B = self.plant.MakeActuationMatrix()
        self.joint_velocity_start = 6
        self.total_mass = self.plant.CalcTotalMass(self.context)
        self._zero = np.zeros(3)

    def update(self, q, v):
        self.plant.SetPositions(self.context, q)
        self.plant.SetVelocities(self.context, v)

    def mass_matrix(self):
        return self.plant.CalcMassMatrix(self.context)

    def nonlinear_terms(self):
        """C(q, v) v - tau_g(q): with it, M vdot + nle = B u + J^T f."""
        return (self.plant.CalcBiasTerm(self.context)
                - self.plant.CalcGravityGeneralizedForces(self.context))

    def foot_jacobian(self, leg):
        """J_v of foot point `leg` (3 x 18), velocity in W."""
        return self.plant.CalcJacobianTranslationalVelocity(
            self.context, JacobianWrtVariable.kV, self.foot_frames[leg],
            self._zero, self.world, self.world)

    def foot_bias_acceleration(self, leg):
        """Jdot v of foot point `leg` (3,), in W."""
        return self.plant.CalcBiasTranslationalAcceleration(
            self.context, JacobianWrtVariable.kV, self.foot_frames[leg],
            self._zero, self.world, self.world).ravel()
