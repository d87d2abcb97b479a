"""NonFiniteInjector: the `faults.nan_time` fault, a NaN in a state signal.

It passes its input through and, from the first sensor sample at or after
`nan_time` (the instants k * period - SAMPLE_LEAD, just before a controller
tick), replaces one element (the trunk's x position by default) with NaN:
a corrupted reading on its way to the controller.  The fall monitor, which
watches what the controller reads between that sample and the tick, ends
the run with "non-finite state" before the controller computes anything
from it.
"""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.ticks import SAMPLE_LEAD


class NonFiniteInjector(LeafSystem):
    """Input ports:
        state (size): the signal on its way to the controller.
    Output ports:
        state (size): the same, with element `index` NaN from the first
            sample at or after `nan_time`.

    Args:
        period: the controller's tick (s).
    """

    def __init__(self, size, *, nan_time, period, index=4):
        super().__init__()
        k = math.ceil((nan_time + SAMPLE_LEAD) / period - 1e-9)
        self.nan_time = max(k, 1) * period - SAMPLE_LEAD
        self._index = index
        self._input = self.DeclareVectorInputPort("state", size)
        self.DeclareVectorOutputPort("state", size, self._calc)

    def _calc(self, context, output: BasicVector):
        x = np.array(self._input.Eval(context), copy=True)
        if context.get_time() >= self.nan_time:
            x[self._index] = np.nan
        output.SetFromVector(x)
