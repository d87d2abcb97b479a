"""The scene (drake_ballbot.world.scene): the initial stance puts every foot on
the ball (or the ground) with nothing penetrating and the trunk level, for the
default ball, an offset robot, a small ball and flat ground; and a ball on
its own rolls without slip after a horizontal push."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.core import robot
from drake_ballbot.run import scenarios as run_scenarios
from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import (
    FallConfig,
    ScenarioError,
    scenario_from_data,
)
from drake_ballbot.world import scene as scene_module, stance
from drake_ballbot.world.balls import kinds

from oracles.robot import BallState
from oracles.run import geometric_fall_reason


CONTACT_TOLERANCE = 1e-6


def _build(data):
    scenario = scenario_from_data(data)
    builder = DiagramBuilder()
    scene = scene_module.add_scene(builder, scenario)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = scene.plant.GetMyMutableContextFromRoot(context)
    stance.set_initial_state(scene, plant_context)
    return scenario, scene, diagram, context, plant_context


def _query(scene, context):
    sg_context = scene.scene_graph.GetMyContextFromRoot(context)
    return scene.scene_graph.get_query_output_port().Eval(sg_context)


def _robot_geometries(scene):
    plant = scene.plant
    ids = set()
    for index in plant.GetBodyIndices(scene.robot):
        ids.update(plant.GetCollisionGeometriesForBody(plant.get_body(index)))
    return ids


def _foot_points(scene, plant_context):
    return np.array([
        scene.plant.EvalBodyPoseInWorld(plant_context, foot).translation()
        for foot in scene.foot_bodies])


def _check_no_penetration(scene, context):
    query = _query(scene, context)
    robot_ids = _robot_geometries(scene)
    inspector = query.inspector()
    for pair in query.ComputePointPairPenetration():
        if {pair.id_A, pair.id_B} & robot_ids:
            assert pair.depth <= CONTACT_TOLERANCE, (
                inspector.GetName(pair.id_A), inspector.GetName(pair.id_B),
                pair.depth)
    feet_touching = set()
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.01):
        ids = {pair.id_A, pair.id_B}
        if not ids & robot_ids:
            continue
        names = (inspector.GetName(pair.id_A), inspector.GetName(pair.id_B))
        assert pair.distance >= -CONTACT_TOLERANCE, (names, pair.distance)
        if abs(pair.distance) <= CONTACT_TOLERANCE:
            feet_touching.update(n for n in names if "foot" in n)
    return feet_touching


def _robot_state(scene, plant_context):
    return RobotState.from_vector(
        scene.plant.GetPositionsAndVelocities(plant_context, scene.robot))


BALL_CASES = [
    {"ball": {}},
    {"ball": {}, "initial": {"robot_offset": [0.1, -0.05]}},
    {"ball": {"radius": 0.5}},
    {"ball": {"radius": 0.5, "initial_position": [1.0, -2.0]},
     "initial": {"robot_offset": [-0.05, 0.08]}},
]


@pytest.mark.parametrize("data", BALL_CASES, ids=["default", "offset",
                                                  "small_ball", "moved"])
def test_feet_on_ball_nothing_penetrates(data):
    scenario, scene, diagram, context, plant_context = _build(data)
    ball = scenario.ball
    centre = np.array([*ball.initial_position, ball.radius])
    X_WC = scene.plant.EvalBodyPoseInWorld(plant_context, scene.ball_body)
    np.testing.assert_allclose(X_WC.translation(), centre, atol=1e-12)
    p_WF = _foot_points(scene, plant_context)
    distances = np.linalg.norm(p_WF - centre, axis=1)
    np.testing.assert_allclose(distances, ball.radius + robot.FOOT_RADIUS,
                               atol=1e-3)
    # Every foot under its hip (the nominal stance), shifted by the offset.
    X_WB = scene.plant.EvalBodyPoseInWorld(plant_context, scene.trunk_body)
    xy = centre[:2] + np.asarray(scenario.initial.robot_offset)
    np.testing.assert_allclose(X_WB.translation()[:2], xy, atol=1e-9)
    np.testing.assert_allclose(p_WF[:, :2], xy + robot.p_BF_nominal_xy,
                               atol=1e-6)
    # Trunk level, at stance height above the mean foot centre.
    np.testing.assert_allclose(X_WB.rotation().matrix(), np.eye(3),
                               atol=1e-9)
    assert X_WB.translation()[2] - p_WF[:, 2].mean() == pytest.approx(
        scenario.initial.stance_height, abs=1e-6)
    touching = _check_no_penetration(scene, context)
    assert len(touching) == 4, touching
    # The fall monitor sees a standing robot, all four feet on the ball.
    state = _robot_state(scene, plant_context)
    ball_state = BallState.from_vector(scene.plant.GetPositionsAndVelocities(
        plant_context, scene.ball))
    assert geometric_fall_reason(state, ball_state.p_WC, ball.radius,
                                 FallConfig()) == 0
    # The controller-side kinematics agree with the plant.
    np.testing.assert_allclose(state.p_WF, p_WF, atol=1e-9)
    # Everything at rest.
    assert not np.any(scene.plant.GetVelocities(plant_context))


def test_flat_ground_feet_touch_ground():
    scenario, scene, diagram, context, plant_context = _build({})
    assert not scene.has_ball
    p_WF = _foot_points(scene, plant_context)
    np.testing.assert_allclose(p_WF[:, 2], robot.FOOT_RADIUS, atol=1e-9)
    X_WB = scene.plant.EvalBodyPoseInWorld(plant_context, scene.trunk_body)
    np.testing.assert_allclose(X_WB.rotation().matrix(), np.eye(3),
                               atol=1e-9)
    assert X_WB.translation()[2] == pytest.approx(
        robot.FOOT_RADIUS + scenario.initial.stance_height, abs=1e-9)
    touching = _check_no_penetration(scene, context)
    assert len(touching) == 4, touching


def test_yawed_stance_feet_on_ball():
    scenario, scene, diagram, context, plant_context = _build(
        {"ball": {}, "initial": {"yaw": 0.7}})
    X_WB = scene.plant.EvalBodyPoseInWorld(plant_context, scene.trunk_body)
    R = X_WB.rotation().matrix()
    assert R[2, 2] == pytest.approx(1.0, abs=1e-9)  # still level
    assert np.arctan2(R[1, 0], R[0, 0]) == pytest.approx(0.7, abs=1e-9)
    p_WF = _foot_points(scene, plant_context)
    np.testing.assert_allclose(
        np.linalg.norm(p_WF - [0, 0, 1.0], axis=1), 1.0 + robot.FOOT_RADIUS,
        atol=1e-3)
    _check_no_penetration(scene, context)


def test_offset_beyond_the_ball_is_refused():
    # Refused when the scenario is loaded to simulate (a one-line
    # ScenarioError naming the key), before any scene is built; and by
    # build_simulation when it was loaded without the world's checks.
    data = {"ball": {"radius": 0.2}, "initial": {"robot_offset": [0.3, 0.0]}}
    with pytest.raises(ScenarioError, match="initial.robot_offset"):
        run_scenarios.scenario_from_data(data)
    with pytest.raises(ScenarioError, match="initial.robot_offset"):
        build_simulation(scenario_from_data(data))


def test_scene_contact_properties():
    scenario, scene, diagram, context, plant_context = _build(
        {"ball": {"friction": 0.7, "mass": 3.0, "radius": 0.8}})
    inspector = scene.scene_graph.model_inspector()
    for foot in scene.foot_bodies:
        (geometry,) = scene.plant.GetCollisionGeometriesForBody(foot)
        props = inspector.GetProximityProperties(geometry)
        friction = props.GetProperty("material", "coulomb_friction")
        assert friction.static_friction() == pytest.approx(0.7)
        assert friction.dynamic_friction() == pytest.approx(0.7)
    assert scene.ball_body.default_mass() == pytest.approx(3.0)
    assert scene.ball_radius == pytest.approx(0.8)
    spatial = scene.ball_body.default_spatial_inertia()
    np.testing.assert_allclose(
        spatial.CalcRotationalInertia().CopyToFullMatrix3(),
        np.eye(3) * 0.4 * 3.0 * 0.8**2, rtol=1e-9)
    assert kinds.ball_rotational_inertia(scenario.ball) == (
        pytest.approx(0.4 * 3.0 * 0.8**2))


def test_ball_alone_rolls_without_slip():
    """The robot is put far away in the air; the ball gets a horizontal
    velocity with no spin, slides, then rolls: v = R w."""
    scenario, scene, diagram, context, plant_context = _build({"ball": {}})
    plant = scene.plant
    R = scenario.ball.radius
    q = plant.GetPositions(plant_context, scene.robot)
    q[4:7] = [50.0, 50.0, 30.0]
    plant.SetPositions(plant_context, scene.robot, q)
    v0 = 1.0
    v_ball = np.zeros(6)
    v_ball[3] = v0  # translational x; angular velocity zero
    plant.SetVelocities(plant_context, scene.ball, v_ball)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(1.0)
    x = plant.GetPositionsAndVelocities(plant_context, scene.ball)
    ball = BallState.from_vector(x)
    speed = np.linalg.norm(ball.v_WC[:2])
    # Rolling: v_C = w x (R z), i.e. vx = R wy, vy = -R wx.
    np.testing.assert_allclose(ball.v_WC[:2],
                               R * np.array([ball.w_WC[1], -ball.w_WC[0]]),
                               rtol=0.02, atol=0.02 * speed)
    assert speed == pytest.approx(R * np.linalg.norm(ball.w_WC[:2]),
                                  rel=0.02)
    # Still on the ground, moving along x, having lost the sliding energy
    # (a solid sphere ends at 5/7 of the initial speed).
    assert ball.p_WC[2] == pytest.approx(R, abs=5e-3)
    assert abs(ball.v_WC[1]) < 1e-3
    assert ball.v_WC[0] == pytest.approx(5.0 / 7.0 * v0, rel=0.05)
    # The robot never touched anything: it is in free fall.
    robot_q = plant.GetPositions(plant_context, scene.robot)
    assert robot_q[6] == pytest.approx(30.0 - 0.5 * 9.81 * 1.0**2, abs=0.01)
    assert np.hypot(*(robot_q[4:6] - 50.0)) < 1e-6
