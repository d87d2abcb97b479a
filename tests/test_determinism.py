"""Determinism: the same scenario and seed give the same run (every logged
signal and summary figure but the wall-clock timings), with sensors, the
estimator, latency, the motor model and random faults all on; another seed
gives another run.  Also a short closed-loop check of the wiring: the
estimate's error figures are reported and small."""

import numpy as np
import pytest

from conftest import DIAGRAMS
from drake_ballbot.control.signals import MpcDiagnostics, WbicDiagnostics
from drake_ballbot.scenario import load_scenario
from drake_ballbot.run.simulation import simulate

WALL_CLOCK_KEYS = {"wall_time_s", "real_time_factor", "mpc_solve_ms_p50",
                   "mpc_solve_ms_p95", "wbic_ms_p50", "wbic_ms_p95"}
WALL_CLOCK_COLUMNS = {"mpc_diagnostics": MpcDiagnostics._fields.index(
    "solve_ms"), "wbic_diagnostics": WbicDiagnostics._fields.index(
    "tick_ms")}
DURATION = 0.6


def _run(seed):
    scenario = load_scenario(DIAGRAMS / "ball_circle_sensors.yaml", [
        f"seed={seed}", "faults.mpc_failure_rate=0.2",
        "faults.sensor_dropout_rate=0.2"])
    return simulate(scenario, duration=DURATION)


@pytest.fixture(scope="module")
def runs():
    return _run(11), _run(11), _run(12)


def _comparable_log(log):
    out = {}
    for name, data in log.items():
        data = np.array(data, copy=True)
        if name in WALL_CLOCK_COLUMNS:
            data = np.delete(data, WALL_CLOCK_COLUMNS[name], axis=1)
        out[name] = data
    return out


def test_same_seed_same_run(runs):
    first, second, _ = runs
    a, b = _comparable_log(first.log), _comparable_log(second.log)
    assert a.keys() == b.keys()
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    summary_a = {k: v for k, v in first.summary.items()
                 if k not in WALL_CLOCK_KEYS}
    summary_b = {k: v for k, v in second.summary.items()
                 if k not in WALL_CLOCK_KEYS}
    assert summary_a == summary_b


def test_other_seed_other_run(runs):
    first, _, other = runs
    assert not np.array_equal(first.log["estimated_robot_state"],
                              other.log["estimated_robot_state"])
    assert not np.array_equal(first.log["imu"], other.log["imu"])


def test_short_closed_loop_with_everything_on(runs):
    first = runs[0]
    s = first.summary
    assert not s["fell"]
    assert s["mpc_failures"] > 0      # 20 % of ~24 solves were made to fail
    assert 0.0 < s["estimation_position_rmse_m"] < 0.03
    assert 0.0 < s["estimation_velocity_rmse_mps"] < 0.15
    assert 0.0 < s["ball_estimation_position_rmse_m"] < 0.01
    # The controller read the estimate, not the plant: they differ.
    estimate = first.log["estimated_robot_state"]
    assert not np.array_equal(estimate, first.log["robot_state"])
