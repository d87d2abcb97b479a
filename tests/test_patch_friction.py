"""The inflated ball's ground-patch spin friction: its formula, the torque
through PatchSpinFriction's ports, a spun ball stopping in a short
simulation as the formula says, and where the system is wired."""

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import BodyIndex, SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import load_scenario
from drake_ballbot.world import ground
from drake_ballbot.world.balls import inflated, kinds, rigid as rigid_ball
from drake_ballbot.world.patch_friction import (
    PatchSpinFriction,
    drake_combined_friction,
    patch_spin_torque,
    stable_slip_rate,
)

DIAGRAMS = Path(__file__).parents[1] / "diagrams"
G = inflated.GRAVITY


def _yoga(overrides=()):
    return load_scenario(DIAGRAMS / "yoga_ball_hold.yaml", list(overrides))


def test_torque_is_coulomb_over_an_evenly_loaded_disc():
    load, pressure, mu = 97.2, 1600.0, 0.85
    a = math.sqrt(load / (math.pi * pressure))
    assert patch_spin_torque(load, pressure, mu) == pytest.approx(
        2.0 / 3.0 * mu * load * a)
    assert patch_spin_torque(0.0, pressure, mu) == 0.0
    assert patch_spin_torque(-5.0, pressure, mu) == 0.0
    assert drake_combined_friction(0.9, 0.8) == pytest.approx(
        2 * 0.9 * 0.8 / 1.7)


def test_slip_rate_keeps_the_explicit_damper_inside_its_bound():
    torque, dt, inertia = 7.6, 1e-3, 0.07
    rate = stable_slip_rate(torque, dt, inertia)
    # The damper T / rate applied explicitly is stable while
    # (T / rate) dt / I < 2; the rate keeps it at a quarter of that.
    assert (torque / rate) * dt / inertia == pytest.approx(0.5)


def _friction(slip_rate=0.2):
    return PatchSpinFriction(ball_body_index=BodyIndex(7), radius=0.325,
                             pressure=1600.0, ground_stiffness=3267.0,
                             friction=0.85, slip_rate=slip_rate)


def _applied(system, ball_state):
    context = system.CreateDefaultContext()
    system.get_input_port().FixValue(context, ball_state)
    return system.get_output_port().Eval(context)


def _ball_state(z, w_z):
    x = np.zeros(13)
    x[0] = 1.0
    x[6] = z
    x[9] = w_z
    return x


def test_torque_opposes_the_spin_and_saturates():
    system = _friction(slip_rate=0.2)
    sag = 0.03
    limit = patch_spin_torque(3267.0 * sag, 1600.0, 0.85)
    for w_z, expected in ((1.0, -limit), (-3.0, limit), (0.1, -limit / 2),
                          (0.0, 0.0)):
        (force,) = _applied(system, _ball_state(0.325 - sag, w_z))
        assert int(force.body_index) == 7
        np.testing.assert_allclose(force.p_BoBq_B, 0.0)
        np.testing.assert_allclose(force.F_Bq_W.translational(), 0.0)
        np.testing.assert_allclose(force.F_Bq_W.rotational(),
                                   [0.0, 0.0, expected], atol=1e-12)


def test_no_torque_off_the_ground():
    (force,) = _applied(_friction(), _ball_state(0.4, 2.0))
    assert force.F_Bq_W.rotational()[2] == 0.0


def test_a_non_positive_slip_rate_is_refused():
    with pytest.raises(ValueError, match="slip_rate"):
        _friction(slip_rate=0.0)


def _spun_loaded_ball(with_friction, w0=2.0, duration=1.0):
    """The yoga ball with a 9 kg mass welded at its centre, settled on the
    ground and spun about the vertical at w0: its spin after `duration`,
    and the torque limit and spin inertia."""
    s = _yoga()
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=s.plant.time_step,
        discrete_contact_approximation=s.plant.discrete_contact_approximation,
        contact_model="hydroelastic_with_fallback"), builder)
    _, ball = rigid_ball.add_ball(plant, s)
    ground.add_ground(plant, s.ground.friction)
    load = plant.AddRigidBody(
        "load", ball.model_instance(),
        SpatialInertia.SolidSphereWithMass(9.0, 0.05))
    plant.WeldFrames(ball.body_frame(), load.body_frame())
    plant.Finalize()
    R, p = s.ball.radius, s.ball.pressure
    k_g = inflated.ground_stiffness(R, p)
    mu = drake_combined_friction(s.ball.friction, s.ground.friction)
    weight = (9.0 + s.ball.mass) * G
    limit = patch_spin_torque(weight, p, mu)
    inertia = (kinds.ball_rotational_inertia(s.ball)
               + 0.4 * 9.0 * 0.05**2)
    if with_friction:
        spin = builder.AddSystem(PatchSpinFriction(
            ball_body_index=ball.index(), radius=R, pressure=p,
            ground_stiffness=k_g, friction=mu,
            slip_rate=stable_slip_rate(limit, s.plant.time_step, inertia)))
        builder.Connect(plant.get_state_output_port(ball.model_instance()),
                        spin.get_input_port())
        builder.Connect(spin.get_output_port(),
                        plant.get_applied_spatial_force_input_port())
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(
        simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, ball,
                          RigidTransform([0, 0, R - weight / k_g]))
    plant.SetFreeBodySpatialVelocity(
        context, ball, SpatialVelocity(w=[0.0, 0.0, w0], v=[0.0, 0.0, 0.0]))
    simulator.AdvanceTo(duration)
    w_z = plant.EvalBodySpatialVelocityInWorld(
        context, ball).rotational()[2]
    return w_z, limit, inertia


def test_a_spun_ball_stops_as_the_patch_friction_says():
    """Spun at 2 rad/s, the loaded ball stops in I w / T_max (0.02 s);
    without the patch's friction its point contact lets it spin on."""
    w_stopped, limit, inertia = _spun_loaded_ball(True, duration=0.3)
    assert inertia * 2.0 / limit < 0.3
    assert abs(w_stopped) < 0.05
    w_free, _, _ = _spun_loaded_ball(False, duration=0.3)
    assert w_free > 1.9
    # Early on, the spin falls at the formula's rate T_max / I.
    w_early, _, _ = _spun_loaded_ball(True, duration=0.01)
    assert (2.0 - w_early) / 0.01 == pytest.approx(limit / inertia,
                                                   rel=0.1)


@pytest.mark.parametrize("overrides, expected", [
    ((), True),
    (("ball.spin_friction=false",), False),
])
def test_the_inflated_scene_has_the_spin_friction(overrides, expected):
    sim = build_simulation(_yoga(overrides))
    assert sim.diagram.HasSubsystemNamed("patch_spin_friction") == expected


def test_rigid_balls_have_none_and_pushes_share_the_port():
    rigid = load_scenario(DIAGRAMS / "ball_hold.yaml")
    assert not build_simulation(rigid).diagram.HasSubsystemNamed(
        "patch_spin_friction")
    pushed = _yoga(["disturbances=[{time: 1.0, duration: 0.1, "
                    "impulse: [1.0, 0.0, 0.0], body: ball}]"])
    diagram = build_simulation(pushed).diagram
    assert diagram.HasSubsystemNamed("patch_spin_friction")
    assert diagram.HasSubsystemNamed("applied_forces")
