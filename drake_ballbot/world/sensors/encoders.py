"""JointEncoders: the 12 joint angles and rates as the motor drivers report
them.

Angles are quantized by an encoder of `encoder_bits` per rotor turn, seen
through each joint's gear ratio (6 / 6 / 9.33), then get white noise
`position_noise`; rates get white noise `velocity_noise`.  One noise draw
per sample, reproducible from the scenario's seed.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    ROBOT_STATE_SIZE,
    X_JOINTS,
    X_JOINT_RATES,
)
from drake_ballbot.core.robot import GEAR_RATIOS
from drake_ballbot.world.sensors.noise import IndexedNoise, sample_index


def joint_resolution(encoder_bits):
    """Angle step (12, rad) at each joint of a rotor encoder (0: none)."""
    if encoder_bits <= 0:
        return np.zeros(12)
    return 2.0 * np.pi / (2**encoder_bits * GEAR_RATIOS)


class JointEncoders(LeafSystem):
    """Measured joint angles and rates.

    Input ports:
        robot_state (37): the robot's plant state.
    Output ports:
        joints (24): [q_joints (12, rad), v_joints (12, rad/s)].

    Args:
        config: sensors.joints (encoder_bits, position_noise,
            velocity_noise).
        period: sampling period (s): one noise draw per period.
        seed: the scenario's seed.
    """

    def __init__(self, config, *, period, seed):
        super().__init__()
        self._period = period
        self.resolution = joint_resolution(config.encoder_bits)
        self._noise_std = np.repeat([config.position_noise,
                                     config.velocity_noise], 12)
        self._noise = IndexedNoise(seed, "joints", 24)
        self._state = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self.DeclareVectorOutputPort("joints", 24, self._calc)

    def quantize(self, q_joints):
        step = self.resolution
        return np.where(step > 0, np.round(q_joints / np.where(
            step > 0, step, 1.0)) * step, q_joints)

    def _calc(self, context, output: BasicVector):
        x = self._state.Eval(context)
        k = sample_index(context.get_time(), self._period)
        clean = np.concatenate([self.quantize(x[X_JOINTS]),
                                x[X_JOINT_RATES]])
        output.SetFromVector(clean + self._noise_std * self._noise.sample(k))
