"""Short closed-loop locomotion runs (drake_ballbot.run.simulation.simulate):
the baseline trot on flat ground tracks 0.5 m/s, and the proposed controller
trots on the ball and stays on it.  Full-length runs are in
test_acceptance.py (slow)."""

import numpy as np
import pytest

from drake_ballbot.control.signals import MpcDiagnostics
from drake_ballbot.scenario import load_scenario
from drake_ballbot.run.simulation import simulate

from conftest import DIAGRAMS


@pytest.fixture(scope="module")
def flat_trot():
    scenario = load_scenario(DIAGRAMS / "flat_trot.yaml")
    return scenario, simulate(scenario, duration=3.0)


@pytest.fixture(scope="module")
def ball_hold():
    scenario = load_scenario(DIAGRAMS / "ball_hold.yaml")
    return scenario, simulate(scenario, duration=5.0)


def _check_trots(result):
    contact = result.log["contact"]
    # Diagonal pairs alternate: both stance patterns occur.
    patterns = {tuple(row) for row in np.round(contact).astype(int)}
    assert (1, 0, 0, 1) in patterns and (0, 1, 1, 0) in patterns


def test_flat_trot_tracks_forward_speed(flat_trot):
    scenario, result = flat_trot
    assert scenario.reference.vx == pytest.approx(0.5)
    assert not result.fell, result.fall_reason
    assert result.sim_time == pytest.approx(3.0, abs=1e-6)
    summary = result.summary
    assert summary["mean_forward_speed_mps"] == pytest.approx(0.5, rel=0.2)
    _check_trots(result)
    x = result.log["robot_state"]
    # Walked forward (x), not sideways, roughly at the commanded height.
    assert x[-1, 4] - x[0, 4] > 0.8
    assert abs(x[-1, 5] - x[0, 5]) < 0.2
    assert summary["height_rmse_m"] < 0.03
    assert summary["mpc_failures"] == 0


def test_ball_hold_stays_on_ball(ball_hold):
    scenario, result = ball_hold
    assert not result.fell, (result.fall_time, result.fall_reason)
    summary = result.summary
    assert summary["on_ball"] is True
    assert summary["fell"] is False
    assert summary["sim_time_s"] == pytest.approx(5.0, abs=1e-6)
    _check_trots(result)
    # Feet stay on the ball: the longest time with no foot touching it (a
    # touch-down bounce at a pair change) is far below the gait cycle, and
    # on average at least a stance pair carries the robot.
    on_ball = result.log["foot_on_ball"]
    t = result.log["time"]
    assert _longest_gap(t, on_ball.max(axis=1) > 0) < 0.02
    assert on_ball.sum(axis=1).mean() >= 2.0
    # The ball is held near its start, under the robot.
    p_ball = result.log["ball_state"][:, 4:7]
    start = np.array([*scenario.ball.initial_position, scenario.ball.radius])
    assert np.linalg.norm(p_ball[:, :2] - start[:2], axis=1).max() < 0.25
    trunk = result.log["robot_state"][:, 4:7]
    assert np.linalg.norm(trunk[-1, :2] - p_ball[-1, :2]) < 0.2
    diagnostics = MpcDiagnostics(result.log["mpc_diagnostics"][-1])
    assert diagnostics.solves > 100



def _longest_gap(t, touching):
    longest, start = 0.0, None
    for time, on in zip(t, touching):
        if not on and start is None:
            start = time
        elif on and start is not None:
            longest, start = max(longest, time - start), None
    return longest if start is None else max(longest, t[-1] - start)
