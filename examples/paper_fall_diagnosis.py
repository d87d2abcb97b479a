"""Why the paper's method falls off the ball: the hold on the paper's 2 kg,
1 m ball with `controller.kind: paper` and with our additions one at a
time, and per run the figures that tell the two failures apart
(docs/results.md, "The paper's controller"):

  * torque about the ball's ground point G that the WBIC commands (its
    stance forces, on the ball) against the ball's own I_G alpha, over
    0.1-0.6 s: the flat stack commands torque-producing tangential forces
    as if the support were fixed ground; the free ball takes a fraction
    of them and rolls out from under the robot;
  * the robot's centre of mass relative to the ball, d, at 0.5 s.

    python examples/paper_fall_diagnosis.py [--duration 3]

Each run is `ballbot run ball_hold --set controller.kind=paper --set
'controller.add=[...]' --duration D` (outputs in runs/paper_fall/).
"""

import argparse

import numpy as np

from drake_ballbot.control.robot_model import RobotState, com_offset_in_trunk
from drake_ballbot.scenario import load_scenario, resolve_scenario_path
from drake_ballbot.scene import ball_rotational_inertia
from drake_ballbot.simulation import simulate

ROWS = {"paper": [], "+ relative_damping": ["relative_damping"],
        "+ rolling_contact": ["rolling_contact"],
        "+ force_split": ["force_split"],
        "+ force_split + relative_damping": ["force_split",
                                             "relative_damping"]}
WINDOW = (0.1, 0.6)   # s: before any of these runs falls


def smoothed(t, x, width=0.052):
    """x averaged over `width` seconds (the log's 4 ms samples)."""
    n = max(1, int(round(width / (t[1] - t[0]))))
    kernel = np.ones(n) / n
    return np.apply_along_axis(lambda c: np.convolve(c, kernel, "same"), 0,
                               x)


def figures(log, ball):
    """(|d| at 0.5 s, |v_ball| at 0.5 s, RMS commanded torque on the ball,
    RMS I_G alpha, the least-squares gain of I_G alpha on the command)."""
    t = log["time"]
    states = [RobotState.from_vector(x) for x in log["robot_state"]]
    p_WF = np.array([s.p_WF for s in states])
    p_Cm = np.array([s.p_WB + s.R_WB @ com_offset_in_trunk()
                     for s in states])
    p_WC, w_C, v_C = (log["ball_state"][:, i:i + 3] for i in (4, 7, 10))
    p_WG = p_WC - [0.0, 0.0, ball.radius]
    n = len(t)
    on_ball = -log["wbic_forces"].reshape(n, 4, 3)   # the feet's, on the ball
    commanded = np.sum(np.cross(p_WF - p_WG[:, None], on_ball), axis=1)
    # I_G = I_b + m_b R^2: the ball's inertia about its ground point.
    inertia = ball_rotational_inertia(ball) + ball.mass * ball.radius**2
    response = inertia * np.gradient(w_C, t, axis=0)
    window = (t >= WINDOW[0]) & (t < min(WINDOW[1], t[-1]))
    cmd = smoothed(t, commanded)[window, :2]
    got = smoothed(t, response)[window, :2]
    i = np.argmin(np.abs(t - 0.5))
    return (np.linalg.norm(p_Cm[i, :2] - p_WC[i, :2]),
            np.linalg.norm(v_C[i, :2]),
            np.sqrt(np.mean(np.sum(cmd**2, axis=1))),
            np.sqrt(np.mean(np.sum(got**2, axis=1))),
            np.sum(got * cmd) / np.sum(cmd**2))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0)
    args = parser.parse_args()
    print(f"{'run':34s} {'falls at':>9s} {'|d| 0.5 s':>9s} "
          f"{'|v_b| 0.5 s':>11s} {'cmd torque':>10s} {'I_G alpha':>9s} "
          f"{'gain':>6s}")
    for label, added in ROWS.items():
        overrides = ["controller.kind=paper", "output.replay=false",
                     "output.plots=false",
                     f"controller.add=[{','.join(added)}]"]
        scenario = load_scenario(resolve_scenario_path("ball_hold"),
                                 overrides)
        result = simulate(scenario, duration=args.duration)
        d, v, cmd, got, gain = figures(result.log, scenario.ball)
        fall = result.summary["fall_time_s"]
        print(f"{label:34s} {'held' if fall is None else f'{fall:.2f} s':>9s}"
              f" {d:7.3f} m {v:7.3f} m/s {cmd:6.1f} N m {got:5.1f} N m "
              f"{gain:6.2f}")


if __name__ == "__main__":
    main()
