"""A controller kind's own gains, found with the baseline's search budget
(docs/design.md, "Each controller's own gains").

The baseline's defaults came from two searches through the sweep engine,
97 configurations in all; this script runs the same two for any kind
(`paper` by default), over the same six keys and ranges, on the same
scenarios, with the same objective, and prints the ranking:

  A1  48 draws (seed 1) holding the paper's baseline limit, a 4 kg,
      0.8 m ball, 15 s;
  A2  the best 5 of A1 on five harder tasks: holding 2 kg / 0.8 m,
      1 kg / 0.8 m, 4 kg / 0.6 m, 2 kg / 1 m for 15 s and the circle 20 s;
  B1  24 draws (seed 7), each on the speed ramp (30 s) and holding a
      0.5 kg, 0.5 m ball (15 s);
  B2  16 draws (seed 8) over the box of half each range's width centred
      on B1's best (the baseline's second batch was narrowed by hand
      around its best; here the rule is written down);
  B3  the best 3 of B1 + B2 and the kind's current defaults on the
      whole stabilization map (25 balls, 15 s) and the circle (20 s).

"Best" is the baseline's objective: most tasks held, then least total
drift (ball position RMSE); for a configuration that falls, longest on
the ball first (the baseline's search never needed that rule: it had
holders).  Every sweep resumes where it stopped (finished cases are
skipped), so a search cut short goes on with the same command:

    python examples/gain_search.py --kind paper \\
        --output docs/studies/gain_search_paper [--workers 2]

It ends with the ranked table and writes `ranking.json` into --output.
"""

import argparse
import json
from pathlib import Path
import sys

from drake_ballbot.experiments.sweep_cases import (
    prepare_sweep,
    sample_cases,
)
from drake_ballbot.experiments.sweep_engine import run_sweeps
from drake_ballbot.experiments.sweep_results import succeeded

# The baseline's searched keys and ranges (docs/design.md).
RANGES = {
    "reference.gains.kp_velocity": (0.5, 5.0),
    "reference.gains.kd_velocity": (0.0, 3.0),
    "reference.gains.kp_path": (0.0, 1.0),
    "controller.swing.velocity_gain": (0.0, 0.15),
    "controller.wbic.floating_base_weight": (0.1, 5.0),
    "controller.gait_cycle": (0.2, 0.36),
}
QUIET = ["output.replay=false", "output.plots=false"]
# (name, scenario, overrides, duration)
HARDER = (
    ("hold 2 kg 0.8 m", "ball_hold", ["ball.mass=2", "ball.radius=0.8"],
     15.0),
    ("hold 1 kg 0.8 m", "ball_hold", ["ball.mass=1", "ball.radius=0.8"],
     15.0),
    ("hold 4 kg 0.6 m", "ball_hold", ["ball.mass=4", "ball.radius=0.6"],
     15.0),
    ("hold 2 kg 1 m", "ball_hold", ["ball.mass=2", "ball.radius=1.0"], 15.0),
    ("circle 20 s", "ball_circle", [], 20.0),
)
LIMIT = ("hold 4 kg 0.8 m", "ball_hold", ["ball.mass=4", "ball.radius=0.8"],
         15.0)
LIGHT = ("hold 0.5 kg 0.5 m", "ball_hold",
         ["ball.mass=0.5", "ball.radius=0.5"], 15.0)
RAMP = ("ramp 30 s", "ball_ramp", [], 30.0)
MAP = tuple((f"map {m} kg {r} m", "ball_hold",
             [f"ball.mass={m}", f"ball.radius={r}"], 15.0)
            for m in (0.3, 0.5, 1.0, 2.0, 4.0)
            for r in (0.4, 0.5, 0.6, 0.8, 1.0))
CIRCLE = ("circle 20 s", "ball_circle", [], 20.0)
TOP_A, TOP_B = 5, 3


def score(rows):
    """The objective over one configuration's task rows, smaller better:
    (-tasks held, -seconds on the ball summed over the tasks, drift)."""
    held = sum(bool(succeeded(r)) for r in rows)
    on_ball = sum(_seconds_on(r) for r in rows)
    drift = sum(float(r.get("ball_position_rmse_m") or 1.0) for r in rows)
    return (-held, -round(on_ball, 3), drift)


def _seconds_on(row):
    fall = row.get("fall_time_s")
    if fall in (None, ""):
        return float(row.get("sim_time_s") or 0.0)
    return float(fall)


def narrowed(best):
    """The box of half each range's width centred on `best`, inside the
    ranges."""
    out = {}
    for key, (low, high) in RANGES.items():
        half = (high - low) / 4
        centre = min(max(best[key], low + half), high - half)
        out[key] = (centre - half, centre + half)
    return out


def _sweeps(kind, tasks, candidates, output, stage, extra):
    base = [f"controller.kind={kind}", *QUIET, *extra]
    return [prepare_sweep(scenario, base + overrides, candidates,
                          duration=duration,
                          output=Path(output) / stage / str(k))
            for k, (_, scenario, overrides, duration) in enumerate(tasks)]


def run_stage(kind, tasks, candidates, output, stage, workers, extra=()):
    """Each candidate on each task; [(score, candidate, rows)] ranked."""
    results = run_sweeps(_sweeps(kind, tasks, candidates, output, stage,
                                 list(extra)), workers=workers)
    ranked = []
    for i, gains in enumerate(candidates):
        rows = [result.rows[i] for result in results]
        ranked.append((score(rows), i, gains, rows))
    ranked.sort(key=lambda item: item[:2])
    return [(s, gains, rows) for s, _, gains, rows in ranked]


def _outcome(row):
    if succeeded(row):
        return f"on {float(row.get('ball_position_rmse_m') or 0):.3f}"
    fall = row.get("fall_time_s")
    return f"fell {float(fall):.2f}" if fall not in (None, "") else "error"


def print_stage(title, tasks, ranked, file=sys.stdout):
    print(f"\n{title}", file=file)
    print("rank  held  " + "  |  ".join(name for name, *_ in tasks),
          file=file)
    for rank, (s, gains, rows) in enumerate(ranked, 1):
        print(f"{rank:>4}  {-s[0]}/{len(tasks)}   "
              + "  |  ".join(_outcome(r) for r in rows), file=file)
        print("      " + ", ".join(f"{k.split('.')[-1]}={v:.4g}"
                                   for k, v in gains.items()), file=file)


def current_defaults(kind):
    """The kind's values of RANGES' keys as the scenario gives them now."""
    from drake_ballbot.scenario.names import resolve_scenario_path
    from drake_ballbot.scenario import load_scenario
    scenario = load_scenario(resolve_scenario_path("ball_hold"),
                             [f"controller.kind={kind}"])
    out = {}
    for key in RANGES:
        node = scenario
        for part in key.split("."):
            node = getattr(node, part)
        out[key] = float(node)
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kind", default="paper",
                        choices=("paper", "baseline", "proposed"))
    parser.add_argument("--output", default=None)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--overrides", nargs="*", default=[],
                        help="KEY=VALUE set on every run (before the draws)")
    args = parser.parse_args(argv)
    output = Path(args.output or f"runs/gain_search_{args.kind}")
    extra = list(args.overrides)
    # Search A: the baseline's first search.
    a1 = run_stage(args.kind, (LIMIT,), sample_cases(RANGES, 48, seed=1),
                   output, "A1", args.workers, extra)
    print_stage("A1: 48 draws on the 4 kg, 0.8 m hold", (LIMIT,), a1)
    a2 = run_stage(args.kind, HARDER, [g for _, g, _ in a1[:TOP_A]],
                   output, "A2", args.workers, extra)
    print_stage(f"A2: the best {TOP_A} of A1 on the harder tasks", HARDER,
                a2)
    # Search B: the baseline's second search.
    b_tasks = (RAMP, LIGHT)
    b1 = run_stage(args.kind, b_tasks, sample_cases(RANGES, 24, seed=7),
                   output, "B1", args.workers, extra)
    print_stage("B1: 24 draws on the ramp and the light hold", b_tasks, b1)
    box = narrowed(b1[0][1])
    b2 = run_stage(args.kind, b_tasks, sample_cases(box, 16, seed=8),
                   output, "B2", args.workers, extra)
    print_stage("B2: 16 draws around B1's best", b_tasks, b2)
    best_b = sorted(b1 + b2, key=lambda item: item[0])[:TOP_B]
    finalists = [g for _, g, _ in best_b] + [current_defaults(args.kind)]
    b3 = run_stage(args.kind, MAP + (CIRCLE,), finalists, output, "B3",
                   args.workers, extra)
    print_stage(f"B3: the best {TOP_B} of B and the current defaults on the "
                "map and the circle", MAP + (CIRCLE,), b3)
    # The winner over both searches: A2's best and B3's, by the harder
    # tasks of each (A2's objective first: the baseline's defaults came
    # from it).
    ranking = {
        "kind": args.kind, "overrides": args.overrides,
        "configurations": 48 + TOP_A + 24 + 16 + len(finalists),
        "A2_best": {"gains": a2[0][1], "score": list(a2[0][0])},
        "B3_best": {"gains": b3[0][1], "score": list(b3[0][0])},
        "A1": [{"gains": g, "score": list(s)} for s, g, _ in a1],
        "A2": [{"gains": g, "score": list(s)} for s, g, _ in a2],
        "B1": [{"gains": g, "score": list(s)} for s, g, _ in b1],
        "B2": [{"gains": g, "score": list(s)} for s, g, _ in b2],
        "B2_box": box,
        "B3": [{"gains": g, "score": list(s)} for s, g, _ in b3],
    }
    (output / "ranking.json").write_text(json.dumps(ranking, indent=1))
    print(f"\nranking: {output / 'ranking.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
