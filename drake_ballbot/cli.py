"""The `ballbot` command.

    ballbot run SCENARIO.yaml [--set KEY=VALUE ...] [--duration S]
                [--output DIR] [--meshcat] [--quiet] [--verbose]
    ballbot diagram SCENARIO [--set KEY=VALUE ...] [--output FILE]
                [--ports FILE] [--max-depth N]   (drake_ballbot/run/diagram.py)
    ballbot list
    ballbot sweep SCENARIO ...   (drake_ballbot/experiments/sweep.py)
    ballbot report [--quick] ... (drake_ballbot/experiments/report.py)
    ballbot ladder [--stage S] ...  (drake_ballbot/experiments/ladder.py)

Exit status: 0 when the simulation ran (a fall is a result, reported in the
summary), 2 for bad input (one line naming the file, key and allowed values),
1 for anything else.

A run's folder holds what reruns it: scenario.yaml (`ballbot run
RUN/scenario.yaml --output DIR`) and run.json (outputs.write_record).
Drake's own log shows errors only unless --verbose or BALLBOT_DRAKE_LOG
(logs.py).
"""

import argparse
import math
from pathlib import Path
import sys
import time

from drake_ballbot.experiments import ladder, report, sweep
from drake_ballbot.experiments.sweep_cases import SweepError
from drake_ballbot.run import diagram
from drake_ballbot.run.diagram import DiagramError
from drake_ballbot.run.logs import (
    LogLevelError,
    add_verbose_option,
    configure_drake_logs,
    quiet_drake_logs,
)
from drake_ballbot.run.scenarios import load_scenario
from drake_ballbot.scenario import (
    ScenarioError,
    resolve_scenario_path,
    scenario_files,
)

EXIT_BAD_INPUT = 2
# The default output of a run folder's scenario.yaml rerun: beside it.
RERUN_SUFFIX = "-rerun"


class BadInput(Exception):
    """A command-line problem reported in one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise BadInput(f"ballbot: {message}")


def _parser():
    parser = _Parser(prog="ballbot", description=(
        "Mini Cheetah balancing on a ball (and walking on flat ground), "
        "simulated in Drake."))
    sub = parser.add_subparsers(dest="command", required=True,
                                parser_class=_Parser)
    run = sub.add_parser("run", help="simulate a scenario")
    run.add_argument("scenario", help="scenario YAML file (or the name of "
                     "one in diagrams/)")
    run.add_argument("--set", dest="overrides", action="append", default=[],
                     metavar="KEY=VALUE",
                     help="override a scenario key, e.g. ball.mass=0.5")
    run.add_argument("--duration", type=float, default=None,
                     help="simulated seconds (default: the scenario's)")
    run.add_argument("--output", type=Path, default=None,
                     help="output folder (default: runs/<scenario name>)")
    run.add_argument("--meshcat", action="store_true",
                     help="show the run live in Meshcat (localhost)")
    run.add_argument("--quiet", action="store_true",
                     help="no progress bar, no summary table")
    add_verbose_option(run)
    listing = sub.add_parser("list", help="the scenarios in diagrams/")
    listing.add_argument("--dir", type=Path, default=None,
                         help=argparse.SUPPRESS)
    sweep.add_command(sub)
    report.add_command(sub)
    ladder.add_command(sub)
    diagram.add_command(sub)
    return parser


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        configure_drake_logs()
        args = _parser().parse_args(argv)
        if getattr(args, "verbose", False):
            configure_drake_logs(verbose=True)
        if args.command == "list":
            return _list(args.dir)
        if args.command in ("sweep", "report", "diagram", "ladder"):
            return args.handler(args)
        return _run(args, argv)
    except (BadInput, ScenarioError, SweepError, LogLevelError,
            DiagramError) as e:
        print(str(e), file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("ballbot: interrupted", file=sys.stderr)
        return 1


def _list(directory):
    files = scenario_files(directory)
    width = max((len(f.stem) for f in files), default=0)
    for f in files:
        try:
            description = load_scenario(f).description
        except ScenarioError as e:
            description = f"(invalid: {e})"
        print(f"{f.stem:<{width}}  {description}")
    return 0


def _run(args, argv):
    """`ballbot run`: simulates, writes the run folder and its record."""
    # Imported here: `ballbot list` needs none of it.
    from drake_ballbot.run.provenance import RunStart
    path = resolve_scenario_path(args.scenario)
    start = RunStart(command=["ballbot", *argv], scenario_file=str(path),
                     overrides=list(args.overrides), duration=args.duration)
    scenario = load_scenario(path, args.overrides)
    if args.duration is not None and not 0 < args.duration < math.inf:
        raise BadInput(f"ballbot: --duration {args.duration}: must be a "
                       "finite number > 0")
    duration = args.duration or scenario.duration
    out = args.output or Path("runs") / scenario.name
    if args.output is None and out.resolve() == path.parent.resolve():
        # A run folder's scenario.yaml names its run: runs/<name> is the
        # folder it was written into, whose record the rerun would replace.
        out = out.with_name(f"{out.name}{RERUN_SUFFIX}")
        print(f"ballbot: {path.parent} holds the run's record; the rerun "
              f"goes to {out}", file=sys.stderr)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BadInput(f"ballbot: --output {out}: {e.strerror}") from None

    from drake_ballbot.run.outputs import write_outputs
    from drake_ballbot.run.simulation import (
        check_parts,
        make_meshcat,
        simulate,
    )

    check_parts(scenario)   # before the progress bar: bad input, exit 2

    meshcat = None
    if args.meshcat or scenario.output.replay:
        meshcat = make_meshcat()
        if args.meshcat:
            print(f"Meshcat: {meshcat.web_url()}", file=sys.stderr)
    progress = None if args.quiet else _ProgressBar(duration)
    result = simulate(scenario, duration=duration, meshcat=meshcat,
                      live=args.meshcat, progress=progress)
    if progress is not None:
        progress.close()
    write_outputs(result, out, meshcat, start=start)
    if not args.quiet:
        _print_summary(result.summary, out)
    if args.meshcat and sys.stdin.isatty():
        print(f"Meshcat stays open at {meshcat.web_url()}; press Ctrl+C to "
              "quit.", file=sys.stderr)
        try:
            while True:
                time.sleep(1.0)
        except KeyboardInterrupt:
            pass
    return 0


class _ProgressBar:
    """tqdm bar over simulated time, with the real-time factor."""

    def __init__(self, duration):
        from tqdm import tqdm
        self._bar = tqdm(total=round(duration, 3), unit="sim s",
                         bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} sim s "
                         "[{elapsed}<{remaining}{postfix}]",
                         file=sys.stderr)

    def __call__(self, sim_time, wall_time):
        self._bar.n = round(sim_time, 3)
        rtf = sim_time / wall_time if wall_time > 0 else 0.0
        self._bar.set_postfix_str(f"RTF {rtf:.2f}", refresh=False)
        self._bar.refresh()

    def close(self):
        self._bar.close()


def _print_summary(summary, out):
    print(f"\n{summary['scenario']}: ", end="")
    if summary["fell"]:
        print(f"FELL at {summary['fall_time_s']:.2f} s "
              f"({summary['fall_reason']})")
    else:
        print(f"ran {summary['sim_time_s']:.2f} s without falling")
    for key, value in summary.items():
        if key in ("scenario", "fell", "fall_time_s", "fall_reason") or (
                value is None):
            continue
        text = f"{value:.4g}" if isinstance(value, float) else str(value)
        print(f"  {key:<26} {text}")
    print(f"outputs in {out}/")


# resolve_scenario_path and quiet_drake_logs live below this module (in
# drake_ballbot.scenario and drake_ballbot.run.logs); importable from here too.
__all__ = ["main", "quiet_drake_logs", "resolve_scenario_path"]


if __name__ == "__main__":
    sys.exit(main())
