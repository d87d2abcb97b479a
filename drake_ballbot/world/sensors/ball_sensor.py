"""BallSensor: an external tracker (motion capture) of the ball.

Every 1/`rate` seconds it captures the ball's centre position and
orientation, adds white noise (position: N(0, position_noise^2) per axis;
orientation: a rotation by a N(0, orientation_noise^2) rotation vector) and
delivers the frame `latency` seconds later, with its capture time stamp (a
tracker timestamps its frames).  With `faults.sensor_dropout_rate` that
fraction of frames is lost at random (reproducible from the seed); the
output keeps the last frame that arrived, and the estimator, which sees
that no newer frame came, predicts through the gap.

The frames in flight are a fixed-size buffer in the discrete state, so the
sensor's whole memory is in the Context.
"""

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_ballbot.core.layouts import (
    BALL_POSITION,
    BALL_QUATERNION,
    BALL_STATE_SIZE,
    FRAME_POSITION,
    FRAME_QUATERNION,
    FRAME_SIZE,
    FRAME_STAMP,
    FRAME_VALID,
)
from drake_ballbot.core.rotations import (
    exp_so3,
    quaternion_to_rotation,
    rotation_to_quaternion,
)
from drake_ballbot.core.ticks import SAMPLE_LEAD
from drake_ballbot.world.sensors.noise import IndexedNoise


class BallSensor(LeafSystem):
    """Noisy, late, sometimes missing frames of the ball's pose.

    Input ports:
        ball_state (13): the ball's plant state.
    Output ports:
        ball_measurement (9): the newest frame that has arrived:
            [valid (0 before the first one), capture time (s), p_WC (m),
            quaternion wxyz].

    Args:
        config: sensors.ball (rate, position_noise, orientation_noise,
            latency).
        dropout_rate: fraction of frames lost.
        seed: the scenario's seed.
        input_port: (name, size) of the input `measure` reads (a subclass
            that measures something else than the 13-state).
    """

    def __init__(self, config, *, dropout_rate=0.0, seed=0,
                 input_port=("ball_state", BALL_STATE_SIZE)):
        super().__init__()
        self.period = 1.0 / config.rate
        self.latency = config.latency
        self._position_noise = config.position_noise
        self._orientation_noise = config.orientation_noise
        self._dropout_rate = dropout_rate
        self._noise = IndexedNoise(seed, "ball_sensor", 6)
        self._dropout = IndexedNoise(seed, "ball_dropout", 1, kind="uniform")
        # Frames captured but not delivered yet, plus the last delivered.
        self.buffer_size = math.ceil(self.latency / self.period) + 2
        # What `measure` reads (MarkerBallSensor: the FEM ball's nodes).
        self._ball = self.DeclareVectorInputPort(*input_port)
        self._frames = self.DeclareDiscreteState(
            self.buffer_size * FRAME_SIZE)
        self.DeclareInitializationDiscreteUpdateEvent(self._capture)
        # Captures just before the controller's tick (see ticks.SAMPLE_LEAD)
        # and before the estimator reads the output at that tick.
        self.DeclarePeriodicDiscreteUpdateEvent(
            self.period, self.period - 2 * SAMPLE_LEAD, self._capture)
        self.DeclareVectorOutputPort("ball_measurement", FRAME_SIZE,
                                     self._calc_measurement)

    def frame_index(self, t):
        """Which capture (0, 1, ...) happens at time t."""
        return int(math.floor((t + 2 * SAMPLE_LEAD) / self.period + 1e-6))

    def measure(self, x, j):
        """Frame j captured from ball state x (noise and dropout applied)."""
        noise = self._noise.sample(j)
        R_WC = exp_so3(self._orientation_noise * noise[3:]) @ (
            quaternion_to_rotation(x[BALL_QUATERNION]))
        return self.frame(j, x[BALL_POSITION]
                          + self._position_noise * noise[:3],
                          R_WC)

    def frame(self, j, p_WC, R_WC):
        """Frame j showing the pose (p_WC, R_WC), lost (valid 0) with the
        dropout rate; its time stamp is set at capture."""
        frame = np.zeros(FRAME_SIZE)
        frame[FRAME_VALID] = float(
            self._dropout.sample(j)[0] >= self._dropout_rate)
        frame[FRAME_POSITION] = p_WC
        frame[FRAME_QUATERNION] = rotation_to_quaternion(R_WC)
        return frame

    def _capture(self, context, discrete_state):
        t = context.get_time()
        frames = context.get_discrete_state(self._frames).value().reshape(
            self.buffer_size, FRAME_SIZE)
        frame = self.measure(self._ball.Eval(context), self.frame_index(t))
        if frame[FRAME_VALID] == 0:
            return  # lost: nothing arrives (the state is left as it was)
        frame[FRAME_STAMP] = t
        discrete_state.set_value(self._frames, np.vstack(
            [frame, frames[:-1]]).ravel())

    def delivered(self, frames, t):
        """The newest valid frame with capture time + latency <= t."""
        for frame in frames:
            if (frame[FRAME_VALID] > 0
                    and frame[FRAME_STAMP] + self.latency <= t + 1e-9):
                return frame
        return np.zeros(FRAME_SIZE)

    def _calc_measurement(self, context, output: BasicVector):
        frames = context.get_discrete_state(self._frames).value().reshape(
            self.buffer_size, FRAME_SIZE)
        output.SetFromVector(self.delivered(frames, context.get_time()))
