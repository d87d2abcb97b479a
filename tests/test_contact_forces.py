"""The ContactForceReporter (contact_forces.py) on simulated contacts: after
0.05 s of the robot standing on the ball (stand controller, so that it
carries its weight) the four feet touch the ball, each is pushed outwards
along the ball's normal within its friction cone, the vertical forces add up
to the order of the robot's weight, and foot_forces equal the plant's
ContactResults point pairs summed per foot here in the test (force on the
foot); with zero actuation in a bare scene (add_scene) and on flat ground
the reporter agrees with the ContactResults too and, on the ground, reports
no foot on the ball."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.core import robot
from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import load_scenario, scenario_from_data
from drake_ballbot.world import scene as scene_module, stance
from drake_ballbot.world.contact_forces import ContactForceReporter

from conftest import DIAGRAMS

SETTLE = 0.05
WEIGHT = 8.912 * 9.81


def _forces_by_hand(plant, results):
    """Force on each foot (4x3, W) and which feet touch the ball, from the
    point pairs, attributing bodies by name."""
    leg_of = {f"{leg}_foot": i for i, leg in enumerate(robot.LEGS)}
    forces, touching = np.zeros((4, 3)), [set() for _ in range(4)]
    for k in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(k)
        a = plant.get_body(info.bodyA_index()).name()
        b = plant.get_body(info.bodyB_index()).name()
        if b in leg_of:                     # contact_force acts on B
            forces[leg_of[b]] += info.contact_force()
            touching[leg_of[b]].add(a)
        if a in leg_of:
            forces[leg_of[a]] -= info.contact_force()
            touching[leg_of[a]].add(b)
    return forces, touching


def _hydroelastic_bodies(scene, results):
    inspector = scene.scene_graph.model_inspector()
    names = set()
    for k in range(results.num_hydroelastic_contacts()):
        surface = results.hydroelastic_contact_info(k).contact_surface()
        for geometry in (surface.id_M(), surface.id_N()):
            names.add(scene.plant.GetBodyFromFrameId(
                inspector.GetFrameId(geometry)).name())
    return names


def _run(sim_or_scene, diagram, reporter):
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = sim_or_scene.plant.GetMyMutableContextFromRoot(context)
    stance.set_initial_state(sim_or_scene, plant_context)
    simulator.Initialize()
    simulator.AdvanceTo(SETTLE)
    reporter_context = reporter.GetMyContextFromRoot(context)
    forces = reporter.GetOutputPort("foot_forces").Eval(reporter_context)
    on_ball = reporter.GetOutputPort("foot_on_ball").Eval(reporter_context)
    results = sim_or_scene.plant.get_contact_results_output_port().Eval(
        plant_context)
    return forces.reshape(4, 3), on_ball, results, plant_context


@pytest.fixture(scope="module")
def standing_on_ball():
    scenario = load_scenario(DIAGRAMS / "ball_passive.yaml")
    assert scenario.controller.kind == "stand" and scenario.ball is not None
    sim = build_simulation(scenario)
    reporter = sim.diagram.GetSubsystemByName("contact_forces")
    return (sim.scene, *_run(sim.scene, sim.diagram, reporter))


def test_feet_touch_the_ball(standing_on_ball):
    scene, forces, on_ball, results, _ = standing_on_ball
    np.testing.assert_array_equal(on_ball, np.ones(4))
    _, touching = _forces_by_hand(scene.plant, results)
    assert touching == [{"ball"}] * 4
    # The feet are point contacts; only the ball and the ground are
    # hydroelastic.
    assert _hydroelastic_bodies(scene, results) <= {"ball", "world"}


def test_forces_carry_the_weight(standing_on_ball):
    scene, forces, _, _, plant_context = standing_on_ball
    assert np.all(forces[:, 2] > 0)
    assert 0.5 * WEIGHT < forces[:, 2].sum() < 2.0 * WEIGHT
    # Symmetric stance: left and right feet of a pair carry the same load.
    np.testing.assert_allclose(forces[0, 2], forces[1, 2], rtol=1e-3)
    np.testing.assert_allclose(forces[2, 2], forces[3, 2], rtol=1e-3)
    # Pushed outwards along the ball's normal, within the friction cone.
    centre = scene.plant.EvalBodyPoseInWorld(
        plant_context, scene.ball_body).translation()
    mu = scene.scenario.ball.friction
    for i, foot in enumerate(scene.foot_bodies):
        p = scene.plant.EvalBodyPoseInWorld(plant_context,
                                            foot).translation()
        n = (p - centre) / np.linalg.norm(p - centre)
        f_n = forces[i] @ n
        f_t = np.linalg.norm(forces[i] - f_n * n)
        assert f_n > 0.1 * WEIGHT / 4
        assert f_t <= mu * f_n * (1 + 1e-6)


def test_foot_forces_equal_the_contact_results(standing_on_ball):
    scene, forces, _, results, _ = standing_on_ball
    by_hand, _ = _forces_by_hand(scene.plant, results)
    assert np.abs(by_hand).max() > 1.0
    np.testing.assert_allclose(forces, by_hand, rtol=1e-12, atol=1e-12)


def test_bare_scene_with_zero_actuation():
    scenario = scenario_from_data({"ball": {}})
    builder = DiagramBuilder()
    scene = scene_module.add_scene(builder, scenario)
    reporter = builder.AddSystem(ContactForceReporter(
        scene.plant, scene.foot_bodies, scene.ball_body))
    builder.Connect(scene.plant.get_contact_results_output_port(),
                    reporter.get_input_port())
    diagram = builder.Build()
    forces, on_ball, results, _ = _run(scene, diagram, reporter)
    by_hand, touching = _forces_by_hand(scene.plant, results)
    assert touching == [{"ball"}] * 4
    np.testing.assert_array_equal(on_ball, np.ones(4))
    assert np.all(forces[:, 2] > 0)
    np.testing.assert_allclose(forces, by_hand, rtol=1e-12, atol=1e-12)


def test_flat_ground_no_foot_on_ball():
    scenario = load_scenario(DIAGRAMS / "stand_flat.yaml")
    sim = build_simulation(scenario)
    reporter = sim.diagram.GetSubsystemByName("contact_forces")
    forces, on_ball, results, _ = _run(sim.scene, sim.diagram, reporter)
    np.testing.assert_array_equal(on_ball, np.zeros(4))
    by_hand, touching = _forces_by_hand(sim.scene.plant, results)
    assert touching == [{"world"}] * 4
    np.testing.assert_allclose(forces, by_hand, rtol=1e-12, atol=1e-12)
    assert np.all(forces[:, 2] > 0)
    assert 0.5 * WEIGHT < forces[:, 2].sum() < 2.0 * WEIGHT
