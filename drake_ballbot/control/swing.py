"""Swing-foot trajectories and the SwingController LeafSystem.

Per leg, from the lift-off point p0 (latched while the leg is in stance) to
the foothold pf (re-planned every tick), with phase s = 3 phi^2 - 2 phi^3:
the horizontal path is p0 + (pf - p0) s(phi); the height rises from p0_z to
the apex max(p0_z, pf_z) + h over the first half of the swing and descends to
pf_z over the second half (MIT Cheetah-Software's FootSwingTrajectory).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.robot_model import ROBOT_STATE_SIZE, RobotState


def smoothstep(phi):
    """s, ds/dphi, d2s/dphi2 of the cubic 3 phi^2 - 2 phi^3."""
    return (3 * phi**2 - 2 * phi**3, 6 * phi * (1 - phi), 6 - 12 * phi)


def swing_point(p0, pf, phi, duration, height):
    """Position, velocity, acceleration (3 each) of a swing at phase phi."""
    phi = float(np.clip(phi, 0.0, 1.0))
    s, ds, dds = smoothstep(phi)
    p = p0 + (pf - p0) * s
    v = (pf - p0) * ds / duration
    a = (pf - p0) * dds / duration**2
    apex = max(p0[2], pf[2]) + height
    if phi < 0.5:
        z0, z1, half_phase = p0[2], apex, 2 * phi
    else:
        z0, z1, half_phase = apex, pf[2], 2 * phi - 1
    s, ds, dds = smoothstep(half_phase)
    p[2] = z0 + (z1 - z0) * s
    v[2] = (z1 - z0) * ds * 2 / duration
    a[2] = (z1 - z0) * dds * 4 / duration**2
    return p, v, a


class SwingController(LeafSystem):
    """Swing-foot references from lift-off point to foothold.

    Input ports:
        robot_state (37): the robot's plant state.
        contact (4): scheduled stance legs.
        phase (4): progress through the current stance or swing.
        footholds (12): each leg's next touch-down point (W).
    State (discrete, 12): lift-off points, tracking the feet while in stance.
    Output ports:
        swing_reference (36): position (12), velocity (12), acceleration
            (12) of each foot (W); stance feet get their lift-off point and
            zeros.
    """

    def __init__(self, gait, config, period):
        super().__init__()
        self._swing_time = gait.swing_time
        self._height = config.height
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._contact = self.DeclareVectorInputPort("contact", 4)
        self._phase = self.DeclareVectorInputPort("phase", 4)
        self._footholds = self.DeclareVectorInputPort("footholds", 12)
        self._liftoff = self.DeclareDiscreteState(12)
        self.DeclareInitializationDiscreteUpdateEvent(self._latch)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._latch)
        self.DeclareVectorOutputPort("swing_reference", 36, self._calc)

    def _latch(self, context, discrete_state):
        p_WF = RobotState.from_vector(self._robot.Eval(context)).p_WF
        contact = self._contact.Eval(context)
        liftoff = context.get_discrete_state(self._liftoff).value().reshape(
            4, 3).copy()
        stance = contact > 0.5
        liftoff[stance] = p_WF[stance]
        discrete_state.set_value(self._liftoff, liftoff.ravel())

    def _calc(self, context, output):
        liftoff = context.get_discrete_state(self._liftoff).value().reshape(
            4, 3)
        contact = self._contact.Eval(context)
        phase = self._phase.Eval(context)
        footholds = self._footholds.Eval(context).reshape(4, 3)
        reference = np.zeros((3, 4, 3))
        for i in range(4):
            if contact[i] > 0.5:
                reference[0, i] = liftoff[i]
                continue
            reference[:, i] = swing_point(liftoff[i], footholds[i], phase[i],
                                          self._swing_time[i], self._height)
        output.SetFromVector(reference.ravel())
