"""Swing-foot trajectories and the SwingController LeafSystem.

Per leg, from the lift-off point p0 (latched while the leg is in stance) to
the foothold pf (re-planned every tick).  The horizontal path is the cubic
Hermite curve leaving p0 with the foot's lift-off velocity v0 and arriving
at pf with the support's velocity vf there; with v0 = vf = 0 (flat ground)
it is MIT Cheetah-Software's p0 + (pf - p0)(3 phi^2 - 2 phi^3).  On the ball
the support moves (README "Control design", 3): a foot that lands at rest
would hit a surface moving at up to twice the ball's speed, so with
`match_support` (the proposed controller) it leaves and lands moving with
it.
The height rises from p0_z to the apex max(p0_z, pf_z) + h over the first
half of the swing and descends to pf_z over the second half (as MIT).

The controller runs every 2 ms: the lift-off latch (the feet from the
closed-form leg kinematics) and every swing leg's position, velocity and
acceleration are one compiled call (swing_kernels.py).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.feet import swing_kernels
from drake_ballbot.control.feet.swing_kernels import MAX_LIFTOFF_SPEED  # noqa
from drake_ballbot.core.layouts import ROBOT_STATE_SIZE
from drake_ballbot.core.ticks import counted, declare_staged_update


class SwingController(LeafSystem):
    """Swing-foot references from lift-off point to foothold.

    Input ports:
        robot_state (37): the robot's plant state.
        contact (4): scheduled stance legs.
        phase (4): progress through the current stance or swing.
        footholds (12): each leg's next touch-down point (W).
        foothold_velocities (12): the support's velocity at each foothold
            (W; zero on flat ground).
    State (discrete): lift-off points and velocities (24), tracking the
        feet while in stance, and the held output.
    Output ports (held, computed once per tick, core/ticks.py):
        swing_reference (36): position (12), velocity (12), acceleration
            (12) of each foot (W); stance feet get their lift-off point and
            zeros.
    """

    def __init__(self, gait, config, period, match_support=False):
        super().__init__()
        self._match_support = match_support
        self._swing_time = np.array(gait.swing_time, dtype=float)
        self._height = float(config.height)
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._contact = self.DeclareVectorInputPort("contact", 4)
        self._phase = self.DeclareVectorInputPort("phase", 4)
        self._footholds = self.DeclareVectorInputPort("footholds", 12)
        self._foothold_velocities = self.DeclareVectorInputPort(
            "foothold_velocities", 12)
        self._liftoff = self.DeclareDiscreteState(24)
        self._reference = self.DeclareDiscreteState(36)
        declare_staged_update(self, period, "swing", self._update)
        self.DeclareStateOutputPort("swing_reference", self._reference)

    @counted
    def _update(self, context, discrete_state):
        liftoff, reference = swing_kernels.swing_tick(
            self._robot.Eval(context), self._contact.Eval(context),
            self._phase.Eval(context), self._footholds.Eval(context),
            self._foothold_velocities.Eval(context),
            context.get_discrete_state(self._liftoff).value(),
            self._swing_time, self._height, self._match_support)
        discrete_state.set_value(self._liftoff, liftoff)
        discrete_state.set_value(self._reference, reference)
