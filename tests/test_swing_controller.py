"""The SwingController LeafSystem (control/feet/swing.py) driven through its
ports: the lift-off latch copies the stance feet's positions (and, matching the
support, their horizontal velocities, bounded); a swing leg's reference
starts at its latched lift-off point and ends at its foothold, leaving and
landing with the latched and the given support velocities when
`match_support` is on and at rest when it is off; stance legs get their
lift-off point with zero velocity and acceleration."""

import numpy as np
import pytest

from drake_ballbot.control.feet.gait import Gait
from drake_ballbot.control.feet.swing import MAX_LIFTOFF_SPEED, SwingController
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.core import robot
from drake_ballbot.core.rotations import rotation_z
from drake_ballbot.scenario import SwingConfig

from oracles.feet import swing_point

PERIOD = 0.002
TROT = Gait.named("trot")
# Trot at t = 0: FR and HL in stance, FL and HR in swing.
CONTACT = np.array([1.0, 0.0, 0.0, 1.0])
SWING_LEGS = (1, 2)
STANCE_LEGS = (0, 3)


def _quaternion_z(yaw):
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def _robot_state(rng, v_scale=0.0):
    """A standing robot (stand pose with small joint perturbations, a yaw),
    trunk at the stance height over flat ground; random velocities of
    scale `v_scale`."""
    q = np.zeros(19)
    q[:4] = _quaternion_z(0.4)
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4) + rng.normal(scale=0.05,
                                                              size=12)
    q[4:6] = rng.normal(scale=0.2, size=2)
    q[6] = robot.FOOT_RADIUS - robot.feet_in_trunk(q[7:])[:, 2].mean()
    v = rng.normal(scale=v_scale, size=18)
    return np.concatenate([q, v])


def _make(match_support, x, contact, phase, footholds, velocities):
    system = SwingController(TROT, SwingConfig(), PERIOD,
                             match_support=match_support)
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, x)
    system.GetInputPort("contact").FixValue(context, contact)
    system.GetInputPort("phase").FixValue(context, phase)
    system.GetInputPort("footholds").FixValue(context, footholds.ravel())
    system.GetInputPort("foothold_velocities").FixValue(context,
                                                        velocities.ravel())
    return system, context


def _latch_all_feet(system, context):
    """Latches with every leg in stance, then restores the trot contact."""
    port = system.GetInputPort("contact")
    contact = port.Eval(context).copy()
    port.FixValue(context, np.ones(4))
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    port.FixValue(context, contact)


def _reference(system, context):
    """The held reference after the tick's update, with the inputs as they
    are now."""
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    ref = system.GetOutputPort("swing_reference").Eval(context)
    assert ref.shape == (36,)
    return ref.reshape(3, 4, 3)  # position, velocity, acceleration


def _footholds(state, rng):
    footholds = state.p_WF + rng.normal(scale=0.05, size=(4, 3))
    footholds[:, 2] = robot.FOOT_RADIUS
    return footholds


def test_latch_copies_stance_feet_only():
    rng = np.random.default_rng(1)
    x = _robot_state(rng, v_scale=0.3)
    state = RobotState.from_vector(x)
    system, context = _make(True, x, CONTACT, np.zeros(4),
                            _footholds(state, rng),
                            rng.normal(size=(4, 3)))
    before = rng.normal(size=24)
    context.SetDiscreteState(0, before)
    latched = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value().reshape(2, 4, 3)
    previous = before.reshape(2, 4, 3)
    for i in STANCE_LEGS:
        np.testing.assert_allclose(latched[0, i], state.p_WF[i], atol=1e-12)
        expected_v = state.v_WF[i].copy()
        expected_v[2] = 0.0
        np.testing.assert_allclose(latched[1, i], expected_v, atol=1e-12)
    # Swing legs keep what they had.
    for i in SWING_LEGS:
        np.testing.assert_array_equal(latched[:, i], previous[:, i])


def test_initialization_latches_the_stance_feet():
    rng = np.random.default_rng(2)
    x = _robot_state(rng)
    state = RobotState.from_vector(x)
    system, context = _make(False, x, np.ones(4), np.zeros(4),
                            _footholds(state, rng), np.zeros((4, 3)))
    system.ExecuteInitializationEvents(context)
    latched = context.get_discrete_state(0).value().reshape(2, 4, 3)
    np.testing.assert_allclose(latched[0], state.p_WF, atol=1e-12)
    np.testing.assert_array_equal(latched[1], np.zeros((4, 3)))
    # The latched points are the feet: FK through the trunk pose.
    p_WF = (x[4:7] + (robot.feet_in_trunk(x[7:19]))
            @ rotation_z(0.4).T)
    np.testing.assert_allclose(latched[0], p_WF, atol=1e-12)


def test_liftoff_velocity_is_bounded():
    rng = np.random.default_rng(3)
    x = _robot_state(rng)
    x[19 + 3:19 + 5] = [5.0, -4.0]  # trunk moving much faster than the cap
    state = RobotState.from_vector(x)
    system, context = _make(True, x, np.ones(4), np.zeros(4),
                            _footholds(state, rng), np.zeros((4, 3)))
    latched = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value().reshape(2, 4, 3)
    v = state.v_WF.copy()
    assert np.all(np.abs(v[:, :2]) > MAX_LIFTOFF_SPEED)
    np.testing.assert_allclose(latched[1, :, 0], MAX_LIFTOFF_SPEED)
    np.testing.assert_allclose(latched[1, :, 1], -MAX_LIFTOFF_SPEED)
    np.testing.assert_array_equal(latched[1, :, 2], 0.0)


@pytest.mark.parametrize("match_support", [False, True])
def test_swing_starts_at_liftoff_and_ends_at_foothold(match_support):
    rng = np.random.default_rng(4)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    footholds = _footholds(state, rng)
    velocities = rng.normal(scale=0.3, size=(4, 3))
    system, context = _make(match_support, x, CONTACT, np.zeros(4),
                            footholds, velocities)
    _latch_all_feet(system, context)
    phase_port = system.GetInputPort("phase")

    phase_port.FixValue(context, np.zeros(4))
    p, v, a = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(p[i], state.p_WF[i], atol=1e-12)
        assert v[i, 2] == pytest.approx(0.0, abs=1e-12)
    phase_port.FixValue(context, np.ones(4))
    p, v, a = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(p[i], footholds[i], atol=1e-12)
        assert v[i, 2] == pytest.approx(0.0, abs=1e-12)
    # Mid-swing the foot is at the apex above the higher end point.
    phase_port.FixValue(context, np.full(4, 0.5))
    p, _, _ = _reference(system, context)
    for i in SWING_LEGS:
        apex = max(state.p_WF[i, 2], footholds[i, 2]) + SwingConfig().height
        assert p[i, 2] == pytest.approx(apex, abs=1e-12)


def test_stance_legs_hold_their_liftoff_point():
    rng = np.random.default_rng(5)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    system, context = _make(True, x, CONTACT, np.array([0.3, 0.6, 0.6, 0.3]),
                            _footholds(state, rng),
                            rng.normal(scale=0.3, size=(4, 3)))
    _latch_all_feet(system, context)
    p, v, a = _reference(system, context)
    for i in STANCE_LEGS:
        np.testing.assert_allclose(p[i], state.p_WF[i], atol=1e-12)
        np.testing.assert_array_equal(v[i], np.zeros(3))
        np.testing.assert_array_equal(a[i], np.zeros(3))
    # Swing legs mid-way are moving (not held).
    for i in SWING_LEGS:
        assert np.linalg.norm(v[i]) > 0.05


def test_match_support_leaves_and_lands_with_the_support():
    rng = np.random.default_rng(6)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    footholds = _footholds(state, rng)
    velocities = rng.normal(scale=0.3, size=(4, 3))
    system, context = _make(True, x, CONTACT, np.zeros(4), footholds,
                            velocities)
    _latch_all_feet(system, context)
    assert np.all(np.abs(state.v_WF[:, :2]) < MAX_LIFTOFF_SPEED)
    _, v, _ = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(v[i, :2], state.v_WF[i, :2], atol=1e-12)
        assert np.linalg.norm(v[i, :2]) > 0.01
    system.GetInputPort("phase").FixValue(context, np.ones(4))
    _, v, _ = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(v[i, :2], velocities[i, :2], atol=1e-12)


def test_without_match_support_the_swing_leaves_at_rest():
    rng = np.random.default_rng(7)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    system, context = _make(False, x, CONTACT, np.zeros(4),
                            _footholds(state, rng), np.zeros((4, 3)))
    _latch_all_feet(system, context)
    assert np.linalg.norm(state.v_WF[list(SWING_LEGS), :2]) > 0.05
    latched = context.get_discrete_state(0).value().reshape(2, 4, 3)
    np.testing.assert_array_equal(latched[1], np.zeros((4, 3)))
    _, v, _ = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(v[i], 0.0, atol=1e-12)
    system.GetInputPort("phase").FixValue(context, np.ones(4))
    _, v, _ = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(v[i], 0.0, atol=1e-12)


def test_without_match_support_the_swing_lands_at_rest():
    rng = np.random.default_rng(8)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    velocities = rng.normal(scale=0.3, size=(4, 3))
    system, context = _make(False, x, CONTACT, np.ones(4),
                            _footholds(state, rng), velocities)
    _latch_all_feet(system, context)
    _, v, _ = _reference(system, context)
    for i in SWING_LEGS:
        np.testing.assert_allclose(v[i], 0.0, atol=1e-12)


@pytest.mark.parametrize("match_support", [False, True])
def test_swing_legs_follow_swing_point_with_their_own_swing_times(
        match_support):
    """Each swing leg's reference is swing_point from its latched lift-off
    point (and velocity, matching the support) to its foothold at its
    phase over its own swing time; here every leg's differs."""
    gait = Gait("uneven", 0.3, (0.0, 0.5, 0.25, 0.75), (0.5, 0.4, 0.6, 0.3))
    rng = np.random.default_rng(9)
    x = _robot_state(rng, v_scale=0.2)
    state = RobotState.from_vector(x)
    footholds = _footholds(state, rng)
    velocities = rng.normal(scale=0.3, size=(4, 3))
    phase = np.array([0.2, 0.45, 0.55, 0.8])
    system = SwingController(gait, SwingConfig(), PERIOD,
                             match_support=match_support)
    context = system.CreateDefaultContext()
    for name, value in (("robot_state", x), ("contact", np.zeros(4)),
                        ("phase", phase), ("footholds", footholds.ravel()),
                        ("foothold_velocities", velocities.ravel())):
        system.GetInputPort(name).FixValue(context, value)
    _latch_all_feet(system, context)
    latched = context.get_discrete_state(0).value().reshape(2, 4, 3)
    reference = _reference(system, context)
    for i in range(4):
        expected = swing_point(
            latched[0, i], footholds[i], phase[i], gait.swing_time[i],
            SwingConfig().height, v0=latched[1, i],
            vf=velocities[i] if match_support else None)
        for k in range(3):
            np.testing.assert_allclose(reference[k, i], expected[k],
                                       rtol=1e-12, atol=1e-12)
