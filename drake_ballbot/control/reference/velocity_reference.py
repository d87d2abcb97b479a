"""VelocityReference: the flat-ground command (vx, vy, yaw rate over time).

The command (vx, vy) is in the robot's heading frame (MIT convention); it is
rotated into W with the measured yaw.  Desired x, y and yaw are integrated
every tick; the desired position is held within `POSITION_LEASH` of the
measured one so that a robot held back does not wind the reference up.
Each tick is one compiled call (velocity_reference_kernels.py).
"""

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.reference import (
    velocity_reference_kernels as kernels,
)
from drake_ballbot.control.reference.velocity_reference_kernels import (  # noqa: F401
    POSITION_LEASH,
)
from drake_ballbot.core import robot
from drake_ballbot.core.layouts import ROBOT_STATE_SIZE
from drake_ballbot.core.ticks import counted, declare_staged_update, tick_time


def _profile(config):
    """The profile rows [t, vx, vy, yaw_rate] (n x 4, n = 0 without)."""
    return np.array(config.profile, dtype=float).reshape(-1, 4)


def velocity_command(config, t):
    """(vx, vy, yaw_rate) at time t: the profile rows [t, vx, vy, yaw_rate]
    interpolated, or the constant command ramped up over `ramp_time`."""
    return np.array(kernels.velocity_command(
        float(t), np.array([config.vx, config.vy, config.yaw_rate],
                           dtype=float), float(config.ramp_time),
        _profile(config)))


class VelocityReference(LeafSystem):
    """Body reference from a velocity command.

    Input ports:
        robot_state (37): the robot's plant state.
    State (discrete): desired x, y, yaw (3) and the held output.
    Output ports (held, computed once per tick, core/ticks.py):
        body_reference (12): BodyReference.
    """

    def __init__(self, config, body_height, period):
        super().__init__()
        self.config = config
        self._z = robot.FOOT_RADIUS + body_height
        self._period = period
        self._command = np.array([config.vx, config.vy, config.yaw_rate],
                                 dtype=float)
        self._ramp_time = float(config.ramp_time)
        self._profile = _profile(config)
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._state = self.DeclareDiscreteState(3)
        self._reference = self.DeclareDiscreteState(12)
        self._outputs = [({"pose": self._state,
                           "body_reference": self._reference}[name],
                          (start, end))
                         for name, start, end in kernels.OUTPUTS]
        declare_staged_update(self, period, "reference", self._integrate,
                              initialize=self._initialize)
        self.DeclareStateOutputPort("body_reference", self._reference)

    def _initialize(self, context, discrete_state):
        """The desired pose starts at the measured one."""
        self._hold(context, discrete_state, step=0.0, from_state=True)

    def _integrate(self, context, discrete_state):
        self._hold(context, discrete_state, step=self._period,
                   from_state=False)

    @counted
    def _hold(self, context, discrete_state, step, from_state):
        """Integrates the desired pose over `step` with the command of this
        tick and stores it with the tick's body reference."""
        out = kernels.velocity_reference_tick(
            tick_time(context.get_time(), self._period), step,
            context.get_discrete_state(self._state).value(), from_state,
            self._robot.Eval(context), self._command, self._ramp_time,
            self._profile, self._z)
        for index, (start, end) in self._outputs:
            discrete_state.set_value(index, out[start:end])
