"""PatchSpinFriction: the inflated ball's ground patch resists its spin.

The inflated ball stands on the ground through one point contact (its
stiffness k_g = 2 pi R p, inflated.py), and a point carries no torque about
its normal: nothing stops the ball spinning about the vertical.  The real
ball rests on a flat patch of radius a = sqrt(N / (pi p)) over which the
inflation pressure carries the load N evenly, and Coulomb friction over an
evenly loaded disc resists a spin with the torque

    T_max = (2 / 3) mu N a            (mu: the ball-ground pair's friction)

(8 N m under the robot on the 65 cm, 1600 Pa ball).  This system applies
that torque about the world's vertical, opposing the ball's spin w_z,
regularized linearly below `slip_rate`:

    tau_z = -T_max clip(w_z / slip_rate, -1, 1).

N is the ground pair's spring force at the ball's sag, k_g (R - z_C): the
dissipation's part averages out over the run.  The torque is applied from
the state at the start of each plant step (an explicit damper of rate
T_max / slip_rate), which is stable while T_max dt / (I_zz slip_rate) < 2;
`stable_slip_rate` gives the smallest such rate with a margin.

Input ports:
    ball_state (13): the ball's plant state [q_WC (wxyz), p_WC, w_WC,
        v_WC].
Output ports:
    applied_spatial_force (abstract list of ExternallyAppliedSpatialForce):
        the torque on the ball.
"""

import math

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem

from drake_ballbot.core.layouts import BALL_STATE_SIZE

# Explicit damping's stability: c dt / I < 2; kept under 1/2.
STABILITY_MARGIN = 4.0


def drake_combined_friction(a, b):
    """Drake's rule for a pair's friction: 2 a b / (a + b)."""
    return 2.0 * a * b / (a + b)


def patch_spin_torque(load, pressure, friction):
    """T_max = (2/3) mu N a, a = sqrt(N / (pi p)) (N m): the most torque
    an evenly loaded disc of friction mu resists a spin with."""
    if load <= 0.0:
        return 0.0
    patch = math.sqrt(load / (math.pi * pressure))
    return 2.0 / 3.0 * friction * load * patch


def stable_slip_rate(max_torque, time_step, spin_inertia):
    """The smallest regularization rate (rad/s) at which the explicit
    damper T_max / slip_rate stays well inside its stability bound."""
    return STABILITY_MARGIN * max_torque * time_step / (2.0 * spin_inertia)


class PatchSpinFriction(LeafSystem):
    """The ground patch's friction torque against the ball's spin."""

    def __init__(self, *, ball_body_index, radius, pressure,
                 ground_stiffness, friction, slip_rate):
        """Args:
            ball_body_index: the ball's BodyIndex in the plant.
            radius: the ball's unloaded radius R (m).
            pressure: gauge pressure p (Pa).
            ground_stiffness: the ball-ground pair's k_g (N/m).
            friction: the ball-ground pair's friction mu.
            slip_rate: spin rate (rad/s) below which the torque is
                proportional to the spin (> 0).
        """
        super().__init__()
        if slip_rate <= 0.0:
            raise ValueError(f"slip_rate must be > 0, got {slip_rate}")
        self._body = ball_body_index
        self._radius = radius
        self._pressure = pressure
        self._k_g = ground_stiffness
        self._friction = friction
        self._slip_rate = slip_rate
        self._ball = self.DeclareVectorInputPort("ball_state",
                                                 BALL_STATE_SIZE)
        self.DeclareAbstractOutputPort(
            "applied_spatial_force",
            lambda: Value[list[ExternallyAppliedSpatialForce]]([]),
            self._calc)

    def torque(self, ball_state):
        """tau_z (N m) on the ball in the state `ball_state` (13)."""
        x = np.asarray(ball_state, float)
        load = self._k_g * max(self._radius - x[6], 0.0)
        limit = patch_spin_torque(load, self._pressure, self._friction)
        return -limit * float(np.clip(x[9] / self._slip_rate, -1.0, 1.0))

    def _calc(self, context, output):
        applied = ExternallyAppliedSpatialForce()
        applied.body_index = self._body
        applied.p_BoBq_B = np.zeros(3)
        applied.F_Bq_W = SpatialForce(
            np.array([0.0, 0.0, self.torque(self._ball.Eval(context))]),
            np.zeros(3))
        output.set_value([applied])
