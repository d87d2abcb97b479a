"""StandController: joint PD holding one pose (the smoke test of the wiring).

The PD itself runs inside the plant at every step (Drake's joint-actuator PD
controllers, gains set by the scene builder); this system only publishes the
targets, and a zero feed-forward torque.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


class StandController(LeafSystem):
    """Holds the joints at `q_joints` (12).

    Input ports:
        robot_state (37): unused, declared so that every controller has the
            same interface.
    Output ports:
        actuation (12): feed-forward joint torques (zero).
        desired_state (24): joint position and velocity targets.
    """

    def __init__(self, q_joints):
        super().__init__()
        self._desired = np.concatenate([np.asarray(q_joints, float),
                                        np.zeros(12)])
        self.DeclareVectorInputPort("robot_state", 37)
        self.DeclareVectorOutputPort("actuation", 12, self._calc_actuation)
        self.DeclareVectorOutputPort("desired_state", 24, self._calc_desired)

    def _calc_actuation(self, context, output: BasicVector):
        output.SetZero()

    def _calc_desired(self, context, output: BasicVector):
        output.SetFromVector(self._desired)
