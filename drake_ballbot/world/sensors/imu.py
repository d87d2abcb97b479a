"""ImuSensor: a gyro and an accelerometer on the trunk, at its origin.

The accelerometer measures specific force in the trunk frame B,
f_B = R_WB^T (a_WBo - g_W), with a_WBo the acceleration of the trunk origin.
a_WBo comes from the plant's generalized-acceleration output port (the
discrete plant's (v_next - v) / h over its last step): it is the
acceleration the plant actually integrated, contact impulses included,
whereas finite differences of logged velocities would add a step of lag and
amplify the velocity's own rounding.  The MIT simulator does the same: its
IMU reads the model's state derivative.

Each axis adds white Gaussian noise (a fresh draw per sample, at the
controller rate) and a constant bias drawn once per run from N(0, bias^2),
both reproducible from the scenario's seed.
"""

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    IMU_SIZE,
    ROBOT_STATE_SIZE,
    V_LINEAR,
    X_ANGULAR,
    X_QUATERNION,
)
from drake_ballbot.core.physics import GRAVITY
from drake_ballbot.core.rotations import quaternion_to_rotation
from drake_ballbot.world.sensors.noise import (
    IndexedNoise,
    constant_draw,
    sample_index,
)


class ImuSensor(LeafSystem):
    """Gyro and accelerometer readings with noise and bias.

    Input ports:
        robot_state (37): the robot's plant state.
        generalized_acceleration (18): the robot's vdot from the plant
            (Drake's order: angular then linear, in W).
    Output ports:
        imu (6): [w_B (rad/s), f_B (m/s^2)], the gyro's angular velocity and
            the accelerometer's specific force, both in the trunk frame.

    Args:
        config: sensors.imu (gyro_noise, gyro_bias, accel_noise, accel_bias,
            standard deviations).
        period: sampling period (s): one noise draw per period.
        seed: the scenario's seed.
        gravity_W: the plant's gravity vector.
    """

    def __init__(self, config, *, period, seed,
                 gravity_W=(0.0, 0.0, -GRAVITY)):
        super().__init__()
        self._period = period
        self._g_W = np.asarray(gravity_W, float)
        self._noise_std = np.repeat([config.gyro_noise, config.accel_noise], 3)
        # The run's biases (exposed for tests and logs).
        self.bias = np.repeat([config.gyro_bias, config.accel_bias], 3) * (
            constant_draw(seed, "imu_bias", IMU_SIZE))
        self._noise = IndexedNoise(seed, "imu", IMU_SIZE)
        self._state = self.DeclareVectorInputPort("robot_state",
                                                  ROBOT_STATE_SIZE)
        self._accel = self.DeclareVectorInputPort("generalized_acceleration",
                                                  18)
        self.DeclareVectorOutputPort("imu", IMU_SIZE, self._calc)

    def true_reading(self, x, vdot):
        """[w_B, f_B] without noise for robot state x and vdot."""
        R_WB = quaternion_to_rotation(x[X_QUATERNION])
        w_B = R_WB.T @ x[X_ANGULAR]
        f_B = R_WB.T @ (vdot[V_LINEAR] - self._g_W)
        return np.concatenate([w_B, f_B])

    def _calc(self, context, output: BasicVector):
        reading = self.true_reading(self._state.Eval(context),
                                    self._accel.Eval(context))
        k = sample_index(context.get_time(), self._period)
        output.SetFromVector(reading + self.bias
                             + self._noise_std * self._noise.sample(k))
