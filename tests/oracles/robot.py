"""The robot's kinematics and the controller-side model's references:
Drake's foot positions, Jacobians and bias accelerations, and the leg
Jacobian and joint velocities in closed form (numpy)."""

import dataclasses as dc
import math

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_ballbot.control import robot_model
from drake_ballbot.core.layouts import BALL_POSITION, BALL_SPIN, BALL_VELOCITY
from drake_ballbot.core.robot import (
    ABAD_LINK_LENGTH,
    HIP_LINK_LENGTH,
    KNEE_LINK_LENGTH,
    KNEE_LINK_Y_OFFSET,
    SIDE_SIGN,
    _leg_kinematics,
)
from drake_ballbot.core.rotations import skew


def leg_jacobian(q_leg, leg):
    """d(foot point in leg frame)/d(q_leg), 3x3."""
    _, J = _leg_kinematics(np.asarray(q_leg, float).reshape(1, 3),
                           SIDE_SIGN[leg:leg + 1])
    return J[0]


def legs_joint_velocities(q, v_legs):
    """Joint velocities (4 x 3) moving each foot at v_legs (4 x 3, leg
    frames) at joint angles q (4 x 3), and where that is solvable (the leg
    Jacobian's determinant, reach * l2 l3 sin q3 in size, above 1e-6).

    The Jacobian's structure solves it in closed form: turned back by the
    abad angle, the foot's yz velocity is [q1' reach, q1' d - reach'], and
    hip and knee make p_x' and reach' through a 2x2 block of determinant
    -l2 l3 sin q3.  Unsolvable rows are zero.
    """
    q1, q2, q3 = q[:, 0], q[:, 1], q[:, 2]
    l2, l3 = HIP_LINK_LENGTH, KNEE_LINK_LENGTH
    d = (ABAD_LINK_LENGTH + KNEE_LINK_Y_OFFSET) * SIDE_SIGN
    s1, c1, s2, c2 = np.sin(q1), np.cos(q1), np.sin(q2), np.cos(q2)
    s23, c23 = np.sin(q2 + q3), np.cos(q2 + q3)
    reach = l2 * c2 + l3 * c23
    block_det = -l2 * l3 * np.sin(q3)
    solvable = np.abs(reach * block_det) > 1e-6
    reach = np.where(solvable, reach, 1.0)
    block_det = np.where(solvable, block_det, 1.0)
    vx, vy, vz = v_legs[:, 0], v_legs[:, 1], v_legs[:, 2]
    # R_x(q1)^T [vy, vz].
    w0, w1 = c1 * vy + s1 * vz, -s1 * vy + c1 * vz
    qd1 = w0 / reach
    reach_rate = qd1 * d - w1
    qd2 = (-l3 * s23 * vx - l3 * c23 * reach_rate) / block_det
    qd3 = ((l2 * s2 + l3 * s23) * vx + reach * reach_rate) / block_det
    qd = np.column_stack([qd1, qd2, qd3])
    qd[~solvable] = 0.0
    return qd, solvable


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


def skews(v):
    """[v]x of each 3-vector in v (..., 3), shape (..., 3, 3), in one
    product with the basis [e_c]x (each entry is +-1 times one component, so
    it equals skew's exactly)."""
    v = np.asarray(v, float)
    return (v @ _SKEW_BASIS).reshape(v.shape + (3,))


# [e_c]x for c = x, y, z, as rows of 9: v @ _SKEW_BASIS = [v]x, flattened.
_SKEW_BASIS = np.array([skew(e) for e in np.eye(3)]).reshape(3, 9)


@dc.dataclass
class BallState:
    """The ball's centre position and velocity and its angular velocity."""
    p_WC: np.ndarray   # centre
    v_WC: np.ndarray
    w_WC: np.ndarray

    @classmethod
    def from_vector(cls, x):
        x = np.asarray(x)
        return cls(p_WC=x[BALL_POSITION].copy(),
                   v_WC=x[BALL_VELOCITY].copy(),
                   w_WC=x[BALL_SPIN].copy())


class RobotModel(robot_model.RobotModel):
    """The controller-side plant, with Drake's own foot kinematics (what
    the kernels' closed-form feet are checked against)."""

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
