"""MotorModel: the joint PD of the motor drivers and the Mini Cheetah
motors' torque-speed limit (`actuators.torque_speed_limit`).

The plant's built-in joint PD adds its torque inside the plant, past any
limit a system could apply to the actuation input.  With the limit on, the
PD runs here instead, on the plant's state at every plant step (as the
motor drivers run it on the encoders), and the plant's actuators get no
PD gains (measured in pydrake 1.58: an actuator with gains whose
desired-state input is unconnected ignores its actuation input too):

    tau = tau_ff + Kp (q_des - q) + Kd (qdot_des - qdot),

then each joint's torque is limited as MIT's actuator model
(Cheetah-Software `ActuatorModel.h`): with gear ratio N, torque constant
K_T, winding resistance R and battery voltage V_max, the motor torque
tau_m = tau / N needs a current i = tau_m / (1.5 K_T) and a voltage
V = i R + 2 K_T N qdot (back-EMF); V is clipped to +-V_max, so

    tau_m in [1.5 K_T (-V_max - bemf) / R, 1.5 K_T (V_max - bemf) / R],

and |tau| <= the joints' effort limits (17 / 17 / 26 N m).  At 24 V the
voltage binds only above about 29 rad/s at the abad and hip and 19 rad/s at
the knee (no-load speeds 40 and 25.7 rad/s).  MIT's model also subtracts
joint friction (0.01 qdot + 0.2 sgn(qdot) N m); that is not modelled here.

The system has direct feedthrough from the plant's state, which is a
discrete plant's state: no algebraic loop.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    ROBOT_STATE_SIZE,
    X_JOINTS,
    X_JOINT_RATES,
)
from drake_ballbot.core.robot import EFFORT_LIMITS, GEAR_RATIOS

TORQUE_CONSTANT = 0.05      # K_T, N m / A (MIT: flux linkage x pole pairs)
WINDING_RESISTANCE = 0.173  # ohm


def torque_limits(v_joints, battery_voltage=24.0):
    """(tau_min, tau_max) (12 each) the motors can give at joint rates
    v_joints: the voltage window, then the effort limits (MIT's order)."""
    v = np.asarray(v_joints, float)
    N = GEAR_RATIOS
    back_emf = 2.0 * TORQUE_CONSTANT * N * v
    gain = 1.5 * TORQUE_CONSTANT / WINDING_RESISTANCE
    low = N * gain * (-battery_voltage - back_emf)
    high = N * gain * (battery_voltage - back_emf)
    return (np.clip(low, -EFFORT_LIMITS, EFFORT_LIMITS),
            np.clip(high, -EFFORT_LIMITS, EFFORT_LIMITS))


def limit_torque(tau, v_joints, battery_voltage=24.0):
    """tau (12) limited to what the motors can give at v_joints."""
    low, high = torque_limits(v_joints, battery_voltage)
    return np.clip(tau, low, high)


class MotorModel(LeafSystem):
    """Joint PD + feed-forward, limited by the motors' torque-speed curve.

    Input ports:
        actuation (12): the controller's feed-forward torques.
        desired_state (24): its joint position and rate targets.
        robot_state (37): the robot's plant state.
    Output ports:
        actuation (12): the joint torques for the plant.

    Args:
        kp, kd: joint PD gains (12 each), as the plant's PD would use.
        battery_voltage: V_max (V).
    """

    def __init__(self, kp, kd, *, battery_voltage=24.0):
        super().__init__()
        self._kp = np.asarray(kp, float)
        self._kd = np.asarray(kd, float)
        self.battery_voltage = battery_voltage
        self._ff = self.DeclareVectorInputPort("actuation", 12)
        self._desired = self.DeclareVectorInputPort("desired_state", 24)
        self._state = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self.DeclareVectorOutputPort("actuation", 12, self._calc)

    def torque(self, tau_ff, desired, x):
        q, v = x[X_JOINTS], x[X_JOINT_RATES]
        tau = (tau_ff + self._kp * (desired[:12] - q)
               + self._kd * (desired[12:] - v))
        return limit_torque(tau, v, self.battery_voltage)

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self.torque(self._ff.Eval(context),
                                         self._desired.Eval(context),
                                         self._state.Eval(context)))
