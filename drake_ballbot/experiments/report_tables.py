"""The report's tables, from its runs: the paper against this project,
the contact-force MSE, the stabilization map, the ablation and every run.
Each table is a `Table` that the page and results.md both render."""



from drake_ballbot.experiments.ladder_tables import Table, ladder_tables
from drake_ballbot.experiments.report_set import (
    CONTROLLERS,
    FORCE_WINDOW,
    PAPER,
)
from drake_ballbot.experiments.sweep_results import succeeded as stayed_up
from drake_ballbot.run.scenarios import load_scenario


class Runs:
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


def top_speed(row):
    """The run's top ball speed (summary ball_speed_max_mps, the highest
    held for 1 s), None for a run that fell or ended in an error: what it
    reached before a fall is not a speed it holds (older summaries carry
    one; metrics no longer writes it)."""
    return row.get("ball_speed_max_mps") if stayed_up(row) else None


def _command(runs, name, **values):
    """The `ballbot run` command of one case of an experiment."""
    e = runs.experiments[name]
    row = runs.row(name, **values)
    sets = [o for o in e.overrides]
    if row is not None:
        sets += [f"{k}={row[k]}" for k in runs.results[name].sweep.keys]
    text = f"ballbot run {e.scenario} --duration {runs.duration(name):g}"
    return text + "".join(f" --set {s}" for s in sets)


def _map_command(runs, kind, name="map", value_text=str):
    """The `ballbot sweep` command of one controller's part of the map
    experiment `name`: its scenario and grid (values written by
    `value_text`) with controller.kind set."""
    grid = runs.results[name].sweep.definition["grid"]
    grids = "".join(
        f" --grid {k}={','.join(value_text(v) for v in values)}"
        for k, values in grid.items() if k != "controller.kind")
    return (f"ballbot sweep {runs.experiments[name].scenario} "
            f"--set controller.kind={kind}{grids} "
            f"--duration {runs.duration(name):g}")


def lightest_and_smallest(rows):
    """'M kg / R m': the lightest ball mass held at any radius and the
    smallest radius held at any mass; "none held" if none."""
    held = [r for r in rows if stayed_up(r)]
    if not held:
        return "none held"
    mass = min(r["ball.mass"] for r in held)
    radius = min(r["ball.radius"] for r in held)
    return f"{mass:g} kg / {radius:g} m"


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
                 _command(runs, "circle", kind="baseline")),
                ("the paper's method", runs.run("circle", "paper",
                                                kind="paper"),
                 _command(runs, "circle", kind="paper"))]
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
    """([label, own MSE, the paper's reading, own window, shared-window
    MSE, ratio], ratio, shared seconds) of one run against the proposed
    one."""
    from drake_ballbot.experiments import figures
    if run is None:
        return [label, "no run", "—", "—", "—", "—"], None, None
    own_end = min(window, run.fall_time() or window)
    own = _fmt(run.summary.get("contact_force_mse_n2"), 4, " N²")
    # The paper's reading: per component, all four legs, every sample.
    own = [own, _fmt(run.summary.get("contact_force_component_mse_n2"), 4,
                     " N²")]
    if proposed is None:
        return [label, *own, f"0–{own_end:.2f} s", "—", "—"], None, None
    common = min(own_end, proposed.fall_time() or window)
    mine = figures.force_mse(run, common)
    if run is proposed:
        shared = f"{_fmt(mine, 4, ' N²')} (0–{common:.2f} s)"
        return [label, *own, f"0–{own_end:.2f} s", shared, "—"], None, \
            common
    theirs = figures.force_mse(proposed, common)
    pair = theirs / mine if mine and theirs else None
    shared = (f"{_fmt(mine, 4, ' N²')} against the proposed "
              f"{_fmt(theirs, 4, ' N²')} (0–{common:.2f} s)")
    return ([label, *own, f"0–{own_end:.2f} s", shared, _fmt(pair, 3)],
            pair, common)


def report_tables(runs, ladder=None):
    """The report's tables, in the order the page shows them; with
    `ladder` (a ladder folder, experiments/ladder.py) its tables too."""
    force_rows, ratio = _force_comparison(runs)
    tables = [_paper_table(runs, ratio)]
    tables.append(Table(
        "force_mse", "Contact-force MSE on the circle (simulated force "
        "against the WBIC command, stance feet, all four legs)",
        ["controller", "MSE over its window (‖f_sim − f_WBIC‖², stance "
         "samples)", "the paper's reading (per component, every sample)",
         "its window", "MSE over the window shared with the proposed run",
         "proposed / this (same window)", "reproduce"], force_rows,
        "A run that falls covers only the seconds before its fall; the "
        "ratio compares both controllers over the same seconds. The first "
        "MSE (summary contact_force_mse_n2) is the mean over scheduled-"
        "stance samples of the squared vector error; the paper's reading "
        "(contact_force_component_mse_n2) is the mean over every sample, "
        "each component and all four legs (a swing leg's zero command "
        "against its zero force counts), the paper's \"between the real "
        "contact force and the WBIC command among four legs\"."))
    if runs.rows("stand"):
        tables.append(_stand_table(runs))
    tables.append(_map_table(runs))
    if runs.rows("yoga_map"):
        tables.append(_yoga_map_table(runs))
    if ladder is not None:
        tables += ladder_tables(ladder)
    tables.append(_runs_table(runs))
    return tables


def _stand_table(runs):
    """Standing on the paper's ball, each controller: how long, the
    drift."""
    rows = []
    for kind in CONTROLLERS:
        row = runs.row("stand", kind=kind)
        if row is None:
            continue
        rmse = row.get("ball_position_rmse_m")
        rows.append([kind, _up(row), "—" if rmse is None else f"{rmse:.3f}",
                     _command(runs, "stand", kind=kind)])
    return Table(
        "stand", f"Standing on the ball ({runs.duration('stand'):g} s "
        "hold, the paper's 2 kg, 1 m ball)",
        ["controller", "outcome", "ball position RMSE (m)", "reproduce"],
        rows, "The hold alone, before any path: the paths start at "
        "reference.start_time (1 s) and fade in over reference.ramp_time "
        "(1 s); each run's summary says whether a fall came before its "
        "path started (fell_before_path).")


# The paper table's columns of this project, in order.
HERE = ("proposed", "baseline", "paper")


def _paper_table(runs, force_ratio):
    header = ["result", "paper: proposed", "paper: baseline",
              "here: proposed", "here: baseline",
              "here: the paper's method as published", "reproduce"]
    rows = []

    def ramp(kind):
        row = runs.row("ramp", kind=kind)
        if row is None or row["status"] != "ok":
            return _up(row)
        speed = _fmt(top_speed(row), 3, " m/s")
        error = _fmt(row.get("ball_speed_rmse_mps"), 2, " m/s")
        text = f"{speed}, speed RMSE {error}"
        return text if stayed_up(row) else f"{text} (until its fall), " \
            f"{_up(row)}"
    rows.append(["top ball speed under a step + ramp command (held 1 s), "
                 "and the speed's RMSE against the command",
                 *PAPER["ramp"], *(ramp(k) for k in HERE),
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
                 "4 legs (circle)", *PAPER["force_mse"],
                 *(mse(k) for k in HERE),
                 _command(runs, "circle", kind="proposed")])
    ratio, common = force_ratio
    rows.append(["proposed / baseline contact-force MSE", *PAPER[
        "force_ratio"], f"{_fmt(ratio, 3)} over the same 0–{common:.2f} s"
        if ratio is not None else "—", "", "", "see the contact-force table"])
    rows.append(["lightest ball (any radius) / smallest (any mass) "
                 f"stabilized ({runs.duration('map'):g} s hold)",
                 *PAPER["map"],
                 *(lightest_and_smallest([r for r in runs.rows("map")
                                          if r["controller.kind"] == k])
                   for k in HERE), _map_command(runs, "proposed")])

    def paths(kind):
        texts = [_path_text(name, runs.row(name, kind=kind))
                 for name in ("line", "sinusoid", "circle")]
        turn = runs.row("turn", kind=kind)
        texts.append(f"turn: {_up(turn)}" + (
            f", yaw RMSE {_fmt(turn.get('robot_yaw_rmse_rad'), 2, ' rad')}"
            if turn is not None and turn["status"] == "ok" else ""))
        return "; ".join(texts)
    rows.append(["paths at 0.3 m/s, 2 kg ball, R = 1 m, μ = 0.9",
                 *PAPER["paths"], paths("proposed"), "-", paths("paper"),
                 "; ".join(_command(runs, n, kind="proposed")
                           for n in ("line", "sinusoid", "turn"))])

    def gaits(kind):
        texts = [f"trot: {_up(runs.row('circle', kind=kind))} (circle)"]
        texts += [f"{g}: {_up(runs.row(g, kind=kind))}"
                  for g in ("bound", "pronk")]
        return "; ".join(texts)
    rows.append(["gaits on the ball", *PAPER["gaits"], gaits("proposed"),
                 "-", gaits("paper"),
                 "; ".join(_command(runs, g, kind="proposed")
                           for g in ("bound", "pronk"))])
    def attitude(row, lean):
        if row is None or row["status"] != "ok":
            return f"{lean}: {_up(row)}"
        return (f"{lean}: pitch {_fmt(row.get('pitch_mean_rad'), 2, ' rad')}"
                f", roll {_fmt(row.get('roll_mean_rad'), 2, ' rad')}"
                + ("" if stayed_up(row) else f" ({_up(row)})"))
    leaning = [attitude(runs.row("circle", kind="proposed"),
                        "the lean by the centre of mass (reference.lean "
                        "com)")]
    commands = [_command(runs, "circle", kind="proposed")]
    if runs.has("circle_trunk_lean"):
        leaning.append(attitude(runs.row("circle_trunk_lean"),
                                "by the trunk's tilt (trunk)"))
        commands.append(_command(runs, "circle_trunk_lean"))
    rows.append(["trunk attitude while rolling the circle (means after the "
                 "settling time)", *PAPER["pitch"], "; ".join(leaning), "-",
                 "-", "; ".join(commands)])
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


def smallest_held_radius(rows):
    """'R m': the smallest ball radius held among `rows`; "none held"."""
    held = [r["ball.radius"] for r in rows if stayed_up(r)]
    return f"{min(held):g} m" if held else "none held"


def _yoga_map_table(runs):
    """Per controller: the smallest inflated 1 kg ball held at each
    pressure, and the cells held."""
    all_rows = runs.rows("yoga_map")
    pressures = sorted({r["ball.pressure"] for r in all_rows})
    rows = []
    for kind in CONTROLLERS:
        own = [r for r in all_rows if r["controller.kind"] == kind]
        if not own:
            continue
        held = sum(bool(stayed_up(r)) for r in own)
        rows.append([kind, *(smallest_held_radius(
            [r for r in own if r["ball.pressure"] == p]) for p in pressures),
            f"{held} of {len(own)}",
            _map_command(runs, kind, "yoga_map", lambda v: f"{v:g}")])
    return Table(
        "yoga_map", "The inflated 1 kg ball: radius x gauge pressure, "
        f"{runs.duration('yoga_map'):g} s hold (yoga_map.png)",
        ["controller", *(f"smallest held at {p:g} Pa" for p in pressures),
         "cells held", "reproduce"], rows,
        "yoga_ball_hold's ball (ball.kind: inflated, thin shell, "
        "friction 0.9) at each radius and pressure; the contact's "
        "stiffness and sag follow from them (docs/model.md, \"The inflated "
        "ball\").")


def _runs_table(runs):
    rows = []
    for name, result in runs.results.items():
        for row in result.rows:
            values = ", ".join(f"{k}={row[k]}" for k in result.sweep.keys)
            rows.append([name, values or "-", _up(row),
                         _fmt(row.get("ball_position_rmse_m")),
                         _fmt(row.get("contact_force_mse_n2"), 4),
                         _fmt(top_speed(row)),
                         _fmt(row.get("real_time_factor"), 2),
                         f"runs/{name}/cases/{row['case']}/"])
    return Table("runs", "Every run", ["experiment", "case", "outcome",
                                       "position RMSE (m)",
                                       "force MSE (N²)",
                                       "top speed (m/s)", "real-time factor",
                                       "folder"], rows)

