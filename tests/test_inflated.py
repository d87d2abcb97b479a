"""The inflated ball: each formula of drake_ballbot/world/balls/inflated.py,
the geometry properties that give each pair its formula under Drake's
combination rules, the sag under a known load in short simulations, and
bad input refused."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import PrismaticJoint, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.core import robot
from drake_ballbot.run.scenarios import load_scenario
from drake_ballbot.scenario import ScenarioError
from drake_ballbot.world import ground, scene, stance
from drake_ballbot.world.balls import inflated, kinds, rigid as rigid_ball

from oracles import ball as oracle_ball

G = inflated.GRAVITY
R, P = 0.325, 1600.0      # the yoga ball: 65 cm at 1600 Pa gauge
LOAD = (robot.TOTAL_MASS + 1.0) * G
YOGA_FILE = Path(__file__).parents[1] / "diagrams" / "yoga_ball_hold.yaml"


def _yoga(overrides=()):
    return load_scenario(YOGA_FILE, list(overrides))


def test_ground_stiffness_is_the_patch_the_pressure_carries():
    """W = p pi a^2 on the patch, and the cap over it is a^2 / (2 R) deep:
    the sag W / k_g with k_g = 2 pi R p, for any load."""
    k_g = inflated.ground_stiffness(R, P)
    assert k_g == pytest.approx(2 * math.pi * 0.325 * 1600.0)
    for load in (10.0, LOAD, 300.0):
        a = inflated.patch_radius(load, P)
        assert P * math.pi * a**2 == pytest.approx(load)
        assert oracle_ball.cap_height(a, R) == pytest.approx(load / k_g)


def test_wall_tension_is_laplace_for_a_sphere():
    """A sphere's wall holds p = 2 T / R."""
    T = inflated.wall_tension(R, P)
    assert 2 * T / R == pytest.approx(P)


def test_foot_stiffness_is_the_membrane_under_a_disc():
    """k_f = 2 pi T / ln(b / r_f), b = R unless given: linear in the
    pressure, weakly (through the log) in b."""
    r_f = robot.FOOT_RADIUS
    k_f = inflated.foot_stiffness(R, P, r_f)
    assert k_f == pytest.approx(2 * math.pi * (P * R / 2)
                                / math.log(R / r_f))
    assert inflated.foot_stiffness(R, 2 * P, r_f) == pytest.approx(2 * k_f)
    wide = inflated.foot_stiffness(R, P, r_f, dimple_radius=2 * R)
    assert wide == pytest.approx(k_f * math.log(R / r_f)
                                 / math.log(2 * R / r_f))


def test_dissipation_gives_the_damping_ratio_at_the_sag():
    """Hunt-Crossley f = k x (1 + d v) about the sag x0 = W / k damps as
    c = k x0 d = W d; c / (2 sqrt(k m)) with m = W / g is zeta."""
    for zeta, sag in ((0.2, 0.03), (0.5, 0.01)):
        d = inflated.hunt_crossley_dissipation(zeta, sag)
        load = 50.0
        k, m = load / sag, load / G
        assert load * d / (2 * math.sqrt(k * m)) == pytest.approx(zeta)


def test_partners_give_the_pair_under_drakes_series_rule():
    k_other, d_other = 1e6, 5.0
    k = inflated.partner_stiffness(3000.0, k_other)
    assert oracle_ball.series_stiffness(k, k_other) == pytest.approx(3000.0)
    d = inflated.partner_dissipation(0.7, k, k_other, d_other)
    assert oracle_ball.series_dissipation(k, d, k_other, d_other) == (
        pytest.approx(0.7))
    with pytest.raises(ValueError):
        inflated.partner_stiffness(2e6, k_other)
    with pytest.raises(ValueError):
        inflated.partner_dissipation(0.001, 5e5, k_other, d_other)


def test_the_yoga_ball_pairs_and_sag():
    """The shipped yoga ball: its pairs are the formulas', and the standing
    robot sinks it 2-4 cm into the ground (the scenario's premise)."""
    s = _yoga()
    c = inflated.contact(s)
    k_g = inflated.ground_stiffness(R, P)
    k_f = inflated.foot_stiffness(R, P, robot.FOOT_RADIUS)
    assert c.ground_stiffness == k_g and c.foot_stiffness == k_f
    assert oracle_ball.series_stiffness(
        c.ball_stiffness, ground.GROUND_STIFFNESS) == pytest.approx(k_g)
    assert oracle_ball.series_stiffness(
        c.feet_stiffness, c.ball_stiffness) == pytest.approx(k_f)
    assert oracle_ball.series_dissipation(
        c.ball_stiffness, c.ball_dissipation, ground.GROUND_STIFFNESS,
        ground.GROUND_DISSIPATION) == pytest.approx(c.ground_dissipation)
    assert oracle_ball.series_dissipation(
        c.feet_stiffness, c.feet_dissipation, c.ball_stiffness,
        c.ball_dissipation) == pytest.approx(c.foot_dissipation)
    assert c.ground_sag == pytest.approx(LOAD / k_g)
    assert 0.02 <= c.ground_sag <= 0.04
    assert c.foot_sag == pytest.approx(robot.TOTAL_MASS * G / 4 / k_f)
    assert f"{P:.0f} Pa" in s.description


def test_the_robot_starts_on_the_loaded_ball():
    """The ball's centre at R - delta_g, the feet R - delta_f + r_foot from
    it, so that nothing drops at t = 0."""
    s = _yoga()
    c = inflated.contact(s)
    assert kinds.loaded_radii(s) == (R - c.ground_sag, R - c.foot_sag)
    X_WB, q = stance.nominal_stance(s)
    p_WF = np.array([X_WB @ p for p in robot.feet_in_trunk(q)])
    centre = np.array([0.0, 0.0, R - c.ground_sag])
    np.testing.assert_allclose(
        np.linalg.norm(p_WF - centre, axis=1),
        R - c.foot_sag + robot.FOOT_RADIUS, atol=1e-9)
    rigid = _yoga(["ball.kind=rigid"])
    assert kinds.loaded_radii(rigid) == (R, R)


def _settle(builder, plant, seconds=2.0, context_setup=None):
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    if context_setup is not None:
        context_setup(plant_context)
    simulator.AdvanceTo(seconds)
    return plant_context


def _plant():
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=1e-3, contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged"), builder)
    return builder, plant


def test_ball_sags_under_a_known_load_as_the_formula():
    """The ball with a 9 kg mass welded at its centre, alone on the
    ground (lagged, the default): after 2 s its centre is W / k_g below R
    (within 2% of the sag; the pair is linear, so only the settling is
    left), and its first overshoot is the damping ratio's."""
    s = _yoga()
    load_mass = 9.0
    builder, plant = _plant()
    _, ball = rigid_ball.add_ball(plant, s)
    ground.add_ground(plant, s.ground.friction)
    weight = plant.AddRigidBody(
        "load", ball.model_instance(),
        SpatialInertia.SolidSphereWithMass(load_mass, 0.05))
    plant.WeldFrames(ball.body_frame(), weight.body_frame())
    plant.Finalize()
    sag = (load_mass + s.ball.mass) * G / inflated.ground_stiffness(R, P)
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(
        simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, ball, RigidTransform([0, 0, R]))
    sags = []
    for t in np.arange(0.005, 2.0 + 1e-9, 0.005):
        simulator.AdvanceTo(t)
        sags.append(R - plant.EvalBodyPoseInWorld(
            context, ball).translation()[2])
    assert sags[-1] == pytest.approx(sag, rel=0.02)
    # Dropped from touching, the load overshoots as the damping ratio says
    # (a linear oscillator's exp(-pi zeta / sqrt(1 - zeta^2)), 0.53 at
    # 0.2; Hunt-Crossley's damping grows with the penetration: 0.56).
    zeta = s.ball.damping_ratio
    overshoot = max(sags) / sag - 1
    assert overshoot == pytest.approx(
        math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), abs=0.05)


def test_foot_sinks_under_a_known_load_as_the_formula():
    """A foot (the robot's sphere and proximity properties) on a vertical
    slider, pressed by 20 N onto the ball's apex (the ball welded): it
    sinks W / k_f, k_f the foot pair's formula, through Drake's series
    combination of the foot's and the ball's properties."""
    s = _yoga()
    load = 20.0
    builder, plant = _plant()
    _, ball = rigid_ball.add_ball(plant, s)
    plant.WeldFrames(plant.world_frame(), ball.body_frame(),
                     RigidTransform([0, 0, R]))
    instance = plant.AddModelInstance("foot")
    foot = plant.AddRigidBody("foot", instance,
                              SpatialInertia.SolidSphereWithMass(
                                  load / G, robot.FOOT_RADIUS))
    plant.RegisterCollisionGeometry(foot, RigidTransform(),
                                    Sphere(robot.FOOT_RADIUS), "foot",
                                    scene.foot_properties(s))
    plant.AddJoint(PrismaticJoint("slider", plant.world_frame(),
                                  foot.body_frame(), [0, 0, 1]))
    plant.Finalize()
    top = 2 * R + robot.FOOT_RADIUS
    context = _settle(builder, plant, context_setup=lambda c: (
        plant.SetPositions(c, instance, [top])))
    z = plant.GetPositions(context, instance)[0]
    k_f = inflated.foot_stiffness(R, P, robot.FOOT_RADIUS)
    assert top - z == pytest.approx(load / k_f, rel=0.02)


@pytest.mark.parametrize("overrides, fragments", [
    (["ball.pressure=0"], ["ball.pressure", "> 0"]),
    (["ball.pressure=-100"], ["ball.pressure", "> 0"]),
    (["ball.kind=balloon"], ["ball.kind", "balloon", "rigid", "inflated"]),
    (["ball.shell=false"], ["ball.shell", "thin shell"]),
    (["plant.feet_contact=hydroelastic"], ["plant.feet_contact", "point"]),
    (["ball.pressure=1e7"], ["ball.pressure", "partner"]),
    (["controller.ball_model=squishy"], ["controller.ball_model", "loaded",
                                         "rigid"]),
])
def test_bad_inflated_input_is_one_line(overrides, fragments):
    with pytest.raises(ScenarioError) as error:
        _yoga(overrides)
    message = str(error.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message


def test_cli_refuses_a_pressure_at_or_below_zero(capsys):
    from drake_ballbot import cli
    assert cli.main(["run", str(YOGA_FILE), "--set", "ball.pressure=0",
                     "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "ball.pressure" in err and "Traceback" not in err
    assert len(err.splitlines()) == 1


def test_the_controller_plans_with_the_loaded_ball():
    """controller.ball_model loaded: the rolling radius R - delta_g, the
    feet's surface R - delta_f on the trot's two stance feet, footholds
    landed and the stance height measured from R, the support's centre at
    r_g, the footholds pulled in; rigid: R throughout, as on a rigid ball
    (where loaded is the same, exactly)."""
    from drake_ballbot.run.simulation import ball_parameters
    s = _yoga()
    ball = ball_parameters(s)
    trot = inflated.contact(s, stance_feet=2)
    assert ball.radius == R - trot.ground_sag
    assert ball.surface_radius == R - trot.foot_sag
    assert trot.foot_sag == pytest.approx(
        robot.TOTAL_MASS * G / 2 / inflated.foot_stiffness(
            R, P, robot.FOOT_RADIUS))
    assert ball.unloaded_radius == R
    assert ball.centre_height == ball.radius
    # A foot under a foothold pulled in by the scale meets the sunk wall at
    # the angle it meets the rigid ball under the unscaled one.
    r_foot = robot.FOOT_RADIUS
    d = np.linalg.norm(robot.p_BF_nominal_xy[0])
    assert math.asin(ball.foothold_scale * d / (
        ball.surface_radius + r_foot)) == pytest.approx(
            math.asin(d / (R + r_foot)))
    assert ball.inertia == pytest.approx(2 / 3 * 1.0 * R**2)
    for overrides in (["controller.ball_model=rigid"], ["ball.kind=rigid"]):
        rigid = ball_parameters(_yoga(overrides))
        assert (rigid.radius, rigid.surface_radius, rigid.unloaded_radius,
                rigid.centre_height, rigid.foothold_scale) == (
                    R, R, R, None, 1.0)
