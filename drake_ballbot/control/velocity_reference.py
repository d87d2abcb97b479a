"""VelocityReference: the flat-ground command (vx, vy, yaw rate over time).

The command (vx, vy) is in the robot's heading frame (MIT convention); it is
rotated into W with the measured yaw.  Desired x, y and yaw are integrated
every tick; the desired position is held within `POSITION_LEASH` of the
measured one so that a robot held back does not wind the reference up.
The command is evaluated once per tick (and rotated on floats: a 3 x 3
rotation matrix costs more than the command).
"""

import math

import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot import robot
from drake_ballbot.control.robot_model import ROBOT_STATE_SIZE, RobotState
from drake_ballbot.control.signals import planar_body_reference
from drake_ballbot.control.ticks import (
    counted,
    declare_staged_update,
    tick_time,
)

POSITION_LEASH = 0.1  # m, as MIT's ConvexMPCLocomotion


def velocity_command(config, t):
    """(vx, vy, yaw_rate) at time t: the profile rows [t, vx, vy, yaw_rate]
    interpolated, or the constant command ramped up over `ramp_time`."""
    if config.profile:
        rows = np.asarray(config.profile, dtype=float)
        return np.array([np.interp(t, rows[:, 0], rows[:, j])
                         for j in (1, 2, 3)])
    scale = 1.0 if config.ramp_time <= 0 else min(1.0, t / config.ramp_time)
    return scale * np.array([config.vx, config.vy, config.yaw_rate])


class VelocityReference(LeafSystem):
    """Body reference from a velocity command.

    Input ports:
        robot_state (37): the robot's plant state.
    State (discrete): desired x, y, yaw (3) and the held output.
    Output ports (held, computed once per tick, control/ticks.py):
        body_reference (12): BodyReference.
    """

    def __init__(self, config, body_height, period):
        super().__init__()
        self.config = config
        self._z = robot.FOOT_RADIUS + body_height
        self._period = period
        self._robot = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._state = self.DeclareDiscreteState(3)
        self._reference = self.DeclareDiscreteState(12)
        declare_staged_update(self, period, "reference", self._integrate,
                              initialize=self._initialize)
        self.DeclareStateOutputPort("body_reference", self._reference)

    def _initialize(self, context, discrete_state):
        state, v_W, yaw_rate = self._world_velocity(context)
        self._hold(discrete_state, state.p_WB[:2], state.rpy[2], v_W,
                   yaw_rate)

    def _world_velocity(self, context):
        """(RobotState, the command's (vx, vy) in W (2), yaw rate) at the
        tick's time."""
        state = RobotState.from_vector(self._robot.Eval(context))
        t = tick_time(context.get_time(), self._period)
        vx, vy, yaw_rate = velocity_command(self.config, t).tolist()
        # Rz(yaw) (vx, vy, 0), its xy.
        c, s = math.cos(state.rpy[2]), math.sin(state.rpy[2])
        return state, np.array([c * vx - s * vy, s * vx + c * vy]), yaw_rate

    def _integrate(self, context, discrete_state):
        x, y, yaw = context.get_discrete_state(self._state).value()
        state, v_W, yaw_rate = self._world_velocity(context)
        # On the leash: np.clip's bounds, without its Python wrapper.
        p_WB_xy = state.p_WB[:2]
        xy = np.minimum(np.maximum(np.array([x, y]) + self._period * v_W,
                                   p_WB_xy - POSITION_LEASH),
                        p_WB_xy + POSITION_LEASH)
        self._hold(discrete_state, xy, yaw + self._period * yaw_rate, v_W,
                   yaw_rate)

    @counted
    def _hold(self, discrete_state, xy, yaw, v_W, yaw_rate):
        """Stores the desired pose (xy (2), yaw) and the body reference of
        this tick, with the command (v_W (2), yaw_rate) it was integrated
        with."""
        (x, y), (vx, vy) = xy.tolist(), v_W.tolist()
        discrete_state.set_value(self._state, [x, y, yaw])
        discrete_state.set_value(self._reference, planar_body_reference(
            x, y, self._z, yaw, vx, vy, yaw_rate))
