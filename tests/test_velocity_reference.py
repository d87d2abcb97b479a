"""The flat-ground velocity reference
(control/reference/velocity_reference.py): the command ramp and the
interpolated profile; the VelocityReference system's initialization at the
measured x, y, yaw, its periodic integration of the command rotated by the
measured yaw, the position leash, and the body_reference output."""

import numpy as np
import pytest

from drake_ballbot.core import robot
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.control.reference.velocity_reference import (
    POSITION_LEASH,
    VelocityReference,
    velocity_command,
)
from drake_ballbot.scenario import ReferenceConfig

PERIOD = 0.002
BODY_HEIGHT = 0.28


def _robot_state(xy, yaw, rng):
    q = np.zeros(19)
    q[:4] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    q[4:7] = [xy[0], xy[1], 0.3]
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    v = rng.normal(scale=0.1, size=18)
    return np.concatenate([q, v])


def _system(config, x):
    system = VelocityReference(config, BODY_HEIGHT, PERIOD)
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, x)
    return system, context


def _rotated(yaw, vx, vy):
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([c * vx - s * vy, s * vx + c * vy])


def test_constant_command_ramps_up():
    config = ReferenceConfig(kind="velocity", vx=0.4, vy=-0.2, yaw_rate=0.3,
                             ramp_time=0.8)
    full = np.array([0.4, -0.2, 0.3])
    np.testing.assert_allclose(velocity_command(config, 0.0), 0.0)
    np.testing.assert_allclose(velocity_command(config, 0.2), 0.25 * full)
    np.testing.assert_allclose(velocity_command(config, 0.6), 0.75 * full)
    np.testing.assert_allclose(velocity_command(config, 0.8), full)
    np.testing.assert_allclose(velocity_command(config, 5.0), full)
    config.ramp_time = 0.0
    np.testing.assert_allclose(velocity_command(config, 0.0), full)


def test_profile_rows_are_interpolated():
    config = ReferenceConfig(
        kind="velocity", vx=9.0, vy=9.0, yaw_rate=9.0, ramp_time=1.0,
        profile=[[0.0, 0.0, 0.0, 0.0], [1.0, 0.5, 0.0, 0.2],
                 [3.0, 0.5, 0.4, -0.2]])
    # The profile replaces the (ramped) constant command.
    np.testing.assert_allclose(velocity_command(config, 0.0), [0, 0, 0])
    np.testing.assert_allclose(velocity_command(config, 0.5),
                               [0.25, 0.0, 0.1])
    np.testing.assert_allclose(velocity_command(config, 1.0),
                               [0.5, 0.0, 0.2])
    np.testing.assert_allclose(velocity_command(config, 2.5),
                               [0.5, 0.3, -0.1])
    # Held at the last row afterwards.
    np.testing.assert_allclose(velocity_command(config, 7.0),
                               [0.5, 0.4, -0.2])


def test_initialization_takes_the_measured_pose():
    rng = np.random.default_rng(11)
    x = _robot_state([0.7, -1.3], 2.1, rng)
    system, context = _system(ReferenceConfig(kind="velocity", vx=0.5), x)
    context.SetDiscreteState(0, np.array([9.0, 9.0, 9.0]))
    system.ExecuteInitializationEvents(context)
    np.testing.assert_allclose(context.get_discrete_state(0).value(),
                               [0.7, -1.3, 2.1], atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.9, -2.5])
def test_update_integrates_the_rotated_command(yaw):
    rng = np.random.default_rng(12)
    config = ReferenceConfig(kind="velocity", vx=0.5, vy=0.2, yaw_rate=-0.4,
                             ramp_time=1.0)
    x = _robot_state([0.2, 0.1], yaw, rng)
    system, context = _system(config, x)
    t = 0.5
    context.SetTime(t)
    desired = np.array([0.23, 0.08, yaw + 0.05])  # inside the leash
    context.SetDiscreteState(0, desired)
    updated = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    # Half-way through the ramp: half the command, rotated into W.
    v_W = _rotated(yaw, 0.25, 0.1)
    np.testing.assert_allclose(updated[:2], desired[:2] + PERIOD * v_W,
                               atol=1e-12)
    assert updated[2] == pytest.approx(desired[2] + PERIOD * (-0.2),
                                       abs=1e-12)


def test_position_is_held_on_the_leash():
    rng = np.random.default_rng(13)
    config = ReferenceConfig(kind="velocity", vx=0.5, ramp_time=0.0)
    x = _robot_state([1.0, -2.0], 0.0, rng)
    system, context = _system(config, x)
    # Far ahead in x, far behind in y: clipped to the measured +- leash.
    context.SetDiscreteState(0, np.array([1.5, -2.6, 0.3]))
    updated = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    np.testing.assert_allclose(updated[:2], [1.0 + POSITION_LEASH,
                                             -2.0 - POSITION_LEASH],
                               atol=1e-12)
    # The yaw is not leashed.
    assert updated[2] == pytest.approx(0.3, abs=1e-12)
    # Integrating from the leash's edge outwards stays on it.
    context.SetDiscreteState(0, updated)
    again = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    assert again[0] == pytest.approx(1.0 + POSITION_LEASH, abs=1e-12)
    # Just inside the leash, the update moves freely.
    context.SetDiscreteState(0, np.array([1.09, -2.0, 0.0]))
    inside = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value()
    assert inside[0] == pytest.approx(1.09 + PERIOD * 0.5, abs=1e-12)


def test_body_reference_output():
    rng = np.random.default_rng(14)
    config = ReferenceConfig(kind="velocity", vx=0.3, vy=-0.1, yaw_rate=0.6,
                             ramp_time=0.0)
    yaw = 1.2
    x = _robot_state([0.0, 0.0], yaw, rng)
    system, context = _system(config, x)
    context.SetTime(0.3)
    context.SetDiscreteState(0, np.array([0.04, -0.03, 1.25]))
    # The output is held: the tick's update integrates the pose and holds
    # the reference.
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    ref = BodyReference(system.GetOutputPort("body_reference").Eval(context))
    v_W = _rotated(yaw, 0.3, -0.1)
    assert (ref.x, ref.y, ref.yaw) == pytest.approx(
        (0.04 + PERIOD * v_W[0], -0.03 + PERIOD * v_W[1],
         1.25 + PERIOD * 0.6), abs=1e-12)
    assert ref.z == pytest.approx(robot.FOOT_RADIUS + BODY_HEIGHT, abs=1e-12)
    np.testing.assert_allclose([ref.vx, ref.vy], _rotated(yaw, 0.3, -0.1),
                               atol=1e-12)
    assert ref.wz == pytest.approx(0.6, abs=1e-12)
    for name in ("roll", "pitch", "vz", "wx", "wy"):
        assert getattr(ref, name) == 0.0
