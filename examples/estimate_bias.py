"""The estimator's steady biases on the ball, in the trunk's frame: a run
with the estimator, and the mean over the run (after the settle time) of
the error in the estimated offset d of the robot's centre of mass from
the ball and in the ball's estimated velocity, along the trunk's heading
and to its left; on a circle also how far the ball ran from the circle's
centre against the path.  A bias in d moves a light ball (M g / rho per
metre of d), and one fixed in the trunk's frame turns with the robot on a
circle.  docs/limits.md, "The inflated ball".

    python examples/estimate_bias.py yoga_ball_circle --set seed=0
"""

import argparse

import numpy as np

from drake_ballbot.control.robot_model import com_offset_in_trunk
from drake_ballbot.core.rotations import quaternion_to_rotation
from drake_ballbot.run.logs import quiet_drake_logs
from drake_ballbot.run.metrics import trunk_kinematics
from drake_ballbot.run.simulation import simulate
from drake_ballbot.scenario import load_scenario, resolve_scenario_path


def in_heading_frame(vectors_W, robot_states):
    """Horizontal vectors (n x 2, W) along the trunk's heading and to its
    left (n x 2)."""
    yaw = trunk_kinematics(robot_states)["rpy"][:, 2]
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = vectors_W[:, 0], vectors_W[:, 1]
    return np.column_stack([c * x + s * y, c * y - s * x])


def com_ball_offset(robot_states, ball_states, p_BCm):
    """d = p_Cm - p_C (n x 2, W), the controller's centre of mass (the
    stand pose's offset in the trunk)."""
    return np.array([x[4:6] + (quaternion_to_rotation(x[:4]) @ p_BCm)[:2]
                     - b[4:6] for x, b in zip(robot_states, ball_states)])


def circle_centre(points):
    """The centre of the circle through points (n x 2), least squares
    (2 c . p + k = |p|^2)."""
    A = np.column_stack([2 * points, np.ones(len(points))])
    solution = np.linalg.lstsq(A, np.sum(points**2, axis=1), rcond=None)[0]
    return solution[:2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default="yoga_ball_circle")
    parser.add_argument("--duration", type=float, default=30.0)
    parser.add_argument("--set", action="append", default=[],
                        dest="overrides", metavar="KEY=VALUE")
    args = parser.parse_args()
    quiet_drake_logs()
    scenario = load_scenario(resolve_scenario_path(args.scenario), [
        "estimation.kind=estimator", *args.overrides, "output.plots=false",
        "output.replay=false"])
    if scenario.ball is None or scenario.estimation.kind != "estimator":
        parser.error("needs a ball and estimation.kind estimator")
    result = simulate(scenario, duration=args.duration)
    log = result.log
    t = log["time"]
    rows = t >= scenario.metrics.settle_time
    x, b = log["robot_state"][rows], log["ball_state"][rows]
    x_hat = log["estimated_robot_state"][rows]
    b_hat = log["estimated_ball_state"][rows]
    p_BCm = com_offset_in_trunk()
    d_error = (com_ball_offset(x_hat, b_hat, p_BCm)
               - com_ball_offset(x, b, p_BCm))
    v_error = b_hat[:, 10:12] - b[:, 10:12]
    outcome = (f"fell at {result.fall_time:.2f} s" if result.fell
               else "held")
    rmse = result.summary.get("ball_position_rmse_m")
    print(f"{args.scenario}: {outcome}; ball position RMSE "
          f"{rmse if rmse is None else round(rmse, 4)} m; means after "
          f"{scenario.metrics.settle_time} s, trunk frame (ahead, left)")
    for name, error, unit, scale in (
            ("d's error", d_error, "mm", 1e3),
            ("ball velocity's error", v_error, "mm/s", 1e3)):
        ahead, left = scale * in_heading_frame(error, x).mean(axis=0)
        print(f"  {name:22} {ahead:+7.1f} {left:+7.1f} {unit}")
    if scenario.reference.kind == "circle":
        path = log["ball_path"][rows, :2]
        centre = circle_centre(path)
        print(f"  ball from the circle's centre "
              f"{np.linalg.norm(b[:, 4:6] - centre, axis=1).mean():.3f} m,"
              f" the path {np.linalg.norm(path - centre, axis=1).mean():.3f}"
              f" m")


if __name__ == "__main__":
    main()
