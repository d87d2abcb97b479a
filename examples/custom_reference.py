"""Swap one LeafSystem of the controller for your own.

Here the flat-ground velocity command is replaced by a slalom: forward at
0.4 m/s with a yaw rate swinging as a sine.  The replacement only needs the
ports of the part it replaces (input robot_state, output body_reference).

    python examples/custom_reference.py
"""


import numpy as np
from pydrake.systems.framework import LeafSystem

from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import rotation_z
from drake_ballbot.run.simulation import simulate
from drake_ballbot.scenario import load_scenario, resolve_scenario_path



class SlalomReference(LeafSystem):
    """Body reference: trunk follows its own heading at `speed`, yaw rate
    `amplitude * sin(2 pi t / period)`; no position feedback (the reference
    position is the measured one)."""

    def __init__(self, speed=0.4, amplitude=0.8, period=4.0,
                 body_height=0.28):
        super().__init__()
        self.speed, self.amplitude, self.period = speed, amplitude, period
        self.z = robot.FOOT_RADIUS + body_height
        self.robot = self.DeclareVectorInputPort("robot_state", 37)
        self.DeclareVectorOutputPort("body_reference", 12, self.calc)

    def calc(self, context, output):
        state = RobotState.from_vector(self.robot.Eval(context))
        t = context.get_time()
        yaw_rate = self.amplitude * np.sin(2 * np.pi * t / self.period)
        v = rotation_z(state.rpy[2]) @ [self.speed, 0.0, 0.0]
        ref = BodyReference(np.zeros(12))
        ref.x, ref.y, ref.z = state.p_WB[0], state.p_WB[1], self.z
        ref.yaw, ref.wz = state.rpy[2], yaw_rate
        ref.vx, ref.vy = v[0], v[1]
        output.SetFromVector(ref[:])


scenario = load_scenario(resolve_scenario_path("flat_trot"))
result = simulate(scenario, duration=8.0,
                  replace={"reference": SlalomReference()})
xy = result.log["robot_state"][:, 4:6]
print("fell:", result.fell)
print("trunk path from", np.round(xy[0], 2), "to", np.round(xy[-1], 2))
print("yaw rate RMSE (vs the slalom):",
      round(result.summary["yaw_rate_rmse_radps"], 3), "rad/s")
