"""Cases of one scenario, run in parallel on Dask's distributed scheduler.

    ballbot sweep SCENARIO [--set K=V ...]
                  (--grid KEY=V1,V2,... ... | --sample KEY=LOW:HIGH ...
                   --runs N [--seed S])
                  [--duration S] [--workers N] [--scheduler tcp://HOST:PORT]
                  [--ladder KEY] [--output DIR] [--keep-logs] [--quiet]

With `--ladder KEY` (a --grid key) the cases that differ only in KEY form a
ladder climbed from KEY's smallest value: a rung runs only after the rungs
below it ran and fell, and the rest of a ladder is not run once a rung
stays up ("the lightest ball held" costs a few runs, not the whole grid).

From Python:

    from drake_ballbot.experiments.sweep import grid_cases, run_sweep
    result = run_sweep("diagrams/ball_hold.yaml", ["controller.kind=baseline"],
                       grid_cases({"ball.mass": [0.5, 1.0, 2.0]}),
                       duration=15.0, output="runs/mass")
    result.rows          # one dict per case: the columns of results.csv

The sweep, one idea a module (every public name is importable from here):

    sweep_cases    the cases and their ids, checked before anything runs
    sweep_engine   the Dask engine (local cluster or --scheduler), resume
    sweep_results  results.csv, sweep.json, each case's summary.json
    sweep_plots    the plots of a sweep
    sweep          (this module) the `ballbot sweep` command
"""

from pathlib import Path
import sys

from drake_ballbot.experiments.sweep_cases import (
    CaseSpec,
    Sweep,
    SweepError,
    case_ids,
    check_output,
    grid_cases,
    override_text,
    parse_grid,
    parse_sample,
    prepare_sweep,
    sample_cases,
)
from drake_ballbot.experiments.sweep_engine import (
    SweepResult,
    default_workers,
    open_client,
    run_case,
    run_sweep,
    run_sweeps,
)
from drake_ballbot.experiments.sweep_results import (
    provenance,
    read_results_csv,
    read_summary,
    results_columns,
    succeeded,
    success_figures,
    versions,
    wilson_interval,
    write_results_csv,
    write_sweep_json,
)


def add_command(subparsers):
    """Adds `ballbot sweep` to the `ballbot` parser."""
    sweep = subparsers.add_parser(
        "sweep", help="run many cases of a scenario in parallel (Dask)",
        description="Run a grid or a random sample of cases of a scenario, "
        "in parallel on a local Dask cluster or an existing one.")
    sweep.add_argument("scenario", help="scenario YAML file (or the name of "
                       "one in diagrams/)")
    sweep.add_argument("--set", dest="overrides", action="append",
                       default=[], metavar="KEY=VALUE",
                       help="override a scenario key in every case")
    sweep.add_argument("--grid", action="append", default=[],
                       metavar="KEY=V1,V2,...",
                       help="sweep a scalar key over these values (several "
                       "--grid: every combination)")
    sweep.add_argument("--sample", action="append", default=[],
                       metavar="KEY=LOW:HIGH",
                       help="draw a number key uniformly in [LOW, HIGH] "
                       "(with --runs)")
    sweep.add_argument("--runs", type=int, default=None,
                       help="number of --sample cases")
    sweep.add_argument("--seed", type=int, default=None,
                       help="random seed of --sample (default 0)")
    add_cluster_options(sweep)
    sweep.add_argument("--duration", type=float, default=None,
                       help="simulated seconds per case (default: the "
                       "scenario's)")
    sweep.add_argument("--output", type=Path, default=None,
                       help="output folder (default: runs/sweep_<scenario "
                       "name>)")
    sweep.add_argument("--ladder", default=None, metavar="KEY",
                       help="climb this --grid key from its smallest value "
                       "for each combination of the others, stopping at "
                       "the first case that stays up")
    sweep.add_argument("--keep-logs", action="store_true",
                       help="also keep each case's log.npz, replay.html "
                       "and plots")
    sweep.add_argument("--quiet", action="store_true",
                       help="no progress bar, no closing lines")
    sweep.set_defaults(handler=command)


def add_cluster_options(parser):
    """--workers and --scheduler, for sweep and report."""
    parser.add_argument("--workers", type=int, default=None,
                        help="local worker processes (default: the cores)")
    parser.add_argument("--scheduler", default=None,
                        metavar="tcp://HOST:PORT",
                        help="run on this Dask scheduler's workers instead "
                        "of a local cluster")


def check_cluster_options(args):
    """--workers N > 0, and not together with --scheduler."""
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"ballbot: --workers {args.workers}: must be at "
                         "least 1")
    if args.workers is not None and args.scheduler:
        raise SweepError("ballbot: --workers is for the local cluster; the "
                         "scheduler's cluster has its own workers "
                         "(--scheduler)")


def cases_from_args(args):
    """The cases and the definition sweep.json records, from --grid or
    --sample/--runs/--seed; one-line SweepError for a wrong combination."""
    if args.grid and args.sample:
        raise SweepError("ballbot: --grid and --sample exclude each other "
                         "(one sweep is a grid or a random sample)")
    if not args.grid and not args.sample:
        raise SweepError("ballbot: sweep needs --grid KEY=V1,V2,... or "
                         "--sample KEY=LOW:HIGH with --runs N")
    if args.grid:
        for option in ("runs", "seed"):
            if getattr(args, option) is not None:
                raise SweepError(f"ballbot: --{option} is for --sample "
                                 "(a --grid sweep runs every combination)")
        grid = parse_grid(args.grid)
        return grid_cases(grid), {"mode": "grid", "grid": grid}
    ranges = parse_sample(args.sample)
    if args.runs is None or args.runs < 1:
        raise SweepError("ballbot: --sample needs --runs N (N >= 1)")
    seed = 0 if args.seed is None else args.seed
    if seed < 0:
        raise SweepError(f"ballbot: --seed {seed}: must be >= 0")
    return sample_cases(ranges, args.runs, seed), {
        "mode": "sample", "sample": {k: list(v) for k, v in ranges.items()},
        "runs": args.runs, "seed": seed}


def command(args):
    """`ballbot sweep`: exit 0 when every case ran (falls are results), 1
    when some case ended in an error (its row says which)."""
    check_cluster_options(args)
    cases, definition = cases_from_args(args)
    if args.ladder is not None:
        if definition["mode"] != "grid":
            raise SweepError("ballbot: --ladder climbs a --grid key; a "
                             "--sample sweep has no ladder")
        definition["ladder"] = args.ladder
    sweep = prepare_sweep(args.scenario, args.overrides, cases,
                          duration=args.duration, output=args.output,
                          keep_logs=args.keep_logs, definition=definition,
                          ladder=args.ladder)
    (result,) = run_sweeps([sweep], workers=args.workers,
                           scheduler=args.scheduler,
                           progress=not args.quiet)
    if not args.quiet:
        _print_closing(result)
    if result.errors:
        print(f"ballbot: {result.errors} of {len(result.rows)} cases ended "
              f"in an error (see {result.output / 'results.csv'})",
              file=sys.stderr)
        return 1
    return 0


def _print_closing(result):
    ran = len(result.rows) - result.skipped
    above = (f", {result.not_needed} not needed (a lower rung stayed up)"
             if result.not_needed else "")
    print(f"{len(result.rows)} cases: {ran} run, {result.skipped} already "
          f"done, {result.errors} errors{above}, in "
          f"{result.wall_time:.1f} s")
    if result.sweep.definition.get("mode") == "sample":
        s = success_figures(result.rows)
        if s["success_runs"]:
            low, high = s["success_interval"]
            print(f"success: {s['successes']}/{s['success_runs']} = "
                  f"{s['success_rate']:.3f} (95 % Wilson interval "
                  f"{low:.3f} to {high:.3f})")
    print(f"results in {result.output}/results.csv")



__all__ = ["CaseSpec", "Sweep", "SweepError", "SweepResult", "case_ids",
           "check_output", "default_workers", "grid_cases", "open_client",
           "override_text", "parse_grid", "parse_sample", "prepare_sweep",
           "provenance", "read_results_csv", "read_summary",
           "results_columns", "run_case", "run_sweep", "run_sweeps",
           "sample_cases", "succeeded", "success_figures", "versions",
           "wilson_interval", "write_results_csv", "write_sweep_json"]
