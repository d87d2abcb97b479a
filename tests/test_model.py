"""The Mini Cheetah model: mass, kinematics (URDF vs. closed form), the
actuators, the foot collision spheres, and the URDF matching its generator."""

import importlib.util

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.multibody.tree import JointActuatorIndex
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.core import robot

from conftest import MODELS
from oracles.robot import leg_jacobian, legs_joint_velocities


FOOT_BODIES = [f"{leg}_foot" for leg in robot.LEGS]
# Joint limits of the model (abad, hip, knee), slightly inside the stops.
LOWER = np.array([-1.5, -3.14, 0.0])
UPPER = np.array([1.5, 3.14, 2.8])


@pytest.fixture(scope="module")
def model():
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    instance = robot.add_mini_cheetah(plant)
    plant.Finalize()
    context = plant.CreateDefaultContext()
    return plant, scene_graph, instance, context


def _random_legs(rng, n):
    return rng.uniform(LOWER, UPPER, size=(n, 4, 3))


def test_total_mass(model):
    plant, _, _, context = model
    assert plant.CalcTotalMass(context) == pytest.approx(8.9, abs=0.1)
    assert plant.CalcTotalMass(context) == pytest.approx(robot.TOTAL_MASS,
                                                         abs=1e-9)


def test_joint_limits_are_the_documented_ones(model):
    plant, _, instance, _ = model
    lower = plant.GetPositionLowerLimits()[7:]
    upper = plant.GetPositionUpperLimits()[7:]
    np.testing.assert_allclose(lower, np.tile(LOWER, 4))
    np.testing.assert_allclose(upper, np.tile(UPPER, 4))


def test_urdf_feet_match_closed_form_kinematics(model):
    plant, _, instance, context = model
    body = plant.GetBodyByName("body", instance).body_frame()
    feet = [plant.GetBodyByName(name, instance).body_frame()
            for name in FOOT_BODIES]
    rng = np.random.default_rng(1234)
    q = np.zeros(plant.num_positions())
    q[0] = 1.0
    for q_legs in _random_legs(rng, 20):
        # A random (non-identity) trunk pose too: the result is in B.
        q[:4] = rng.normal(size=4)
        q[:4] /= np.linalg.norm(q[:4])
        q[4:7] = rng.normal(size=3)
        q[7:] = q_legs.ravel()
        plant.SetPositions(context, q)
        for i, foot in enumerate(feet):
            p_BF = plant.CalcPointsPositions(context, foot, np.zeros(3),
                                             body).ravel()
            expected = robot.p_BA[i] + robot.leg_forward_kinematics(
                q_legs[i], i)
            np.testing.assert_allclose(p_BF, expected, atol=1e-6,
                                       err_msg=f"{robot.LEGS[i]} at "
                                       f"{q_legs[i]}")
        np.testing.assert_allclose(
            robot.feet_in_trunk(q_legs.ravel()),
            robot.p_BA + np.array([robot.leg_forward_kinematics(q_legs[i], i)
                                   for i in range(4)]), atol=1e-12)


def test_vectorized_kinematics_match_per_leg():
    rng = np.random.default_rng(7)
    for q_legs in _random_legs(rng, 20):
        p, J = robot.legs_forward_kinematics(q_legs.ravel())
        assert p.shape == (4, 3) and J.shape == (4, 3, 3)
        for i in range(4):
            np.testing.assert_allclose(
                p[i], robot.leg_forward_kinematics(q_legs[i], i), atol=1e-12)
            np.testing.assert_allclose(
                J[i], leg_jacobian(q_legs[i], i), atol=1e-12)


def test_leg_jacobian_matches_finite_differences():
    rng = np.random.default_rng(11)
    h = 1e-6
    for q_legs in _random_legs(rng, 20):
        for i in range(4):
            q = q_legs[i]
            J_fd = np.zeros((3, 3))
            for j in range(3):
                dq = np.zeros(3)
                dq[j] = h
                J_fd[:, j] = (robot.leg_forward_kinematics(q + dq, i)
                              - robot.leg_forward_kinematics(q - dq, i)) / (
                                  2 * h)
            np.testing.assert_allclose(leg_jacobian(q, i), J_fd,
                                       atol=1e-8)


def test_inverse_kinematics_round_trip():
    rng = np.random.default_rng(3)
    count = same = 0
    for q_legs in _random_legs(rng, 40):
        for i in range(4):
            q = q_legs[i]
            if q[2] < 0.05:  # knee > 0 (away from the straight-leg branch)
                continue
            p = robot.leg_forward_kinematics(q, i)
            q_ik = robot.leg_inverse_kinematics(p, i)
            np.testing.assert_allclose(
                robot.leg_forward_kinematics(q_ik, i), p, atol=1e-9)
            count += 1
            # With the foot below the hip in the leg plane (reach > 0, the
            # branch the IK picks) the angles are the ones we started with.
            reach = (robot.HIP_LINK_LENGTH * np.cos(q[1])
                     + robot.KNEE_LINK_LENGTH * np.cos(q[1] + q[2]))
            if reach > 0.01:
                diff = np.mod(q_ik - q + np.pi, 2 * np.pi) - np.pi
                np.testing.assert_allclose(diff, 0.0, atol=1e-7,
                                           err_msg=f"leg {i} q={q}")
                same += 1
    assert count > 100 and same > 30


def test_inverse_kinematics_rejects_unreachable_points():
    with pytest.raises(ValueError):
        robot.leg_inverse_kinematics(np.array([0.0, 0.0, -1.0]), 0)
    with pytest.raises(ValueError):
        robot.leg_inverse_kinematics(np.array([0.0, 0.0, 0.0]), 1)


def test_stand_pose_feet():
    p_BF = robot.feet_in_trunk(np.tile(robot.STAND_JOINT_ANGLES, 4))
    expected = np.array([[0.180, -0.115, -0.2815],
                         [0.180, 0.115, -0.2815],
                         [-0.200, -0.115, -0.2815],
                         [-0.200, 0.115, -0.2815]])
    np.testing.assert_allclose(p_BF, expected, atol=1e-3)


def test_stand_pose_feet_in_urdf(model):
    plant, _, instance, context = model
    q = np.zeros(plant.num_positions())
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    plant.SetPositions(context, q)
    body = plant.GetBodyByName("body", instance).body_frame()
    for name, x, y in zip(FOOT_BODIES, (0.18, 0.18, -0.2, -0.2),
                          (-0.115, 0.115, -0.115, 0.115)):
        frame = plant.GetBodyByName(name, instance).body_frame()
        p = plant.CalcPointsPositions(context, frame, np.zeros(3),
                                      body).ravel()
        np.testing.assert_allclose(p, [x, y, -0.2815], atol=1e-3)


def test_actuators(model):
    plant, _, instance, _ = model
    assert plant.num_actuators() == 12
    expected = {"abad": (17.0, 6.0), "hip": (17.0, 6.0), "knee": (26.0, 9.33)}
    names = []
    for k in range(plant.num_actuators()):
        actuator = plant.get_joint_actuator(JointActuatorIndex(k))
        leg, joint = actuator.name().split("_")
        names.append(actuator.name())
        effort, gear = expected[joint]
        assert actuator.joint().name() == actuator.name()
        assert actuator.effort_limit() == pytest.approx(effort)
        assert actuator.default_gear_ratio() == pytest.approx(gear)
        assert actuator.default_rotor_inertia() == pytest.approx(63e-6)
    assert names == [f"{leg}_{joint}" for leg in robot.LEGS
                     for joint in robot.JOINTS]


def test_each_foot_has_one_collision_sphere(model):
    plant, scene_graph, instance, _ = model
    inspector = scene_graph.model_inspector()
    for name in FOOT_BODIES:
        ids = plant.GetCollisionGeometriesForBody(
            plant.GetBodyByName(name, instance))
        assert len(ids) == 1, name
        shape = inspector.GetShape(ids[0])
        assert type(shape).__name__ == "Sphere"
        assert shape.radius() == pytest.approx(robot.FOOT_RADIUS)
        # Centred on the foot point (the foot body's origin).
        np.testing.assert_allclose(
            inspector.GetPoseInFrame(ids[0]).translation(), np.zeros(3),
            atol=1e-12)


def test_committed_urdf_matches_generator():
    path = MODELS / "generate_mini_cheetah.py"
    spec = importlib.util.spec_from_file_location("generate_mini_cheetah",
                                                  path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert (MODELS / "mini_cheetah.urdf").read_text() == (
        module.build_urdf_text())
    # The generator's numbers agree with robot.py's.
    assert module.FOOT_RADIUS == robot.FOOT_RADIUS
    assert module.ABAD_LINK_LENGTH == robot.ABAD_LINK_LENGTH
    assert module.HIP_LINK_LENGTH == robot.HIP_LINK_LENGTH
    assert module.KNEE_LINK_LENGTH == robot.KNEE_LINK_LENGTH
    assert module.KNEE_LINK_Y_OFFSET == robot.KNEE_LINK_Y_OFFSET


def test_legs_joint_velocities_solve_the_leg_jacobian():
    rng = np.random.default_rng(4)
    q = rng.uniform([-0.5, -1.5, 0.3], [0.5, 1.5, 2.5], size=(4, 3))
    v_legs = rng.normal(size=(4, 3))
    _, J = robot.legs_forward_kinematics(q)
    qd, solvable = legs_joint_velocities(q, v_legs)
    assert solvable.all()
    np.testing.assert_allclose(np.einsum("kij,kj->ki", J, qd), v_legs,
                               atol=1e-10)
    # A straight knee is singular: that leg gets no velocity.
    q[2, 2] = 0.0
    qd, solvable = legs_joint_velocities(q, v_legs)
    assert list(solvable) == [True, True, False, True]
    np.testing.assert_array_equal(qd[2], 0.0)
