"""What the controllers know about the robot: state unpacking, closed-form
foot kinematics, and a controller-side robot-only MultibodyPlant.

Drake's floating base uses v = [w_WB (3, expressed in W), v_WBo (3, in W),
joint rates (12)] and q = [quaternion wxyz, p_WBo, joint angles]; every
controller in this package works with those coordinates directly, so no
body-frame conversion happens anywhere.
"""

import functools

import numpy as np
from pydrake.multibody.plant import MultibodyPlant

from drake_ballbot.core import robot
from drake_ballbot.core.layouts import (
    NQ,
    NV,
    Q_JOINTS,
    Q_POSITION,
    Q_QUATERNION,
    V_ANGULAR,
    V_JOINTS,
    V_LINEAR,
    X_Q,
    X_V,
)
from drake_ballbot.core.rotations import (
    cross_rows,
    quaternion_to_rotation,
    rotation_to_rpy,
)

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
        self.q, self.v = x[X_Q], x[X_V]
        self.R_WB = quaternion_to_rotation(self.q[Q_QUATERNION])
        self.rpy = rotation_to_rpy(self.R_WB)
        self.p_WB = self.q[Q_POSITION]
        self.w_WB, self.v_WB = self.v[V_ANGULAR], self.v[V_LINEAR]
        self.q_joints = self.q[Q_JOINTS]
        self.v_joints = self.v[V_JOINTS]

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


def com_offset_in_trunk(q_joints=None):
    """p_BCm: the whole robot's centre of mass in the trunk frame at a pose
    (the stand pose by default)."""
    model = RobotModel()
    q = np.zeros(NQ)
    q[0] = 1.0
    q[Q_JOINTS] = (np.tile(robot.STAND_JOINT_ANGLES, 4) if q_joints is None
             else q_joints)
    model.update(q, np.zeros(NV))
    return model.plant.CalcCenterOfMassPositionInWorld(model.context)
