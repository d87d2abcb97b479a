"""The push table (docs/estimation.md): impulses on the trunk while holding the
ball and while rolling the circle, forward and lateral, with the true state
and with the state estimator; survived or not.

Each case is one run with a single push of `impulse` N s over 0.05 s on the
trunk, applied at `--hold-time` s on `ball_hold` (forward = +x, the robot's
heading; lateral = +y, its left) and at `--circle-time` s on `ball_circle`
(forward = along the path's velocity at that instant, lateral = to its
left), and run `--after` s past the push.  Every case goes through the sweep
engine, so a rerun into the same folder resumes:

    python examples/push_table.py --output runs/push_table

prints the markdown table and writes it to DIR/push_table.md.
"""

import argparse
from pathlib import Path
import sys

import numpy as np

from drake_ballbot.control.reference.paths import make_path
from drake_ballbot.experiments.sweep import prepare_sweep, run_sweeps
from drake_ballbot.scenario import load_scenario

DIRECTIONS = ("forward", "lateral")
ESTIMATION = ("true_state", "estimator")
BASE = ["output.replay=false", "output.plots=false"]


def path_heading(scenario_name, time):
    """Direction of the ball path's velocity at `time` (unit xy, world);
    +x for a path standing still."""
    from drake_ballbot.scenario import resolve_scenario_path
    scenario = load_scenario(resolve_scenario_path(scenario_name))
    path = make_path(scenario.reference, np.zeros(2), 0.0, None)
    v = np.asarray(path(time).v, dtype=float)
    speed = np.linalg.norm(v)
    return v / speed if speed > 1e-9 else np.array([1.0, 0.0])


def push(time, impulse, direction, forward):
    """The `disturbances` list of one push of `impulse` N s."""
    u = forward if direction == "forward" else np.array(
        [-forward[1], forward[0]])
    j = [round(float(impulse * u[0]), 4), round(float(impulse * u[1]), 4),
         0.0]
    return [{"time": time, "impulse": j, "body": "trunk", "duration": 0.05}]


def situations(args):
    """(name, scenario, push time)."""
    return (("holding", "ball_hold", args.hold_time),
            ("rolling the circle", "ball_circle", args.circle_time))


def cases_of(scenario, time, impulses):
    forward = path_heading(scenario, time)
    return [{"estimation.kind": est,
             "disturbances": push(time, j, direction, forward)}
            for est in ESTIMATION for direction in DIRECTIONS
            for j in impulses]


def outcome(row):
    if row.get("status") != "ok":
        return "error"
    if row.get("on_ball"):
        return "on"
    return f"fell {float(row['fall_time_s']):.2f} s"


def table(results, impulses, args):
    """Markdown: one row per situation x direction x estimation, one column
    per impulse."""
    head = "| situation | push | state | " + " | ".join(
        f"{j:g} N s" for j in impulses) + " |"
    lines = [head, "|" + "---|" * (3 + len(impulses))]
    for (name, _, time), result in zip(situations(args), results):
        rows = iter(result.rows)
        for est in ESTIMATION:
            for direction in DIRECTIONS:
                cells = [outcome(next(rows)) for _ in impulses]
                lines.append(f"| {name} (at {time:g} s) | {direction} | "
                             f"{est} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--impulses", default="2,4,6,8,10",
                        help="impulses in N s, comma-separated")
    parser.add_argument("--hold-time", type=float, default=3.0)
    parser.add_argument("--circle-time", type=float, default=8.0)
    parser.add_argument("--after", type=float, default=5.0,
                        help="simulated seconds after the push")
    parser.add_argument("--output", default="runs/push_table")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    impulses = [float(j) for j in args.impulses.split(",")]
    sweeps = [prepare_sweep(scenario, BASE, cases_of(scenario, time,
                                                     impulses),
                            duration=time + args.after,
                            output=Path(args.output) / scenario)
              for _, scenario, time in situations(args)]
    results = run_sweeps(sweeps, workers=args.workers)
    text = table(results, impulses, args)
    (Path(args.output) / "push_table.md").write_text(text + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
