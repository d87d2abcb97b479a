"""Closed-loop runs of the stand controller (drake_ballbot.run.simulation):
standing on flat ground holds the height for the full 10 s, and standing
passively on the ball falls, and the fall is reported."""

import numpy as np
import pytest

from drake_ballbot.run.metrics import SUMMARY_KEYS
from drake_ballbot.run.monitor import FALL_REASONS
from drake_ballbot.scenario import load_scenario
from drake_ballbot.run.simulation import simulate

from conftest import DIAGRAMS


@pytest.fixture(scope="module")
def stand_flat():
    scenario = load_scenario(DIAGRAMS / "stand_flat.yaml")
    return scenario, simulate(scenario)


@pytest.fixture(scope="module")
def ball_passive():
    scenario = load_scenario(DIAGRAMS / "ball_passive.yaml")
    return scenario, simulate(scenario)


def test_stand_flat_stays_up(stand_flat):
    scenario, result = stand_flat
    assert scenario.duration == pytest.approx(10.0)
    assert not result.fell
    assert result.fall_reason is None and result.fall_time is None
    assert result.sim_time == pytest.approx(scenario.duration, abs=1e-6)
    summary = result.summary
    assert summary["sim_time_s"] == pytest.approx(scenario.duration)
    assert set(SUMMARY_KEYS) <= set(summary)
    assert summary["fell"] is False
    assert summary["height_rmse_m"] is not None
    assert summary["height_rmse_m"] < 0.01
    # Ball figures do not apply on flat ground.
    assert summary["on_ball"] is None


def test_stand_flat_log(stand_flat):
    scenario, result = stand_flat
    t = result.log["time"]
    x = result.log["robot_state"]
    assert x.shape == (t.size, 37)
    period = scenario.output.log_period
    assert t[-1] >= scenario.duration - period - 1e-9
    np.testing.assert_allclose(np.diff(t), period, atol=1e-9)
    # Level and nearly still at the end, trunk close to where it started.
    w, v = x[-1, 19:22], x[-1, 22:25]
    assert np.linalg.norm(w) < 0.05 and np.linalg.norm(v) < 0.05
    assert abs(x[-1, 6] - x[0, 6]) < 0.03
    assert np.hypot(*(x[-1, 4:6] - x[0, 4:6])) < 0.05
    # The feet carry the weight: total vertical foot force ~ m g at the end.
    f = result.log["foot_forces"][-1].reshape(4, 3)
    assert f[:, 2].sum() == pytest.approx(8.912 * 9.81, rel=0.05)
    assert np.all(f[:, 2] > 0)


def test_log_includes_final_sample(stand_flat):
    """The run ends exactly at the duration, so that the logger's sample at
    t = duration (a multiple of the log period) is there."""
    scenario, result = stand_flat
    assert result.sim_time == scenario.duration
    assert result.log["time"][-1] == pytest.approx(scenario.duration,
                                                   abs=1e-9)


def test_ball_passive_falls(ball_passive):
    scenario, result = ball_passive
    assert result.fell is True
    assert isinstance(result.fall_reason, str) and result.fall_reason
    assert result.fall_reason in FALL_REASONS[1:]
    assert result.fall_time is not None
    assert 0.0 < result.fall_time < 10.0
    # The run ends at the fall.
    assert result.sim_time == pytest.approx(result.fall_time, abs=0.02)
    summary = result.summary
    assert summary["fell"] is True
    assert summary["fall_reason"] == result.fall_reason
    assert summary["fall_time_s"] == pytest.approx(result.fall_time)
    assert summary["fall_time_s"] < 10.0
    assert summary["on_ball"] is False
