"""The ball's rocking under the robot (docs/design.md, "The rocking
mode"): for each run folder with a log.npz, the RMS of the ball's
velocity along and across the robot's heading after `--after` s, and the
frequency at which each peaks.

    ballbot run ball_turn --set ball.mass=1.05 --set ball.radius=0.75 \\
        --duration 12 --output runs/turn_light
    python examples/ball_rocking.py runs/turn_light

A ball under a standing robot rocks at about sqrt(M g / rho), rho =
m_b R + I_b / R; a mode along the heading that grows while the robot turns
is what the light-ball circles lose the ball to.
"""

import argparse
from pathlib import Path
import sys

import numpy as np

from drake_ballbot.run.metrics import trunk_kinematics


def heading_frame_velocity(log):
    """Time (n), and the ball centre's velocity (n x 2) in the frame of the
    robot's heading: along it, to its left."""
    yaw = trunk_kinematics(log["robot_state"])["rpy"][:, 2]
    ball_names = list(log["ball_state__names"])
    v = log["ball_state"][:, [ball_names.index("ball_vx"),
                              ball_names.index("ball_vy")]]
    c, s = np.cos(yaw), np.sin(yaw)
    return log["time"], np.column_stack([c * v[:, 0] + s * v[:, 1],
                                         -s * v[:, 0] + c * v[:, 1]])


def rms_and_peak(t, signal):
    """RMS about the mean, and the frequency (Hz) of the largest peak of
    its Hann-windowed spectrum."""
    x = signal - signal.mean()
    spectrum = np.abs(np.fft.rfft(x * np.hanning(len(x))))
    frequencies = np.fft.rfftfreq(len(x), t[1] - t[0])
    return float(np.std(x)), float(frequencies[np.argmax(spectrum[1:]) + 1])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=Path,
                        help="run folders (each with a log.npz)")
    parser.add_argument("--after", type=float, default=4.0,
                        help="seconds skipped at the start (default 4)")
    args = parser.parse_args(argv)
    rows = []
    for run in args.runs:
        path = run / "log.npz"
        if not path.is_file():
            print(f"ball_rocking: no log.npz in {run}", file=sys.stderr)
            return 2
        t, v = heading_frame_velocity(np.load(path))
        keep = t > args.after
        if keep.sum() < 16:
            print(f"ball_rocking: {run} has too little log after "
                  f"{args.after:g} s", file=sys.stderr)
            return 2
        cells = [f"{rms:.2f} m/s RMS, peak {peak:.2f} Hz" for rms, peak in (
            rms_and_peak(t[keep], v[keep, i]) for i in range(2))]
        rows.append(f"| {run} | {cells[0]} | {cells[1]} |")
    print("| run | along the heading | across |\n|---|---|---|")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
