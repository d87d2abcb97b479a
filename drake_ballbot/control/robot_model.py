"""What the controllers know about the robot: state unpacking, closed-form
foot kinematics, and a controller-side robot-only MultibodyPlant.

Drake's floating base uses v = [w_WB (3, expressed in W), v_WBo (3, in W),
joint rates (12)] and q = [quaternion wxyz, p_WBo, joint angles]; every
controller in this package works with those coordinates directly, so no
body-frame conversion happens anywhere.
"""

import dataclasses as dc
import functools
import math

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable

from drake_ballbot.core import robot

NQ = 19
NV = 18
ROBOT_STATE_SIZE = NQ + NV
BALL_STATE_SIZE = 13


def quaternion_to_rotation(wxyz):
    """R_WB from a (not necessarily unit) quaternion (w, x, y, z)."""
    # Scalar math: at this size numpy's per-call cost is all there is.
    w, x, y, z = (float(c) for c in wxyz)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / norm, x / norm, y / norm, z / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def rotation_to_rpy(R):
    """Roll, pitch, yaw (ZYX Euler) of R_WB."""
    pitch = math.asin(min(max(-float(R[2, 0]), -1.0), 1.0))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([roll, pitch, yaw])


def rpy_to_rotation(rpy):
    """R_WB = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p),
                              math.sin(p), math.cos(y), math.sin(y))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def rotation_z(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def cross(a, b):
    """a x b for 3-vectors (numpy's cross costs ~10x more at this size)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def cross_rows(a, b):
    """Row-wise a x b for arrays of 3-vectors (n x 3, or a 3-vector against
    n x 3), without numpy.cross's overhead at these sizes."""
    a, b = np.asarray(a), np.asarray(b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2,
                     a0 * b1 - a1 * b0], axis=-1)


def skew(v):
    """[v]x such that skew(v) @ u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


def skews(v):
    """[v]x of each 3-vector in v (..., 3), shape (..., 3, 3), in one
    product with the basis [e_c]x (each entry is +-1 times one component, so
    it equals skew's exactly)."""
    v = np.asarray(v, float)
    return (v @ _SKEW_BASIS).reshape(v.shape + (3,))


# [e_c]x for c = x, y, z, as rows of 9: v @ _SKEW_BASIS = [v]x, flattened.
_SKEW_BASIS = np.array([skew(e) for e in np.eye(3)]).reshape(3, 9)


_RECENT_STATES = {}
_RECENT_STATES_SIZE = 8


class RobotState:
    """The robot's state unpacked into named, world-frame quantities.

    Attributes: q (19) and v (18) in Drake's order, R_WB, rpy (roll, pitch,
    yaw), p_WB (trunk origin), w_WB and v_WB (in W), q_joints, v_joints (12
    each); p_WF and v_WF (4x3 foot points and their velocities) are computed
    on first use.
    """

    def __init__(self, x):
        x = np.asarray(x)
        self.q, self.v = x[:NQ], x[NQ:]
        self.R_WB = quaternion_to_rotation(self.q[:4])
        self.rpy = rotation_to_rpy(self.R_WB)
        self.p_WB = self.q[4:7]
        self.w_WB, self.v_WB = self.v[:3], self.v[3:6]
        self.q_joints, self.v_joints = self.q[7:], self.v[6:]

    @classmethod
    def from_vector(cls, x):
        """The RobotState of x.  Several systems unpack the same state in a
        control tick, so recent ones are memoized (treat them as
        read-only)."""
        x = np.array(x, dtype=float, copy=True)
        key = x.tobytes()
        state = _RECENT_STATES.get(key)
        if state is None:
            state = cls(x)
            if len(_RECENT_STATES) >= _RECENT_STATES_SIZE:
                _RECENT_STATES.pop(next(iter(_RECENT_STATES)))
            _RECENT_STATES[key] = state
        return state

    @functools.cached_property
    def _feet(self):
        p_leg, J = robot.legs_forward_kinematics(self.q_joints)
        p_BF_W = (robot.p_BA + p_leg) @ self.R_WB.T
        v_leg = np.einsum("kij,kj->ki", J, self.v_joints.reshape(4, 3))
        v_WF = (self.v_WB + cross_rows(self.w_WB, p_BF_W)
                + v_leg @ self.R_WB.T)
        return self.p_WB + p_BF_W, v_WF

    @property
    def p_WF(self):
        return self._feet[0]

    @property
    def v_WF(self):
        return self._feet[1]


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
    terms and the feet's Jacobians (or `dynamics(x)` for the first two).
    """

    def __init__(self):
        self.plant = MultibodyPlant(time_step=0.0)
        self.instance = robot.add_mini_cheetah(self.plant)
        self.plant.Finalize()
        robot.check_state_layout(self.plant, self.instance)
        self.context = self.plant.CreateDefaultContext()
        self.world = self.plant.world_frame()
        self.foot_frames = [
            self.plant.GetBodyByName(f"{leg}_foot").body_frame()
            for leg in robot.LEGS]
        # Selection of actuated rows (generalized velocities of the joints).
        self.B = self.plant.MakeActuationMatrix()
        self.total_mass = self.plant.CalcTotalMass(self.context)
        self._zero = np.zeros(3)

    def update(self, q, v):
        self.plant.SetPositionsAndVelocities(self.context,
                                             np.concatenate([q, v]))

    def dynamics(self, x):
        """(M, nle) at the robot's plant state x = [q, v] (37), in one state
        update: the mass matrix and C(q, v) v - tau_g(q)."""
        self.plant.SetPositionsAndVelocities(self.context, x)
        return self.mass_matrix(), self.nonlinear_terms()

    def mass_matrix(self):
        return self.plant.CalcMassMatrix(self.context)

    def nonlinear_terms(self):
        """C(q, v) v - tau_g(q): with it, M vdot + nle = B u + J^T f."""
        return (self.plant.CalcBiasTerm(self.context)
                - self.plant.CalcGravityGeneralizedForces(self.context))

    def foot_positions(self):
        """p_WF of the four foot points (4x3)."""
        return np.array([
            self.plant.CalcPointsPositions(self.context, frame, self._zero,
                                           self.world)[:, 0]
            for frame in self.foot_frames])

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


def com_offset_in_trunk(q_joints=None):
    """p_BCm: the whole robot's centre of mass in the trunk frame at a pose
    (the stand pose by default)."""
    model = RobotModel()
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = (np.tile(robot.STAND_JOINT_ANGLES, 4) if q_joints is None
             else q_joints)
    model.update(q, np.zeros(18))
    return model.plant.CalcCenterOfMassPositionInWorld(model.context)
