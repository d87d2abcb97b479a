"""Faults (scenario `faults`): MPC solves made to fail at the configured
rate, reproducibly, running the MPC's fallback (the previous plan shifted);
the NaN injector and the fall monitor watching what the controller reads;
a NaN in the controller's input ends a closed-loop run with "non-finite
state" (exit 0 and a finite summary.json from the command line).  Ball
tracker dropouts are tested with the sensor (test_sensors.py) and the
estimator (test_estimator.py)."""

import json
import subprocess

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from conftest import BALLBOT, DIAGRAMS, ROOT
from drake_ballbot.control.mpc.mpc import NU, ConvexMpc
from drake_ballbot.control.robot_model import RobotState
from drake_ballbot.control.signals import BodyReference, MpcDiagnostics
from drake_ballbot.core import robot
from drake_ballbot.core.ticks import SAMPLE_LEAD
from drake_ballbot.run.metrics import SUMMARY_KEYS
from drake_ballbot.run.monitor import (
    FALL_REASONS,
    NUM_CONTACT_FLAGS,
    FallMonitor,
)
from drake_ballbot.run.simulation import simulate
from drake_ballbot.scenario import FallConfig, MpcConfig, load_scenario
from drake_ballbot.world.sensors.fault_injector import NonFiniteInjector

TROT = np.array([[1, 0, 0, 1]] * 5 + [[0, 1, 1, 0]] * 5, float)


def test_mpc_failure_draws_rate_and_reproducibility():
    config = MpcConfig()
    n = 4000
    draws = {}
    for seed in (1, 2):
        mpc = ConvexMpc(config, failure_rate=0.1, failure_seed=[seed, 7])
        draws[seed] = np.array([mpc.injected_failure(k) for k in range(n)])
    assert draws[1].mean() == pytest.approx(0.1, abs=4.5 * np.sqrt(
        0.09 / n))
    again = ConvexMpc(config, failure_rate=0.1, failure_seed=[1, 7])
    np.testing.assert_array_equal(
        draws[1], [again.injected_failure(k) for k in range(n)])
    assert not np.array_equal(draws[1], draws[2])
    never = ConvexMpc(config)
    assert not any(never.injected_failure(k) for k in range(200))


def _standing_robot_state():
    q = np.zeros(19)
    q[0] = 1.0
    q[7:] = np.tile(robot.STAND_JOINT_ANGLES, 4)
    q[6] = -robot.feet_in_trunk(q[7:])[:, 2].mean() + robot.FOOT_RADIUS
    return np.concatenate([q, np.zeros(18)])


def test_injected_failures_run_the_fallback():
    config = MpcConfig()
    N = config.horizon
    mpc = ConvexMpc(config, failure_rate=0.5, failure_seed=[3, 1])
    context = mpc.CreateDefaultContext()
    x = _standing_robot_state()
    state = RobotState.from_vector(x)
    ref = BodyReference(np.zeros(12))
    ref.x, ref.y, ref.z = state.p_WB
    mpc.GetInputPort("robot_state").FixValue(context, x)
    mpc.GetInputPort("body_reference").FixValue(context, ref[:])
    mpc.GetInputPort("contact_table").FixValue(context, TROT.ravel())
    mpc.GetInputPort("footholds").FixValue(context, state.p_WF.ravel())
    mpc.GetInputPort("force_reference").FixValue(context, np.zeros(3))
    failed = 0
    for k in range(12):
        previous = mpc.GetOutputPort("force_plan").Eval(context).copy()
        context.SetDiscreteState(mpc.EvalUniquePeriodicDiscreteUpdate(
            context))
        diag = MpcDiagnostics(mpc.GetOutputPort("diagnostics").Eval(context))
        plan = mpc.GetOutputPort("force_plan").Eval(context)
        if mpc.injected_failure(k):
            failed += 1
            assert diag.success == 0.0
            # The fallback: the previous plan one step on, swing feet
            # zeroed by this step's contact table.
            shifted = previous.reshape(N, NU).copy()
            shifted[:-1] = shifted[1:]
            shifted *= np.repeat(TROT, 3, axis=1)
            if previous.any():
                np.testing.assert_allclose(plan, shifted.ravel())
            assert np.all(np.isfinite(plan))
        else:
            assert diag.success == 1.0
        assert diag.failures == failed and diag.solves == k + 1
    assert 0 < failed < 12


def test_nan_injector_through_ports():
    # From the first sample at or after 0.499 s: 0.5 - SAMPLE_LEAD.
    injector = NonFiniteInjector(37, nan_time=0.499, period=0.002)
    assert injector.nan_time == pytest.approx(0.5 - SAMPLE_LEAD)
    context = injector.CreateDefaultContext()
    x = np.arange(37.0)
    injector.get_input_port().FixValue(context, x)
    context.SetTime(0.5 - 1.01 * SAMPLE_LEAD)
    np.testing.assert_array_equal(injector.get_output_port().Eval(context),
                                  x)
    context.SetTime(0.5 - SAMPLE_LEAD)
    out = injector.get_output_port().Eval(context)
    assert np.isnan(out[4]) and np.sum(np.isnan(out)) == 1


def _monitor_run(controller_state):
    builder = DiagramBuilder()
    monitor = builder.AddSystem(FallMonitor(FallConfig(),
                                            input_check_period=0.002))
    plant_state = builder.AddSystem(ConstantVectorSource(
        _standing_robot_state()))
    read = builder.AddSystem(ConstantVectorSource(controller_state))
    no_contacts = builder.AddSystem(ConstantVectorSource(
        np.zeros(NUM_CONTACT_FLAGS)))
    builder.Connect(plant_state.get_output_port(),
                    monitor.GetInputPort("robot_state"))
    builder.Connect(no_contacts.get_output_port(),
                    monitor.GetInputPort("contacts"))
    builder.Connect(read.get_output_port(),
                    monitor.GetInputPort("controller_robot_state"))
    simulator = Simulator(builder.Build())
    simulator.AdvanceTo(0.05)
    context = simulator.get_context()
    return context.get_time(), monitor.get_output_port().Eval(
        monitor.GetMyContextFromRoot(context))


def test_monitor_watches_what_the_controller_reads():
    t, status = _monitor_run(_standing_robot_state())
    assert t == pytest.approx(0.05) and status[0] == 0.0
    corrupt = _standing_robot_state()
    corrupt[20] = np.inf
    t, status = _monitor_run(corrupt)
    assert status[0] == 1.0
    assert FALL_REASONS[int(status[2])] == "non-finite state"
    # At the first check: the regular one at t = 0.
    assert t == 0.0


def test_nan_in_the_controller_input_ends_the_run():
    scenario = load_scenario(DIAGRAMS / "ball_hold.yaml", [
        "faults.nan_time=0.101", "output.log_period=0.002"])
    result = simulate(scenario, duration=1.0)
    assert result.fell and result.fall_reason == "non-finite state"
    # The NaN comes with the sample before the 0.102 s tick; the monitor
    # stops the run between that sample and the tick.
    assert 0.102 - SAMPLE_LEAD < result.fall_time < 0.102
    assert result.sim_time == pytest.approx(result.fall_time)
    assert np.all(np.isfinite(result.log["robot_state"]))
    summary = result.summary
    assert set(SUMMARY_KEYS) <= set(summary)
    json.dumps(summary, allow_nan=False)   # no NaN in summary.json


def test_nan_run_from_the_command_line(tmp_path):
    out = tmp_path / "out"
    result = subprocess.run(
        [str(BALLBOT), "run", str(DIAGRAMS / "ball_hold.yaml"), "--duration",
         "1.0", "--set", "faults.nan_time=0.05", "--set",
         "estimation.kind=estimator", "--set", "output.replay=false",
         "--set", "output.plots=false", "--output", str(out), "--quiet"],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fell"] is True
    assert summary["fall_reason"] == "non-finite state"
    assert summary["fall_time_s"] == pytest.approx(0.05, abs=0.0021)
    assert summary["estimation_position_rmse_m"] is not None
