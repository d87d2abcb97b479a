"""Sensors (drake_ballbot/estimation/): each one driven through its ports
without a Simulator.  Over many samples the noise has the configured mean
and standard deviation (IMU: the run's bias and the white noise; encoders:
the quantization step and the rate noise; ball tracker: position and
orientation noise); the IMU measures specific force in the trunk frame;
the tracker delivers frames `latency` after capture and loses the
configured fraction; everything is reproducible from the seed."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.core.layouts import (
    FRAME_POSITION,
    FRAME_QUATERNION,
    FRAME_STAMP,
    FRAME_VALID,
)
from drake_ballbot.core.rotations import (
    log_so3,
    quaternion_to_rotation,
    rotation_to_quaternion,
)
from drake_ballbot.core.ticks import SAMPLE_LEAD
from drake_ballbot.scenario import (
    BallSensorConfig,
    ImuConfig,
    JointSensorsConfig,
)
from drake_ballbot.world.sensors.ball_sensor import BallSensor
from drake_ballbot.world.sensors.encoders import (
    JointEncoders,
    joint_resolution,
)
from drake_ballbot.world.sensors.imu import ImuSensor

from oracles.robot import rpy_to_rotation

PERIOD = 0.002
N = 4000
RPY = (0.1, -0.2, 0.7)


def _robot_state(rpy=RPY, w_WB=(0.3, -0.1, 0.5)):
    x = np.zeros(37)
    x[:4] = rotation_to_quaternion(rpy_to_rotation(rpy))
    x[4:7] = [0.1, 0.2, 1.3]
    x[7:19] = np.tile([0.05, -0.8, 1.6], 4)
    x[19:22] = w_WB
    x[25:37] = np.linspace(-2.0, 2.0, 12)
    return x


def _samples(system, context, port, n=N, period=PERIOD):
    """Readings at n successive ticks (sampled just before each tick, as
    the estimator reads them)."""
    out = []
    for k in range(n):
        context.SetTime(k * period + period - SAMPLE_LEAD)
        out.append(port.Eval(context).copy())
    return np.array(out)


def _within(mean, std, expected_mean, expected_std, n=N):
    """Sample statistics within 4.5 standard errors of the expected."""
    np.testing.assert_allclose(mean, expected_mean,
                               atol=4.5 * np.max(expected_std) / np.sqrt(n))
    np.testing.assert_allclose(std, expected_std, rtol=4.5 / np.sqrt(2 * n))


def test_imu_noise_bias_and_specific_force():
    config = ImuConfig(gyro_noise=0.01, gyro_bias=0.002, accel_noise=0.05,
                       accel_bias=0.03)
    imu = ImuSensor(config, period=PERIOD, seed=3)
    context = imu.CreateDefaultContext()
    x = _robot_state()
    a_WBo = np.array([0.5, -0.2, 1.0])
    vdot = np.concatenate([np.zeros(3), a_WBo, np.zeros(12)])
    imu.GetInputPort("robot_state").FixValue(context, x)
    imu.GetInputPort("generalized_acceleration").FixValue(context, vdot)
    readings = _samples(imu, context, imu.get_output_port())
    R_WB = rpy_to_rotation(RPY)
    # The gyro reads w in the trunk frame; the accelerometer reads specific
    # force a - g in the trunk frame (at rest and level: +9.81 up).
    truth = np.concatenate([R_WB.T @ x[19:22],
                            R_WB.T @ (a_WBo - [0.0, 0.0, -9.81])])
    np.testing.assert_allclose(imu.true_reading(x, vdot), truth,
                               atol=1e-12)
    expected_std = np.repeat([0.01, 0.05], 3)
    _within(readings.mean(axis=0), readings.std(axis=0), truth + imu.bias,
            expected_std)
    # The bias is a draw of N(0, bias^2) per axis, fixed for the run.
    assert np.all(imu.bias != 0.0)
    assert np.all(np.abs(imu.bias) < 5 * np.repeat([0.002, 0.03], 3))


def test_imu_level_at_rest_reads_gravity_up():
    imu = ImuSensor(dc.replace(ImuConfig(), gyro_noise=0.0, gyro_bias=0.0,
                               accel_noise=0.0, accel_bias=0.0),
                    period=PERIOD, seed=0)
    x = _robot_state(rpy=(0.0, 0.0, 1.0), w_WB=(0.0, 0.0, 0.0))
    np.testing.assert_allclose(imu.true_reading(x, np.zeros(18)),
                               [0, 0, 0, 0, 0, 9.81], atol=1e-12)


def test_imu_samples_are_reproducible_and_depend_on_the_seed():
    config = ImuConfig()
    runs = []
    for seed in (5, 5, 6):
        imu = ImuSensor(config, period=PERIOD, seed=seed)
        context = imu.CreateDefaultContext()
        imu.GetInputPort("robot_state").FixValue(context, _robot_state())
        imu.GetInputPort("generalized_acceleration").FixValue(
            context, np.zeros(18))
        runs.append(_samples(imu, context, imu.get_output_port(), n=50))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert not np.allclose(runs[0], runs[2])
    # One draw per tick: two reads inside one tick agree.
    imu = ImuSensor(config, period=PERIOD, seed=5)
    context = imu.CreateDefaultContext()
    imu.GetInputPort("robot_state").FixValue(context, _robot_state())
    imu.GetInputPort("generalized_acceleration").FixValue(context,
                                                          np.zeros(18))
    context.SetTime(0.1 - SAMPLE_LEAD)
    first = imu.get_output_port().Eval(context).copy()
    context.SetTime(0.1)
    np.testing.assert_array_equal(first, imu.get_output_port().Eval(context))


def test_encoders_quantize_angles_and_add_rate_noise():
    config = JointSensorsConfig(encoder_bits=14, position_noise=0.0,
                                velocity_noise=0.05)
    encoders = JointEncoders(config, period=PERIOD, seed=2)
    step = joint_resolution(14)
    np.testing.assert_allclose(step[:3], 2 * np.pi / 2**14 / np.array(
        [6.0, 6.0, 9.33]))
    context = encoders.CreateDefaultContext()
    x = _robot_state()
    encoders.get_input_port().FixValue(context, x)
    readings = _samples(encoders, context, encoders.get_output_port())
    q = readings[:, :12]
    # Angles: the true angle rounded to the encoder's step, every sample.
    np.testing.assert_allclose(q, np.tile(np.round(x[7:19] / step) * step,
                                          (N, 1)), atol=1e-12)
    assert np.all(np.abs(q[0] - x[7:19]) <= step / 2 + 1e-12)
    v = readings[:, 12:]
    _within(v.mean(axis=0), v.std(axis=0), x[25:37], np.full(12, 0.05))


def test_encoder_position_noise():
    config = JointSensorsConfig(encoder_bits=0, position_noise=0.002,
                                velocity_noise=0.0)
    encoders = JointEncoders(config, period=PERIOD, seed=9)
    context = encoders.CreateDefaultContext()
    x = _robot_state()
    encoders.get_input_port().FixValue(context, x)
    readings = _samples(encoders, context, encoders.get_output_port())
    _within(readings[:, :12].mean(axis=0), readings[:, :12].std(axis=0),
            x[7:19], np.full(12, 0.002))
    np.testing.assert_array_equal(readings[:, 12:],
                                  np.tile(x[25:37], (N, 1)))


def _ball_state(p=(0.3, -0.2, 0.99), rpy=(0.4, -0.3, 1.2)):
    x = np.zeros(13)
    x[:4] = rotation_to_quaternion(rpy_to_rotation(rpy))
    x[4:7] = p
    return x


def _advance(sensor, context, t):
    """Runs the sensor's capture event at time t (as a Simulator would)."""
    context.SetTime(t)
    update = sensor.EvalUniquePeriodicDiscreteUpdate(context)
    context.SetDiscreteState(update)


def _capture_times(sensor, duration):
    first = sensor.period - 2 * SAMPLE_LEAD
    return first + sensor.period * np.arange(
        int(np.floor((duration - first) / sensor.period)) + 1)


def test_ball_sensor_noise_statistics():
    config = BallSensorConfig(rate=100.0, position_noise=0.002,
                              orientation_noise=0.01, latency=0.0)
    sensor = BallSensor(config, seed=4)
    context = sensor.CreateDefaultContext()
    x = _ball_state()
    sensor.get_input_port().FixValue(context, x)
    frames = []
    for t in _capture_times(sensor, 20.0):
        _advance(sensor, context, t)
        frames.append(sensor.get_output_port().Eval(context).copy())
    frames = np.array(frames)
    n = len(frames)
    assert n >= 1990 and np.all(frames[:, FRAME_VALID] == 1.0)
    p = frames[:, FRAME_POSITION]
    _within(p.mean(axis=0), p.std(axis=0), x[4:7], np.full(3, 0.002), n)
    R_true = quaternion_to_rotation(x[:4])
    angles = np.array([log_so3(quaternion_to_rotation(q) @ R_true.T)
                       for q in frames[:, FRAME_QUATERNION]])
    _within(angles.mean(axis=0), angles.std(axis=0), np.zeros(3),
            np.full(3, 0.01), n)


def test_ball_sensor_latency_by_a_step():
    """The ball jumps at 0.5 s: the first frame showing it is captured at
    the first capture after the jump and delivered `latency` later."""
    latency = 0.013
    config = BallSensorConfig(rate=200.0, position_noise=0.0,
                              orientation_noise=0.0, latency=latency)
    sensor = BallSensor(config, seed=0)
    context = sensor.CreateDefaultContext()
    before, after = _ball_state(p=(0.0, 0.0, 1.0)), _ball_state(
        p=(0.1, 0.0, 1.0))
    captures = _capture_times(sensor, 1.0)
    seen = []
    step_time = 0.5
    for t in np.arange(0.0, 1.0, 0.0005):
        while captures.size and captures[0] <= t + 1e-12:
            sensor.get_input_port().FixValue(
                context, after if captures[0] >= step_time else before)
            _advance(sensor, context, captures[0])
            captures = captures[1:]
        context.SetTime(t)
        frame = sensor.get_output_port().Eval(context)
        seen.append((t, frame[FRAME_VALID], frame[FRAME_STAMP],
                     frame[FRAME_POSITION][0]))
    seen = np.array(seen)
    first_capture = _capture_times(sensor, 1.0)
    first_capture = first_capture[first_capture >= step_time][0]
    shows_step = seen[seen[:, 3] > 0.05]
    assert shows_step[0, 2] == pytest.approx(first_capture)
    assert shows_step[0, 0] == pytest.approx(first_capture + latency,
                                             abs=0.0005)
    # Nothing is delivered before the first frame's latency has passed.
    assert np.all(seen[seen[:, 0] < latency - 1e-9, 1] == 0.0)


def test_ball_sensor_dropout_fraction_and_reproducibility():
    config = BallSensorConfig(rate=100.0, latency=0.0)

    def delivered_stamps(seed, rate):
        sensor = BallSensor(config, dropout_rate=rate, seed=seed)
        context = sensor.CreateDefaultContext()
        sensor.get_input_port().FixValue(context, _ball_state())
        stamps = []
        for t in _capture_times(sensor, 30.0):
            _advance(sensor, context, t)
            stamps.append(sensor.get_output_port().Eval(context)[FRAME_STAMP])
        return np.array(stamps)

    stamps = delivered_stamps(1, 0.3)
    new = np.diff(stamps, prepend=-1.0) > 0
    n = new.size
    assert new.mean() == pytest.approx(0.7, abs=4.5 * np.sqrt(
        0.21 / n))
    # A lost frame leaves the last one that arrived on the output.
    assert np.all(stamps[~new] == np.maximum.accumulate(stamps)[~new])
    np.testing.assert_array_equal(stamps, delivered_stamps(1, 0.3))
    assert not np.array_equal(stamps, delivered_stamps(2, 0.3))
    assert np.all(np.diff(delivered_stamps(1, 0.0)) > 0)
