"""Why the paper's method falls off the ball, and what holds it: the hold
on the paper's 2 kg, 1 m ball with `controller.kind: paper` (its printed
damping, -kd_v times the robot's own velocity) and with one of our parts
added, per half second the figures that tell what grows (docs/results.md,
"The paper's controller"):

  * |d|: the horizontal offset of the robot's centre of mass from the
    ball's centre (RMS);
  * |v_r|, |v_b|, |v_r - v_b|: the robot's, the ball's and their relative
    horizontal velocity (RMS);
  * corr: the correlation of v_r and v_b along x (-1: they move
    against each other, the rocking mode).

    python examples/paper_fall_diagnosis.py [--duration 10] \\
        [--add relative_damping] [--add ...]

Each run is `ballbot run ball_hold --set controller.kind=paper --set
'controller.add=[...]' --duration D`.
"""

import argparse

import numpy as np

from drake_ballbot.control.robot_model import RobotState, com_offset_in_trunk
from drake_ballbot.scenario import load_scenario, resolve_scenario_path
from drake_ballbot.run.simulation import simulate

WINDOW = 0.5   # s


def windows(log, width=WINDOW):
    """[(start, |d|, |v_r|, |v_b|, |v_r - v_b|, corr)] per `width`
    seconds of the log."""
    t, x, ball = log["time"], log["robot_state"], log["ball_state"]
    p_BCm = com_offset_in_trunk()
    states = [RobotState.from_vector(s) for s in x]
    p_Cm = np.array([s.p_WB + s.R_WB @ p_BCm for s in states])
    d = p_Cm[:, :2] - ball[:, 4:6]
    v_r, v_b = x[:, 22:24], ball[:, 10:12]
    rows = []
    for start in np.arange(0.0, t[-1], width):
        w = (t >= start) & (t < start + width)
        if w.sum() < 3:
            continue

        def rms(a):
            return float(np.sqrt(np.mean(np.sum(a[w] ** 2, axis=1))))

        corr = float(np.corrcoef(v_r[w, 0], v_b[w, 0])[0, 1])
        rows.append((start, rms(d), rms(v_r), rms(v_b), rms(v_r - v_b),
                     corr))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--add", action="append", default=[],
                        help="a part added to the paper's method (repeat)")
    args = parser.parse_args(argv)
    overrides = ["controller.kind=paper", "output.replay=false",
                 "output.plots=false"]
    if args.add:
        overrides.append(f"controller.add=[{','.join(args.add)}]")
    scenario = load_scenario(resolve_scenario_path("ball_hold"), overrides)
    result = simulate(scenario, duration=args.duration)
    s = result.summary
    label = "paper" + "".join(f" + {p}" for p in args.add)
    outcome = (f"fell at {s['fall_time_s']:.2f} s ({s['fall_reason']})"
               if s["fell"] else f"on the ball {s['sim_time_s']:.0f} s, "
               f"ball position RMSE {s['ball_position_rmse_m']:.3f} m")
    print(f"{label}: {outcome}")
    print("   t (s)   |d| (m)   |v_r| (m/s)   |v_b| (m/s)   |v_r - v_b| "
          "(m/s)   corr(v_r, v_b)")
    for start, d, v_r, v_b, v_rel, corr in windows(result.log):
        print(f"   {start:5.1f}   {d:7.4f}   {v_r:11.4f}   {v_b:11.4f}   "
              f"{v_rel:17.4f}   {corr:+14.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
