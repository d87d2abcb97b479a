"""The search that gave the baseline controller its own gains
(docs/design.md, "The baseline's own gains").

The paper tuned its baseline separately from the proposed controller; so
does this project.  Stage 1 samples the baseline's ball PD gains, its swing
feedback, its WBIC floating-base weight and its gait cycle and keeps the
configurations that hold the paper's baseline limit (a 4 kg, 0.8 m ball)
for 15 s:

    ballbot sweep ball_hold --set ball.mass=4 --set ball.radius=0.8 \\
        --set controller.kind=baseline --set output.replay=false \\
        --set output.plots=false \\
        --sample reference.gains.kp_velocity=0.5:5 \\
        --sample reference.gains.kd_velocity=0:3 \\
        --sample reference.gains.kp_path=0:1 \\
        --sample controller.swing.velocity_gain=0:0.15 \\
        --sample controller.wbic.floating_base_weight=0.1:5 \\
        --sample controller.gait_cycle=0.2:0.36 \\
        --runs 48 --seed 1 --duration 15 --output runs/baseline_search1

Stage 2 (this script) runs the best holders of stage 1 on harder tasks:
smaller and lighter balls held for 15 s and the paper's circle for 20 s,
and prints them ranked by how many they passed, then by drift.

    python examples/baseline_search.py runs/baseline_search1 [--top 8]
"""

import argparse
import csv
from pathlib import Path
import sys

from drake_ballbot.experiments.sweep import (
    prepare_sweep,
    run_sweeps,
    succeeded,
)
from gain_search import HARDER

SEARCHED = ("reference.gains.kp_velocity", "reference.gains.kd_velocity",
            "reference.gains.kp_path", "controller.swing.velocity_gain",
            "controller.wbic.floating_base_weight", "controller.gait_cycle")
BASE = ["controller.kind=baseline", "output.replay=false",
        "output.plots=false"]
# (name, scenario, overrides, duration): the harder tasks, which
# gain_search.py (beside this file) runs for any controller kind.
TASKS = HARDER


def holders(folder, top):
    """The stage-1 configurations that stayed on, smallest drift first."""
    with open(Path(folder) / "results.csv", newline="") as f:
        rows = [r for r in csv.DictReader(f)
                if r["status"] == "ok" and r["fell"].lower() == "false"]
    rows.sort(key=lambda r: float(r["ball_position_rmse_m"] or "inf"))
    return [{key: float(row[key]) for key in SEARCHED} for row in rows[:top]]


def _outcome(ok, row):
    if ok:
        return "on"
    fall = row.get("fall_time_s")
    return f"fell {float(fall):.2f}" if fall not in (None, "") else "error"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stage1", help="the stage-1 sweep folder")
    parser.add_argument("--top", type=int, default=8)
    parser.add_argument("--output", default="runs/baseline_search2")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    candidates = holders(args.stage1, args.top)
    if not candidates:
        print("no configuration of stage 1 held the ball", file=sys.stderr)
        return 1
    sweeps = [prepare_sweep(scenario, BASE + overrides, candidates,
                            duration=duration,
                            output=Path(args.output) / str(k))
              for k, (_, scenario, overrides, duration) in enumerate(TASKS)]
    results = run_sweeps(sweeps, workers=args.workers)
    scores = []
    for i, gains in enumerate(candidates):
        outcomes = [result.rows[i] for result in results]
        passed = [bool(succeeded(row)) for row in outcomes]
        drift = sum(float(row.get("ball_position_rmse_m") or 1.0)
                    for row in outcomes)
        scores.append((-sum(passed), drift, i, gains, passed, outcomes))
    scores.sort(key=lambda s: s[:3])
    print("rank  passed  " + "  ".join(name for name, *_ in TASKS))
    for rank, (_, _, i, gains, passed, outcomes) in enumerate(scores, 1):
        marks = "  ".join(
            _outcome(ok, row).ljust(len(n))
            for ok, row, (n, *_) in zip(passed, outcomes, TASKS))
        print(f"{rank:>4}  {sum(passed)}/{len(TASKS)}     {marks}")
        print("      " + ", ".join(f"{k.split('.')[-1]}={v:.3g}"
                                   for k, v in gains.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
