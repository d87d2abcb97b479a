"""Foot placement (control/feet/footstep.py): the paper's foot placement QP
produces a reachable commanded ball torque with displacements tangent to the
sphere and within their bounds; with the default weights the displacements,
not the discarded force slacks, make the torque, and the planner driven
through its ports moves a foothold by centimetres when asked for a torque
the heuristic footholds cannot give, lands it on the sphere and reports the
touch-down torque error shrinking; drop_onto_sphere puts points on the
sphere; and the Raibert footholds of a standing robot are under its
hips.  The vectorized QP is pinned against one built foot by foot, the
held footholds against a fresh planner's whatever times (or gait) the
planner was asked before, and the QP's forces against each swing leg's
first loaded step."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot.core import robot
from drake_ballbot.control.ball_model import drop_onto_sphere
from drake_ballbot.control.feet.footstep import (
    TOUCHDOWN_DEPTH,
    FootholdPlanner,
    foot_placement_qp,
)
from drake_ballbot.control.feet.gait import Gait
from drake_ballbot.control.signals import BodyReference
from drake_ballbot.scenario import FootPlacementConfig, SwingConfig

RADIUS = 1.0
CENTRE = np.array([0.1, -0.2, RADIUS])
GROUND = CENTRE - [0.0, 0.0, RADIUS]


def _feet_on_ball(legs):
    hips = np.column_stack([robot.p_BF_nominal_xy + CENTRE[:2],
                            np.full(4, 3.0)])
    return drop_onto_sphere(hips, CENTRE, RADIUS + robot.FOOT_RADIUS)[legs]


def _problem(legs, seed):
    rng = np.random.default_rng(seed)
    feet = _feet_on_ball(legs)
    com = np.array([*CENTRE[:2], feet[:, 2].mean() + 0.28])
    f = np.column_stack([rng.uniform(-2, 2, size=(len(legs), 2)),
                         np.full(len(legs), 88.0 / len(legs))])
    return feet, com, f


def _ball_torque(r_b, f):
    return np.cross(r_b, -f).sum(axis=0)


def _xy(v):
    return np.asarray(v)[:2]


LEG_SETS = [[1, 2], [0, 3], [0, 1, 2, 3], [0, 1, 2]]


@pytest.mark.parametrize("legs", LEG_SETS)
def test_displacements_produce_the_ball_torque(legs):
    """With no weight on the robot's torque and force slacks made expensive,
    the displacements alone produce the commanded (reachable) torque."""
    feet, com, f = _problem(legs, 1)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    tau0 = _ball_torque(r_b, f)
    delta = np.array([1.2, -0.8, 0.0])
    errors = []
    for weight in (1e-2, 1e-4):
        config = dc.replace(FootPlacementConfig(), robot_torque_weight=0.0,
                            displacement_weight=weight, force_weight=1e6)
        dp, df = foot_placement_qp(f, r, r_b, p_b, tau0 + delta, config)
        np.testing.assert_allclose(np.sum(dp * p_b, axis=1), 0.0,
                                   atol=1e-10)
        assert np.abs(df).max() < 1e-3
        errors.append(np.linalg.norm(_xy(_ball_torque(r_b + dp, f)
                                         - (tau0 + delta))))
        assert np.linalg.norm(dp) > 0.005
    # The error shrinks with the proximity weight and is small at 1e-4.
    assert errors[1] < errors[0]
    assert errors[1] < 1e-3 * np.linalg.norm(delta)


@pytest.mark.parametrize("legs", LEG_SETS)
def test_torque_reached_without_changing_robot_torque(legs):
    """With both torque terms weighted and small proximity weights: the
    ball gets its (horizontal, hence reachable) torque and the torque on the
    robot does not change, footholds and force slacks together."""
    feet, com, f = _problem(legs, 2)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    tau0 = _ball_torque(r_b, f)
    delta = np.array([-0.7, 1.5, 0.0])
    config = dc.replace(FootPlacementConfig(), robot_torque_weight=1.0,
                        displacement_weight=1e-6, force_weight=1e-7,
                        max_displacement=1.0)
    dp, df = foot_placement_qp(f, r, r_b, p_b, tau0 + delta, config)
    np.testing.assert_allclose(np.sum(dp * p_b, axis=1), 0.0, atol=1e-10)
    tau_b = _ball_torque(r_b + dp, f) + np.cross(r_b, -df).sum(axis=0)
    d_tau_r = (np.cross(dp, f) + np.cross(r, df)).sum(axis=0)
    np.testing.assert_allclose(_xy(tau_b), _xy(tau0 + delta), atol=1e-4)
    np.testing.assert_allclose(d_tau_r, 0.0, atol=1e-4)


@pytest.mark.parametrize("legs", LEG_SETS)
def test_default_weights_move_feet_not_slacks(legs):
    """The slack is discarded, so by default the displacements do the work:
    most of a torque request the heuristic footholds cannot give is met by
    moving feet, each displacement within its bound."""
    feet, com, f = _problem(legs, 6)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    tau0 = _ball_torque(r_b, f)
    delta = np.array([0.6, -0.5, 0.0])
    config = FootPlacementConfig()
    dp, df = foot_placement_qp(f, r, r_b, p_b, tau0 + delta, config)
    by_feet = _xy(_ball_torque(r_b + dp, f) - tau0)
    by_slacks = _xy(np.cross(r_b, -df).sum(axis=0))
    assert by_feet @ _xy(delta) > 0.5 * _xy(delta) @ _xy(delta)
    assert np.linalg.norm(by_slacks) < 0.1 * np.linalg.norm(by_feet)
    assert np.abs(dp).max() <= config.max_displacement + 1e-9
    # A request beyond reach saturates at the bound.
    dp, _ = foot_placement_qp(f, r, r_b, p_b, tau0 + 100 * delta, config)
    assert np.abs(dp).max() == pytest.approx(config.max_displacement,
                                             abs=1e-9)


def test_no_torque_change_no_displacement():
    feet, com, f = _problem([0, 1, 2, 3], 3)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    dp, df = foot_placement_qp(f, r, r_b, p_b, _ball_torque(r_b, f),
                               FootPlacementConfig())
    np.testing.assert_allclose(dp, 0.0, atol=1e-12)
    np.testing.assert_allclose(df, 0.0, atol=1e-12)


def test_large_displacement_weight_keeps_feet_close():
    feet, com, f = _problem([1, 2], 4)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    tau_ref = _ball_torque(r_b, f) + [1.0, 1.0, 0.0]
    small = foot_placement_qp(f, r, r_b, p_b, tau_ref, dc.replace(
        FootPlacementConfig(), robot_torque_weight=0.0, force_weight=1e6,
        displacement_weight=1e-4))[0]
    large = foot_placement_qp(f, r, r_b, p_b, tau_ref, dc.replace(
        FootPlacementConfig(), robot_torque_weight=0.0, force_weight=1e6,
        displacement_weight=1e7))[0]
    assert np.linalg.norm(large) < 0.01 * np.linalg.norm(small)


def test_drop_onto_sphere():
    rng = np.random.default_rng(5)
    centre = np.array([0.3, -1.0, 0.8])
    points = rng.normal(scale=1.0, size=(40, 3)) + centre
    dropped = drop_onto_sphere(points, centre, 0.75)
    np.testing.assert_allclose(np.linalg.norm(dropped - centre, axis=1),
                               0.75, atol=1e-12)
    inside = np.linalg.norm(points[:, :2] - centre[:2], axis=1) < 0.75
    assert inside.any() and (~inside).any()
    # Inside the horizontal extent: straight down (or up), upper half.
    np.testing.assert_allclose(dropped[inside, :2], points[inside, :2],
                               atol=1e-12)
    assert np.all(dropped[inside, 2] >= centre[2])
    # Beyond it: the equator, in the same horizontal direction.
    d, e = points[~inside, :2] - centre[:2], dropped[~inside, :2] - centre[:2]
    np.testing.assert_allclose(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0], 0.0,
                               atol=1e-12)
    assert np.all(np.sum(d * e, axis=1) > 0)
    np.testing.assert_allclose(dropped[~inside, 2], centre[2], atol=1e-12)
    # One centre per point.
    centres = centre + rng.normal(scale=0.1, size=(40, 3))
    np.testing.assert_allclose(
        np.linalg.norm(drop_onto_sphere(points, centres, 0.75) - centres,
                       axis=1), 0.75, atol=1e-12)


def test_flat_footholds_of_standing_robot_under_hips():
    gait = Gait.named("trot", 0.26)
    planner = FootholdPlanner(gait, SwingConfig())
    context = planner.CreateDefaultContext()
    q = np.zeros(19)
    q[0] = 1.0
    q[4:7] = [0.5, -0.2, 0.30]
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    x = np.concatenate([q, np.zeros(18)])
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = q[4:7]
    planner.GetInputPort("robot_state").FixValue(context, x)
    planner.GetInputPort("body_reference").FixValue(context, ref[:])
    for t in (0.0, 0.05, 0.2):
        context.SetTime(t)
        planner.ExecuteInitializationEvents(context)   # the held footholds
        footholds = planner.GetOutputPort("footholds").Eval(context).reshape(
            4, 3)
        np.testing.assert_allclose(footholds[:, :2],
                                   q[4:6] + robot.p_BF_nominal_xy,
                                   atol=1e-12)
        np.testing.assert_allclose(footholds[:, 2],
                                   robot.FOOT_RADIUS - TOUCHDOWN_DEPTH)


@pytest.mark.parametrize("moving_support", [False, True])
def test_ball_footholds_of_standing_robot_under_hips(moving_support):
    """On a ball at rest, with the robot centred and at rest, each foothold
    is straight below its hip on the sphere (as the starting stance), not
    pulled towards the ball's centre."""
    from drake_ballbot.control.ball_model import BallParameters
    gait = Gait.named("trot", 0.26)
    ball = BallParameters(radius=1.0, mass=2.0, inertia=0.8)
    planner = FootholdPlanner(gait, SwingConfig(), ball=ball,
                              surface_raibert=moving_support,
                              landing_velocity=moving_support)
    context = planner.CreateDefaultContext()
    q = np.zeros(19)
    q[0] = 1.0
    q[4:7] = [0.3, 0.1, 2.3]
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    ball_state = np.zeros(13)
    ball_state[0] = 1.0
    ball_state[4:7] = [0.3, 0.1, 1.0]
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = q[4:7]
    planner.GetInputPort("robot_state").FixValue(
        context, np.concatenate([q, np.zeros(18)]))
    planner.GetInputPort("body_reference").FixValue(context, ref[:])
    planner.GetInputPort("ball_state").FixValue(context, ball_state)
    context.SetTime(0.2)
    planner.ExecuteInitializationEvents(context)
    footholds = planner.GetOutputPort("footholds").Eval(context).reshape(4, 3)
    np.testing.assert_allclose(footholds[:, :2],
                               q[4:6] + robot.p_BF_nominal_xy, atol=1e-9)
    reach = 1.0 + robot.FOOT_RADIUS - TOUCHDOWN_DEPTH
    np.testing.assert_allclose(
        np.linalg.norm(footholds - ball_state[4:7], axis=1), reach,
        atol=1e-9)
    # At rest the support does not move.
    velocities = planner.GetOutputPort("foothold_velocities").Eval(context)
    np.testing.assert_allclose(velocities, 0.0, atol=1e-12)


def test_planner_moves_a_foothold_for_a_torque_the_heuristic_cannot_give():
    """Through the ports: a trotting robot at rest on the ball, the force
    plan supporting it; tau_b_ref asks for 1.5 N m more than the next
    stance's forces give at the heuristic footholds.  After the QP (one
    control tick after an MPC solve) a swing foothold moves by centimetres,
    lies on the sphere, and the touch-down torque error shrinks."""
    from drake_ballbot.control.ball_model import BallParameters
    from drake_ballbot.control.signals import FootPlacementDiagnostics
    from drake_ballbot.scenario import MpcConfig
    from pydrake.systems.analysis import Simulator
    gait = Gait.named("trot", 0.26, start=0.0)
    ball = BallParameters(radius=RADIUS, mass=2.0, inertia=0.8)
    mpc = MpcConfig()
    planner = FootholdPlanner(gait, SwingConfig(), period=0.002, ball=ball,
                              mpc_config=mpc,
                              foot_placement=FootPlacementConfig(),
                              surface_raibert=True, landing_velocity=True)
    context = planner.CreateDefaultContext()
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    feet = _feet_on_ball([0, 1, 2, 3])
    q[4:7] = [*CENTRE[:2], feet[:, 2].mean() + 0.28]
    ball_state = np.zeros(13)
    ball_state[0] = 1.0
    ball_state[4:7] = CENTRE
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = q[4:7]
    plan = np.zeros((mpc.horizon, 4, 3))
    plan[:, :, 2] = 88.0 / 2                   # two feet carry the weight
    heuristic = _feet_on_ball([0, 1, 2, 3])
    tau_heuristic = _ball_torque(heuristic[[1, 2]] - GROUND, plan[0, [1, 2]])
    tau_ref = tau_heuristic + [1.5, 0.0, 0.0]
    for name, value in (("robot_state", np.concatenate([q, np.zeros(18)])),
                        ("body_reference", ref[:]),
                        ("ball_state", ball_state),
                        ("force_plan", plan.ravel()),
                        ("ball_torque_reference", tau_ref)):
        planner.GetInputPort(name).FixValue(context, value)
    simulator = Simulator(planner, context)
    simulator.AdvanceTo(0.0001)
    before = planner.GetOutputPort("footholds").Eval(context).reshape(4, 3)
    simulator.AdvanceTo(0.0041)       # QP at 2 ms, held at the 4 ms tick
    after = planner.GetOutputPort("footholds").Eval(context).reshape(4, 3)
    moved = np.linalg.norm(after - before, axis=1)
    # FR and HL stand (trot starts with them), FL and HR swing and move.
    np.testing.assert_allclose(moved[[0, 3]], 0.0, atol=1e-3)
    assert moved[[1, 2]].max() > 0.01
    reach = RADIUS + robot.FOOT_RADIUS - TOUCHDOWN_DEPTH
    np.testing.assert_allclose(np.linalg.norm(after - CENTRE, axis=1), reach,
                               atol=1e-9)
    diag = FootPlacementDiagnostics(planner.GetOutputPort(
        "foot_placement_diagnostics").Eval(context))
    assert diag.solves == 1
    assert diag.adjusted_error < 0.7 * diag.heuristic_error


# --------------------------------------------------------------------------
# The vectorized constructions against plain per-foot ones.

def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]],
                     [-v[1], v[0], 0.0]])


def _plain_foot_placement_qp(f, r, r_b, p_b, tau_ref, config):
    """The foot placement QP built foot by foot (as written in the paper's
    terms), solved with quadprog."""
    import quadprog
    n = len(f)
    M_robot = np.zeros((3, 6 * n))
    M_ball = np.zeros((2, 6 * n))
    E = np.zeros((n, 6 * n))
    for i in range(n):
        M_robot[:, 3 * i:3 * i + 3] = -_skew(f[i])            # dp x f
        M_robot[:, 3 * (n + i):3 * (n + i) + 3] = _skew(r[i])  # r x df
        M_ball[:, 3 * i:3 * i + 3] = _skew(f[i])[:2]          # dp x (-f)
        M_ball[:, 3 * (n + i):3 * (n + i) + 3] = -_skew(r_b[i])[:2]
        E[i, 3 * i:3 * i + 3] = p_b[i]
    error = (tau_ref - _ball_torque(r_b, f))[:2]
    H = 2.0 * (config.robot_torque_weight * M_robot.T @ M_robot
               + config.ball_torque_weight * M_ball.T @ M_ball)
    H += np.diag(np.r_[np.full(3 * n, 2.0 * config.displacement_weight),
                       np.full(3 * n, 2.0 * config.force_weight)])
    g = -2.0 * config.ball_torque_weight * M_ball.T @ error
    selection = np.hstack([np.eye(3 * n), np.zeros((3 * n, 3 * n))])
    C = np.vstack([E, selection, -selection])
    b = np.r_[np.zeros(n), np.full(6 * n, -config.max_displacement)]
    z = quadprog.solve_qp(H + 1e-12 * np.eye(6 * n), -g, C.T, b, n)[0]
    return z[:3 * n].reshape(n, 3), z[3 * n:].reshape(n, 3)


@pytest.mark.parametrize("legs", LEG_SETS + [[2]])
def test_foot_placement_qp_is_the_per_foot_qp(legs):
    feet, com, f = _problem(legs, 21)
    r, r_b, p_b = feet - com, feet - GROUND, feet - CENTRE
    tau_ref = _ball_torque(r_b, f) + [0.8, -0.5, 0.0]
    config = FootPlacementConfig()
    for got, expected in zip(
            foot_placement_qp(f, r, r_b, p_b, tau_ref, config),
            _plain_foot_placement_qp(f, r, r_b, p_b, tau_ref, config)):
        np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-12)


def _planner_on_ball(gait, *, moving=False, **planner_kwargs):
    """A moving-support planner on the 2 kg ball at CENTRE, the robot
    standing on top, its inputs fixed; `moving`: the robot yawing and
    moving, the ball rolling, the reference moving and turning."""
    from drake_ballbot.control.ball_model import BallParameters
    ball = BallParameters(radius=RADIUS, mass=2.0, inertia=0.8)
    planner = FootholdPlanner(gait, SwingConfig(), ball=ball,
                              surface_raibert=True, landing_velocity=True,
                              **planner_kwargs)
    context = planner.CreateDefaultContext()
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    q[4:7] = [*CENTRE[:2], 2.28]
    v = np.zeros(18)
    ball_state = np.zeros(13)
    ball_state[0] = 1.0
    ball_state[4:7] = CENTRE
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = q[4:7]
    if moving:
        v[2], v[3:5] = 0.4, [0.3, -0.2]
        ball_state[7:10] = [0.2, 0.3, 0.0]
        ball_state[10:13] = [0.3, -0.2, 0.0]
        ref.vx, ref.wz = 0.2, 0.3
    for name, value in (("robot_state", np.concatenate([q, v])),
                        ("body_reference", ref[:]),
                        ("ball_state", ball_state)):
        planner.GetInputPort(name).FixValue(context, value)
    return planner, context


def _trotting_planner_on_ball(gait):
    return _planner_on_ball(gait, moving=True)


def _held_footholds(planner, context, t):
    context.SetTime(t)
    planner.ExecuteInitializationEvents(context)
    return np.concatenate([
        planner.GetOutputPort(name).Eval(context)
        for name in ("footholds", "foothold_velocities")])


def test_footholds_do_not_depend_on_the_times_asked_before():
    """The planner keeps the gait's schedule for the last time asked: going
    back and forth in time, or swapping the gait, gives what a fresh
    planner gives."""
    trot, pace = Gait.named("trot", 0.26), Gait.named("pace", 0.3)
    times = [0.05, 0.131, 0.05, 0.2, 0.131]
    planner, context = _trotting_planner_on_ball(trot)
    for t in times:
        fresh, fresh_context = _trotting_planner_on_ball(trot)
        np.testing.assert_array_equal(
            _held_footholds(planner, context, t),
            _held_footholds(fresh, fresh_context, t))
    planner.gait = pace
    fresh, fresh_context = _trotting_planner_on_ball(pace)
    np.testing.assert_array_equal(_held_footholds(planner, context, 0.131),
                                  _held_footholds(fresh, fresh_context,
                                                  0.131))


def test_qp_uses_each_swing_legs_first_loaded_step(monkeypatch):
    """The QP gets, for each swing leg, its force at the first step of the
    plan where it is loaded; a swing leg unloaded over the whole plan is
    left out (and not displaced)."""
    from drake_ballbot.control.feet import footstep
    from drake_ballbot.scenario import MpcConfig
    gait = Gait.named("trot", 0.26, start=0.0)   # FL, HR swing at 2 ms
    mpc = MpcConfig()
    planner, context = _planner_on_ball(
        gait, mpc_config=mpc, foot_placement=FootPlacementConfig())
    plan = np.zeros((mpc.horizon, 4, 3))
    plan[:, [0, 3], 2] = 44.0
    plan[4:, 1] = [1.0, -2.0, 40.0]           # FL loaded from step 4
    plan[5, 1] = [5.0, 5.0, 5.0]              # (later steps differ)
    plan[-1, 1] = [2.0, 2.0, 30.0]
    # HR (leg 2) unloaded over the whole plan.
    for name, value in (("force_plan", plan.ravel()),
                        ("ball_torque_reference", [1.0, 0.5, 0.0])):
        planner.GetInputPort(name).FixValue(context, value)
    calls = []
    qp = footstep.foot_placement_qp

    def recording(f, **kwargs):
        calls.append(np.array(f))
        return qp(f, **kwargs)
    monkeypatch.setattr(footstep, "foot_placement_qp", recording)
    context.SetTime(0.002)
    state = context.get_mutable_discrete_state()
    planner._solve_qp_at(context, state)
    assert len(calls) == 1
    np.testing.assert_array_equal(calls[0], [[1.0, -2.0, 40.0]])
    dp = state.get_vector(0).value().reshape(4, 3)
    np.testing.assert_array_equal(dp[[0, 2, 3]], 0.0)
    assert np.abs(dp[1]).max() > 0.0
