"""`ballbot report`: the paper's experiment set, run through the sweep
engine and written as one HTML page with its PNG images beside it.

    ballbot report [--quick] [--output DIR] [--workers N]
                   [--scheduler tcp://HOST:PORT] [--readme [FILE]] [--quiet]

DIR (default runs/report/) gets index.html, the figures (fig3_... to
fig7_..., stabilization_map.png), results.md (the results tables in
markdown; `--readme` also writes them into docs/results.md, or FILE,
between its markers), report.json (the same numbers as data) and
runs/<experiment>/, one sweep folder per experiment (results.csv,
sweep.json, cases/).  A rerun into the same DIR resumes: finished cases are
not run again.  The paired Monte Carlo is the ladder (`ballbot ladder`,
experiments/ladder.py), hours of runs kept in the repository: the report
shows its tables from `--ladder DIR` (docs/studies/ladder) without running
it.

The report, one idea a module (the public names are importable from here):

    report_set     the experiment set as data (EXPERIMENTS, Experiment)
                   and the paper's numbers
    report_tables  the tables, from the runs
    report_page    index.html and results.md
    report         (this module) running it, the figures, the command
"""

import dataclasses as dc
import json
from pathlib import Path
import sys
import time

from drake_ballbot.experiments.report_page import (
    README_BEGIN,
    README_END,
    check_readme,
    page_html,
    results_markdown,
    update_readme,
)
from drake_ballbot.experiments.ladder_tables import DEFAULT_FOLDER
from drake_ballbot.experiments.report_set import (
    CONTROLLERS,
    EXPERIMENTS,
    REQUIRED,
    Experiment,
)
from drake_ballbot.experiments.report_tables import (
    Runs,
    Table,
    lightest_and_smallest,
    report_tables,
)
from drake_ballbot.experiments.sweep import (
    add_cluster_options,
    check_cluster_options,
)
from drake_ballbot.experiments.sweep_cases import SweepError, prepare_sweep
from drake_ballbot.experiments.sweep_engine import run_sweeps
from drake_ballbot.experiments.sweep_results import provenance
from drake_ballbot.scenario.names import resolve_scenario_path

# figures and sweep_plots (matplotlib, pydrake) are imported where used:
# the `ballbot` command imports this module for its parser.

# Where `ballbot report --readme` (no FILE) writes the tables.
RESULTS_PAGE = Path("docs") / "results.md"


@dc.dataclass
class Report:
    """What `run_report` wrote."""
    output: Path
    index: Path
    results: dict          # experiment name -> SweepResult
    tables: list           # Table
    images: list           # Path
    wall_time: float
    notes: list


def run_report(output="runs/report", *, quick=False, workers=None,
               scheduler=None, progress=True, duration=None,
               experiments=EXPERIMENTS, ladder=DEFAULT_FOLDER):
    """Runs the experiment set and writes DIR/index.html; returns a Report.

    Args:
        quick: the short versions (coarse map, short durations).
        duration: run every experiment this long instead (a smoke test of
            the report itself; the numbers mean nothing then).
        experiments: the set to run (it must hold the REQUIRED names).
        ladder: the ladder's folder whose tables the report shows (None:
            none); the ladder is not run here (`ballbot ladder`).
    """
    start = time.perf_counter()
    output = Path(output)
    notes = []
    experiments = list(experiments)
    note = ladder_note(ladder)
    if note:
        notes.append(note)
    missing = set(REQUIRED) - {e.name for e in experiments}
    if missing:
        raise ValueError(f"the report needs the experiments "
                         f"{', '.join(sorted(missing))}")
    sweeps = _prepare(experiments, output, quick, duration, notes)
    results = dict(zip(sweeps, run_sweeps(list(sweeps.values()),
                                          workers=workers,
                                          scheduler=scheduler,
                                          progress=progress)))
    runs = Runs(results, {e.name: e for e in experiments})
    images = _figures(runs, output)
    tables = report_tables(runs, ladder)
    wall = time.perf_counter() - start
    resumed = sum(r.skipped for r in results.values())
    meta = {"quick": quick, "smoke_duration": duration,
            "ladder": None if ladder is None else str(ladder),
            "wall_time_s": round(wall, 1),
            "cases_run": sum(len(r.rows) for r in results.values()) - resumed,
            "cases_resumed": resumed, **provenance()}
    index = output / "index.html"
    index.write_text(page_html(tables, images, runs, meta, notes))
    (output / "results.md").write_text(results_markdown(tables, meta,
                                                        notes))
    (output / "report.json").write_text(json.dumps(
        {"meta": meta, "notes": notes, "tables": [dc.asdict(t)
                                                  for t in tables]},
        indent=2) + "\n")
    return Report(output=output, index=index, results=results,
                  tables=tables, images=images, wall_time=wall, notes=notes)


def ladder_note(ladder):
    """The page's note when the ladder folder `ladder` has no ladder.json
    (None for a ladder, or when no ladder is asked for)."""
    if ladder is None or (Path(ladder) / "ladder.json").exists():
        return None
    return (f"No ladder in {ladder} (ballbot ladder --output {ladder} runs "
            "it): its tables are left out.")


def _prepare(experiments, output, quick, duration, notes):
    """A prepared (validated) sweep per experiment; a bad experiment is
    bad input."""
    sweeps = {}
    if quick:
        left_out = [e.name for e in experiments if not e.in_quick]
        if left_out:
            notes.append("--quick leaves out (full report only): "
                         + ", ".join(left_out) + ".")
        experiments = [e for e in experiments if e.in_quick]
    for e in experiments:
        run_duration = duration or (e.quick_duration if quick
                                    else e.duration)
        sweeps[e.name] = prepare_sweep(
            resolve_scenario_path(e.scenario), e.base(), e.cases(quick),
            duration=run_duration, output=output / "runs" / e.name,
            keep_logs=e.keep_logs or e.browsable, ladder=e.ladder,
            definition=_definition(e, quick))
    return sweeps


def _definition(e, quick):
    """sweep.json's record of how an experiment's cases were made."""
    return {"mode": "grid", "experiment": e.name, "ladder": e.ladder,
            "grid": e.quick_grid if quick and e.quick_grid else e.grid}


# --------------------------------------------------------------------------
# Figures.


def _figures(runs, out):
    """Fig. 3-7 and the stabilization map; returns the image paths."""
    from drake_ballbot.experiments import figures
    both = {"ramp": [], "circle": []}
    for name in both:
        for kind in CONTROLLERS:
            both[name].append((f"{kind} controller",
                               runs.run(name, kind, kind=kind)))
    images = [
        figures.speed_ramp(both["ramp"], out / "fig3_speed_ramp.png"),
        figures.ball_torque_tracking(both["circle"],
                                     out / "fig4_ball_torque.png"),
        figures.contact_force_y(both["circle"],
                                out / "fig5_contact_force_y.png"),
        figures.tracking_3d(
            [("line", runs.run("line", "line")),
             ("sinusoid", runs.run("sinusoid", "sinusoid")),
             ("circle", both["circle"][0][1])],
            ("turn", runs.run("turn", "turn")), out / "fig6_tracking_3d.png"),
        figures.circle_attitude_velocity(
            both["circle"][0][1], "circle, proposed controller",
            out / "fig7_circle_attitude_velocity.png"),
    ]
    if runs.rows("map"):
        images.append(_stabilization_map(runs.rows("map"),
                                         out / "stabilization_map.png",
                                         runs.duration("map")))
    if runs.rows("yoga_map"):
        images.append(_yoga_map(runs.rows("yoga_map"), out / "yoga_map.png",
                                runs.duration("yoga_map")))
    return images


def _stabilization_map(rows, path, duration):
    """The map over ball mass x radius, a panel per controller."""
    return _controller_maps(
        rows, path, duration, "ball.mass", CONTROLLERS, (13, 5),
        "{kind} controller: on the ball or fall time")


def _yoga_map(rows, path, duration):
    """The inflated ball's map over pressure x radius, a panel per
    controller that ran it."""
    kinds = [k for k in CONTROLLERS
             if any(r["controller.kind"] == k for r in rows)]
    return _controller_maps(
        rows, path, duration, "ball.pressure", kinds,
        (4.5 * len(kinds), 4), "{kind}: inflated 1 kg ball, on or fall time")


def _controller_maps(rows, path, duration, ykey, kinds, size, title):
    """One time-up heat map over ball.radius x `ykey` per controller kind
    in `kinds`, side by side, saved to `path`."""
    import matplotlib.pyplot as plt

    from drake_ballbot.experiments.sweep_plots import plot_heatmap
    fig, axes = plt.subplots(1, len(kinds), figsize=size, squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        own = [r for r in rows if r["controller.kind"] == kind]
        plot_heatmap(None, own, "ball.radius", ykey, "time_up",
                     title=title.format(kind=kind), ax=ax,
                     duration=duration)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------
# The command line.


def add_command(subparsers):
    """Adds `ballbot report` to the `ballbot` parser."""
    import argparse
    report = subparsers.add_parser(
        "report", help="run the paper's experiments and write index.html",
        description="Run the paper's experiment set (Fig. 3-7, the "
        "stabilization map, the contact-force MSE, standing) through the "
        "sweep engine and write DIR/index.html.")
    report.add_argument("--quick", action="store_true",
                        help="short versions (coarse map, short runs): a "
                        "few minutes on 2 cores")
    report.add_argument("--output", type=Path, default=Path("runs/report"),
                        help="output folder (default: runs/report)")
    add_cluster_options(report)
    report.add_argument("--readme", type=Path, nargs="?", default=None,
                        const=RESULTS_PAGE, metavar="FILE",
                        help="also write the results tables into FILE "
                        f"(default {RESULTS_PAGE}) between {README_BEGIN} "
                        f"and {README_END}")
    report.add_argument("--quiet", action="store_true",
                        help="no progress bar")
    report.add_argument(
        "--ladder", type=Path, default=DEFAULT_FOLDER, metavar="DIR",
        help="the ladder's folder whose tables the page shows (default "
        f"{DEFAULT_FOLDER}; `ballbot ladder` runs it)")
    report.add_argument("--smoke-duration", type=float, default=None,
                        help=argparse.SUPPRESS)
    report.set_defaults(handler=command)


def command(args):
    """`ballbot report`: exit 0 when the page is written, even if some
    case ended in an error (the page says which); 2 for bad input."""
    check_cluster_options(args)
    if args.readme is not None:
        check_readme(args.readme)
    if args.smoke_duration is not None and not args.smoke_duration > 0:
        raise SweepError("ballbot: --smoke-duration must be > 0")
    report = run_report(args.output, quick=args.quick, workers=args.workers,
                        scheduler=args.scheduler, progress=not args.quiet,
                        duration=args.smoke_duration, ladder=args.ladder)
    if args.readme is not None:
        # The tables without the provenance (commit, date): that stays in
        # the report's folder (results.md, report.json, index.html).
        update_readme(args.readme, results_markdown(
            report.tables, None, report.notes))
    errors = sum(r.errors for r in report.results.values())
    print(f"report: {report.index} ({report.wall_time:.0f} s"
          + (f", {errors} cases ended in an error" if errors else "") + ")",
          file=sys.stderr)
    return 0


__all__ = ["EXPERIMENTS", "README_BEGIN", "README_END", "RESULTS_PAGE",
           "Experiment", "Report", "Table", "check_readme",
           "lightest_and_smallest", "results_markdown", "run_report",
           "update_readme"]
