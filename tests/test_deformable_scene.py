"""`ball.kind: deformable` in the scene (issue 20): the scenario keys and
their one-line refusals, the modulus taken from the inflated ball's sag, the
robot started on (not in) the FEM mesh, and a short closed-loop run whose
ball state, foot forces and contact flags come from the FEM ball."""

import dataclasses as dc

import numpy as np
import pytest

from drake_ballbot import cli
from drake_ballbot.core import robot
from drake_ballbot.run.scenarios import load_scenario
from drake_ballbot.run.simulation import ball_parameters, simulate
from drake_ballbot.scenario import ScenarioError
from drake_ballbot.world import scene as scene_module, stance
from drake_ballbot.world.balls import deformable as deformable_ball, inflated
from drake_ballbot.world.sensors.marker_sensor import MarkerBallSensor

from conftest import DIAGRAMS
from oracles.run import decode_surface


FEM_FILE = DIAGRAMS / "yoga_ball_deformable.yaml"
INFLATED_FILE = DIAGRAMS / "yoga_ball_hold.yaml"
PUSH_ON_BALL = ("disturbances=[{time: 1.0, impulse: [1.0, 0.0, 0.0], "
                "body: ball, duration: 0.05}]")

# The tracker's keys are the estimator's (true_state refuses them).
ESTIMATOR = "estimation.kind=estimator"
# (overrides, fragments the one-line message must contain)
BAD_FEM_OVERRIDES = [
    (["ball.resolution_hint=0.1"], ["ball.resolution_hint", "833",
                                    "vertices"]),
    (["ball.resolution_hint=0.5"], ["ball.resolution_hint", "7 vertices"]),
    (["plant.time_step=0"], ["plant.time_step", "> 0"]),
    (["ball.pressure=0"], ["ball.pressure", "ball.youngs_modulus"]),
    (["ball.youngs_modulus=-1"], ["ball.youngs_modulus", ">= 0"]),
    (["ball.poissons_ratio=0.5"], ["ball.poissons_ratio", "0.5"]),
    (["ball.shell=true"], ["ball.shell", "solid"]),
    (["plant.feet_contact=hydroelastic"], ["plant.feet_contact", "point"]),
    ([PUSH_ON_BALL], ["disturbances[0].body", "deformable", "trunk"]),
    ([ESTIMATOR, "sensors.ball.markers=3"],
     ["sensors.ball.markers", "between 4 and 18"]),
    ([ESTIMATOR, "sensors.ball.markers=19"], ["sensors.ball.markers", "18"]),
    ([ESTIMATOR, "sensors.ball.marker_noise=-0.001"],
     ["sensors.ball.marker_noise", ">= 0"]),
]


@pytest.mark.parametrize("overrides, fragments", BAD_FEM_OVERRIDES,
                         ids=[";".join(o)[:40] for o, _ in BAD_FEM_OVERRIDES])
def test_bad_deformable_values_raise_one_line_error(overrides, fragments):
    with pytest.raises(ScenarioError) as error:
        load_scenario(FEM_FILE, overrides)
    message = str(error.value)
    assert "\n" not in message, message
    for fragment in [str(FEM_FILE), *fragments]:
        assert fragment in message, (fragment, message)


def test_a_given_modulus_needs_no_pressure_and_pushes_on_the_trunk_load():
    s = load_scenario(FEM_FILE, ["ball.pressure=0",
                                 "ball.youngs_modulus=3e4",
                                 PUSH_ON_BALL.replace("ball,", "trunk,")])
    assert deformable_ball.fem_youngs_modulus(s) == 3e4


def test_bad_resolution_exits_2_with_one_line(tmp_path, capsys):
    assert cli.main(["run", str(FEM_FILE), "--set",
                     "ball.resolution_hint=0.1", "--quiet", "--output",
                     str(tmp_path / "out")]) == 2
    lines = [x for x in capsys.readouterr().err.splitlines() if x.strip()]
    assert len(lines) == 1 and "ball.resolution_hint" in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_modulus_sags_as_the_inflated_ball_at_its_pressure():
    """E from 1600 Pa is the one whose Hertz sag under robot + ball is the
    inflated yoga ball's ground sag (3.0 cm), and the controller's rolling
    radius is then the inflated ball's."""
    fem, air = load_scenario(FEM_FILE), load_scenario(INFLATED_FILE)
    E = deformable_ball.fem_youngs_modulus(fem)
    load = (robot.TOTAL_MASS + fem.ball.mass) * inflated.GRAVITY
    air_sag = inflated.contact(air).ground_sag
    assert deformable_ball.hertz_sag(load, 0.325, E, 0.45) == pytest.approx(
        air_sag, rel=1e-12)
    assert 0.029 < air_sag < 0.031 and 1.9e4 < E < 2.0e4
    ball, air_ball = ball_parameters(fem), ball_parameters(air)
    assert ball.radius == pytest.approx(air_ball.radius, rel=1e-12)
    assert ball.centre_height == pytest.approx(ball.radius)
    assert ball.surface_radius < fem.ball.radius
    # The FEM's inertia, not a continuum sphere's (0.915 of it at 129).
    assert ball.inertia / (0.4 * 1.0 * 0.325**2) == pytest.approx(0.915,
                                                                 abs=0.005)


def test_feet_start_on_the_mesh_not_inside_it():
    """Each foot sphere's centre is outside every facet plane of the
    unloaded mesh (convex: so outside the mesh) by its radius plus at most
    the clearance: touching-ready, not inside (a rigid geometry started in
    a deformable falls through)."""
    s = load_scenario(FEM_FILE)
    vertices, facets = deformable_ball.reference_surface(
        0.325, deformable_ball.fem_resolution_hint(s.ball))
    X_WB, q = stance.nominal_stance(s)
    a, b, c = (vertices[facets[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    assert np.all(np.sum(n * a, axis=1) > 0)   # outward normals
    from pydrake.systems.framework import DiagramBuilder
    builder = DiagramBuilder()
    scene = scene_module.add_scene(builder, s)
    context = scene.plant.CreateDefaultContext()
    stance.set_initial_state(scene, context)
    for foot in scene.foot_bodies:
        p = scene.plant.EvalBodyPoseInWorld(context, foot).translation()
        gap = np.max(np.sum(n * (p - [0, 0, 0.325] - a), axis=1))
        assert robot.FOOT_RADIUS < gap <= (
            robot.FOOT_RADIUS + stance.FEM_FOOT_CLEARANCE + 1e-9)
    assert scene.ball_body is None and scene.ball is None
    assert scene.deformable_ball.num_vertices == 129


def test_short_run_reads_the_fem_ball():
    """0.3 s of the hold: the ball's logged state is the FEM's (at rest its
    centre sinks under the robot, toward Hertz's 3.0 cm), feet touch it
    (deformable contacts reach the flags and the foot forces) and carry
    about the robot's weight, and no fall is declared."""
    s = load_scenario(FEM_FILE)
    result = simulate(s, duration=0.3)
    assert not result.fell
    ball = result.log["ball_state"]
    assert np.allclose(ball[0, :7], [1, 0, 0, 0, 0, 0, 0.325], atol=1e-9)
    assert 0.01 < 0.325 - ball[-1, 6] < 0.05
    on_ball = result.log["foot_on_ball"]
    assert on_ball[-1].sum() >= 2
    weight = robot.TOTAL_MASS * inflated.GRAVITY
    fz = result.log["foot_forces"][-50:, 2::3].sum(axis=1).mean()
    assert 0.5 * weight < fz < 1.5 * weight
    assert result.summary["on_ball"] is True


class _Recording:
    """Stands in for MeshcatAnimation: keeps what is recorded."""

    def __init__(self, fps):
        self.fps, self.transforms, self.properties = fps, {}, []

    def frames_per_second(self):
        return self.fps

    def SetTransform(self, frame, path, X):
        self.transforms[frame, path] = X

    def SetProperty(self, frame, path, name, value):
        self.properties.append((frame, path, name, value))


def test_replay_records_the_surface_nodes_at_every_frame():
    """The replay hides Drake's FEM mesh (its animation cannot move
    vertices) and draws the mesh's surface (66 nodes, 128 triangles of 3
    corners each) whose positions at every frame go into the page: the
    first logged sample at or after the frame's time, to the encoding's
    12 um steps."""
    from types import SimpleNamespace
    from pydrake.geometry import Meshcat
    from drake_ballbot.run import viz
    vertices, tets, _ = deformable_ball.mesh_arrays(
        deformable_ball.sphere_mesh(0.325, 0.1625))
    reference = vertices + [0.0, 0.0, 0.325]
    fem_ball = SimpleNamespace(reference_positions=reference,
                               tetrahedra=tets)
    times = np.arange(0.0, 1.0 + 1e-9, 1.0 / 32.0)
    # Rolling along x and squashed along z more and more.
    squash = 1.0 - 0.1 * times
    nodes = np.array([(reference - [0, 0, 0.325]) * [1, 1, s]
                      + [0.2 * t, 0, 0.325 * s]
                      for t, s in zip(times, squash)])
    recording = _Recording(fps=32.0)
    meshcat = Meshcat()
    surface = viz.record_fem_ball(meshcat, recording, fem_ball, times,
                                  nodes.reshape(len(times), -1))
    assert (0, viz.FEM_MESH_PATH, "visible", False) in recording.properties
    assert meshcat.HasPath(viz.FEM_SURFACE_PATH)
    assert surface["frames"] == 33 and surface["fps"] == 32.0
    assert len(surface["corners"]) == 3 * 128
    positions = decode_surface(surface)
    assert positions.shape == (33, 66, 3)
    on_surface = deformable_ball.surface_vertices(tets)
    for frame in (0, 10, 32):
        assert np.allclose(positions[frame], nodes[frame][on_surface],
                           rtol=0, atol=surface["scale"])
    assert surface["scale"] < 1.3e-5
    # Half a frame late, the log's next sample is the frame's.
    late = viz.surface_frames(times + 0.5 / 32.0, nodes.reshape(33, -1), 33,
                              32.0, on_surface)
    assert np.allclose(late[1:], nodes[1:, on_surface])
    # The page gets the data with the script that plays it.
    page = viz.add_script("<html><body></body></html>",
                          viz.fem_surface_script(surface))
    assert page.index("ballbotFemSurface") < page.index("</body>")
    assert surface["offsets"] in page


def test_estimator_and_sensors_read_the_fem_ball_state():
    """With the estimator the ball tracker reads the markers on the FEM
    ball's nodes, and at rest its fit is the extracted state's pose (the
    one the monitor and the loggers read); the estimate is logged under
    the rigid ball's column names."""
    from drake_ballbot.run.simulation import build_simulation
    s = load_scenario(FEM_FILE, ["estimation.kind=estimator"])
    sim = build_simulation(s)
    tracker = sim.diagram.GetSubsystemByName("ball_sensor")
    state = sim.diagram.GetSubsystemByName("ball_state")
    assert sim.labels["estimated_ball_state"] == sim.labels["ball_state"]
    assert sim.labels["ball_state"][4:7] == ["ball_x", "ball_y", "ball_z"]
    context = sim.diagram.CreateDefaultContext()
    stance.set_initial_state(
        sim.scene, sim.scene.plant.GetMyMutableContextFromRoot(context))
    nodes = tracker.GetInputPort("node_positions").Eval(
        tracker.GetMyContextFromRoot(context))
    assert np.array_equal(nodes, state.GetOutputPort(
        "node_positions").Eval(state.GetMyContextFromRoot(context)))
    assert len(tracker.marker_indices) == s.sensors.ball.markers
    x = state.GetOutputPort("ball_state").Eval(
        state.GetMyContextFromRoot(context))
    exact = MarkerBallSensor(dc.replace(s.sensors.ball, marker_noise=0.0),
                             sim.scene.deformable_ball.reference_positions,
                             tracker.marker_indices, x[4:7])
    frame = exact.measure(nodes, 0)
    assert np.allclose(frame[2:5], x[4:7], atol=1e-12)
    assert np.allclose(frame[5:9], x[:4], atol=1e-12)
    assert np.allclose(x[:7], [1, 0, 0, 0, 0, 0, 0.325], atol=1e-9)
    assert "ball_measurement" in sim.labels
