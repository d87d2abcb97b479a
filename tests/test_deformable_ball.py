"""The deformable (FEM) ball (drake_ballbot/world/balls/deformable.py and
deformable_ball_state.py): the vertex count the guard predicts is Drake's;
the ball holds the stated mass on its mesh, whose volume is the stated
fraction of the sphere's; the guards refuse a mesh too fine or too coarse
and a plant SAP cannot serve, naming the scenario key; Hertz's modulus for
a sag inverts; DeformableBallState, driven through its ports by a rigidly
moving node set, returns that motion's quaternion, position, velocity and
spin, and on a real FEM ball spinning in zero gravity the plant's own
centre of mass, velocity and effective spin; in free fall its velocity
lags the state by the half step (or, without the plant's sampled output
ports, the step and a half) its docstring says; a ball set rolling on the
box ground reads as rolling without slip; and the coarsest ball dropped
on the box ground settles below R with the contact carrying m g."""

import math
import time

import numpy as np
import pytest
from pydrake.geometry import GeometryConfigurationVector, GeometryId
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.core.rotations import (
    exp_so3,
    log_so3,
    quaternion_to_rotation,
)
from drake_ballbot.scenario import ScenarioError
from drake_ballbot.world.balls import deformable as db
from drake_ballbot.world.balls.deformable_state import (
    DeformableBallState,
    best_fit_rotation,
)

from oracles.ball import rotational_inertia

R = 0.325        # the 65 cm ball of issue 20
MASS = 1.0
E = 1e5          # Pa
NU = 0.45
H = 1e-3         # plant step (s)
FINE = 0.5 * R   # 129 vertices, the finest allowed
COARSE = 0.8 * R  # 25 vertices, the coarsest allowed


def _plant(time_step=H, approximation="lagged", sampled=True):
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=time_step,
                             discrete_contact_approximation=approximation,
                             use_sampled_output_ports=sampled),
        builder)
    return builder, plant, scene_graph


def _ball(plant, hint=FINE, center=(0.3, -0.2, R), **kwargs):
    return db.add_deformable_ball(plant, R, MASS, E, NU, hint, 1.0,
                                  list(center), **kwargs)


@pytest.mark.parametrize("fraction, vertices", [
    (1.5, 7), (1.0, 25), (0.8, 25), (0.6, 129), (0.4, 129), (0.3, 833)])
def test_vertex_count_is_drakes(fraction, vertices):
    hint = fraction * R
    assert db.sphere_vertex_count(R, hint) == vertices
    assert db.sphere_mesh(R, hint).num_vertices() == vertices


def test_allowed_hint_range_is_the_mesh_levels():
    low, high = db.resolution_hint_range(R)
    assert db.sphere_vertex_count(R, low) == 129
    assert db.sphere_vertex_count(R, 0.999 * low) == 833
    assert db.sphere_vertex_count(R, 0.999 * high) == 25
    assert db.sphere_vertex_count(R, 1.001 * high) == 7
    assert low <= db.default_resolution_hint(R) < high


@pytest.mark.parametrize("hint, vertices, volume_fraction", [
    (FINE, 129, 0.9114), (COARSE, 25, 0.7025)])
def test_mass_and_volume(hint, vertices, volume_fraction):
    """The density is the mass over the mesh's volume, so the FEM body
    holds the stated mass to rounding; the mesh (read back from the plant's
    SceneGraph) holds 91.1 % of the sphere at 129 vertices, 70.3 % at 25
    (within 0.1 %)."""
    _, plant, scene_graph = _plant()
    ball = _ball(plant, hint)
    mesh = scene_graph.model_inspector().GetReferenceMesh(ball.geometry_id)
    assert mesh.num_vertices() == ball.num_vertices == vertices
    assert ball.mass_density * mesh.CalcVolume() == pytest.approx(
        MASS, rel=1e-12)
    assert ball.vertex_masses.sum() == pytest.approx(MASS, rel=1e-12)
    sphere = 4.0 / 3.0 * math.pi * R**3
    assert mesh.CalcVolume() / sphere == pytest.approx(volume_fraction,
                                                       abs=1e-3)
    # The inertia Drake's FEM gives a rigid rotation (point masses at the
    # tetrahedra's centroids) is diagonal, the same about x and y, a little
    # less about z, and 0.915 (129 vertices) or 0.713 (25) of a solid
    # sphere's 2/5 m R^2: the mesh holds less mass near the surface.
    inertia = rotational_inertia(ball)
    diagonal = np.diag(inertia) / (0.4 * MASS * R**2)
    assert np.allclose(inertia, np.diag(np.diag(inertia)), atol=1e-15)
    assert diagonal[0] == pytest.approx(diagonal[1], rel=1e-12)
    expected = {129: (0.9149, 0.9140), 25: (0.7133, 0.7076)}[vertices]
    assert diagonal[[0, 2]] == pytest.approx(expected, abs=1e-3)
    assert ball.element_masses.sum() == pytest.approx(MASS, rel=1e-12)


def test_guards_name_the_key():
    with pytest.raises(ScenarioError, match=(
            r"ball\.resolution_hint 0\.1 m .* 833 vertices.*0\.1268 <= "
            r"ball\.resolution_hint < 0\.4596 m \(vertices: 129 from "
            r"0\.1268, 25 from 0\.2487 m\)")):
        db.check_resolution(R, 0.1)
    with pytest.raises(ScenarioError, match=r"7 vertices, fewer than"):
        db.check_resolution(R, 0.5)
    with pytest.raises(ScenarioError, match=r"ball\.resolution_hint must"):
        db.check_resolution(R, 0.0)
    assert db.check_resolution(R, FINE) == 129
    with pytest.raises(ScenarioError, match=(
            r"plant\.discrete_contact_approximation 'tamsi' cannot run a "
            r"deformable ball; use one of sap, lagged, similar")):
        db.check_contact_approximation("tamsi", H)
    with pytest.raises(ScenarioError, match=r"plant\.time_step must be > 0"):
        db.check_contact_approximation("lagged", 0.0)
    for name in db.SAP_APPROXIMATIONS:
        db.check_contact_approximation(name, H)
    # add_deformable_ball runs them before Drake sees the ball.
    _, plant, _ = _plant(time_step=0.0)
    with pytest.raises(ScenarioError, match=r"plant\.time_step"):
        _ball(plant)
    _, plant, _ = _plant()
    with pytest.raises(ScenarioError, match=r"ball\.resolution_hint"):
        _ball(plant, hint=0.1)


def test_modulus_for_sag_is_hertz():
    """E = 3 F (1 - nu^2) / (4 sqrt(R) d^1.5): 98.1 N (the ball and a 9 kg
    load) sagging 1 cm on the 0.325 m ball asks E = 1.029e5 Pa."""
    load = 9.81 * 10.0
    modulus = db.modulus_for_sag(load, R, 0.01, NU)
    assert modulus == pytest.approx(
        3 * load * (1 - NU**2) / (4 * math.sqrt(R) * 0.01**1.5), rel=1e-12)
    assert modulus == pytest.approx(1.029e5, rel=1e-3)
    assert db.hertz_sag(load, R, modulus, NU) == pytest.approx(0.01,
                                                               rel=1e-12)


def test_best_fit_rotation_is_proper():
    """A mirrored node set gives a rotation (det +1), not the reflection;
    a rotated one gives that rotation."""
    nodes = np.random.default_rng(1).normal(size=(40, 3))
    nodes -= nodes.mean(axis=0)
    masses = np.ones(len(nodes))
    rotation = best_fit_rotation(nodes, nodes * [1, 1, -1], masses)
    assert np.linalg.det(rotation) == pytest.approx(1.0)
    tilt = exp_so3([0.3, -0.2, 1.1])
    assert np.allclose(best_fit_rotation(nodes, nodes @ tilt.T, masses),
                       tilt, atol=1e-12)


def _configuration(geometry_id, positions):
    value = GeometryConfigurationVector()
    value.set_value(geometry_id, positions.ravel())
    return value


def test_state_follows_a_rigidly_moving_node_set():
    """Nodes R(t) r0_i + p(t), R(t) = exp(w t) about a tilted axis up to
    2.4 rad, p(t) = p0 + u t, fed step by step as the plant's sampled port
    shows them (the port at the update is the configuration after the
    step): the quaternion and position are exact, v is u, and w is the spin
    up to the midpoint fit's 2 tan(a/2)/a (a = |w| h: 3e-7 here)."""
    nodes = db.mesh_arrays(db.sphere_mesh(R, FINE))[0]
    center0 = np.array([0.3, -0.2, R])
    reference = nodes + center0
    masses = np.linspace(1.0, 2.0, len(nodes))   # any positive weights
    masses *= MASS / masses.sum()
    # Non-uniform weights move the weighted centroid off the mesh centre.
    c0 = masses @ reference / masses.sum()
    geometry_id = GeometryId.get_new_id()
    system = DeformableBallState(geometry_id, reference, masses, H)
    context = system.CreateDefaultContext()
    spin = np.array([0.6, -1.0, 1.6])   # rad/s, |w| = 1.98
    velocity = np.array([0.4, 0.1, -0.05])
    port = system.get_input_port(0)
    out = system.get_output_port(0)
    for k in range(1201):
        t = k * H
        rotation = exp_so3(spin * t)
        positions = (reference - c0) @ rotation.T + c0 + velocity * t
        port.FixValue(context, _configuration(geometry_id, positions))
        context.SetDiscreteState(
            system.EvalUniquePeriodicDiscreteUpdate(context))
        context.SetTime(t)
        if k % 200:
            continue
        x = out.Eval(context)
        assert np.allclose(quaternion_to_rotation(x[:4]), rotation,
                           atol=1e-12)
        assert x[0] >= 0.0
        assert np.allclose(x[4:7], c0 + velocity * t, atol=1e-12)
        if k == 0:
            assert not np.any(x[7:13])   # one sample: at rest
            continue
        angle = np.linalg.norm(spin) * H
        scale = 2 * math.tan(angle / 2) / angle
        assert np.allclose(x[7:10], spin * scale, rtol=0, atol=1e-12)
        assert abs(scale - 1) < 1e-6
        assert np.allclose(x[10:13], velocity, atol=1e-9)


def _build_diagram(builder, plant, ball):
    plant.Finalize()
    state = builder.AddSystem(DeformableBallState(
        ball.geometry_id, ball.reference_positions, ball.vertex_masses,
        plant.time_step()))
    builder.Connect(plant.get_deformable_body_configuration_output_port(),
                    state.get_input_port(0))
    diagram = builder.Build()
    return diagram, state


def test_state_at_rest_is_the_registration_pose():
    builder, plant, _ = _plant()
    ball = _ball(plant)
    diagram, state = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    x = state.get_output_port(0).Eval(state.GetMyContextFromRoot(context))
    assert np.allclose(x[:4], [1, 0, 0, 0], atol=1e-12)
    assert np.allclose(x[4:7], [0.3, -0.2, R], atol=1e-12)
    assert not np.any(x[7:13])
    body = plant.deformable_model().GetBody(ball.body_id)
    assert np.allclose(x[4:7], body.CalcCenterOfMassPositionInWorld(
        plant.GetMyContextFromRoot(context)), atol=1e-12)


def test_rotational_inertia_is_drakes():
    """Drake's effective angular velocity of an arbitrary node velocity
    field is I^-1 H with its own inertia and momentum; with
    `rotational_inertia()` and the momentum of the element masses at the
    tetrahedra's centroids it is the same: Drake's FEM sees this inertia."""
    builder, plant, _ = _plant()
    ball = _ball(plant, center=(0.0, 0.0, 1.0))
    diagram, _ = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    velocities = np.random.default_rng(2).normal(
        size=ball.reference_positions.shape)
    model = plant.deformable_model()
    model.SetPositionsAndVelocities(plant_context, ball.body_id,
                                    ball.reference_positions.T, velocities.T)
    m = ball.element_masses
    centroids = ball.reference_positions[ball.tetrahedra].mean(axis=1)
    centroid_velocities = velocities[ball.tetrahedra].mean(axis=1)
    c = m @ centroids / MASS
    v = m @ centroid_velocities / MASS
    momentum = np.sum(m[:, None] * np.cross(centroids - c,
                                            centroid_velocities - v), axis=0)
    expected = np.linalg.solve(rotational_inertia(ball), momentum)
    effective = model.GetBody(ball.body_id).CalcEffectiveAngularVelocity(
        plant_context)
    assert np.allclose(effective, expected, rtol=1e-9, atol=1e-12)


def test_spinning_fem_ball_in_zero_gravity():
    """A free FEM ball given a rigid spin and drift: after 10 steps the
    state's centre and velocity are the plant's centre of mass and its
    velocity, w is within 1e-4 of Drake's effective angular velocity (5e-6
    measured: its consistent inertia against the lumped one here) and 5e-4
    of the spin given (6e-5: the spinning solid stretches a little), and the
    quaternion turned by the spin's angle (to 1e-5 rad; 8e-7 measured)."""
    builder, plant, _ = _plant()
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    ball = _ball(plant, center=(0.0, 0.0, 1.0))
    diagram, state = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    spin = np.array([0.0, 2.0, 1.0])
    drift = np.array([0.1, 0.0, 0.0])
    c = ball.vertex_masses @ ball.reference_positions / MASS
    r = ball.reference_positions - c
    model = plant.deformable_model()
    model.SetPositionsAndVelocities(
        plant_context, ball.body_id, ball.reference_positions.T,
        (np.cross(spin, r) + drift).T)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    steps = 10
    simulator.AdvanceTo(steps * H)
    x = state.get_output_port(0).Eval(state.GetMyContextFromRoot(context))
    body = model.GetBody(ball.body_id)
    assert np.allclose(x[4:7], body.CalcCenterOfMassPositionInWorld(
        plant_context), atol=1e-12)
    v_plant = body.CalcCenterOfMassTranslationalVelocityInWorld(plant_context)
    assert np.allclose(x[10:13], v_plant, atol=1e-9)
    effective = body.CalcEffectiveAngularVelocity(plant_context)
    assert np.linalg.norm(x[7:10] - effective) < 1e-4 * np.linalg.norm(spin)
    assert np.linalg.norm(x[7:10] - spin) < 5e-4 * np.linalg.norm(spin)
    turned = quaternion_to_rotation(x[:4])
    error = log_so3(turned.T @ exp_so3(spin * steps * H))
    assert np.linalg.norm(error) < 1e-5


@pytest.mark.parametrize("sampled, lag", [(True, 0.5), (False, 1.5)])
def test_velocity_lags_the_state_as_documented(sampled, lag):
    """In free fall the nodes' mean velocity over a step is exact, so the
    state's v pins which step it is: with the plant's sampled output ports
    (Drake's default) the last one, v = -g (t - h/2); without them the one
    before, -g (t - 3h/2)."""
    builder, plant, _ = _plant(sampled=sampled)
    ball = _ball(plant, hint=COARSE, center=(0.0, 0.0, 1.0))
    diagram, state = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    for steps in (5, 10):
        simulator.AdvanceTo(steps * H)
        x = state.get_output_port(0).Eval(
            state.GetMyContextFromRoot(context))
        assert x[12] == pytest.approx(-9.81 * (steps - lag) * H, abs=1e-9)
        body = plant.deformable_model().GetBody(ball.body_id)
        assert np.allclose(x[4:7], body.CalcCenterOfMassPositionInWorld(
            plant.GetMyContextFromRoot(context)), atol=1e-12)


def test_rolling_ball_state_is_rolling_without_slip():
    """The 129-vertex ball set rolling at 0.5 m/s on the box ground: over
    0.3 s its state's spin and velocity agree with rolling without slip
    (w_y R / v_x within 1.00-1.02 measured, 0.98-1.04 allowed: the facets
    make it bump, 3.5 mm in height), the spin is Drake's effective one and
    the centre moves about 0.15 m."""
    builder, plant, _ = _plant()
    db.add_box_ground(plant, 1.0)
    ball = _ball(plant, hint=FINE, center=(0.0, 0.0, R))
    diagram, state = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    speed = 0.5
    spin = np.array([0.0, speed / R, 0.0])
    r = ball.reference_positions - ball.vertex_masses @ (
        ball.reference_positions) / MASS
    model = plant.deformable_model()
    model.SetPositionsAndVelocities(
        plant_context, ball.body_id, ball.reference_positions.T,
        (np.cross(spin, r) + [speed, 0.0, 0.0]).T)
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    body = model.GetBody(ball.body_id)
    ratios = []
    for t in (0.1, 0.2, 0.3):
        simulator.AdvanceTo(t)
        x = state.get_output_port(0).Eval(state.GetMyContextFromRoot(context))
        ratios.append(x[8] * R / x[10])
        effective = body.CalcEffectiveAngularVelocity(plant_context)
        assert np.linalg.norm(x[7:10] - effective) < 0.02
    assert 0.98 < np.mean(ratios) < 1.04, ratios
    assert x[4] == pytest.approx(speed * 0.3, abs=0.02)


def test_dropped_on_the_box_ground_settles():
    """The coarsest ball (25 vertices) dropped 2 cm onto the box ground
    comes to rest below R in 0.3 s, the contact carrying its weight; prints
    the real-time factor (wall and CPU)."""
    builder, plant, _ = _plant()
    db.add_box_ground(plant, 1.0)
    ball = _ball(plant, hint=COARSE, center=(0.0, 0.0, R + 0.02))
    diagram, state = _build_diagram(builder, plant, ball)
    context = diagram.CreateDefaultContext()
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    duration = 0.3
    wall, cpu = time.perf_counter(), time.process_time()
    simulator.AdvanceTo(duration)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    print(f"\n25-vertex FEM ball drop, {duration} s: real-time factor "
          f"{duration / wall:.3f} (wall), {duration / cpu:.3f} (CPU)")
    x = state.get_output_port(0).Eval(state.GetMyContextFromRoot(context))
    assert R - 0.02 < x[6] < R
    assert np.linalg.norm(x[10:13]) < 0.02
    plant_context = plant.GetMyContextFromRoot(context)
    results = plant.get_contact_results_output_port().Eval(plant_context)
    force = sum(results.deformable_contact_info(i).F_Ac_W().translational()
                for i in range(results.num_deformable_contacts()))
    assert abs(abs(force[2]) - 9.81 * MASS) < 0.05 * 9.81 * MASS
