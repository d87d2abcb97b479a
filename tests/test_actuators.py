"""Actuators: the Mini Cheetah motors' torque-speed limit (actuators.py)
against MIT's actuator-model formula written out here, the MotorModel's
joint PD through its ports, and the command latency (command_delay.py) by
a step response read the way the plant reads it."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_ballbot.world.actuators import (
    MotorModel,
    limit_torque,
    torque_limits,
)
from drake_ballbot.world.command_delay import CommandDelay

N = np.array([6.0, 6.0, 9.33])
K_T, R_WINDING, V_MAX = 0.05, 0.173, 24.0
CLAMP = np.array([17.0, 17.0, 26.0])


def mit_actuator(tau, qdot, joint):
    """Cheetah-Software's actuator model (without friction): the motor
    torque needs i = tau_m / (1.5 K_T) and V = i R + 2 K_T N qdot, V is
    clipped to the battery, tau_m follows from the clipped voltage and is
    clipped to the torque limit."""
    gear = N[joint]
    tau_m = tau / gear
    current = tau_m / (1.5 * K_T)
    back_emf = 2.0 * K_T * gear * qdot
    voltage = np.clip(current * R_WINDING + back_emf, -V_MAX, V_MAX)
    tau_m = 1.5 * K_T * (voltage - back_emf) / R_WINDING
    return float(np.clip(gear * tau_m, -CLAMP[joint], CLAMP[joint]))


@pytest.mark.parametrize("qdot", [0.0, 10.0, 25.0, 29.0, 35.0, -38.0,
                                  45.0])
@pytest.mark.parametrize("tau", [-30.0, -17.0, -5.0, 0.0, 3.0, 12.0,
                                 17.0, 30.0])
def test_torque_speed_limit_matches_the_formula(tau, qdot):
    for joint in range(3):
        v = np.zeros(12)
        v[joint] = qdot
        requested = np.zeros(12)
        requested[joint] = tau
        got = limit_torque(requested, v)[joint]
        assert got == pytest.approx(mit_actuator(tau, qdot, joint),
                                    abs=1e-9)


def test_torque_speed_curve_values():
    # At rest the clamp binds (the voltage would allow 62 N m at the hip).
    low, high = torque_limits(np.zeros(12))
    np.testing.assert_allclose(high, np.tile(CLAMP, 4))
    np.testing.assert_allclose(low, -np.tile(CLAMP, 4))
    # Hip at 35 rad/s: 6 * 1.5 * 0.05 / 0.173 * (24 - 2 * 0.05 * 6 * 35).
    v = np.zeros(12)
    v[1] = 35.0
    _, high = torque_limits(v)
    assert high[1] == pytest.approx(6 * 0.075 / 0.173 * (24 - 21.0))
    # No-load speeds: no torque left along the motion at V / (2 K_T N).
    v[1], v[2] = 40.0, 24.0 / (2 * 0.05 * 9.33)
    _, high = torque_limits(v)
    assert high[1] == pytest.approx(0.0, abs=1e-9)
    assert high[2] == pytest.approx(0.0, abs=1e-9)
    # Braking against the motion stays available.
    low, _ = torque_limits(v)
    assert low[1] == -17.0


def test_limited_torque_needs_at_most_the_battery_voltage():
    rng = np.random.default_rng(0)
    gear = np.tile(N, 4)
    for _ in range(200):
        tau = rng.uniform(-40, 40, 12)
        v = rng.uniform(-45, 45, 12)
        out = limit_torque(tau, v)
        voltage = (out / gear / (1.5 * K_T) * R_WINDING
                   + 2 * K_T * gear * v)
        assert np.all(np.abs(out) <= np.tile(CLAMP, 4) + 1e-9)
        # Below the no-load speeds (above them MIT's torque clamp, applied
        # after the voltage, may cut a braking torque the back-EMF would
        # drive) the torque needs at most the battery's voltage, and zero
        # torque is available: a request is cut back towards zero, never
        # reversed.
        slow = np.abs(v) < V_MAX / (2 * K_T * gear)
        assert np.all(np.abs(voltage[slow]) <= V_MAX + 1e-9)
        assert np.all(np.abs(out[slow]) <= np.abs(tau[slow]) + 1e-9)
        assert np.all(out[slow] * tau[slow] >= 0.0)


def test_motor_model_runs_the_joint_pd_and_limits_it():
    kp = np.tile([3.0, 3.0, 3.0], 4)
    kd = np.tile([1.0, 0.2, 0.2], 4)
    motor = MotorModel(kp, kd)
    context = motor.CreateDefaultContext()
    x = np.zeros(37)
    x[0] = 1.0
    x[7:19] = np.tile([0.0, -0.8, 1.6], 4)
    x[25:37] = np.tile([0.5, -1.0, 2.0], 4)
    tau_ff = np.linspace(-2.0, 2.0, 12)
    desired = np.concatenate([x[7:19] + 0.1, np.zeros(12)])
    motor.GetInputPort("actuation").FixValue(context, tau_ff)
    motor.GetInputPort("desired_state").FixValue(context, desired)
    motor.GetInputPort("robot_state").FixValue(context, x)
    expected = tau_ff + kp * 0.1 + kd * (0.0 - x[25:37])
    np.testing.assert_allclose(motor.get_output_port().Eval(context),
                               expected)
    # Fast joints: the same command, cut by the torque-speed curve.
    x[25:37] = np.tile([38.0, 38.0, 24.0], 4)
    tau_ff[:] = 15.0
    motor.GetInputPort("actuation").FixValue(context, tau_ff)
    motor.GetInputPort("robot_state").FixValue(context, x)
    out = motor.get_output_port().Eval(context)
    request = tau_ff + kp * 0.1 - kd * x[25:37]
    np.testing.assert_allclose(out, limit_torque(request, x[25:37]))
    assert np.all(np.abs(out) < np.abs(request) - 1.0)


class _Step(LeafSystem):
    """A controller-like output: a state updated every 2 ms that becomes 1
    at the tick at `time`."""

    def __init__(self, time):
        super().__init__()
        self._time = time
        state = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(0.002, 0.0, self._update)
        self.DeclareStateOutputPort("y", state)

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector().SetAtIndex(
            0, float(context.get_time() >= self._time - 1e-9))


class _PlantLikeReader(LeafSystem):
    """Reads its input every 1 ms (as the discrete plant steps) and keeps
    the first time it read a 1."""

    def __init__(self):
        super().__init__()
        self._u = self.DeclareVectorInputPort("u", 1)
        state = self.DeclareDiscreteState([np.inf])
        self.DeclarePeriodicDiscreteUpdateEvent(0.001, 0.0, self._update)
        self.DeclareStateOutputPort("first", state)

    def _update(self, context, discrete_state):
        first = context.get_discrete_state(0).GetAtIndex(0)
        if np.isinf(first) and self._u.Eval(context)[0] > 0.5:
            discrete_state.get_mutable_vector().SetAtIndex(
                0, context.get_time())


def _first_read(steps):
    builder = DiagramBuilder()
    step = builder.AddSystem(_Step(0.05))
    reader = builder.AddSystem(_PlantLikeReader())
    if steps:
        delay = builder.AddSystem(CommandDelay(1, steps=steps, period=0.001))
        builder.Connect(step.get_output_port(), delay.get_input_port())
        builder.Connect(delay.get_output_port(), reader.get_input_port())
    else:
        builder.Connect(step.get_output_port(), reader.get_input_port())
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.1)
    return reader.get_output_port().Eval(
        reader.GetMyContextFromRoot(simulator.get_context()))[0]


def test_latency_by_a_step_response():
    direct = _first_read(0)
    # Without latency the plant steps with the new command 1 ms after the
    # controller's tick (its update and the controller's are simultaneous).
    assert direct == pytest.approx(0.051)
    for steps in (1, 2, 7):
        assert _first_read(steps) - direct == pytest.approx(steps * 0.001)


def test_delay_holds_its_initial_command():
    delay = CommandDelay(2, steps=3, period=0.001, initial=[1.0, -2.0])
    context = delay.CreateDefaultContext()
    np.testing.assert_array_equal(delay.get_output_port().Eval(context),
                                  [1.0, -2.0])
    with pytest.raises(ValueError):
        CommandDelay(2, steps=0, period=0.001)
