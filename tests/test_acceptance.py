"""Acceptance runs: the figures the issues ask for, on full-length runs.

Slow (about 25 minutes on a 2-core machine): `make acceptance` or
`pytest -m slow tests/test_acceptance.py`.  Each test runs one scenario from
diagrams/ with the issue's overrides and checks the issue's thresholds; the
measured figures are printed (`pytest -s`) so that a run doubles as the
report.
"""

import json

import numpy as np
import pytest

from drake_ballbot.run.metrics import trunk_kinematics
from drake_ballbot.scenario import load_scenario
from drake_ballbot.run.simulation import simulate

from conftest import DIAGRAMS

pytestmark = pytest.mark.slow

_RUNS = {}


def run(name, duration, *overrides):
    """Simulates diagrams/<name>.yaml once per (name, duration, overrides)."""
    key = (name, duration, overrides)
    if key not in _RUNS:
        scenario = load_scenario(DIAGRAMS / f"{name}.yaml", list(overrides))
        result = simulate(scenario, duration=duration)
        figures = {k: v for k, v in result.summary.items() if v is not None}
        print(f"\n{name} {' '.join(overrides)}: {json.dumps(figures)}")
        _RUNS[key] = result
    return _RUNS[key]


def heading_frame_velocity(result, since):
    """Mean trunk velocity (forward, left) in its heading frame after
    `since` seconds."""
    trunk = trunk_kinematics(result.log["robot_state"])
    t = result.log["time"]
    yaw = trunk["rpy"][:, 2]
    v = trunk["v"][:, :2]
    forward = v[:, 0] * np.cos(yaw) + v[:, 1] * np.sin(yaw)
    left = -v[:, 0] * np.sin(yaw) + v[:, 1] * np.cos(yaw)
    late = t >= since
    return forward[late].mean(), left[late].mean()


# --------------------------------------------------------- flat ground (#3)


@pytest.mark.parametrize("vx", [0.5, 1.0])
def test_flat_trot_forward(vx):
    result = run("flat_trot", 20.0, f"reference.vx={vx}")
    s = result.summary
    assert not s["fell"], s["fall_reason"]
    assert s["mean_forward_speed_mps"] == pytest.approx(vx, rel=0.10)
    assert s["velocity_rmse_mps"] <= 0.15
    assert s["height_rmse_m"] <= 0.02


def test_flat_trot_sideways():
    result = run("flat_trot", 20.0, "reference.vx=0", "reference.vy=0.3")
    assert not result.fell, result.fall_reason
    _, left = heading_frame_velocity(result, since=10.0)
    assert left == pytest.approx(0.3, rel=0.15)


def test_flat_trot_curve():
    result = run("flat_trot", 20.0, "reference.vx=0.5",
                 "reference.yaw_rate=0.5")
    assert not result.fell, result.fall_reason
    forward, _ = heading_frame_velocity(result, since=10.0)
    assert forward == pytest.approx(0.5, rel=0.15)


def test_flat_turn_in_place():
    result = run("flat_turn", 20.0)
    s = result.summary
    assert not s["fell"], s["fall_reason"]
    assert s["yaw_rate_rmse_radps"] <= 0.2


@pytest.mark.parametrize("gait,vx", [("bound", 0.0), ("bound", 0.5),
                                     ("pronk", 0.0), ("pronk", 0.5),
                                     ("pace", 0.0)])
def test_flat_other_gaits(gait, vx):
    result = run(f"flat_{gait}", 10.0, f"reference.vx={vx}")
    assert not result.fell, result.fall_reason
    if vx > 0:
        # The commanded speed is reached, not only survived (the ball's
        # baseline gains once slowed the bound to 0.2 m/s without a fall).
        assert result.summary["mean_forward_speed_mps"] == pytest.approx(
            vx, rel=0.15)


# ------------------------------------------------------------- the ball (#4)


def test_ball_hold():
    s = run("ball_hold", 60.0).summary
    assert s["on_ball"], s["fall_reason"]
    assert s["ball_position_rmse_m"] <= 0.05


def test_ball_circle():
    s = run("ball_circle", 40.0).summary
    assert s["on_ball"], s["fall_reason"]
    assert s["ball_position_rmse_m"] <= 0.10
    assert s["robot_yaw_rmse_rad"] <= 0.15
    # Issue 7: the planned torque follows tau_b_ref (0.25 s means) ...
    assert s["ball_torque_tracking_rmse_nm"] <= 1.0
    # ... and the foot placement QP's footholds bring the touch-down
    # forces' torque closer to it than the heuristic footholds.
    assert (s["foothold_torque_error_adjusted_nm"]
            < s["foothold_torque_error_heuristic_nm"])


@pytest.mark.parametrize("name,duration", [("ball_line", 20.0),
                                           ("ball_sinusoid", 30.0)])
def test_ball_paths(name, duration):
    s = run(name, duration).summary
    assert s["on_ball"], s["fall_reason"]
    assert s["ball_position_rmse_m"] <= 0.10
    if name == "ball_line":
        assert s["ball_torque_tracking_rmse_nm"] <= 1.0


def test_ball_turn():
    s = run("ball_turn", 20.0).summary
    assert s["on_ball"], s["fall_reason"]
    assert s["ball_position_rmse_m"] <= 0.15
    assert s["robot_yaw_rmse_rad"] <= 0.15


def _describe(summary):
    fell = (f"fell at {summary['fall_time_s']:.2f} s" if summary["fell"]
            else "stayed on")
    return f"{fell}"


def test_ball_ramp_top_speed():
    """Issue 7: the ramp to 1.5 m/s sustains at least 1.2 m/s for 1 s (the
    paper reaches 0.75 m/s)."""
    proposed = run("ball_ramp", 30.0).summary
    baseline = run("ball_ramp", 30.0, "controller.kind=baseline").summary
    # A run that fell reports no top speed (None).
    print(f"\nramp: proposed sustains {proposed['ball_speed_max_mps']} "
          f"m/s ({_describe(proposed)}); baseline "
          f"{baseline['ball_speed_max_mps']} m/s ({_describe(baseline)})")
    assert proposed["on_ball"], proposed["fall_reason"]
    assert proposed["ball_speed_max_mps"] >= 1.2


def test_small_light_ball_held():
    """Issue 7: the paper's smallest and lightest ball, 0.5 kg and 0.5 m,
    held for 15 s by the proposed controller with its default gains."""
    s = run("ball_hold", 15.0, "ball.mass=0.5", "ball.radius=0.5").summary
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])


@pytest.mark.parametrize("name", ["ball_bound", "ball_pronk"])
def test_ball_other_gaits(name):
    s = run(name, 20.0).summary
    assert s["on_ball"], s["fall_reason"]


def test_circle_contact_force_error_proposed_below_baseline():
    proposed = run("ball_circle", 40.0).summary
    baseline = run("ball_circle", 40.0, "controller.kind=baseline").summary
    moving = run("ball_circle", 40.0, "controller.kind=baseline",
                 "controller.moving_support=true").summary
    print(f"\ncircle contact-force MSE over the first 10 s (or until a "
          f"fall): proposed {proposed['contact_force_mse_n2']:.1f} N^2 "
          f"({_describe(proposed)}), baseline "
          f"{baseline['contact_force_mse_n2']:.1f} N^2 ({_describe(baseline)})"
          f", baseline with the moving support "
          f"{moving['contact_force_mse_n2']:.1f} N^2 ({_describe(moving)})")
    assert proposed["contact_force_mse_n2"] < baseline["contact_force_mse_n2"]


# ------------------------------------------------ a real exercise ball (#20)


@pytest.mark.parametrize("estimation", ["true_state", "estimator"])
@pytest.mark.parametrize("name,duration", [("yoga_ball_hold", 30.0),
                                           ("yoga_ball_line", 20.0),
                                           ("yoga_ball_circle", 30.0)])
def test_inflated_yoga_ball(name, duration, estimation):
    """Issue 20: the 65 cm, 1 kg inflated ball held 30 s, the line 20 s
    and the circle 30 s, position RMSE <= 0.10 m, with the true state and
    with the estimator (the default seed)."""
    s = run(name, duration, f"estimation.kind={estimation}").summary
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])
    assert s["ball_position_rmse_m"] <= 0.10


@pytest.mark.parametrize("overrides", [
    (), ("reference.kind=line", "reference.speed=0.2")])
def test_deformable_yoga_ball(overrides):
    """Issue 20: the FEM ball's hold and line, 10 s each, on the ball."""
    s = run("yoga_ball_deformable", 10.0, *overrides).summary
    assert s["on_ball"], (s["fall_time_s"], s["fall_reason"])
    print(f"\nreal-time factor {s['real_time_factor']:.2f}")
