"""The StandController (control/stand.py) through its ports: desired_state
is the held joint angles with zero joint velocities, whatever the robot
state; actuation (the feed-forward torque) is zero."""

import numpy as np
import pytest

from drake_ballbot.core import robot
from drake_ballbot.control.stand import StandController


@pytest.fixture
def q_joints():
    rng = np.random.default_rng(21)
    return np.tile(robot.STAND_JOINT_ANGLES, 4) + rng.normal(scale=0.1,
                                                             size=12)


def test_ports(q_joints):
    system = StandController(q_joints)
    assert system.num_input_ports() == 1 and system.num_output_ports() == 2
    assert system.GetInputPort("robot_state").size() == 37
    assert system.GetOutputPort("actuation").size() == 12
    assert system.GetOutputPort("desired_state").size() == 24


def test_desired_state_and_zero_actuation(q_joints):
    system = StandController(q_joints)
    context = system.CreateDefaultContext()
    rng = np.random.default_rng(22)
    for _ in range(3):
        system.GetInputPort("robot_state").FixValue(
            context, rng.normal(size=37))
        context.SetTime(rng.uniform(0.0, 10.0))
        desired = system.GetOutputPort("desired_state").Eval(context)
        np.testing.assert_array_equal(desired[:12], q_joints)
        np.testing.assert_array_equal(desired[12:], np.zeros(12))
        np.testing.assert_array_equal(
            system.GetOutputPort("actuation").Eval(context), np.zeros(12))


def test_targets_are_a_copy(q_joints):
    """Changing the caller's array later does not move the targets."""
    held = q_joints.copy()
    system = StandController(q_joints)
    q_joints[:] = 0.0
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, np.zeros(37))
    np.testing.assert_array_equal(
        system.GetOutputPort("desired_state").Eval(context)[:12], held)
