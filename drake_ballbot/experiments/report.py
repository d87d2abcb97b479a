"""`ballbot report`: the paper's experiment set, run through the sweep
engine and written as one HTML page with its PNG images beside it.

    ballbot report [--quick] [--output DIR] [--workers N]
                   [--scheduler tcp://HOST:PORT] [--readme FILE] [--quiet]

DIR (default runs/report/) gets index.html, the figures (fig3_... to
fig7_..., stabilization_map.png), results.md (the README's results tables,
in markdown), report.json (the same numbers as data) and runs/<experiment>/,
one sweep folder per experiment (results.csv, sweep.json, cases/).  A rerun
into the same DIR resumes: finished cases are not run again.

The experiment set is data: `EXPERIMENTS` (and `ablation_experiments()`),
each an `Experiment` with its scenario, overrides, grid, duration and the
duration of `--quick`.  The sections of the page read their runs by
experiment name, so an experiment's numbers can change without touching
the code that presents them.
"""

import dataclasses as dc
import html
import json
from pathlib import Path
import sys
import time

from drake_ballbot.experiments.sweep import (
    SweepError,
    add_cluster_options,
    check_cluster_options,
    grid_cases,
    prepare_sweep,
    provenance,
    run_sweeps,
    succeeded as stayed_up,
)
from drake_ballbot.scenario import ScenarioError, load_scenario

# figures and sweep_plots (matplotlib, pydrake) are imported where used:
# the `ballbot` command imports this module for its parser.

CONTROLLERS = ("proposed", "baseline")
MAP_MASSES = (0.3, 0.5, 1.0, 2.0, 4.0)          # kg
MAP_RADII = (0.4, 0.5, 0.6, 0.8, 1.0)           # m
QUICK_MASSES = (0.5, 2.0)
QUICK_RADII = (0.5, 1.0)
ABLATION_PARTS = ("equivalent_mass", "force_reference", "torque_tracking",
                  "foot_placement", "moving_support", "lean_feedforward",
                  "relative_damping")
ABLATION_RADII = (0.5, 0.8, 1.0)
FORCE_WINDOW = 10.0   # s, the paper's contact-force MSE window
README_BEGIN = "<!-- report:begin -->"
README_END = "<!-- report:end -->"

# The paper's results (design.md section 6), to set beside this project's.
PAPER = {
    "ramp": ("0.75 m/s", "well below, steady error"),
    "force_mse": ("1810.2 N²", "2109.4 N²"),
    "force_ratio": ("0.86", ""),
    "map": ("0.5 kg / 0.5 m", "4 kg / 0.8 m"),
    "paths": ("line, sinusoid, circle r = 0.7 m, in-place turn", "-"),
    "gaits": ("trot, bound, pronk", "-"),
    "pitch": ("about 0.2 rad steady offset", "-"),
}


@dc.dataclass(frozen=True)
class Experiment:
    """One sweep of the report.

    Args:
        name: its folder under DIR/runs/, and how the sections find it.
        scenario: a scenario in diagrams/ (name or file).
        duration, quick_duration: simulated seconds in the full report and
            with --quick.
        overrides: `KEY=VALUE` strings for every case.
        grid: {key: values} swept (every combination); None: one case.
        quick_grid: the grid with --quick (None: the same grid).
        keep_logs: keep log.npz (the figures need the time series).
        browsable: also keep replay.html and the run's own plots.
        ladder: a grid key climbed from its smallest value, stopping at the
            first case that stays up (sweep's --ladder): for "the lightest
            ball held" without running the heavier ones.
        in_quick: also run with --quick (False: the full report only; the
            page shows "—" where its numbers would be).
    """
    name: str
    scenario: str
    duration: float
    quick_duration: float
    overrides: tuple = ()
    grid: dict | None = None
    quick_grid: dict | None = None
    keep_logs: bool = False
    browsable: bool = False
    ladder: str | None = None
    in_quick: bool = True

    def cases(self, quick):
        grid = self.quick_grid if quick and self.quick_grid else self.grid
        return grid_cases(grid or {})

    def base(self):
        shown = "true" if self.browsable else "false"
        return [*self.overrides, f"output.replay={shown}",
                f"output.plots={shown}"]


def _controllers(name, scenario, duration, quick_duration, **kwargs):
    return Experiment(name, scenario, duration, quick_duration,
                      grid={"controller.kind": CONTROLLERS}, **kwargs)


EXPERIMENTS = (
    # Fig. 3: step to 0.3 m/s, then 0.05 m/s^2 up to 1.5 m/s.
    _controllers("ramp", "ball_ramp", 30.0, 8.0, keep_logs=True),
    # Fig. 4, 5, 7 and the contact-force MSE.
    _controllers("circle", "ball_circle", 40.0, 10.0, keep_logs=True,
                 browsable=True),
    # The baseline with the moving support (README "Baseline on the ball").
    Experiment("circle_baseline_moving_support", "ball_circle", 40.0, 10.0,
               overrides=("controller.kind=baseline",
                          "controller.moving_support=true"), keep_logs=True),
    # Fig. 6 (with the circle).
    Experiment("line", "ball_line", 20.0, 6.0, keep_logs=True),
    Experiment("sinusoid", "ball_sinusoid", 30.0, 6.0, keep_logs=True),
    Experiment("turn", "ball_turn", 20.0, 6.0, keep_logs=True),
    # Gaits on the ball (trot: the circle).
    Experiment("bound", "ball_bound", 20.0, 4.0),
    Experiment("pronk", "ball_pronk", 20.0, 4.0),
    # The stabilization map: the lightest and smallest ball held 15 s.
    Experiment("map", "ball_hold", 15.0, 4.0, grid={
        "controller.kind": CONTROLLERS, "ball.mass": MAP_MASSES,
        "ball.radius": MAP_RADII}, quick_grid={
        "controller.kind": CONTROLLERS, "ball.mass": QUICK_MASSES,
        "ball.radius": QUICK_RADII}),
)


# The experiments the page's sections read (by name).
REQUIRED = ("ramp", "circle", "line", "sinusoid", "turn", "bound", "pronk",
            "map")


def ablation_experiments(parts=ABLATION_PARTS):
    """Per part switched off alone (`controller.ablate=[part]`): the circle,
    the ramp and the lightest ball held at three radii, as the circle, ramp
    and map experiments run the whole proposed controller and the
    baseline (the table's `none` and `baseline` rows).  The holds climb the
    masses per radius and stop at the first held: the lightest held is
    the same as over the whole grid, and no heavier ball is run."""
    out = []
    for part in parts:
        off = (f"controller.ablate=[{part}]",)
        out += [
            Experiment(f"ablate_{part}_circle", "ball_circle", 40.0, 10.0,
                       overrides=off),
            Experiment(f"ablate_{part}_ramp", "ball_ramp", 30.0, 8.0,
                       overrides=off, in_quick=False),
            Experiment(f"ablate_{part}_hold", "ball_hold", 15.0, 4.0,
                       overrides=off, ladder="ball.mass", grid={
                           "ball.mass": MAP_MASSES,
                           "ball.radius": ABLATION_RADII},
                       in_quick=False),
        ]
    return out


def schema_has_ablate():
    """Whether this version's scenario schema has `controller.ablate`."""
    from drake_ballbot.scenario import ControllerConfig
    return "ablate" in {f.name for f in dc.fields(ControllerConfig)}


# --------------------------------------------------------------------------
# Running.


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


@dc.dataclass
class Table:
    """A table for both the HTML page and results.md."""
    key: str
    title: str
    header: list
    rows: list
    note: str = ""


def run_report(output="runs/report", *, quick=False, workers=None,
               scheduler=None, progress=True, duration=None,
               experiments=EXPERIMENTS, ablation_parts=ABLATION_PARTS):
    """Runs the experiment set and writes DIR/index.html; returns a Report.

    Args:
        quick: the short versions (coarse map, short durations).
        duration: run every experiment this long instead (a smoke test of
            the report itself; the numbers mean nothing then).
        experiments: the set to run (it must hold the REQUIRED names).
        ablation_parts: the parts the ablation switches off, one at a time,
            when the schema has controller.ablate.
    """
    start = time.perf_counter()
    output = Path(output)
    notes = []
    experiments = list(experiments)
    if schema_has_ablate():
        experiments += ablation_experiments(ablation_parts)
    else:
        notes.append("Ablation table skipped: this version's scenario "
                     "schema has no controller.ablate.")
    missing = set(REQUIRED) - {e.name for e in experiments}
    if missing:
        raise ValueError(f"the report needs the experiments "
                         f"{', '.join(sorted(missing))}")
    sweeps = _prepare(experiments, output, quick, duration, notes)
    results = dict(zip(sweeps, run_sweeps(list(sweeps.values()),
                                          workers=workers,
                                          scheduler=scheduler,
                                          progress=progress)))
    runs = _Runs(results, {e.name: e for e in experiments})
    images = _figures(runs, output)
    tables = _tables(runs)
    wall = time.perf_counter() - start
    resumed = sum(r.skipped for r in results.values())
    meta = {"quick": quick, "smoke_duration": duration,
            "wall_time_s": round(wall, 1),
            "cases_run": sum(len(r.rows) for r in results.values()) - resumed,
            "cases_resumed": resumed, **provenance()}
    index = output / "index.html"
    index.write_text(_html(tables, images, runs, meta, notes))
    (output / "results.md").write_text(results_markdown(tables, meta,
                                                        notes))
    (output / "report.json").write_text(json.dumps(
        {"meta": meta, "notes": notes, "tables": [dc.asdict(t)
                                                  for t in tables]},
        indent=2) + "\n")
    return Report(output=output, index=index, results=results,
                  tables=tables, images=images, wall_time=wall, notes=notes)


def _prepare(experiments, output, quick, duration, notes):
    """A prepared (validated) sweep per experiment; an ablation the schema
    refuses is left out with a note, any other bad experiment is bad
    input."""
    from drake_ballbot.cli import resolve_scenario_path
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
        try:
            sweeps[e.name] = prepare_sweep(
                resolve_scenario_path(e.scenario), e.base(), e.cases(quick),
                duration=run_duration, output=output / "runs" / e.name,
                keep_logs=e.keep_logs or e.browsable, ladder=e.ladder,
                definition={"mode": "grid", "experiment": e.name,
                            "ladder": e.ladder,
                            "grid": e.quick_grid if quick and e.quick_grid
                            else e.grid})
        except ScenarioError as error:
            if not e.name.startswith("ablate_"):
                raise
            notes.append(f"{e.name} skipped: {error}")
    return sweeps


class _Runs:
    """The report's access to its results: rows and logs by experiment."""

    def __init__(self, results, experiments):
        self.results = results
        self.experiments = experiments
        self._logs = {}

    def has(self, name):
        return name in self.results

    def rows(self, name):
        return self.results[name].rows if name in self.results else []

    def row(self, name, **values):
        """The row of experiment `name` whose swept keys have `values`
        (keyword `kind` stands for controller.kind)."""
        wanted = {("controller.kind" if k == "kind" else k): v
                  for k, v in values.items()}
        for row in self.rows(name):
            if all(row.get(k) == v for k, v in wanted.items()):
                return row
        return None

    def folder(self, name, row):
        return self.results[name].output / "cases" / row["case"]

    def run(self, name, label, **values):
        """The figures.Run of a case, or None."""
        row = self.row(name, **values)
        if row is None or row["status"] != "ok":
            return None
        if (name, row["case"]) not in self._logs:
            self._logs[name, row["case"]] = self._load(name, row, label)
        return self._logs[name, row["case"]]

    def _load(self, name, row, label):
        from drake_ballbot.experiments import figures
        sweep = self.results[name].sweep
        spec = sweep.spec(row["case"], {k: row[k] for k in sweep.keys})
        scenario = load_scenario(spec.scenario, list(spec.overrides))
        radius = scenario.ball.radius if scenario.ball else None
        return figures.load_run(self.folder(name, row), label, radius)

    def duration(self, name):
        return self.results[name].sweep.case_duration if self.has(
            name) else None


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
    return images


def _stabilization_map(rows, path, duration):
    import matplotlib.pyplot as plt

    from drake_ballbot.experiments.sweep_plots import plot_heatmap
    fig, axes = plt.subplots(1, len(CONTROLLERS), figsize=(13, 5))
    for ax, kind in zip(axes, CONTROLLERS):
        own = [r for r in rows if r["controller.kind"] == kind]
        plot_heatmap(None, own, "ball.radius", "ball.mass", "time_up",
                     title=f"{kind} controller: on the ball or fall time",
                     ax=ax, duration=duration)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------
# Tables.


def _fmt(value, digits=3, unit=""):
    if value is None:
        return "—"
    return f"{value:.{digits}g}{unit}"


def _up(row):
    """On the ball, or the fall time; "error" for a case that failed."""
    if row is None:
        return "no run"
    if row["status"] != "ok":
        return "error"
    if stayed_up(row):
        return "on the ball" if row.get("on_ball") is not None else "up"
    return f"fell at {row['fall_time_s']:.2f} s"


def _command(runs, name, **values):
    """The `ballbot run` command of one case of an experiment."""
    e = runs.experiments[name]
    row = runs.row(name, **values)
    sets = [o for o in e.overrides]
    if row is not None:
        sets += [f"{k}={row[k]}" for k in runs.results[name].sweep.keys]
    text = f"ballbot run {e.scenario} --duration {runs.duration(name):g}"
    return text + "".join(f" --set {s}" for s in sets)


def _map_command(runs, kind):
    grid = runs.results["map"].sweep.definition["grid"]
    grids = "".join(f" --grid {k}={','.join(str(v) for v in values)}"
                    for k, values in grid.items() if k != "controller.kind")
    return (f"ballbot sweep ball_hold --set controller.kind={kind}{grids} "
            f"--duration {runs.duration('map'):g}")


def lightest_and_smallest(rows):
    """'M kg / R m': the lightest ball mass held at any radius and the
    smallest radius held at any mass; "none held" if none."""
    held = [r for r in rows if stayed_up(r)]
    if not held:
        return "none held"
    mass = min(r["ball.mass"] for r in held)
    radius = min(r["ball.radius"] for r in held)
    return f"{mass:g} kg / {radius:g} m"


def _lightest_at(rows, radius):
    """The lightest mass held at `radius`; "none" if every one run there
    fell, "—" if none ran there (the quick map has fewer radii)."""
    at = [r for r in rows if r.get("ball.radius") == radius]
    held = [r["ball.mass"] for r in at if stayed_up(r)]
    return f"{min(held):g} kg" if held else ("none" if at else "—")


def _force_comparison(runs):
    """Rows of the contact-force table, and (proposed / baseline ratio, the
    seconds it covers).  Each circle run's MSE over its own window (the
    summary's) and over the window it shares with the proposed run: the
    paper compares both over the same first 10 s, and a run that falls
    covers fewer."""
    proposed = runs.run("circle", "proposed", kind="proposed")
    window = min(FORCE_WINDOW, runs.duration("circle") or FORCE_WINDOW)
    compared = [("proposed", proposed, _command(runs, "circle",
                                                kind="proposed")),
                ("baseline", runs.run("circle", "baseline", kind="baseline"),
                 _command(runs, "circle", kind="baseline"))]
    if runs.has("circle_baseline_moving_support"):
        compared.append(("baseline + moving support",
                         runs.run("circle_baseline_moving_support", "b+ms"),
                         _command(runs, "circle_baseline_moving_support")))
    rows, ratio = [], (None, None)
    for label, run, command in compared:
        row, pair, common = _force_row(label, run, proposed, window)
        rows.append([*row, command])
        if label == "baseline":
            ratio = (pair, common)
    return rows, ratio


def _force_row(label, run, proposed, window):
    """([label, own MSE, own window, shared-window MSE, ratio], ratio,
    shared seconds) of one run against the proposed one."""
    from drake_ballbot.experiments import figures
    if run is None:
        return [label, "no run", "—", "—", "—"], None, None
    own_end = min(window, run.fall_time() or window)
    own = _fmt(run.summary.get("contact_force_mse_n2"), 4, " N²")
    if proposed is None:
        return [label, own, f"0–{own_end:.2f} s", "—", "—"], None, None
    common = min(own_end, proposed.fall_time() or window)
    mine = figures.force_mse(run, common)
    if run is proposed:
        shared = f"{_fmt(mine, 4, ' N²')} (0–{common:.2f} s)"
        return [label, own, f"0–{own_end:.2f} s", shared, "—"], None, common
    theirs = figures.force_mse(proposed, common)
    pair = theirs / mine if mine and theirs else None
    shared = (f"{_fmt(mine, 4, ' N²')} against the proposed "
              f"{_fmt(theirs, 4, ' N²')} (0–{common:.2f} s)")
    return ([label, own, f"0–{own_end:.2f} s", shared, _fmt(pair, 3)], pair,
            common)


def _tables(runs):
    force_rows, ratio = _force_comparison(runs)
    tables = [_paper_table(runs, ratio)]
    tables.append(Table(
        "force_mse", "Contact-force MSE on the circle (simulated force "
        "against the WBIC command, stance feet, all four legs)",
        ["controller", "MSE over its window", "its window",
         "MSE over the window shared with the proposed run",
         "proposed / this (same window)", "reproduce"], force_rows,
        "A run that falls covers only the seconds before its fall; the "
        "ratio compares both controllers over the same seconds."))
    tables.append(_map_table(runs))
    ablation = _ablation_table(runs)
    if ablation is not None:
        tables.append(ablation)
    tables.append(_runs_table(runs))
    return tables


def _paper_table(runs, force_ratio):
    header = ["result", "paper: proposed", "paper: baseline",
              "here: proposed", "here: baseline", "reproduce"]
    rows = []

    def ramp(kind):
        row = runs.row("ramp", kind=kind)
        if row is None or row["status"] != "ok":
            return _up(row)
        speed = _fmt(row.get("ball_speed_max_mps"), 3, " m/s")
        return speed if stayed_up(row) else f"{speed}, {_up(row)}"
    rows.append(["top ball speed under a step + ramp command (held 1 s)",
                 *PAPER["ramp"], ramp("proposed"), ramp("baseline"),
                 _command(runs, "ramp", kind="proposed")])

    def mse(kind):
        row = runs.row("circle", kind=kind)
        if row is None or row["status"] != "ok":
            return _up(row)
        text = _fmt(row.get("contact_force_mse_n2"), 4, " N²")
        return text if stayed_up(row) else f"{text} (until its fall at " \
            f"{row['fall_time_s']:.2f} s)"
    rows.append([f"contact-force MSE vs the WBIC command, first "
                 f"{min(FORCE_WINDOW, runs.duration('circle')):g} s, "
                 "4 legs (circle)", *PAPER["force_mse"], mse("proposed"),
                 mse("baseline"), _command(runs, "circle", kind="proposed")])
    ratio, common = force_ratio
    rows.append(["proposed / baseline contact-force MSE", *PAPER[
        "force_ratio"], f"{_fmt(ratio, 3)} over the same 0–{common:.2f} s"
        if ratio is not None else "—", "", "see the contact-force table"])
    rows.append(["lightest ball (any radius) / smallest (any mass) "
                 f"stabilized ({runs.duration('map'):g} s hold)",
                 *PAPER["map"],
                 *(lightest_and_smallest([r for r in runs.rows("map")
                                          if r["controller.kind"] == k])
                   for k in CONTROLLERS), _map_command(runs, "proposed")])
    paths = []
    for name in ("line", "sinusoid"):
        paths.append(_path_text(name, runs.row(name)))
    paths.append(_path_text("circle", runs.row("circle", kind="proposed")))
    turn = runs.row("turn")
    paths.append(f"turn: {_up(turn)}" + (
        f", yaw RMSE {_fmt(turn.get('robot_yaw_rmse_rad'), 2, ' rad')}"
        if turn is not None and turn["status"] == "ok" else ""))
    rows.append(["paths at 0.3 m/s, 2 kg ball, R = 1 m, μ = 0.9",
                 *PAPER["paths"], "; ".join(paths), "-",
                 "; ".join(_command(runs, n) for n in ("line", "sinusoid",
                                                       "turn"))])
    gaits = [f"trot: {_up(runs.row('circle', kind='proposed'))} (circle)"]
    gaits += [f"{g}: {_up(runs.row(g))}" for g in ("bound", "pronk")]
    rows.append(["gaits on the ball", *PAPER["gaits"], "; ".join(gaits), "-",
                 "; ".join(_command(runs, g) for g in ("bound", "pronk"))])
    circle = runs.row("circle", kind="proposed")
    pitch = None if circle is None else circle.get("pitch_mean_rad")
    rows.append(["pitch while rolling the circle", *PAPER["pitch"],
                 f"{_fmt(pitch, 2, ' rad')} mean (after the settling time)",
                 "-", _command(runs, "circle", kind="proposed")])
    return Table("paper", "The paper's results and this project's", header,
                 rows)


def _path_text(name, row):
    if row is None or row["status"] != "ok":
        return f"{name}: {_up(row)}"
    return (f"{name}: {_up(row)}, position RMSE "
            f"{_fmt(row.get('ball_position_rmse_m'), 2, ' m')}")


def _map_table(runs):
    rows = []
    for kind in CONTROLLERS:
        own = [r for r in runs.rows("map") if r["controller.kind"] == kind]
        held = sum(bool(stayed_up(r)) for r in own)
        rows.append([kind, lightest_and_smallest(own),
                     f"{held} of {len(own)}", _map_command(runs, kind)])
    return Table("map", "Stabilization map: ball mass x radius, "
                 f"{runs.duration('map'):g} s hold (stabilization_map.png)",
                 ["controller", "lightest ball held (any radius) / "
                  "smallest (any mass)", "cells held", "reproduce"], rows)


def _ablation_table(runs):
    """One row per part switched off alone, plus none and the baseline;
    None when the ablation did not run."""
    parts = [p for p in ABLATION_PARTS if runs.has(f"ablate_{p}_circle")]
    if not parts:
        return None
    c, r, h = (runs.duration(n) for n in ("circle", "ramp", "map"))
    header = ["switched off", f"circle {c:g} s", "position RMSE (m)",
              f"contact-force MSE, first {min(FORCE_WINDOW, c):g} s (N²)",
              "torque-tracking RMSE (N m)",
              f"ramp {r:g} s: top speed held 1 s (m/s)",
              f"lightest ball held {h:g} s at R = "
              + " / ".join(f"{x:g}" for x in ABLATION_RADII) + " m"]
    sources = [("none (proposed)", runs.row("circle", kind="proposed"),
                runs.row("ramp", kind="proposed"),
                [x for x in runs.rows("map")
                 if x["controller.kind"] == "proposed"])]
    for part in parts:
        hold = f"ablate_{part}_hold"
        sources.append((part, runs.row(f"ablate_{part}_circle"),
                        runs.row(f"ablate_{part}_ramp"),
                        runs.rows(hold) if runs.has(hold) else None))
    sources.append(("baseline", runs.row("circle", kind="baseline"),
                    runs.row("ramp", kind="baseline"),
                    [x for x in runs.rows("map")
                     if x["controller.kind"] == "baseline"]))
    rows = []
    for label, circle, ramp, hold in sources:
        get = (lambda row, key: None if row is None else row.get(key))
        rows.append([
            label, _up(circle), _fmt(get(circle, "ball_position_rmse_m")),
            _fmt(get(circle, "contact_force_mse_n2"), 4),
            _fmt(get(circle, "ball_torque_tracking_rmse_nm")),
            _fmt(get(ramp, "ball_speed_max_mps")),
            "—" if hold is None else
            " / ".join(_lightest_at(hold, x) for x in ABLATION_RADII)])
    return Table("ablation", "Ablation: one part of the proposed controller "
                 "switched off at a time", header, rows,
                 "controller.ablate=[part]; `none` and `baseline` are the "
                 "circle, ramp and map runs above.")


def _runs_table(runs):
    rows = []
    for name, result in runs.results.items():
        for row in result.rows:
            values = ", ".join(f"{k}={row[k]}" for k in result.sweep.keys)
            rows.append([name, values or "-", _up(row),
                         _fmt(row.get("ball_position_rmse_m")),
                         _fmt(row.get("contact_force_mse_n2"), 4),
                         _fmt(row.get("ball_speed_max_mps")),
                         _fmt(row.get("real_time_factor"), 2),
                         f"runs/{name}/cases/{row['case']}/"])
    return Table("runs", "Every run", ["experiment", "case", "outcome",
                                       "position RMSE (m)",
                                       "force MSE (N²)",
                                       "top speed (m/s)", "real-time factor",
                                       "folder"], rows)


# --------------------------------------------------------------------------
# Output.


CSS = """
body { font-family: sans-serif; max-width: 1200px; margin: 2em auto;
       padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: left;
         vertical-align: top; }
th { background: #f0f0f0; }
code { font-size: 0.85em; }
figure { margin: 1.5em 0; }
img { max-width: 100%; border: 1px solid #eee; }
.note { color: #555; font-size: 0.9em; }
"""

FIGURE_CAPTIONS = {
    "fig3_speed_ramp.png": "Fig. 3: ball speed (blue) against the step + "
    "ramp command (orange), proposed and baseline controllers.",
    "fig4_ball_torque.png": "Fig. 4: torque of the MPC's planned forces on "
    "the ball (blue) against the ball torque command τ_b,ref (orange), on "
    "the circle.",
    "fig5_contact_force_y.png": "Fig. 5: front-left leg's contact force in "
    "y: MPC plan (red), WBIC command (green), simulated (blue), on the "
    "circle.",
    "fig6_tracking_3d.png": "Fig. 6: trunk position against its reference "
    "in 3D (line, sinusoid, circle; red dot: the start) and the heading on "
    "a unit sphere while turning in place.",
    "fig7_circle_attitude_velocity.png": "Fig. 7: the circle: roll, pitch, "
    "yaw and trunk velocities (blue) against their references (orange).",
    "stabilization_map.png": "Stabilization map: ball mass x radius, each "
    "cell 'on' (held to the end) or the fall time.",
}


def _cell(text):
    text = html.escape(str(text))
    if text.startswith("ballbot "):
        return "<code>" + text.replace("; ", "</code><br><code>") + "</code>"
    if text.startswith("runs/"):
        return f'<a href="{text}">{text}</a>'
    return text


def _html_table(table):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in table.header)
    body = "".join("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in row)
                   + "</tr>\n" for row in table.rows)
    note = (f'<p class="note">{html.escape(table.note)}</p>'
            if table.note else "")
    return (f"<h2>{html.escape(table.title)}</h2>\n<table><tr>{head}</tr>\n"
            f"{body}</table>{note}\n")


def _html(tables, images, runs, meta, notes):
    by_key = {t.key: t for t in tables}
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset="
             f"\"utf-8\"><title>drake-ballbot report</title><style>{CSS}"
             "</style></head><body>",
             "<h1>drake-ballbot: the paper's experiments</h1>",
             f'<p class="note">{_meta_text(meta)}</p>']
    parts += [f'<p class="note">{html.escape(n)}</p>' for n in notes]
    parts.append(_html_table(by_key["paper"]))
    parts.append("<h2>Figures</h2>")
    for image in images:
        caption = FIGURE_CAPTIONS.get(image.name, image.name)
        parts.append(f'<figure><img src="{image.name}" alt="'
                     f'{html.escape(caption)}"><figcaption>'
                     f"{html.escape(caption)}</figcaption></figure>")
    replay = runs.row("circle", kind="proposed")
    if replay is not None and (runs.folder("circle", replay)
                               / "replay.html").is_file():
        link = f"runs/circle/cases/{replay['case']}/replay.html"
        parts.append(f'<p>Replay of the proposed controller on the circle: '
                     f'<a href="{link}">{link}</a></p>')
    for key in ("force_mse", "map", "ablation", "runs"):
        if key in by_key:
            parts.append(_html_table(by_key[key]))
    parts.append("</body></html>\n")
    return "\n".join(parts)


def _meta_text(meta):
    """One line: what kind of report, when, how long, with what."""
    kind = "quick" if meta["quick"] else "full"
    if meta["smoke_duration"]:
        kind += (f" smoke test ({meta['smoke_duration']:g} s runs: the "
                 "numbers mean nothing)")
    cases = f"{meta['cases_run']} cases run"
    if meta["cases_resumed"]:
        cases += f", {meta['cases_resumed']} finished earlier and resumed"
    v = meta["versions"]
    dirty = " (with uncommitted changes)" if meta["git_dirty"] else ""
    command = "ballbot report" + (" --quick" if meta["quick"] else "")
    return html.escape(
        f"{kind} report of {meta['date']}, wall time "
        f"{meta['wall_time_s']:g} s ({cases}); drake-ballbot "
        f"{v['drake-ballbot']}, drake {v['drake']}, Python {v['python']}, "
        f"dask {v['dask']}; git commit {meta['git_commit']}{dirty}. "
        f"Reproduce: {command}")


def _md_table(table):
    def cell(text):
        text = str(text).replace("|", "\\|")
        if text.startswith("ballbot "):
            return "<br>".join(f"`{t}`" for t in text.split("; "))
        return text
    lines = [f"**{table.title}**", "",
             "| " + " | ".join(table.header) + " |",
             "|" + "---|" * len(table.header)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |"
              for row in table.rows]
    if table.note:
        lines += ["", table.note]
    return "\n".join(lines) + "\n"


def results_markdown(tables, meta, notes):
    """The README's results tables (every table but the list of runs)."""
    parts = [f"{html.unescape(_meta_text(meta))}\n"]
    parts += [f"{n}\n" for n in notes]
    parts += [_md_table(t) for t in tables if t.key != "runs"]
    return "\n".join(parts)


def update_readme(path, markdown):
    """Replaces the text between README_BEGIN and README_END in `path` by
    the report's tables."""
    text = check_readme(path)
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    Path(path).write_text(
        f"{head}{README_BEGIN}\n{markdown}\n{README_END}{tail}")


def check_readme(path):
    """The text of a --readme file, refused (one line) without the block
    to replace; checked before anything runs."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise SweepError(f"ballbot: --readme {path}: {e.strerror}") from None
    if README_BEGIN not in text or README_END not in text:
        raise SweepError(f"ballbot: --readme {path}: no {README_BEGIN} ... "
                         f"{README_END} block to replace")
    return text


# --------------------------------------------------------------------------
# The command line.


def add_command(subparsers):
    """Adds `ballbot report` to the `ballbot` parser."""
    import argparse
    report = subparsers.add_parser(
        "report", help="run the paper's experiments and write index.html",
        description="Run the paper's experiment set (Fig. 3-7, the "
        "stabilization map, the contact-force MSE, the ablation) through the "
        "sweep engine and write DIR/index.html.")
    report.add_argument("--quick", action="store_true",
                        help="short versions (coarse map, short runs): a "
                        "few minutes on 2 cores")
    report.add_argument("--output", type=Path, default=Path("runs/report"),
                        help="output folder (default: runs/report)")
    add_cluster_options(report)
    report.add_argument("--readme", type=Path, default=None, metavar="FILE",
                        help="also write the results tables into FILE "
                        f"between {README_BEGIN} and {README_END}")
    report.add_argument("--quiet", action="store_true",
                        help="no progress bar")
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
                        duration=args.smoke_duration)
    if args.readme is not None:
        update_readme(args.readme, (report.output / "results.md")
                      .read_text())
    errors = sum(r.errors for r in report.results.values())
    print(f"report: {report.index} ({report.wall_time:.0f} s"
          + (f", {errors} cases ended in an error" if errors else "") + ")",
          file=sys.stderr)
    return 0


__all__ = ["EXPERIMENTS", "Experiment", "Report", "Table",
           "ablation_experiments", "lightest_and_smallest",
           "results_markdown", "run_report", "schema_has_ablate",
           "update_readme"]
