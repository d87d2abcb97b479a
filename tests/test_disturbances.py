"""Pushes (disturbances.py): PushGenerator's active_forces(t) is
impulse / duration during [time, time + duration) and nothing outside, for
each push on its own body; the abstract output port holds one
ExternallyAppliedSpatialForce per active push (body index, force at the
body origin, no torque); and in the closed loop (stand controller on flat
ground) a push on the trunk changes the robot's horizontal momentum by
about its impulse, exactly so (2 %) once the ground's contact impulse and
gravity are accounted for, with nothing unexplained without a push."""

import numpy as np
import pytest
from pydrake.multibody.tree import BodyIndex
from pydrake.systems.analysis import Simulator

from drake_ballbot.run.simulation import build_simulation
from drake_ballbot.scenario import Push, load_scenario
from drake_ballbot.world import stance
from drake_ballbot.world.disturbances import PushGenerator

from conftest import DIAGRAMS

TRUNK, BALL = BodyIndex(3), BodyIndex(20)
PUSHES = [Push(time=0.5, impulse=[3.0, -1.5, 0.6], body="trunk",
               duration=0.05),
          Push(time=0.52, impulse=[0.0, 0.4, 0.0], body="ball",
               duration=0.2)]


@pytest.fixture
def generator():
    return PushGenerator(PUSHES, {"trunk": TRUNK, "ball": BALL})


def test_active_forces_inside_the_window_only(generator):
    f_trunk = np.array([3.0, -1.5, 0.6]) / 0.05
    f_ball = np.array([0.0, 0.4, 0.0]) / 0.2
    assert generator.active_forces(0.0) == []
    assert generator.active_forces(0.4999) == []
    for t in (0.5, 0.51, 0.5199):
        ((body, force),) = generator.active_forces(t)
        assert body == TRUNK
        np.testing.assert_allclose(force, f_trunk, rtol=1e-12)
    active = generator.active_forces(0.53)
    assert [body for body, _ in active] == [TRUNK, BALL]
    np.testing.assert_allclose(active[1][1], f_ball, rtol=1e-12)
    # The trunk push ends at time + duration (excluded).
    end = PUSHES[0].time + PUSHES[0].duration
    assert [b for b, _ in generator.active_forces(end)] == [BALL]
    assert [b for b, _ in generator.active_forces(end - 1e-9)] == [TRUNK,
                                                                   BALL]
    assert generator.active_forces(0.72) == []
    assert generator.active_forces(5.0) == []


def test_force_times_duration_is_the_impulse(generator):
    dt = 1e-4
    times = np.arange(0.0, 1.0, dt)
    total = {TRUNK: np.zeros(3), BALL: np.zeros(3)}
    for t in times:
        for body, force in generator.active_forces(t):
            total[body] += force * dt
    np.testing.assert_allclose(total[TRUNK], PUSHES[0].impulse, rtol=1e-3)
    np.testing.assert_allclose(total[BALL], PUSHES[1].impulse, rtol=1e-3)


def _applied(generator, t):
    context = generator.CreateDefaultContext()
    context.SetTime(t)
    return generator.get_output_port().Eval(context)


def test_output_port_holds_the_spatial_forces(generator):
    assert _applied(generator, 0.1) == []
    (applied,) = _applied(generator, 0.51)
    assert applied.body_index == TRUNK
    np.testing.assert_array_equal(applied.p_BoBq_B, np.zeros(3))
    np.testing.assert_allclose(applied.F_Bq_W.translational(),
                               np.array([3.0, -1.5, 0.6]) / 0.05, rtol=1e-12)
    np.testing.assert_array_equal(applied.F_Bq_W.rotational(), np.zeros(3))
    both = _applied(generator, 0.6)
    assert [a.body_index for a in both] == [BALL]
    both = _applied(generator, 0.53)
    assert [a.body_index for a in both] == [TRUNK, BALL]
    np.testing.assert_allclose(both[1].F_Bq_W.translational(),
                               [0.0, 2.0, 0.0], rtol=1e-12)


PUSH_TIME, PUSH_DURATION, IMPULSE = 0.5, 0.05, np.array([3.0, 0.0, 0.0])
MASS, GRAVITY = 8.912, 9.81


def _push_run(overrides):
    """Runs stand_flat to the push, then steps through the push window one
    plant step at a time.  Returns the diagram, the robot's change of linear
    momentum over the window and the impulse of the ground contact forces
    on the feet over it (rectangle rule on the contact reporter)."""
    scenario = load_scenario(DIAGRAMS / "stand_flat.yaml", overrides)
    sim = build_simulation(scenario)
    simulator = Simulator(sim.diagram)
    context = simulator.get_mutable_context()
    plant = sim.scene.plant
    plant_context = plant.GetMyMutableContextFromRoot(context)
    stance.set_initial_state(sim.scene, plant_context)
    simulator.Initialize()
    reporter = sim.diagram.GetSubsystemByName("contact_forces")
    reporter_context = reporter.GetMyContextFromRoot(context)

    def momentum():
        return plant.CalcSpatialMomentumInWorldAboutPoint(
            plant_context, [sim.scene.robot], np.zeros(3)).translational()

    simulator.AdvanceTo(PUSH_TIME)
    before = momentum()
    h = plant.time_step()
    steps = int(round(PUSH_DURATION / h))
    ground = np.zeros(3)
    for k in range(steps):
        ground += h * reporter.GetOutputPort("foot_forces").Eval(
            reporter_context).reshape(4, 3).sum(axis=0)
        simulator.AdvanceTo(PUSH_TIME + (k + 1) * h)
    return sim, momentum() - before, ground


def test_push_delivers_its_impulse():
    sim, change, ground = _push_run([
        f"disturbances=[{{time: {PUSH_TIME}, impulse: {IMPULSE.tolist()}, "
        f"body: trunk, duration: {PUSH_DURATION}}}]"])
    pushes = sim.diagram.GetSubsystemByName("pushes")
    ((body, force),) = pushes.active_forces(PUSH_TIME)
    assert body == sim.scene.trunk_body.index()
    np.testing.assert_allclose(force, IMPULSE / PUSH_DURATION)
    # Ground friction acts against the push, so only about the impulse.
    assert change[0] == pytest.approx(IMPULSE[0], rel=0.3)
    assert abs(change[1]) < 0.01 * IMPULSE[0]
    assert ground[0] < 0            # friction resists the push
    # Momentum balance: what the ground and gravity did not supply, the push
    # did (2 %: the reported contact forces are sampled once per step).
    applied = change - ground
    applied[2] += MASS * GRAVITY * PUSH_DURATION
    np.testing.assert_allclose(applied, IMPULSE, atol=0.02 * IMPULSE[0])


def test_no_push_no_unexplained_momentum():
    sim, change, ground = _push_run([])
    assert not sim.diagram.HasSubsystemNamed("pushes")
    applied = change - ground
    applied[2] += MASS * GRAVITY * PUSH_DURATION
    np.testing.assert_allclose(applied, 0.0, atol=0.02 * IMPULSE[0])
