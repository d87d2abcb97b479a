"""Pushes: ExternallyAppliedSpatialForce on the trunk or the ball.

Each push of the scenario is a constant force impulse / duration acting at
the body's origin from `time` to `time + duration`.
"""

import numpy as np
from pydrake.common.value import Value
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import LeafSystem


class PushGenerator(LeafSystem):
    """Output ports:
        applied_spatial_force (abstract list of ExternallyAppliedSpatialForce).
    """

    def __init__(self, pushes, body_indices):
        super().__init__()
        self._pushes = [(p.time, p.time + p.duration,
                         np.asarray(p.impulse, float) / p.duration,
                         body_indices[p.body]) for p in pushes]
        self.DeclareAbstractOutputPort(
            "applied_spatial_force",
            lambda: Value[list[ExternallyAppliedSpatialForce]]([]),
            self._calc)

    def active_forces(self, t):
        """(body index, force in W) of the pushes acting at time t."""
        return [(body, force) for start, end, force, body in self._pushes
                if start <= t < end]

    def _calc(self, context, output):
        forces = []
        for body, force in self.active_forces(context.get_time()):
            applied = ExternallyAppliedSpatialForce()
            applied.body_index = body
            applied.p_BoBq_B = np.zeros(3)
            applied.F_Bq_W = SpatialForce(np.zeros(3), force)
            forces.append(applied)
        output.set_value(forces)
