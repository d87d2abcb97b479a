"""CommandDelay: `actuators.latency`, the time a command takes from the
controller to the joints.

A buffer of `steps` samples taken every `period` (the plant's step): what
the plant reads is the command of `steps` periods before.  Until then it
holds `initial` (the command the drives hold at start: zero torque, the
starting joint angles), not zeros, so the start is not a jolt.
"""

import numpy as np
from pydrake.systems.framework import LeafSystem


class CommandDelay(LeafSystem):
    """Input ports:
        command (size): the controller's output.
    Output ports:
        command (size): the same, `steps` * `period` seconds later.
    """

    def __init__(self, size, *, steps, period, initial=None):
        super().__init__()
        if steps < 1:
            raise ValueError("CommandDelay needs steps >= 1")
        self.size = size
        self.steps = steps
        self.delay = steps * period
        initial = np.zeros(size) if initial is None else np.asarray(
            initial, float)
        self._input = self.DeclareVectorInputPort("command", size)
        self._buffer = self.DeclareDiscreteState(np.tile(initial, steps))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._shift)
        self.DeclareVectorOutputPort(
            "command", size, self._calc,
            prerequisites_of_calc={self.discrete_state_ticket(
                self._buffer)})

    def _shift(self, context, discrete_state):
        buffer = context.get_discrete_state(self._buffer).value()
        discrete_state.set_value(self._buffer, np.concatenate(
            [self._input.Eval(context), buffer[:-self.size]]))

    def _calc(self, context, output):
        buffer = context.get_discrete_state(self._buffer).value()
        output.SetFromVector(buffer[-self.size:])
