"""The report's tables (experiments/report_tables.py) and its page
(report_page.py) on synthetic results whose every number is known
(synthetic_report.py): each cell of the paper table, the contact-force MSE
table, the stabilization map, the ablation and the list of runs, by
column, so that a value in the wrong column (the proposed controller's in
the baseline's, a pitch where a position error belongs) or the wrong one
of several (the heaviest ball held instead of the lightest) fails; and the
page holds every table as the tables give it, in the page's order."""

from html.parser import HTMLParser

import numpy as np
import pytest

from drake_ballbot.experiments.report_page import page_html, results_markdown
from drake_ballbot.experiments.report_tables import (
    lightest_and_smallest,
    report_tables,
)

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


def fell(at):
    return {"on_ball": False, "fell": True, "fall_time_s": at}


def held(kind, mass, radius):
    return {"controller.kind": kind, "ball.mass": mass,
            "ball.radius": radius, **UP}


def dropped(kind, mass, radius, at):
    return {"controller.kind": kind, "ball.mass": mass,
            "ball.radius": radius, **fell(at)}


# Every value differs from every other of its row, so that one read from
# the wrong key shows.
ROWS = {
    "ramp": [
        {"controller.kind": "proposed", **UP, "ball_speed_max_mps": 0.712,
         "ball_position_rmse_m": 0.333, "pitch_mean_rad": 0.171,
         "contact_force_mse_n2": 41.5, "real_time_factor": 0.87},
        {"controller.kind": "baseline", **fell(12.5),
         "ball_speed_max_mps": 0.31, "ball_position_rmse_m": 0.444,
         "contact_force_mse_n2": 52.25, "real_time_factor": 0.91},
    ],
    "circle": [
        {"controller.kind": "proposed", **UP,
         "contact_force_mse_n2": PROPOSED_MSE_10,
         "ball_position_rmse_m": 0.0912, "pitch_mean_rad": 0.2134,
         "ball_torque_tracking_rmse_nm": 0.377, "ball_speed_max_mps": 0.29,
         "real_time_factor": 0.66, "log": PROPOSED_LOG},
        {"controller.kind": "baseline", **fell(7.25),
         "contact_force_mse_n2": 64.0, "ball_position_rmse_m": 0.655,
         "pitch_mean_rad": -0.12, "ball_torque_tracking_rmse_nm": 1.23,
         "ball_speed_max_mps": 0.18, "real_time_factor": 0.7,
         "log": BASELINE_LOG},
    ],
    "circle_baseline_moving_support": [
        {**UP, "contact_force_mse_n2": 49.0, "ball_position_rmse_m": 0.25,
         "log": MOVING_SUPPORT_LOG},
    ],
    "line": [{**UP, "ball_position_rmse_m": 0.12, "pitch_mean_rad": 0.31,
              "real_time_factor": 1.37}],
    "sinusoid": [{**UP, "ball_position_rmse_m": 0.27,
                  "pitch_mean_rad": 0.05}],
    "turn": [{**UP, "robot_yaw_rmse_rad": 0.047,
              "ball_position_rmse_m": 0.5, "pitch_mean_rad": 0.08}],
    "bound": [{**UP}],
    "pronk": [{**fell(3.2)}],
    # Proposed: held 1 and 2 kg at 1 m, 2 kg at 0.6 m, 4 kg at 0.8 m;
    # lighter and smaller balls fell or ended in an error.  Baseline: held
    # 2 kg at 1 m and 4 kg at 0.4 m.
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
    ],
    "ablate_foot_placement_circle": [
        {**UP, "ball_position_rmse_m": 0.144, "contact_force_mse_n2": 33.3,
         "ball_torque_tracking_rmse_nm": 0.52, "pitch_mean_rad": 0.4}],
    "ablate_foot_placement_ramp": [{**UP, "ball_speed_max_mps": 0.65}],
    "ablate_foot_placement_hold": [
        {"ball.mass": 0.3, "ball.radius": 0.5, **fell(0.5)},
        {"ball.mass": 0.5, "ball.radius": 0.5, **UP},
        {"ball.mass": 0.3, "ball.radius": 0.8, **fell(0.6)},
        {"ball.mass": 0.5, "ball.radius": 0.8, **fell(0.7)},
        {"ball.mass": 1.0, "ball.radius": 0.8, **UP},
        {"ball.mass": 0.3, "ball.radius": 1.0, **fell(0.9)},
    ],
}

RUN = "ballbot run"
MAP_GRID = ("--grid ball.mass=0.3,0.5,1.0,2.0,4.0 "
            "--grid ball.radius=0.4,0.5,0.6,0.8,1.0 --duration 15")
CIRCLE = {kind: f"{RUN} ball_circle --duration 40 --set controller.kind="
          f"{kind}" for kind in ("proposed", "baseline")}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return synthetic_runs(tmp_path_factory.mktemp("report"), ROWS)


@pytest.fixture(scope="module")
def tables(runs):
    return {t.key: t for t in report_tables(runs)}


def test_tables_in_the_pages_order(tables):
    assert list(tables) == ["paper", "force_mse", "map", "ablation", "runs"]


def test_paper_table_cell_by_cell(tables):
    paper = tables["paper"]
    assert paper.header == ["result", "paper: proposed", "paper: baseline",
                            "here: proposed", "here: baseline", "reproduce"]
    labels = [
        "top ball speed under a step + ramp command (held 1 s)",
        "contact-force MSE vs the WBIC command, first 10 s, 4 legs (circle)",
        "proposed / baseline contact-force MSE",
        "lightest ball (any radius) / smallest (any mass) stabilized "
        "(15 s hold)",
        "paths at 0.3 m/s, 2 kg ball, R = 1 m, μ = 0.9",
        "gaits on the ball",
        "pitch while rolling the circle",
    ]
    assert [row[0] for row in paper.rows] == labels
    cells = table_cells(paper)
    ramp, mse, ratio, lightest, paths, gaits, pitch = (cells[label]
                                                       for label in labels)
    # The paper's numbers (report_set.PAPER), left of this project's.
    assert [c["paper: proposed"] for c in cells.values()] == [
        "0.75 m/s", "1810.2 N²", "0.86", "0.5 kg / 0.5 m",
        "line, sinusoid, circle r = 0.7 m, in-place turn",
        "trot, bound, pronk", "about 0.2 rad steady offset"]
    assert [c["paper: baseline"] for c in cells.values()] == [
        "well below, steady error", "2109.4 N²", "", "4 kg / 0.8 m", "-",
        "-", "-"]
    assert ramp["here: proposed"] == "0.712 m/s"
    assert ramp["here: baseline"] == "0.31 m/s, fell at 12.50 s"
    assert ramp["reproduce"] == (f"{RUN} ball_ramp --duration 30 --set "
                                 "controller.kind=proposed")
    assert mse["here: proposed"] == "26.24 N²"
    assert mse["here: baseline"] == "64 N² (until its fall at 7.25 s)"
    assert mse["reproduce"] == CIRCLE["proposed"]
    # Over the 7.25 s both ran: 22.67 / 64.
    assert ratio["here: proposed"] == "0.354 over the same 0–7.25 s"
    assert ratio["here: baseline"] == ""
    assert ratio["reproduce"] == "see the contact-force table"
    assert lightest["here: proposed"] == "1 kg / 0.6 m"
    assert lightest["here: baseline"] == "2 kg / 0.4 m"
    assert lightest["reproduce"] == (
        f"ballbot sweep ball_hold --set controller.kind=proposed {MAP_GRID}")
    assert paths["here: proposed"] == (
        "line: on the ball, position RMSE 0.12 m; "
        "sinusoid: on the ball, position RMSE 0.27 m; "
        "circle: on the ball, position RMSE 0.091 m; "
        "turn: on the ball, yaw RMSE 0.047 rad")
    assert paths["here: baseline"] == "-"
    assert paths["reproduce"] == (
        f"{RUN} ball_line --duration 20; {RUN} ball_sinusoid --duration 30; "
        f"{RUN} ball_turn --duration 20")
    assert gaits["here: proposed"] == ("trot: on the ball (circle); "
                                       "bound: on the ball; "
                                       "pronk: fell at 3.20 s")
    assert gaits["here: baseline"] == "-"
    assert gaits["reproduce"] == (f"{RUN} ball_bound --duration 20; "
                                  f"{RUN} ball_pronk --duration 20")
    assert pitch["here: proposed"] == "0.21 rad mean (after the settling time)"
    assert pitch["here: baseline"] == "-"
    assert pitch["reproduce"] == CIRCLE["proposed"]


def test_force_table_compares_over_the_shared_window(tables):
    """Each run's MSE over its own window (the summary's, up to 10 s or
    its fall) and over the seconds it shares with the proposed run, from
    the logs; the ratio is proposed / this."""
    force = tables["force_mse"]
    assert force.header == [
        "controller", "MSE over its window", "its window",
        "MSE over the window shared with the proposed run",
        "proposed / this (same window)", "reproduce"]
    cells = table_cells(force)
    assert list(cells) == ["proposed", "baseline",
                           "baseline + moving support"]
    assert list(cells["proposed"].values())[1:] == [
        "26.24 N²", "0–10.00 s", "26.24 N² (0–10.00 s)", "—",
        CIRCLE["proposed"]]
    assert list(cells["baseline"].values())[1:] == [
        "64 N²", "0–7.25 s", "64 N² against the proposed 22.67 N² "
        "(0–7.25 s)", "0.354", CIRCLE["baseline"]]
    assert list(cells["baseline + moving support"].values())[1:] == [
        "49 N²", "0–10.00 s", "49 N² against the proposed 26.24 N² "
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
        ["proposed", "1 kg / 0.6 m", "4 of 7",
         f"ballbot sweep ball_hold --set controller.kind=proposed "
         f"{MAP_GRID}"],
        ["baseline", "2 kg / 0.4 m", "2 of 4",
         f"ballbot sweep ball_hold --set controller.kind=baseline "
         f"{MAP_GRID}"]]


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


def test_ablation_table(tables):
    ablation = tables["ablation"]
    assert ablation.header == [
        "switched off", "circle 40 s", "position RMSE (m)",
        "contact-force MSE, first 10 s (N²)", "torque-tracking RMSE (N m)",
        "ramp 30 s: top speed held 1 s (m/s)",
        "lightest ball held 15 s at R = 0.5 / 0.8 / 1 m"]
    assert ablation.rows == [
        # The map's proposed cells: none at 0.5 m, 4 kg at 0.8, 1 kg at 1.
        ["none (proposed)", "on the ball", "0.0912", "26.24", "0.377",
         "0.712", "— / 4 kg / 1 kg"],
        ["foot_placement", "on the ball", "0.144", "33.3", "0.52", "0.65",
         "0.5 kg / 1 kg / none"],
        ["baseline", "fell at 7.25 s", "0.655", "64", "1.23", "0.31",
         "none / — / 2 kg"]]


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
        "line", "-", "on the ball", "0.12", "—", "—", "1.4",
        "runs/line/cases/000-synthetic/"]
    assert by_folder["runs/circle/cases/001-synthetic/"] == [
        "circle", "controller.kind=baseline", "fell at 7.25 s", "0.655",
        "64", "0.18", "0.7", "runs/circle/cases/001-synthetic/"]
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


def test_page_holds_every_table_as_given(tables, runs):
    """index.html: the paper table, then (after the figures) the
    contact-force MSE, the map, the ablation and the runs, each with the
    Table's title, header and cells."""
    page = page_html(list(tables.values()), [], runs, META, [])
    parser = _PageTables()
    parser.feed(page)
    shown = {title: rows for title, rows in parser.tables}
    assert list(shown) == [tables[k].title for k in (
        "paper", "force_mse", "map", "ablation", "runs")]
    for table in tables.values():
        assert shown[table.title] == [table.header, *table.rows], table.key
    assert page.index("Figures") < page.index(tables["force_mse"].title)
    assert "64 N² against the proposed 22.67 N² (0–7.25 s)" in page
    assert "4 of 7" in page


def test_results_markdown_holds_every_table_but_the_runs(tables):
    markdown = results_markdown(list(tables.values()), META, [])
    for key in ("paper", "force_mse", "map", "ablation"):
        assert f"**{tables[key].title}**" in markdown, key
    assert f"**{tables['runs'].title}**" not in markdown
    assert "| baseline | 2 kg / 0.4 m | 2 of 4 |" in markdown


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
