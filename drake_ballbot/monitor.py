"""FallMonitor: ends the simulation when the robot has fallen.

A fall is any of: the trunk's collision box within `fall.trunk_clearance` of
the ground or of the ball surface; |roll| or |pitch| beyond `fall.max_tilt`;
on the ball, no foot on the ball for longer than `fall.off_ball_time` (one
gait cycle by default).  The monitor checks every `fall.check_period` and
returns EventStatus.ReachedTermination, which stops Simulator.AdvanceTo.
"""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_ballbot import robot
from drake_ballbot.control.robot_model import BallState, RobotState

FALL_REASONS = ("", "trunk touched the ground", "trunk touched the ball",
                "roll beyond limit", "pitch beyond limit",
                "no foot on the ball")
# A foot counts as on the ball when its sphere is within this of the surface.
ON_BALL_TOLERANCE = 0.01

_HALF_BOX = 0.5 * np.array(robot.TRUNK_COLLISION_BOX)
_BOX_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                         for sz in (-1, 1)]) * _HALF_BOX


def fall_reason(state, ball, ball_radius, config):
    """Index into FALL_REASONS of the first fall condition that holds (0 if
    none), ignoring the off-ball timer."""
    corners_W = state.p_WB + _BOX_CORNERS @ state.R_WB.T
    if corners_W[:, 2].min() < config.trunk_clearance:
        return 1
    if ball is not None:
        p_BC = state.R_WB.T @ (ball.p_WC - state.p_WB)
        closest = np.clip(p_BC, -_HALF_BOX, _HALF_BOX)
        if np.linalg.norm(p_BC - closest) < ball_radius + config.trunk_clearance:
            return 2
    if abs(state.rpy[0]) > config.max_tilt:
        return 3
    if abs(state.rpy[1]) > config.max_tilt:
        return 4
    return 0


def feet_on_ball(state, ball, ball_radius):
    """Which feet (4 bools) touch the ball, within ON_BALL_TOLERANCE."""
    distance = np.linalg.norm(state.p_WF - ball.p_WC, axis=1)
    return distance < ball_radius + robot.FOOT_RADIUS + ON_BALL_TOLERANCE


class FallMonitor(LeafSystem):
    """Watches the robot (and ball) and stops the run on a fall.

    Input ports:
        robot_state (37): the robot's plant state.
        ball_state (13): the ball's plant state (only with a ball).
    State (discrete, 4): fell (0/1), fall time, reason index, last time a
        foot was on the ball.
    """

    def __init__(self, config, ball_radius=None, off_ball_time=0.26):
        super().__init__()
        self._config = config
        self._ball_radius = ball_radius
        self._off_ball_time = off_ball_time
        self._robot_port = self.DeclareVectorInputPort("robot_state", 37)
        self._ball_port = (self.DeclareVectorInputPort("ball_state", 13)
                           if ball_radius is not None else None)
        self._state = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(config.check_period, 0.0,
                                                self._check)
        self.DeclareStateOutputPort("status", self._state)

    def _check(self, context, discrete_state):
        status = context.get_discrete_state(self._state).value().copy()
        if status[0] > 0:
            return EventStatus.ReachedTermination(self, "fallen")
        t = context.get_time()
        state = RobotState.from_vector(self._robot_port.Eval(context))
        ball = (BallState.from_vector(self._ball_port.Eval(context))
                if self._ball_port is not None else None)
        reason = fall_reason(state, ball, self._ball_radius, self._config)
        if ball is not None:
            if np.any(feet_on_ball(state, ball, self._ball_radius)) or t == 0:
                status[3] = t
            elif reason == 0 and t - status[3] > self._off_ball_time:
                reason = 5
        if reason:
            status[:3] = (1.0, t, reason)
        discrete_state.set_value(self._state, status)
        if reason:
            return EventStatus.ReachedTermination(self, FALL_REASONS[reason])
        return EventStatus.Succeeded()
