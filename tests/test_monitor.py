"""Fall detection (monitor.py): geometric_fall_reason for a level robot
standing on the ball (none), a trunk at the ground (1), a trunk box touching
the ball (2), roll (3) and pitch (4) beyond max_tilt, each just inside and
just beyond its limit; contact_fall_reason for each contact flag; each
contact fall reason triggered by a constructed contact in a real plant (a
shank in the ball, a knee on the ground, a foot on the ground beside the
ball) through the ContactForceReporter; and the FallMonitor system's
periodic update, which records fell/time/reason in its state, reports the
termination, keeps it once fallen, counts "no foot on the ball" (5) only
when no foot touches the ball for longer than off_ball_time, and stops on a
non-finite state."""

import numpy as np
import pytest
from pydrake.systems.framework import EventStatus

from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.core import robot
from drake_ballbot.run.monitor import FALL_REASONS, REASON, FallMonitor
from drake_ballbot.scenario import FallConfig, scenario_from_data
from drake_ballbot.world import scene as scene_module, stance
from drake_ballbot.world.contact_forces import (
    ContactFlags,
    ContactForceReporter,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from oracles.robot import BallState, rpy_to_rotation
from oracles.run import (
    contact_fall_reason,
    feet_on_ball,
    geometric_fall_reason,
)


RADIUS = 1.0
HALF_HEIGHT = 0.5 * robot.TRUNK_COLLISION_BOX[2]
CONFIG = FallConfig()            # max_tilt 0.7, clearance 0.005
OFF_BALL_TIME = 0.26


def _quaternion(rpy):
    """wxyz of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = 0.5 * np.asarray(rpy, float)
    cr, sr, cp, sp, cy, sy = (np.cos(r), np.sin(r), np.cos(p), np.sin(p),
                              np.cos(y), np.sin(y))
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def _robot(p_WB, rpy=(0.0, 0.0, 0.0), q_joints=None):
    q = np.zeros(19)
    q[:4] = _quaternion(rpy)
    q[4:7] = p_WB
    q[7:] = (np.tile(robot.STAND_JOINT_ANGLES, 4) if q_joints is None
             else q_joints)
    return np.concatenate([q, np.zeros(18)])


def _ball(centre):
    x = np.zeros(13)
    x[0] = 1.0
    x[4:7] = centre
    return x


def _on_the_ball():
    """The scene's starting stance: feet on the default ball, trunk level."""
    X_WB, q_joints = stance.nominal_stance(scenario_from_data(
        {"ball": {}}))
    return _robot(X_WB.translation(), q_joints=q_joints), _ball(
        [0.0, 0.0, RADIUS])


def _reason(x, ball=None):
    state = RobotState.from_vector(x)
    return geometric_fall_reason(
        state, None if ball is None else BallState.from_vector(ball).p_WC,
        RADIUS, CONFIG)


def _flags(**set_flags):
    """ContactFlags with the named flags set; by default every foot on the
    ball and nothing else."""
    flags = ContactFlags(np.zeros(len(ContactFlags._fields)))
    for leg in robot.LEGS:
        setattr(flags, f"foot_ball_{leg}", 1.0)
    for name, value in set_flags.items():
        setattr(flags, name, value)
    return flags[:].copy()


def test_quaternion_helper_matches_rpy():
    rpy = np.array([0.3, -0.2, 1.1])
    state = RobotState.from_vector(_robot([0, 0, 1], rpy))
    np.testing.assert_allclose(state.R_WB, rpy_to_rotation(rpy), atol=1e-12)


def test_standing_on_the_ball_is_no_fall():
    x, ball = _on_the_ball()
    assert _reason(x, ball) == 0
    assert FALL_REASONS[0] == ""
    # Level robot standing on flat ground, too.
    assert _reason(_robot([0, 0, 0.3])) == 0


def test_trunk_at_the_ground():
    clearance = CONFIG.trunk_clearance
    assert _reason(_robot([0, 0, HALF_HEIGHT + clearance + 1e-3])) == 0
    assert _reason(_robot([0, 0, HALF_HEIGHT + clearance - 1e-3])) == 1
    assert _reason(_robot([0, 0, 0.02])) == 1
    # Tilted: the lowest corner counts.  Pitch 0.3 drops a corner by
    # (L/2) sin 0.3 + (H/2)(cos 0.3 - 1) relative to the level box's bottom.
    L, _, H = robot.TRUNK_COLLISION_BOX
    drop = 0.5 * L * np.sin(0.3) + 0.5 * H * (np.cos(0.3) - 1)
    z = HALF_HEIGHT + clearance + drop
    assert _reason(_robot([0, 0, z + 1e-3], (0, 0.3, 0))) == 0
    assert _reason(_robot([0, 0, z - 1e-3], (0, 0.3, 0))) == 1
    # The ground check comes first.
    assert _reason(_robot([0, 0, 0.02], (0.9, 0, 0))) == 1


def test_trunk_box_touching_the_ball():
    x = _robot([0.3, -0.1, 2.5])
    gap = HALF_HEIGHT + RADIUS + CONFIG.trunk_clearance
    assert _reason(x, _ball([0.3, -0.1, 2.5 - gap - 1e-3])) == 0
    assert _reason(x, _ball([0.3, -0.1, 2.5 - gap + 1e-3])) == 2
    # Beside the box (along y): the box's half width counts, in the trunk
    # frame (yawed a quarter turn the half length does).
    half_w, half_l = 0.5 * robot.TRUNK_COLLISION_BOX[1], 0.5 * (
        robot.TRUNK_COLLISION_BOX[0])
    side = half_w + RADIUS + CONFIG.trunk_clearance
    assert _reason(x, _ball([0.3, -0.1 + side + 1e-3, 2.5])) == 0
    assert _reason(x, _ball([0.3, -0.1 + side - 1e-3, 2.5])) == 2
    yawed = _robot([0.3, -0.1, 2.5], (0, 0, np.pi / 2))
    assert _reason(yawed, _ball([0.3, -0.1 + side + 1e-3, 2.5])) == 2
    end = half_l + RADIUS + CONFIG.trunk_clearance
    assert _reason(yawed, _ball([0.3, -0.1 + end + 1e-3, 2.5])) == 0
    assert _reason(yawed, _ball([0.3, -0.1 + end - 1e-3, 2.5])) == 2


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_roll_and_pitch_beyond_the_limit(sign):
    limit = CONFIG.max_tilt
    for axis, reason in ((0, 3), (1, 4)):
        rpy = np.zeros(3)
        rpy[axis] = sign * (limit - 0.01)
        assert _reason(_robot([0, 0, 1.0], rpy)) == 0
        rpy[axis] = sign * (limit + 0.01)
        assert _reason(_robot([0, 0, 1.0], rpy)) == reason
    # Roll is reported before pitch; yaw does not count.
    assert _reason(_robot([0, 0, 1.0], (0.8, 0.8, 0.0))) == 3
    assert _reason(_robot([0, 0, 1.0], (0.0, 0.0, 3.0))) == 0


def test_contact_fall_reasons():
    assert contact_fall_reason(_flags(), True) == 0
    cases = {"trunk_ground": "trunk touched the ground",
             "trunk_ball": "trunk touched the ball",
             "leg_ball": "leg touched the ball",
             "leg_ground": "leg touched the ground",
             "foot_ground_HL": "foot on the ground"}
    for flag, reason in cases.items():
        assert FALL_REASONS[contact_fall_reason(
            _flags(**{flag: 1.0}), True)] == reason
    # On flat ground feet belong on the ground.
    assert contact_fall_reason(_flags(foot_ground_FR=1.0), False) == 0
    assert contact_fall_reason(_flags(leg_ground=1.0), False) == REASON[
        "leg touched the ground"]
    np.testing.assert_array_equal(feet_on_ball(_flags(foot_ball_FL=0.0)),
                                  [True, False, True, True])


def _scene_flags(data, x_robot, p_ball=None):
    """The ContactForceReporter's flags for the robot at x_robot (and the
    ball centre at p_ball) in a real plant of scenario `data`."""
    scenario = scenario_from_data(data)
    builder = DiagramBuilder()
    scene = scene_module.add_scene(builder, scenario)
    reporter = builder.AddSystem(ContactForceReporter(
        scene.plant, scene.foot_bodies, scene.ball_body,
        leg_bodies=scene.leg_bodies, trunk_body=scene.trunk_body))
    builder.Connect(scene.plant.get_contact_results_output_port(),
                    reporter.get_input_port())
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    scene.plant.SetPositions(plant_context, scene.robot, x_robot[:19])
    if p_ball is not None:
        q_ball = np.zeros(7)
        q_ball[0] = 1.0
        q_ball[4:] = p_ball
        scene.plant.SetPositions(plant_context, scene.ball, q_ball)
    # The plant's output ports are sampled at its steps: take one step so
    # that the contact results are those of this configuration.
    simulator.AdvanceTo(scene.plant.time_step())
    flags = reporter.GetOutputPort("contacts").Eval(
        reporter.GetMyContextFromRoot(context))
    return ContactFlags(flags.copy())


def test_standing_on_the_ball_touches_with_feet_only():
    x, ball = _on_the_ball()
    x = x.copy()
    x[6] -= 0.002   # the stance touches exactly; press the feet in a little
    flags = _scene_flags({"ball": {}}, x, ball[4:7])
    np.testing.assert_array_equal(feet_on_ball(flags[:]), [True] * 4)
    assert contact_fall_reason(flags[:], True) == 0


def test_shank_in_the_ball_is_a_leg_touching_it():
    # The robot lowered onto the ball with its knees bent far back: the
    # shanks lie along the sphere and dip into it.
    x, ball = _on_the_ball()
    x = x.copy()
    x[6] -= 0.10
    flags = _scene_flags({"ball": {}}, x, ball[4:7])
    assert flags.leg_ball == 1.0
    assert FALL_REASONS[contact_fall_reason(flags[:], True)] == (
        "leg touched the ball")


def test_knee_on_the_ground_and_foot_on_the_ground():
    # Flat ground, trunk low: the knees reach the ground before the trunk.
    low = _robot([0, 0, 0.08], q_joints=np.tile([0.0, -1.4, 2.7], 4))
    flags = _scene_flags({}, low)
    assert flags.leg_ground == 1.0 and flags.trunk_ground == 0.0
    assert FALL_REASONS[contact_fall_reason(flags[:], False)] == (
        "leg touched the ground")
    # Beside the ball, standing on the ground: feet on the ground is a fall
    # on a ball scene.
    standing = _robot([3.0, 0, 0.30])
    flags = _scene_flags({"ball": {}}, standing, [0.0, 0.0, RADIUS])
    assert all(getattr(flags, f"foot_ground_{leg}") == 1.0
               for leg in robot.LEGS)
    assert FALL_REASONS[contact_fall_reason(flags[:], True)] == (
        "foot on the ground")


def _monitor(x, ball, t, last_on_ball=0.0, ball_radius=RADIUS,
             flags=None):
    system = FallMonitor(CONFIG, ball_radius=ball_radius,
                         off_ball_time=OFF_BALL_TIME)
    context = system.CreateDefaultContext()
    system.GetInputPort("robot_state").FixValue(context, x)
    if flags is None:
        flags = _flags() if ball_radius is not None else np.zeros(
            len(ContactFlags._fields))
    system.GetInputPort("contacts").FixValue(context, flags)
    if ball_radius is not None:
        system.GetInputPort("ball_state").FixValue(context, ball)
    context.SetTime(t)
    context.SetDiscreteState(np.array([0.0, 0.0, 0.0, last_on_ball]))
    return system, context


_monitor_with = _monitor


def _update(system, context):
    return system.EvalUniquePeriodicDiscreteUpdate(context).get_vector(
        0).value().copy()


def _status(system, context):
    """The EventStatus of the monitor's periodic callback, called on a copy
    of the discrete state."""
    discrete = context.get_discrete_state().Clone()
    return system._check(context, discrete), discrete.get_vector(0).value()


def test_monitor_standing_is_quiet():
    x, ball = _on_the_ball()
    system, context = _monitor(x, ball, 0.37, last_on_ball=0.2)
    # Feet on the ball: the off-ball timer restarts at t.
    np.testing.assert_allclose(_update(system, context), [0, 0, 0, 0.37])
    status, _ = _status(system, context)
    assert status.severity() == EventStatus.Severity.kSucceeded
    np.testing.assert_array_equal(system.get_output_port().Eval(context),
                                  [0, 0, 0, 0.2])


def test_monitor_records_a_fall_and_terminates():
    x, ball = _on_the_ball()
    x[:4] = _quaternion((0.0, 0.75, 0.0))   # pitched beyond the limit
    assert _reason(x, ball) == 4
    system, context = _monitor(x, ball, 1.23, last_on_ball=1.2)
    updated = _update(system, context)
    np.testing.assert_allclose(updated[:3], [1.0, 1.23, 4.0])
    status, _ = _status(system, context)
    assert status.severity() == EventStatus.Severity.kReachedTermination
    assert status.message().endswith(FALL_REASONS[4])
    # Once fallen, the record stays (time and reason of the first fall) and
    # every check terminates, even after the robot looks fine again.
    context.SetDiscreteState(updated)
    x_ok, _ = _on_the_ball()
    system.GetInputPort("robot_state").FixValue(context, x_ok)
    context.SetTime(1.5)
    np.testing.assert_array_equal(_update(system, context), updated)
    status, _ = _status(system, context)
    assert status.severity() == EventStatus.Severity.kReachedTermination


def test_monitor_on_flat_ground():
    system, context = _monitor(_robot([0, 0, 0.03]), None, 0.5,
                               ball_radius=None)
    assert not system.HasInputPort("ball_state")
    np.testing.assert_allclose(_update(system, context)[:3], [1, 0.5, 1])
    system.GetInputPort("robot_state").FixValue(context, _robot([0, 0, 0.3]))
    # No ball: no off-ball timer, however long.
    context.SetTime(5.0)
    np.testing.assert_allclose(_update(system, context), [0, 0, 0, 0])


def test_no_foot_on_the_ball_for_too_long():
    x, ball = _on_the_ball()
    off = _flags(**{f"foot_ball_{leg}": 0.0 for leg in robot.LEGS})
    assert _reason(x, ball) == 0
    assert not np.any(feet_on_ball(off))
    last = 0.4

    def _monitor(x, ball, t, last):
        return _monitor_with(x, ball, t, last, flags=off)

    # A shorter gap is no fall, and the timer keeps its start.
    system, context = _monitor(x, ball, last + OFF_BALL_TIME - 0.01, last)
    np.testing.assert_allclose(_update(system, context), [0, 0, 0, last])
    status, _ = _status(system, context)
    assert status.severity() == EventStatus.Severity.kSucceeded
    # Longer than off_ball_time: reason 5.
    t = last + OFF_BALL_TIME + 0.01
    system, context = _monitor(x, ball, t, last)
    np.testing.assert_allclose(_update(system, context), [1, t, 5, last])
    status, _ = _status(system, context)
    assert status.severity() == EventStatus.Severity.kReachedTermination
    assert status.message().endswith(FALL_REASONS[5])
    # At t = 0 the timer starts even with no foot on the ball.
    system, context = _monitor(x, ball, 0.0, 0.0)
    np.testing.assert_allclose(_update(system, context), [0, 0, 0, 0])


def test_monitor_reads_the_contacts_and_a_non_finite_state():
    x, ball = _on_the_ball()
    system, context = _monitor(x, ball, 0.5, flags=_flags(leg_ball=1.0))
    np.testing.assert_allclose(_update(system, context)[:3],
                               [1, 0.5, REASON["leg touched the ball"]])
    x_nan = x.copy()
    x_nan[20] = np.nan
    system, context = _monitor(x_nan, ball, 0.6)
    np.testing.assert_allclose(_update(system, context)[:3],
                               [1, 0.6, REASON["non-finite state"]])
