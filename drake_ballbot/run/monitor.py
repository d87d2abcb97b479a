"""FallMonitor: ends the simulation when the robot has fallen.

A fall is the first of:
  * a non-finite robot state;
  * the trunk touching the ground or the ball: in the plant's contact
    results, or its collision box within `fall.trunk_clearance` of either
    (geometry, so that a trunk about to hit is caught a step early);
  * a leg (thigh, knee or shank) touching the ball or the ground, and, on
    the ball, a foot touching the ground (contact results);
  * |roll| or |pitch| beyond `fall.max_tilt`;
  * on the ball, no foot touching the ball (contact results) for longer
    than `fall.off_ball_time` (one gait cycle by default).
The monitor checks every `fall.check_period` and returns
EventStatus.ReachedTermination, which stops Simulator.AdvanceTo.  When the
controller reads something other than the plant's state (an estimate, a
faulty signal), what it reads is watched too, and checked for non-finite
values just before every controller tick, after the sensors and the
estimator have produced it (world/sensors/noise.py, SAMPLE_LEAD): the run stops
before the controller computes anything from a NaN (its robot model would
refuse it).  A check is one compiled call (monitor_kernels.py).
"""

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_ballbot.core.ticks import SAMPLE_LEAD, counted
from drake_ballbot.run import monitor_kernels as kernels
from drake_ballbot.run.monitor_kernels import FALL_REASONS, NON_FINITE  # noqa
from drake_ballbot.world.contact_forces import LEG_NAMES, ContactFlags

REASON = {name: index for index, name in enumerate(FALL_REASONS)}
NUM_CONTACT_FLAGS = len(ContactFlags._fields)
_FOOT_BALL = [ContactFlags._fields.index(f"foot_ball_{leg}")
              for leg in LEG_NAMES]


class FallMonitor(LeafSystem):
    """Watches the robot (and ball) and stops the run on a fall.

    Input ports:
        robot_state (37): the robot's plant state.
        contacts (12): ContactFlags from the ContactForceReporter.
        ball_state (13): the ball's plant state (only with a ball).
        controller_robot_state (37), controller_ball_state (13, with a
            ball): what the controller reads (only with
            `input_check_period`).
    State (discrete, 4): fell (0/1), fall time, reason index, last time a
        foot was on the ball.
    Output ports:
        status (4): the state.

    Args:
        input_check_period: the controller's tick, when the controller
            reads something other than the plant's state: those inputs are
            then checked for non-finite values just before every tick.
    """

    def __init__(self, config, ball_radius=None, off_ball_time=0.26,
                 input_check_period=None):
        super().__init__()
        self._config = config
        self._ball_radius = ball_radius
        # The kernel's ball numbers (a dummy ball state off the ball).
        self._radius = float(ball_radius) if ball_radius is not None else 0.0
        self._no_ball = np.zeros(13)
        self._off_ball_time = off_ball_time
        self._robot_port = self.DeclareVectorInputPort("robot_state", 37)
        self._contacts_port = self.DeclareVectorInputPort("contacts",
                                                          NUM_CONTACT_FLAGS)
        self._ball_port = (self.DeclareVectorInputPort("ball_state", 13)
                           if ball_radius is not None else None)
        self._watched = []
        if input_check_period is not None:
            self._watched.append(self.DeclareVectorInputPort(
                "controller_robot_state", 37))
            if ball_radius is not None:
                self._watched.append(self.DeclareVectorInputPort(
                    "controller_ball_state", 13))
        self._state = self.DeclareDiscreteState(4)
        self.DeclarePeriodicDiscreteUpdateEvent(config.check_period, 0.0,
                                                self._check)
        if input_check_period is not None:
            self.DeclarePeriodicDiscreteUpdateEvent(
                input_check_period, input_check_period - SAMPLE_LEAD / 2,
                self._check_finite)
        self.DeclareStateOutputPort("status", self._state)

    def _all_finite(self, context, ports=None):
        ports = ([self._robot_port, self._ball_port, *self._watched]
                 if ports is None else ports)
        return all(kernels.all_finite(port.Eval(context)) for port in ports
                   if port is not None)

    def fall_reason(self, context, last_on_ball):
        """(reason index, updated last time a foot was on the ball)."""
        if self._watched and not self._all_finite(context, self._watched):
            return NON_FINITE, last_on_ball
        on_ball_scene = self._ball_port is not None
        reason, last_on_ball = kernels.fall_check(
            context.get_time(), last_on_ball,
            self._robot_port.Eval(context),
            self._contacts_port.Eval(context),
            self._ball_port.Eval(context) if on_ball_scene else self._no_ball,
            on_ball_scene, self._radius, self._config.trunk_clearance,
            self._config.max_tilt, self._off_ball_time)
        return reason, last_on_ball

    @counted
    def _check(self, context, discrete_state):
        status = context.get_discrete_state(self._state).value().copy()
        if status[0] > 0:
            return EventStatus.ReachedTermination(self, "fallen")
        reason, status[3] = self.fall_reason(context, status[3])
        return self._record(context, discrete_state, status, reason)

    @counted
    def _check_finite(self, context, discrete_state):
        status = context.get_discrete_state(self._state).value().copy()
        if status[0] > 0:
            return EventStatus.ReachedTermination(self, "fallen")
        reason = 0 if self._all_finite(context) else NON_FINITE
        return self._record(context, discrete_state, status, reason)

    def _record(self, context, discrete_state, status, reason):
        if reason:
            status[:3] = (1.0, context.get_time(), reason)
        discrete_state.set_value(self._state, status)
        if reason:
            return EventStatus.ReachedTermination(self, FALL_REASONS[reason])
        return EventStatus.Succeeded()
