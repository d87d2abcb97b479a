"""Acceptance runs of issue 10 (a controller facing a real robot), full
length: `pytest -m slow tests/test_acceptance_robust.py -s` (about 20
minutes on a 2-core machine; `make acceptance` runs them with the others).
The measured figures are printed, so a run doubles as the report.

  - ball_circle_sensors (estimator, sensor noise, 2 ms latency, the
    torque-speed limit), 40 s: on the ball, ball position RMSE <= 0.15 m;
  - the circle with faults.mpc_failure_rate = 0.1, 30 s: on the ball;
  - a 5 N s push to the robot's left at 12 s while rolling the circle, with
    the estimator: survived.
"""

import json

import pytest

from conftest import DIAGRAMS
from drake_ballbot.scenario import load_scenario
from drake_ballbot.run.simulation import simulate

pytestmark = pytest.mark.slow


def run(name, duration, *overrides):
    scenario = load_scenario(DIAGRAMS / f"{name}.yaml", list(overrides))
    result = simulate(scenario, duration=duration)
    figures = {k: v for k, v in result.summary.items() if v is not None}
    print(f"\n{name} {' '.join(overrides)}: {json.dumps(figures)}")
    return result.summary


def test_circle_on_sensors():
    s = run("ball_circle_sensors", 40.0)
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])
    assert s["ball_position_rmse_m"] <= 0.15
    assert s["estimation_position_rmse_m"] is not None


def test_circle_with_mpc_failures():
    s = run("ball_circle", 30.0, "faults.mpc_failure_rate=0.1")
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])
    # 30 s / 26 ms = 1154 solves, a tenth of them failed.
    assert 80 <= s["mpc_failures"] <= 150


def test_lateral_push_while_rolling_with_the_estimator():
    s = run("ball_push_rolling", 16.0, "estimation.kind=estimator")
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])
