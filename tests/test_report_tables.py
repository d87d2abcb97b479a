"""The report's tables (experiments/report_tables.py) and its page
(report_page.py) on synthetic results whose every number is known
(synthetic_report.py): each cell of the paper table (the paper's numbers,
then this project's proposed, baseline and the paper's method as
published), the contact-force MSE table, standing on the ball, the
stabilization map, the inflated ball's map and the list of runs, by
column, so that a value in the wrong column (one controller's in
another's, a pitch where a position error belongs) or the wrong one of
several (the heaviest ball held instead of the lightest) fails; the
ladder's tables (their cells: test_ladder.py) where the page has them,
from a synthetic ladder folder (synthetic_ladder.py), and none without
one; and the page and results.md hold every table as the tables give it,
in the page's order."""

import html
from html.parser import HTMLParser

import numpy as np
import pytest

from drake_ballbot.experiments.report_page import page_html, results_markdown
from drake_ballbot.experiments.report_tables import (
    lightest_and_smallest,
    report_tables,
)

from synthetic_ladder import write_ladder
from synthetic_report import synthetic_runs, table_cells

# The force logs: a sample every 0.25 s, FR and HL in stance, the WBIC
# commanding (0, 0, 40) N at every foot; the simulated stance forces are
# off by a chosen vector, the swing ones by 100 N (which must not count).
DT = 0.25


def force_log(errors, samples=49):
    """A log whose stance-foot force error at sample k is errors(k) (3)."""
    t = DT * np.arange(samples)
    wbic = np.tile([0.0, 0.0, 40.0] * 4, (samples, 1))
    sim = wbic + 100.0
    for k in range(samples):
        for leg in (0, 3):
            sim[k, 3 * leg:3 * leg + 3] = wbic[k, 3 * leg:3 * leg + 3] + (
                errors(k))
    return {"time": t, "foot_forces": sim, "wbic_forces": wbic,
            "contact": np.tile([1.0, 0.0, 0.0, 1.0], (samples, 1))}


# Proposed: squared error 16 N^2 for t < 5 s (k < 20), 36 N^2 after.  Over
# its first 10 s (41 samples) the MSE is (20 * 16 + 21 * 36) / 41 = 1076 /
# 41 = 26.24 N^2; over the 7.25 s the baseline lasted (30 samples) 680 / 30
# = 22.67 N^2.  Ratios: 22.67 / 64 = 0.354 (baseline), 26.24 / 49 = 0.536
# (baseline + moving support).
PROPOSED_MSE_10 = 1076 / 41
PROPOSED_LOG = force_log(lambda k: [0.0, 4.0 if k < 20 else 6.0, 0.0])
# Baseline: 64 N^2 throughout, falls at 7.25 s (its log ends there);
# baseline + moving support: 49 N^2, stays up.
BASELINE_LOG = force_log(lambda k: [0.0, 8.0, 0.0], samples=30)
MOVING_SUPPORT_LOG = force_log(lambda k: [0.0, 0.0, 7.0])

UP = {"on_ball": True, "fell": False}
ERROR = {"status": "error"}


def fell(at):
    return {"on_ball": False, "fell": True, "fall_time_s": at}


def held(kind, mass, radius):
    return {"controller.kind": kind, "ball.mass": mass,
            "ball.radius": radius, **UP}


def dropped(kind, mass, radius, at):
    return {"controller.kind": kind, "ball.mass": mass,
            "ball.radius": radius, **fell(at)}


def proposed(**values):
    return {"controller.kind": "proposed", **values}


def paper(**values):
    return {"controller.kind": "paper", **values}


ROWS = {
    "ramp": [
        proposed(**UP, ball_speed_max_mps=0.712, ball_speed_rmse_mps=0.0812,
                 ball_position_rmse_m=0.333, pitch_mean_rad=0.171,
                 contact_force_mse_n2=41.5, real_time_factor=0.87),
        {"controller.kind": "baseline", **fell(12.5),
         "ball_speed_max_mps": 0.31, "ball_speed_rmse_mps": 0.146,
         "ball_position_rmse_m": 0.444, "contact_force_mse_n2": 52.25,
         "real_time_factor": 0.91},
        paper(**UP, ball_speed_max_mps=0.655, ball_speed_rmse_mps=0.0391,
              ball_position_rmse_m=0.222, contact_force_mse_n2=47.0),
    ],
    "circle": [
        {"controller.kind": "proposed", **UP,
         "contact_force_mse_n2": PROPOSED_MSE_10,
         "contact_force_component_mse_n2": 7.125,
         "ball_position_rmse_m": 0.0912, "pitch_mean_rad": 0.2134,
         "roll_mean_rad": -0.0163,
         "ball_torque_tracking_rmse_nm": 0.377, "ball_speed_max_mps": 0.29,
         "real_time_factor": 0.66, "log": PROPOSED_LOG},
        {"controller.kind": "baseline", **fell(7.25),
         "contact_force_mse_n2": 64.0,
         "contact_force_component_mse_n2": 19.5,
         "ball_position_rmse_m": 0.655,
         "pitch_mean_rad": -0.12, "ball_torque_tracking_rmse_nm": 1.23,
         "ball_speed_max_mps": 0.18, "real_time_factor": 0.7,
         "log": BASELINE_LOG},
        paper(**fell(15.5), contact_force_mse_n2=71.5,
              ball_position_rmse_m=0.388, pitch_mean_rad=0.09),
    ],
    "circle_trunk_lean": [
        {**UP, "pitch_mean_rad": -0.0449, "roll_mean_rad": -0.152}],
    "circle_baseline_moving_support": [
        {**UP, "contact_force_mse_n2": 49.0, "ball_position_rmse_m": 0.25,
         "log": MOVING_SUPPORT_LOG},
    ],
    "line": [proposed(**UP, ball_position_rmse_m=0.12, pitch_mean_rad=0.31,
                      real_time_factor=1.37),
             paper(**fell(8.5), ball_position_rmse_m=0.61)],
    "sinusoid": [proposed(**UP, ball_position_rmse_m=0.27,
                          pitch_mean_rad=0.05),
                 paper(**UP, ball_position_rmse_m=0.34)],
    "turn": [proposed(**UP, robot_yaw_rmse_rad=0.047,
                      ball_position_rmse_m=0.5, pitch_mean_rad=0.08),
             paper(**UP, robot_yaw_rmse_rad=0.18, ball_position_rmse_m=0.7)],
    "bound": [proposed(**UP), paper(**fell(1.75))],
    "pronk": [proposed(**fell(3.2)), paper(**ERROR)],
    # Proposed: held 1 and 2 kg at 1 m, 2 kg at 0.6 m, 4 kg at 0.8 m;
    # lighter and smaller balls fell or ended in an error.  Baseline: held
    # 2 kg at 1 m and 4 kg at 0.4 m.  The paper's method: 4 kg at 1 and at
    # 0.5 m.
    "map": [
        held("proposed", 1.0, 1.0), held("proposed", 2.0, 0.6),
        held("proposed", 4.0, 0.8), dropped("proposed", 0.3, 0.4, 1.5),
        dropped("proposed", 0.5, 1.0, 2.25),
        {"controller.kind": "proposed", "ball.mass": 0.3,
         "ball.radius": 0.6, "status": "error"},
        held("proposed", 2.0, 1.0),
        held("baseline", 2.0, 1.0), held("baseline", 4.0, 0.4),
        dropped("baseline", 0.5, 0.5, 0.8),
        dropped("baseline", 0.5, 1.0, 1.1),
        held("paper", 4.0, 1.0), held("paper", 4.0, 0.5),
        dropped("paper", 1.0, 0.5, 0.4),
    ],
}

RUN = "ballbot run"
MAP_GRID = ("--grid ball.mass=0.3,0.5,1.0,2.0,4.0 "
            "--grid ball.radius=0.4,0.5,0.6,0.8,1.0 --duration 15")
CIRCLE = {kind: f"{RUN} ball_circle --duration 40 --set controller.kind="
          f"{kind}" for kind in ("proposed", "baseline", "paper")}
PAPER_METHOD = "here: the paper's method as published"
PAGE_ORDER = ["paper", "force_mse", "map", "runs"]
LADDER_KEYS = ["ladder_paper", "ladder_greedy", "ladder_ours",
               "ladder_weight"]
# Every table the page can have, in its order (report_page.page_html).
FULL_ORDER = ["paper", "force_mse", "stand", "map", "yoga_map",
              *LADDER_KEYS, "runs"]


# The synthetic runs once per module; their tables (and the logs they
# load) anew for each test: mutation testing (make mutation) runs against
# a mutant only the tests that called the mutated function, and a
# module-scoped fixture's calls count for the first test alone.
@pytest.fixture(scope="module")
def module_runs(tmp_path_factory):
    return synthetic_runs(tmp_path_factory.mktemp("report"), ROWS)


@pytest.fixture
def runs(module_runs):
    module_runs._logs.clear()
    return module_runs


@pytest.fixture
def tables(runs):
    return {t.key: t for t in report_tables(runs)}


@pytest.fixture(scope="module")
def ladder_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ladder")
    write_ladder(folder)
    return folder


@pytest.fixture(scope="module")
def module_full_runs(tmp_path_factory):
    """Every experiment the page has a table for: ROWS, standing and the
    inflated ball's map."""
    return synthetic_runs(tmp_path_factory.mktemp("report_full"), {
        **ROWS, "stand": STAND_ROWS, "yoga_map": YOGA_ROWS})


@pytest.fixture
def full_runs(module_full_runs):
    module_full_runs._logs.clear()
    return module_full_runs


@pytest.fixture
def full_tables(full_runs, ladder_folder):
    """Every table, the ladder's too."""
    return {t.key: t for t in report_tables(full_runs, ladder=ladder_folder)}


def test_tables_in_the_pages_order(tables, full_tables):
    assert list(tables) == PAGE_ORDER
    assert list(full_tables) == FULL_ORDER


def test_the_ladders_tables_are_its_folders_and_none_without_one(
        runs, ladder_folder, tmp_path):
    """With a ladder folder, its tables (ladder_tables.ladder_tables, as
    they are) between the maps and the runs; none without ladder.json, or
    without a folder."""
    from drake_ballbot.experiments.ladder_tables import ladder_tables
    tables = report_tables(runs, ladder=ladder_folder)
    assert [t.key for t in tables] == [
        "paper", "force_mse", "map", *LADDER_KEYS, "runs"]
    assert tables[3:-1] == ladder_tables(ladder_folder)
    (tmp_path / "empty").mkdir()
    for folder in (tmp_path / "empty", tmp_path / "missing", None):
        assert [t.key for t in report_tables(runs, ladder=folder)] == (
            PAGE_ORDER)
    only_greedy = tmp_path / "greedy"
    write_ladder(only_greedy, ("greedy",))
    assert [t.key for t in report_tables(runs, ladder=only_greedy)] == [
        "paper", "force_mse", "map", "ladder_greedy", "runs"]


PAPER_LABELS = [
    "top ball speed under a step + ramp command (held 1 s), and the "
    "speed's RMSE against the command",
    "contact-force MSE vs the WBIC command, first 10 s, 4 legs (circle)",
    "proposed / baseline contact-force MSE",
    "lightest ball (any radius) / smallest (any mass) stabilized "
    "(15 s hold)",
    "paths at 0.3 m/s, 2 kg ball, R = 1 m, μ = 0.9",
    "gaits on the ball",
    "trunk attitude while rolling the circle (means after the settling "
    "time)",
]


def test_paper_table_cell_by_cell(tables):
    paper_table = tables["paper"]
    assert paper_table.header == [
        "result", "paper: proposed", "paper: baseline", "here: proposed",
        "here: baseline", PAPER_METHOD, "reproduce"]
    assert [row[0] for row in paper_table.rows] == PAPER_LABELS
    cells = table_cells(paper_table)
    ramp, mse, ratio, lightest, paths, gaits, pitch = (
        cells[label] for label in PAPER_LABELS)
    # The paper's numbers (report_set.PAPER), left of this project's.
    assert [c["paper: proposed"] for c in cells.values()] == [
        "0.75 m/s", "1810.2 N²", "0.86", "0.5 kg / 0.5 m",
        "line, sinusoid, circle r = 0.7 m, in-place turn",
        "trot, bound, pronk", "about 0.2 rad steady offset"]
    assert [c["paper: baseline"] for c in cells.values()] == [
        "well below, steady error", "2109.4 N²", "", "4 kg / 0.8 m", "-",
        "-", "-"]
    assert ramp["here: proposed"] == "0.712 m/s, speed RMSE 0.081 m/s"
    # A run that fell has no top speed (its row's 0.31 m/s, as an older
    # summary may carry, is not read).
    assert ramp["here: baseline"] == (
        "—, speed RMSE 0.15 m/s (until its fall), fell at 12.50 s")
    assert ramp[PAPER_METHOD] == "0.655 m/s, speed RMSE 0.039 m/s"
    assert ramp["reproduce"] == (f"{RUN} ball_ramp --duration 30 --set "
                                 "controller.kind=proposed")
    assert mse["here: proposed"] == "26.24 N²"
    assert mse["here: baseline"] == "64 N² (until its fall at 7.25 s)"
    assert mse[PAPER_METHOD] == "71.5 N² (until its fall at 15.50 s)"
    assert mse["reproduce"] == CIRCLE["proposed"]
    # Over the 7.25 s both ran: 22.67 / 64.
    assert ratio["here: proposed"] == "0.354 over the same 0–7.25 s"
    assert ratio["here: baseline"] == ""
    assert ratio[PAPER_METHOD] == ""
    assert ratio["reproduce"] == "see the contact-force table"
    assert lightest["here: proposed"] == "1 kg / 0.6 m"
    assert lightest["here: baseline"] == "2 kg / 0.4 m"
    assert lightest[PAPER_METHOD] == "4 kg / 0.5 m"
    assert lightest["reproduce"] == (
        f"ballbot sweep ball_hold --set controller.kind=proposed {MAP_GRID}")
    assert paths["here: proposed"] == (
        "line: on the ball, position RMSE 0.12 m; "
        "sinusoid: on the ball, position RMSE 0.27 m; "
        "circle: on the ball, position RMSE 0.091 m; "
        "turn: on the ball, yaw RMSE 0.047 rad")
    assert paths["here: baseline"] == "-"
    assert paths[PAPER_METHOD] == (
        "line: fell at 8.50 s, position RMSE 0.61 m; "
        "sinusoid: on the ball, position RMSE 0.34 m; "
        "circle: fell at 15.50 s, position RMSE 0.39 m; "
        "turn: on the ball, yaw RMSE 0.18 rad")
    assert paths["reproduce"] == "; ".join(
        f"{RUN} ball_{name} --duration {seconds} --set "
        "controller.kind=proposed"
        for name, seconds in (("line", 20), ("sinusoid", 30), ("turn", 20)))
    assert gaits["here: proposed"] == ("trot: on the ball (circle); "
                                       "bound: on the ball; "
                                       "pronk: fell at 3.20 s")
    assert gaits["here: baseline"] == "-"
    assert gaits[PAPER_METHOD] == ("trot: fell at 15.50 s (circle); "
                                   "bound: fell at 1.75 s; pronk: error")
    assert gaits["reproduce"] == "; ".join(
        f"{RUN} ball_{name} --duration 20 --set controller.kind=proposed"
        for name in ("bound", "pronk"))
    assert pitch["here: proposed"] == (
        "the lean by the centre of mass (reference.lean com): pitch "
        "0.21 rad, roll -0.016 rad; by the trunk's tilt (trunk): pitch "
        "-0.045 rad, roll -0.15 rad")
    assert pitch["here: baseline"] == "-"
    assert pitch[PAPER_METHOD] == "-"
    assert pitch["reproduce"] == (
        f"{CIRCLE['proposed']}; {RUN} ball_circle --duration 40 --set "
        "reference.lean=trunk")


def test_force_table_compares_over_the_shared_window(tables):
    """Each run's MSE over its own window (the summary's, up to 10 s or
    its fall) and over the seconds it shares with the proposed run, from
    the logs; the ratio is proposed / this."""
    force = tables["force_mse"]
    assert force.header == [
        "controller", "MSE over its window (‖f_sim − f_WBIC‖², stance "
        "samples)", "the paper's reading (per component, every sample)",
        "its window", "MSE over the window shared with the proposed run",
        "proposed / this (same window)", "reproduce"]
    cells = table_cells(force)
    assert list(cells) == ["proposed", "baseline", "the paper's method",
                           "baseline + moving support"]
    assert list(cells["proposed"].values())[1:] == [
        "26.24 N²", "7.125 N²", "0–10.00 s", "26.24 N² (0–10.00 s)", "—",
        CIRCLE["proposed"]]
    assert list(cells["baseline"].values())[1:] == [
        "64 N²", "19.5 N²", "0–7.25 s", "64 N² against the proposed "
        "22.67 N² (0–7.25 s)", "0.354", CIRCLE["baseline"]]
    # Its synthetic run has no log: the table says so.
    assert list(cells["the paper's method"].values())[1:] == [
        "no run", "—", "—", "—", "—", CIRCLE["paper"]]
    assert list(cells["baseline + moving support"].values())[1:] == [
        "49 N²", "—", "0–10.00 s", "49 N² against the proposed 26.24 N² "
        "(0–10.00 s)", "0.536",
        f"{RUN} ball_circle --duration 40 --set controller.kind=baseline "
        "--set controller.moving_support=true"]


def test_map_table(tables):
    stab = tables["map"]
    assert stab.title.startswith("Stabilization map: ball mass x radius, "
                                 "15 s hold")
    assert stab.header == ["controller", "lightest ball held (any radius) / "
                           "smallest (any mass)", "cells held", "reproduce"]
    # An error is not a held cell, but it is one of the cells.
    assert stab.rows == [
        [kind, lightest, cells,
         f"ballbot sweep ball_hold --set controller.kind={kind} {MAP_GRID}"]
        for kind, lightest, cells in (
            ("proposed", "1 kg / 0.6 m", "4 of 7"),
            ("paper", "4 kg / 0.5 m", "2 of 3"),
            ("baseline", "2 kg / 0.4 m", "2 of 4"))]


def test_lightest_and_smallest_are_the_minima_of_the_held_balls():
    """The lightest mass and the smallest radius held, each over the held
    cells (not one cell's), never of a ball that fell or ended in an
    error, and not the heaviest or largest."""
    rows = [held("proposed", 2.0, 0.5), held("proposed", 1.0, 1.0),
            held("proposed", 4.0, 0.4), held("proposed", 1.5, 0.8),
            dropped("proposed", 0.3, 0.3, 1.0),
            {"ball.mass": 0.2, "ball.radius": 0.2, "status": "error",
             "on_ball": None}]
    for row in rows:
        row.setdefault("status", "ok")
    assert lightest_and_smallest(rows) == "1 kg / 0.4 m"
    assert lightest_and_smallest(rows[4:]) == "none held"
    assert lightest_and_smallest([]) == "none held"


def test_runs_table(tables):
    runs_table = tables["runs"]
    assert runs_table.header == [
        "experiment", "case", "outcome", "position RMSE (m)",
        "force MSE (N²)", "top speed (m/s)", "real-time factor", "folder"]
    assert len(runs_table.rows) == sum(len(r) for r in ROWS.values())
    assert [r[0] for r in runs_table.rows] == [
        name for name, rows in ROWS.items() for _ in rows]
    by_folder = {r[-1]: r for r in runs_table.rows}
    assert by_folder["runs/line/cases/000-synthetic/"] == [
        "line", "controller.kind=proposed", "on the ball", "0.12", "—", "—",
        "1.4", "runs/line/cases/000-synthetic/"]
    assert by_folder[
        "runs/circle_baseline_moving_support/cases/000-synthetic/"][:5] == [
        "circle_baseline_moving_support", "-", "on the ball", "0.25", "49"]
    # It fell: no top speed, though its row carries one.
    assert by_folder["runs/circle/cases/001-synthetic/"] == [
        "circle", "controller.kind=baseline", "fell at 7.25 s", "0.655",
        "64", "—", "0.7", "runs/circle/cases/001-synthetic/"]
    assert by_folder["runs/circle/cases/000-synthetic/"][5] == "0.29"
    assert by_folder["runs/ramp/cases/001-synthetic/"][5] == "—"
    assert by_folder["runs/ramp/cases/000-synthetic/"] == [
        "ramp", "controller.kind=proposed", "on the ball", "0.333", "41.5",
        "0.712", "0.87", "runs/ramp/cases/000-synthetic/"]
    assert by_folder["runs/map/cases/005-synthetic/"] == [
        "map", "controller.kind=proposed, ball.mass=0.3, ball.radius=0.6",
        "error", "—", "—", "—", "—", "runs/map/cases/005-synthetic/"]


class _PageTables(HTMLParser):
    """[(h2 title, [row cells])] of a page, a cell's text as the table
    gave it (<br> between commands back to "; ")."""

    def __init__(self):
        super().__init__()
        self.tables, self._title, self._text = [], None, None

    def handle_starttag(self, tag, attrs):
        if tag in ("h2", "td", "th"):
            self._text = []
        elif tag == "table":
            self.tables.append((self._title, []))
        elif tag == "tr":
            self.tables[-1][1].append([])
        elif tag == "br" and self._text is not None:
            self._text.append("; ")

    def handle_endtag(self, tag):
        if tag == "h2":
            self._title = "".join(self._text)
        elif tag in ("td", "th"):
            self.tables[-1][1][-1].append("".join(self._text))
        if tag in ("h2", "td", "th"):
            self._text = None

    def handle_data(self, data):
        if self._text is not None:
            self._text.append(data)


META = {"quick": False, "smoke_duration": None, "wall_time_s": 12.0,
        "cases_run": 27, "cases_resumed": 0, "git_commit": "0123abc",
        "git_dirty": False, "date": "2025-01-01T00:00:00+00:00",
        "versions": {"drake-ballbot": "0.0", "drake": "1.58.0",
                     "python": "3.12", "dask": "2025.1"}}


def _page_tables(tables, runs):
    page = page_html(list(tables.values()), [], runs, META, [])
    parser = _PageTables()
    parser.feed(page)
    return page, {title: rows for title, rows in parser.tables}


def test_page_holds_every_table_as_given(tables, runs):
    """index.html: the paper table, then (after the figures) the
    contact-force MSE, the map and the runs, each with the Table's title,
    header and cells."""
    page, shown = _page_tables(tables, runs)
    assert list(shown) == [tables[k].title for k in PAGE_ORDER]
    for key in PAGE_ORDER:
        table = tables[key]
        assert shown[table.title] == [table.header, *table.rows], key
    assert page.index("Figures") < page.index(tables["force_mse"].title)
    assert "64 N² against the proposed 22.67 N² (0–7.25 s)" in page
    assert "4 of 7" in page


def test_page_holds_every_table_in_its_order_the_ladders_too(full_tables,
                                                             full_runs):
    """With standing, the inflated ball's map and a ladder: every table,
    in the page's order (standing before the maps, the ladder's four
    between the maps and the runs), each with its header, cells and
    note."""
    page, shown = _page_tables(full_tables, full_runs)
    assert list(shown) == [full_tables[k].title for k in FULL_ORDER]
    for key, table in full_tables.items():
        assert shown[table.title] == [table.header, *table.rows], key
        assert html.escape(table.note) in page, key
    assert page.index("Figures") < page.index(
        html.escape(full_tables["ladder_paper"].title))


def test_results_markdown_holds_every_table_but_the_runs(full_tables):
    markdown = results_markdown(list(full_tables.values()), META, [])
    assert markdown.startswith("full report of 2025-01-01T00:00:00+00:00")
    titles = [full_tables[k].title for k in FULL_ORDER[:-1]]
    assert [markdown.index(f"**{t}**") for t in titles] == sorted(
        markdown.index(f"**{t}**") for t in titles)
    assert f"**{full_tables['runs'].title}**" not in markdown
    assert "| baseline | 2 kg / 0.4 m | 2 of 4 |" in markdown
    for key in LADDER_KEYS:
        table = full_tables[key]
        for row in table.rows:
            assert "| " + " | ".join(row) + " |" in markdown, (key, row[0])
        assert table.note in markdown, key
    assert ("| paper + rolling_contact | 12/12 (0.76–1.00) | 12/12 "
            "(0.76–1.00) | 5/6 (0.44–0.97) | 0.056 | ") in markdown


def test_results_markdown_for_the_docs_has_no_provenance_line(tables):
    """`ballbot report --readme` writes the tables without the report's
    provenance line (meta None), its notes first."""
    markdown = results_markdown(list(tables.values()), None,
                                ["No ladder in x: its tables are left out."])
    assert markdown.startswith("No ladder in x: its tables are left out.\n")
    assert "Reproduce: ballbot report" not in markdown
    assert "git commit" not in markdown
    assert f"**{tables['paper'].title}**" in markdown


def test_synthetic_rows_refuse_keys_that_are_neither_swept_nor_summary(
        tmp_path):
    """A misspelt key in a fixture fails rather than leaving its cell
    empty; swept keys other than a grid's can be declared."""
    with pytest.raises(KeyError, match="ball_position_rmse"):
        synthetic_runs(tmp_path / "a", {"line": [{"ball_position_rmse": 1}]})
    runs = synthetic_runs(tmp_path / "b", {"line": [{"seed": 3, **UP}]},
                          keys={"line": ["seed"]})
    assert runs.row("line", seed=3)["case"] == "000-synthetic"
    assert runs.row("line", seed=3)["on_ball"] is True
    runs = synthetic_runs(tmp_path / "c", {"map": [held("paper", 2.0, 0.5)]})
    sweep = runs.results["map"].sweep
    assert sweep.keys == ["controller.kind", "ball.mass", "ball.radius"]
    assert sweep.definition["mode"] == "grid"
    assert runs.row("map", kind="paper", **{"ball.mass": 2.0})[
        "ball.radius"] == 0.5
    with pytest.raises(KeyError, match=r"\['ball\.mas'\]"):
        synthetic_runs(tmp_path / "d", {"map": [
            {"controller.kind": "paper", "ball.mas": 0.3,
             "ball.radius": 0.5}]})


def yoga(kind, radius, pressure, outcome):
    return {"controller.kind": kind, "ball.radius": radius,
            "ball.pressure": pressure, **outcome}


# The inflated ball's map: the proposed controller holds 0.45 m at
# 1200 Pa, 0.3 and 0.325 m at 1600 Pa (0.28 m falls there) and 0.28 m at
# 2400 Pa (0.3 m ended in an error); the paper's method only 0.375 m at
# 2400 Pa; the baseline did not run.
YOGA_ROWS = [
    yoga("proposed", 0.45, 1200.0, UP), yoga("proposed", 0.325, 1600.0, UP),
    yoga("proposed", 0.3, 1600.0, UP),
    yoga("proposed", 0.28, 1600.0, fell(3.5)),
    yoga("proposed", 0.28, 2400.0, UP),
    yoga("proposed", 0.3, 2400.0, ERROR),
    yoga("paper", 0.45, 1200.0, fell(0.8)),
    yoga("paper", 0.3, 1600.0, fell(1.1)),
    yoga("paper", 0.375, 2400.0, UP),
]


def test_yoga_map_table(tmp_path):
    """After the stabilization map: per controller that ran, the smallest
    radius held at each pressure (not the largest, not one that fell or
    ended in an error), the cells held, the command."""
    runs = synthetic_runs(tmp_path, {**ROWS, "yoga_map": YOGA_ROWS})
    tables = {t.key: t for t in report_tables(runs)}
    assert list(tables) == ["paper", "force_mse", "map", "yoga_map", "runs"]
    table = tables["yoga_map"]
    assert table.title == ("The inflated 1 kg ball: radius x gauge "
                           "pressure, 15 s hold (yoga_map.png)")
    assert table.header == ["controller", "smallest held at 1200 Pa",
                            "smallest held at 1600 Pa",
                            "smallest held at 2400 Pa", "cells held",
                            "reproduce"]
    grid = ("--grid ball.radius=0.28,0.3,0.325,0.375,0.45 --grid "
            "ball.pressure=1200,1600,2400 --duration 15")
    assert table.rows == [
        ["proposed", "0.45 m", "0.3 m", "0.28 m", "4 of 6",
         f"ballbot sweep yoga_ball_hold --set controller.kind=proposed "
         f"{grid}"],
        ["paper", "none held", "none held", "0.375 m", "1 of 3",
         f"ballbot sweep yoga_ball_hold --set controller.kind=paper {grid}"]]
    assert table.note == (
        "yoga_ball_hold's ball (ball.kind: inflated, thin shell, friction "
        "0.9) at each radius and pressure; the contact's stiffness and sag "
        "follow from them (docs/model.md, \"The inflated ball\").")


# Standing on the paper's ball: the proposed controller holds it, the
# paper's method falls (its RMSE until the fall shown), the baseline's
# case ended in an error; listed in no particular order.
STAND_ROWS = [
    {"controller.kind": "baseline", **ERROR},
    proposed(**UP, ball_position_rmse_m=0.0137, pitch_mean_rad=0.0412),
    paper(**fell(0.62), ball_position_rmse_m=0.4121),
]
STAND_NOTE = (
    "The hold alone, before any path: the paths start at "
    "reference.start_time (1 s) and fade in over reference.ramp_time (1 s); "
    "each run's summary says whether a fall came before its path started "
    "(fell_before_path).")


def test_stand_table(tmp_path):
    """After the contact-force table: each controller in CONTROLLERS'
    order (not the rows'), its outcome, its position RMSE (not another
    figure) and its command; a controller without a run has no row, and
    the title says the hold's duration."""
    runs = synthetic_runs(tmp_path / "a", {**ROWS, "stand": STAND_ROWS})
    tables = {t.key: t for t in report_tables(runs)}
    assert list(tables) == ["paper", "force_mse", "stand", "map", "runs"]
    table = tables["stand"]
    assert table.title == ("Standing on the ball (10 s hold, the paper's "
                           "2 kg, 1 m ball)")
    assert table.header == ["controller", "outcome",
                            "ball position RMSE (m)", "reproduce"]
    command = f"{RUN} ball_hold --duration 10 --set controller.kind="
    assert table.rows == [
        ["proposed", "on the ball", "0.014", f"{command}proposed"],
        ["paper", "fell at 0.62 s", "0.412", f"{command}paper"],
        ["baseline", "error", "—", f"{command}baseline"]]
    assert table.note == STAND_NOTE
    # Without the paper's method's run (the middle one): the others.
    runs = synthetic_runs(tmp_path / "b", {**ROWS, "stand": STAND_ROWS[:2]},
                          durations={"stand": 4.0})
    table = {t.key: t for t in report_tables(runs)}["stand"]
    assert table.title.startswith("Standing on the ball (4 s hold")
    assert [row[0] for row in table.rows] == ["proposed", "baseline"]
    assert table.rows[0][-1] == (f"{RUN} ball_hold --duration 4 --set "
                                 "controller.kind=proposed")


def test_force_table_of_a_controller_that_did_not_run(tmp_path):
    """No circle row at all for the paper's method: "no run" (not a
    lookup of a missing row)."""
    rows = {**ROWS, "circle": ROWS["circle"][:2]}
    force = table_cells({t.key: t for t in report_tables(synthetic_runs(
        tmp_path, rows))}["force_mse"])
    assert list(force["the paper's method"].values())[1:-1] == [
        "no run", "—", "—", "—", "—"]
