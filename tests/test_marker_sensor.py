"""The deformable ball's marker tracker (drake_ballbot/world/sensors/markers.py
and marker_sensor.py): the markers are surface vertices spread over the
sphere; the rigid fit recovers a known rotation and translation of the
marker set to machine precision; with marker noise its errors have the
size fit_noise predicts; on a dimpled and sagging ball it stays close to
the centroid and best-fit rotation of all nodes (DeformableBallState's);
and MarkerBallSensor, driven through its ports without a Simulator,
delivers that fitted pose in BallSensor's frame, late by the latency."""

import numpy as np
import pytest

from drake_ballbot.core.layouts import (
    FRAME_POSITION,
    FRAME_QUATERNION,
    FRAME_STAMP,
    FRAME_VALID,
)
from drake_ballbot.core.rotations import (
    exp_so3,
    log_so3,
    quaternion_to_rotation,
)
from drake_ballbot.core.ticks import SAMPLE_LEAD
from drake_ballbot.scenario import BallSensorConfig
from drake_ballbot.world.balls import deformable as db
from drake_ballbot.world.balls.deformable_state import ball_state_from_nodes
from drake_ballbot.world.sensors.marker_sensor import MarkerBallSensor
from drake_ballbot.world.sensors.markers import (
    choose_markers,
    fit_noise,
    fit_rigid_transform,
)

R = 0.325
CENTRE = np.array([0.3, -0.2, R])
MARKERS = 10


@pytest.fixture(scope="module")
def mesh():
    """(reference nodes in world (N, 3), tetrahedra, marker indices) of the
    129-vertex ball."""
    vertices, tets, _ = db.mesh_arrays(db.sphere_mesh(R, 0.5 * R))
    reference = vertices + CENTRE
    markers = choose_markers(reference, db.surface_vertices(tets), MARKERS)
    return reference, tets, markers


def _rigid_motion(seed=3):
    rng = np.random.default_rng(seed)
    return exp_so3(rng.normal(size=3) * 1.5), rng.normal(size=3)


def test_surface_is_drakes_and_markers_spread_over_it(mesh):
    reference, tets, markers = mesh
    faces = db.surface_triangles(reference, tets)
    assert faces.shape == (128, 3)
    assert len(db.surface_vertices(tets)) == 66
    r = reference[markers] - CENTRE
    assert np.allclose(np.linalg.norm(r, axis=1), R)
    assert len(set(markers)) == MARKERS
    # Spread: no two closer than 45 degrees' chord, and their centroid
    # near the centre (a cap of markers would be far off it).
    gaps = np.linalg.norm(r[:, None] - r[None], axis=2)
    chord = 2 * R * np.sin(np.pi / 8)
    assert gaps[~np.eye(MARKERS, dtype=bool)].min() == pytest.approx(chord)
    # The octahedron's six corners first, wherever the ball stands.
    corners = np.abs(r[:6]) > 0.99 * R
    assert np.all(corners.sum(axis=1) == 1)
    assert np.all(corners.sum(axis=0) == 2)
    np.testing.assert_array_equal(markers, choose_markers(
        reference - CENTRE, db.surface_vertices(tets), MARKERS))
    assert np.linalg.norm(r.mean(axis=0)) < R / 3   # 0.26 R; a cap: 0.9 R


def test_known_rigid_motion_is_recovered_to_machine_precision(mesh):
    reference, _, markers = mesh
    r_CM = reference[markers] - CENTRE
    R_WC, p_WC = _rigid_motion()
    p_WM = r_CM @ R_WC.T + p_WC
    R_fit, p_fit = fit_rigid_transform(r_CM, p_WM)
    assert np.allclose(R_fit, R_WC, rtol=0, atol=1e-14)
    assert np.allclose(p_fit, p_WC, rtol=0, atol=1e-14)
    assert np.linalg.det(R_fit) == pytest.approx(1.0, abs=1e-14)


def test_noisy_markers_give_the_predicted_error(mesh):
    """4000 fits of the same pose with 1 mm noise per marker axis: the
    position and rotation errors have zero mean and the standard deviations
    fit_noise predicts (within 4.5 standard errors)."""
    reference, _, markers = mesh
    r_CM = reference[markers] - CENTRE
    R_WC, p_WC = _rigid_motion()
    sigma, n = 0.001, 4000
    rng = np.random.default_rng(7)
    errors = []
    for _ in range(n):
        p_WM = r_CM @ R_WC.T + p_WC + sigma * rng.normal(size=r_CM.shape)
        R_fit, p_fit = fit_rigid_transform(r_CM, p_WM)
        errors.append(np.concatenate([p_fit - p_WC,
                                      log_so3(R_fit @ R_WC.T)]))
    errors = np.array(errors)
    position, rotation = fit_noise(r_CM, sigma)
    # The rotation error is expected in world axes: R_WC J^-1 R_WC^T.
    expected = np.concatenate([
        np.sqrt(np.diag(R_WC @ position @ R_WC.T)),
        np.sqrt(np.diag(R_WC @ rotation @ R_WC.T))])
    np.testing.assert_allclose(errors.mean(axis=0), 0.0,
                               atol=4.5 * expected.max() / np.sqrt(n))
    np.testing.assert_allclose(errors.std(axis=0), expected,
                               rtol=4.5 / np.sqrt(2 * n))
    # Ten markers: the centre is found to about sigma / sqrt(10).
    assert np.all(expected[:3] < 1.2 * sigma / np.sqrt(MARKERS))


def _dimpled(reference, depth=0.02, sag=0.04):
    """The nodes pressed in by `depth` under a foot-sized cap at the top
    (falling off over 0.1 m) and flattened by `sag` on the ground (every
    node below z = sag lifted to it)."""
    p = reference - CENTRE
    apex = np.array([0.0, 0.0, R])
    reach = np.linalg.norm(p - apex, axis=1)
    dimple = depth * np.clip(1.0 - reach / 0.1, 0.0, 1.0)
    p = p - dimple[:, None] * p / np.maximum(
        np.linalg.norm(p, axis=1), 1e-12)[:, None]
    p[:, 2] = np.maximum(p[:, 2], sag - R)
    return p + CENTRE


def test_dimpled_ball_reads_close_to_the_nodes_fit(mesh):
    """The ball dimpled 2 cm at the top and sagging 4 cm at the bottom,
    turned and moved: the markers' pose is within the markers' mean
    displacement (6 mm) of the all-node centroid, and turned from the
    all-node best-fit rotation by less than the largest displacement over
    the radius (the top and bottom markers' unequal displacements tilt
    and shift the fit: 2.5 mrad, 2 mm)."""
    reference, tets, markers = mesh
    masses = db.lumped_masses(len(reference), tets,
                              db.mesh_arrays(db.sphere_mesh(R, 0.5 * R))[2],
                              1.0)
    c0 = masses @ reference / masses.sum()
    deformed = _dimpled(reference)
    moved = np.linalg.norm(deformed - reference, axis=1)
    assert moved[markers].max() == pytest.approx(0.04)   # the bottom one
    R_WC, p_WC = _rigid_motion()
    nodes = (deformed - c0) @ R_WC.T + c0 + p_WC
    x = ball_state_from_nodes(nodes, None, reference - c0, masses, 1e-3)
    R_fit, p_fit = fit_rigid_transform(reference[markers] - c0,
                                       nodes[markers])
    offset = np.linalg.norm(p_fit - x[4:7])
    angle = np.linalg.norm(log_so3(R_fit @ quaternion_to_rotation(x[:4]).T))
    assert offset < moved[markers].mean() + np.linalg.norm(
        (masses @ (deformed - reference)) / masses.sum())
    assert angle < moved[markers].max() / R
    # ... and it does see the deformation: not the rigid motion itself.
    assert offset > 1e-4


def _advance(sensor, context, t):
    context.SetTime(t)
    context.SetDiscreteState(sensor.EvalUniquePeriodicDiscreteUpdate(
        context))


def test_sensor_delivers_the_fitted_pose_through_its_ports(mesh):
    """Nodes of a rigidly moved ball on the input port: with no marker
    noise every frame is that pose to 1e-12, captured at the sensor's
    period and delivered `latency` later; with noise, the frames scatter
    by the fit's predicted size."""
    reference, tets, markers = mesh
    config = BallSensorConfig(rate=100.0, latency=0.02, marker_noise=0.0)
    sensor = MarkerBallSensor(config, reference, markers, CENTRE, seed=2)
    assert sensor.get_input_port().get_name() == "node_positions"
    assert sensor.get_input_port().size() == reference.size
    assert sensor.get_output_port().get_name() == "ball_measurement"
    context = sensor.CreateDefaultContext()
    R_WC, p_WC = _rigid_motion()
    nodes = (reference - CENTRE) @ R_WC.T + p_WC
    sensor.get_input_port().FixValue(context, nodes.ravel())
    first = sensor.period - 2 * SAMPLE_LEAD
    _advance(sensor, context, first)
    context.SetTime(first + config.latency - 1e-4)
    assert sensor.get_output_port().Eval(context)[FRAME_VALID] == 0.0
    for k in (1, 2):   # the captures up to the first frame's delivery
        _advance(sensor, context, first + k * sensor.period)
    context.SetTime(first + config.latency)
    frame = sensor.get_output_port().Eval(context)
    assert frame[FRAME_VALID] == 1.0
    assert frame[FRAME_STAMP] == pytest.approx(first)
    assert np.allclose(frame[FRAME_POSITION], p_WC, rtol=0, atol=1e-12)
    assert np.allclose(quaternion_to_rotation(frame[FRAME_QUATERNION]), R_WC,
                       rtol=0, atol=1e-12)

    noisy = MarkerBallSensor(BallSensorConfig(marker_noise=0.002),
                             reference, markers, CENTRE, seed=2)
    positions = np.array([noisy.measure(nodes.ravel(), j)[FRAME_POSITION]
                          for j in range(2000)])
    expected = np.sqrt(np.diag(R_WC @ fit_noise(noisy.r_CM, 0.002)[0]
                               @ R_WC.T))
    np.testing.assert_allclose(positions.std(axis=0), expected,
                               rtol=4.5 / np.sqrt(4000))
    np.testing.assert_array_equal(
        positions[5], noisy.measure(nodes.ravel(), 5)[FRAME_POSITION])
