"""Unit-test one LeafSystem through its ports, without a Simulator.

The MPC is given a standing robot on four feet and a zero-velocity
reference; its first planned forces must carry the weight.

    python examples/test_one_system.py
    pytest examples/test_one_system.py      (the same, as a test)
"""

import numpy as np

from drake_ballbot.core import robot
from drake_ballbot.control.mpc.mpc import ConvexMpc
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.scenario import MpcConfig


def standing_state(height=0.30):
    q = np.zeros(19)
    q[0] = 1.0                        # quaternion w
    q[6] = height                     # trunk z
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    return np.concatenate([q, np.zeros(18)])


def test_mpc_carries_the_weight():
    config = MpcConfig()
    mpc = ConvexMpc(config)
    context = mpc.CreateDefaultContext()
    x = standing_state()
    p_WF = robot.feet_in_trunk(x[7:19]) + [0, 0, 0.30]
    reference = BodyReference(np.zeros(12))
    reference.z = 0.30
    mpc.GetInputPort("robot_state").FixValue(context, x)
    mpc.GetInputPort("body_reference").FixValue(context, reference[:])
    mpc.GetInputPort("contact_table").FixValue(
        context, np.ones(4 * config.horizon))
    mpc.GetInputPort("footholds").FixValue(context, p_WF.ravel())
    mpc.GetInputPort("force_reference").FixValue(context, np.zeros(3))
    update = mpc.EvalUniquePeriodicDiscreteUpdate(context)
    forces = update.get_vector(0).value()[:12].reshape(4, 3)
    print("first-step forces (N):\n", np.round(forces, 2))
    assert abs(forces[:, 2].sum() - config.mass * 9.81) < 0.5


if __name__ == "__main__":
    test_mpc_carries_the_weight()
    print("ok")
