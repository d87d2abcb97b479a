"""The report's tables (experiments/report_tables.py) and its page
(report_page.py) on synthetic results whose every number is known
(synthetic_report.py): each cell of the paper table (the paper's numbers,
then this project's proposed, baseline and the paper's method as
published), the contact-force MSE table, the stabilization map, the
paired Monte Carlo's two tables (the controllers and the ablation, and the
ladder) and the list of runs, by column, so that a value in the wrong
column (one controller's in another's, a pitch where a position error
belongs) or the wrong one of several (the heaviest ball held instead of
the lightest, draws paired by their order instead of their values) fails;
and the page holds every table as the tables give it, in the page's
order."""

import dataclasses as dc
import html
import math
from fractions import Fraction
from html.parser import HTMLParser

import numpy as np
import pytest

from drake_ballbot.experiments import paired as paired_module
from drake_ballbot.experiments.paired import (
    HeldCounts,
    HeldDifference,
    RmseDifference,
)
from drake_ballbot.experiments.report_page import page_html, results_markdown
from drake_ballbot.experiments.report_set import MC_RANGES
from drake_ballbot.experiments.report_tables import (
    _reading,
    lightest_and_smallest,
    report_tables,
)
from drake_ballbot.experiments.sweep_results import wilson_interval

from paired_reference import (
    holm_rejected,
    newcombe_by_bisection,
    order_statistic_rank,
    two_sided_binomial_p,
    z_of,
)
from synthetic_report import known_experiments, synthetic_runs, table_cells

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
# = 22.67 N^2.  Ratios: 22.67 / 64 = 0.354 (baseline), 26.24 / 50.74 =
# 0.517 (baseline + moving support, 7.1234^2 = 50.743 N^2: five digits,
# of which the cell shows four).
# (baseline + moving support).
PROPOSED_MSE_10 = 1076 / 41
PROPOSED_LOG = force_log(lambda k: [0.0, 4.0 if k < 20 else 6.0, 0.0])
# Baseline: 64 N^2 throughout, falls at 7.25 s (its log ends there);
# baseline + moving support: 50.74 N^2, stays up.
BASELINE_LOG = force_log(lambda k: [0.0, 8.0, 0.0], samples=30)
MOVING_SUPPORT_LOG = force_log(lambda k: [0.0, 0.0, 7.1234])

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


# --------------------------------------------------------------------------
# The paired Monte Carlo: twelve draws of MC_RANGES, the same for every
# variant; each variant's rows have their own case ids (as each sweep
# hashes its own overrides) and one variant's come in another order, so
# that only pairing by the sampled values gives the cells below.  Twelve
# draws, so that the exact tests can show a difference after Holm's
# adjustment (with five the smallest two-sided p is 2/32 = 0.0625); the
# RMSE differences are irregular (no two medians alike, no mean equal to
# a median) and none of the figures the cells round falls on a rounding
# boundary.
DRAWS = [dict(zip(MC_RANGES, values)) for values in (
    (1.25, 0.75, 0.65, 0.01, -0.04),
    (3.5, 1.1, 0.95, -0.03, 0.02),
    (2.0, 0.9, 0.7, 0.04, 0.0),
    (3.0, 0.8, 0.85, 0.0, 0.03),
    (1.75, 1.0, 0.8, -0.02, -0.01),
    (2.6, 0.72, 0.62, 0.035, -0.025),
    (1.1, 1.15, 0.9, -0.045, 0.015),
    (3.8, 0.95, 0.75, 0.02, 0.045),
    (2.25, 1.05, 0.68, -0.01, -0.035),
    (1.55, 0.85, 0.98, 0.045, 0.005),
    (3.25, 1.18, 0.83, -0.035, -0.045),
    (2.8, 0.78, 0.72, 0.005, 0.04))]
# A draw no other variant ran (paired with nothing): the fifth but for
# the robot's offset in y (so that matching on fewer keys than all pairs
# it).
UNMATCHED = {**DRAWS[4], "initial.robot_offset.1": 0.045}


def on(rmse):
    """A draw held to the end with this position RMSE (m)."""
    return {**UP, "ball_position_rmse_m": rmse}


def off(at):
    """A draw that fell at `at` s (its RMSE until the fall, which no
    median or difference may count)."""
    return {**fell(at), "ball_position_rmse_m": 0.9 + at / 100}


def draws(tag, outcomes, order=None, extra=()):
    """A variant's circle rows: outcomes[i] on DRAWS[i], in `order`, case
    ids '<position>-<tag>'; `extra`: (values, outcome) pairs after."""
    order = range(len(outcomes)) if order is None else order
    shown = [(DRAWS[i], outcomes[i]) for i in order] + list(extra)
    return [{"case": f"{position:03d}-{tag}", **values, **outcome}
            for position, (values, outcome) in enumerate(shown)]


def light(at_03, at_05):
    """The light-ball holds: the 0.3 and the 0.5 kg ball at R 0.5 m."""
    return [{"ball.mass": 0.3, "ball.radius": 0.5, **at_03},
            {"ball.mass": 0.5, "ball.radius": 0.5, **at_05}]


PROPOSED_RMSE = [0.052, 0.061, 0.047, 0.083, 0.058, 0.071, 0.066, 0.049,
                 0.090, 0.055, 0.077, 0.063]


def held_by(differences):
    """Outcomes on the draws: the proposed RMSE plus each difference, a
    fall for "fell" (at a time of its own), an error for "error"."""
    out = []
    for i, d in enumerate(differences):
        out.append(ERROR if d == "error" else off(2.0 + 0.75 * i)
                   if d == "fell" else on(PROPOSED_RMSE[i] + d))
    return out


# Each variant's differences from the proposed RMSE, draw by draw.
DIFFERENCES = {
    # Falls on every draw that ran; draw 2 ended in an error.
    "paper": ["fell"] * 2 + ["error"] + ["fell"] * 9,
    # Holds all twelve; 9 worse and 3 better, median +0.010.
    "baseline": [0.031, -0.012, 0.018, 0.004, -0.027, 0.009, 0.022, 0.015,
                 -0.006, 0.040, 0.011, 0.007],
    # Holds draws 0 and 7 only (+0.008, +0.0132).
    "proposed - force_split": [0.008] + ["fell"] * 6 + [0.0132]
    + ["fell"] * 4,
    # Ran only the first four draws, held them: 3 worse, 1 better.
    "proposed - relative_damping": [0.0065, -0.004, 0.012, 0.002],
    # Falls on draws 1, 4 and 9; of the nine held 7 worse, 2 better (its
    # rows shuffled).
    "proposed + foot_placement": [0.009, "fell", 0.021, -0.003, "fell",
                                  0.014, 0.006, -0.008, 0.018, "fell",
                                  0.011, 0.026],
    # The ladder.  Every draw that ran held, 12 to 30 mm worse (draw 3
    # ended in an error: no draw, and no fall).
    "paper + rolling_contact": [0.012, 0.025, 0.018, "error", 0.030,
                                0.016, 0.021, 0.014, 0.027, 0.019, 0.023,
                                0.013],
    # Holds all twelve, each 1 to 4 mm worse: shown by the test, below
    # the 5 mm threshold.
    "paper + ball_task": [0.002, 0.001, 0.003, 0.004, 0.0015, 0.0025,
                          0.001, 0.003, 0.002, 0.0035, 0.004, 0.002],
    # Falls on draw 5, holds the other eleven 6 to 12 mm better, and one
    # more draw that the proposed controller did not run.
    "paper + force_split + relative_damping": [
        -0.008, -0.011, -0.006, -0.012, -0.009, "fell", -0.007, -0.010,
        -0.0065, -0.0118, -0.0095, -0.0085],
}
FOOT_PLACEMENT_ORDER = (4, 0, 7, 1, 11, 2, 9, 3, 10, 5, 8, 6)

MC_ROWS = {
    # Holds every draw.
    "mc_proposed": draws("7f3a9c01", [on(r) for r in PROPOSED_RMSE]),
    "mc_proposed_light": light(fell(1.25), UP),
    "mc_paper": draws("b2e4d6f8", held_by(DIFFERENCES["paper"])),
    "mc_paper_light": light(ERROR, fell(0.25)),
    "mc_baseline": draws("0c1d2e3f", held_by(DIFFERENCES["baseline"])),
    "mc_baseline_light": light(fell(0.5), fell(0.75)),
    "mc_proposed_plus_foot_placement": draws(
        "5a6b7c8d", held_by(DIFFERENCES["proposed + foot_placement"]),
        order=FOOT_PLACEMENT_ORDER),
    "mc_proposed_plus_foot_placement_light": light(UP, fell(2.0)),
    "mc_proposed_minus_force_split": draws(
        "9e8d7c6b", held_by(DIFFERENCES["proposed - force_split"])),
    "mc_proposed_minus_force_split_light": light(fell(0.4), fell(0.6)),
    "mc_proposed_minus_relative_damping": draws(
        "77aa88bb", held_by(DIFFERENCES["proposed - relative_damping"])),
    "mc_proposed_minus_relative_damping_light": light(UP, UP),
    # No light-ball run.
    "mc_paper_plus_rolling_contact": draws(
        "1234abcd", held_by(DIFFERENCES["paper + rolling_contact"])),
    "mc_paper_plus_ball_task": draws(
        "0f0f1e1e", held_by(DIFFERENCES["paper + ball_task"])),
    "mc_paper_plus_force_split_plus_relative_damping": draws(
        "fedc4321", held_by(
            DIFFERENCES["paper + force_split + relative_damping"]),
        extra=[(UNMATCHED, on(0.02))]),
    "mc_paper_plus_force_split_plus_relative_damping_light": light(UP, UP),
}

# Every value differs from every other of its row, so that one read from
# the wrong key shows.
ROWS = {
    "ramp": [
        # More digits than the cells show, so that a cell with more
        # shows.
        proposed(**UP, ball_speed_max_mps=0.71234,
                 ball_speed_rmse_mps=0.0812, ball_position_rmse_m=0.33349,
                 pitch_mean_rad=0.171, contact_force_mse_n2=41.537,
                 real_time_factor=0.87),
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
         "contact_force_component_mse_n2": 7.12345,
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
    "turn": [proposed(**UP, robot_yaw_rmse_rad=0.0473,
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
    **MC_ROWS,
}
NO_MC_ROWS = {k: v for k, v in ROWS.items() if not k.startswith("mc_")}

RUN = "ballbot run"
MAP_GRID = ("--grid ball.mass=0.3,0.5,1.0,2.0,4.0 "
            "--grid ball.radius=0.4,0.5,0.6,0.8,1.0 --duration 15")
CIRCLE = {kind: f"{RUN} ball_circle --duration 40 --set controller.kind="
          f"{kind}" for kind in ("proposed", "baseline", "paper")}
PAPER_METHOD = "here: the paper's method as published"
PAGE_ORDER = ["paper", "force_mse", "map", "monte_carlo", "ladder", "runs"]


# The synthetic runs once per module; their tables (and the logs they
# load) anew for each test: mutation testing (make mutation) runs against
# a mutant only the tests that called the mutated function, and a
# module-scoped fixture's calls count for the first test alone.
# The ablation row that ran only its first four draws (the report's
# --ablation-draws): its experiment says so.
FEWER_DRAWS = {"mc_proposed_minus_relative_damping": dc.replace(
    known_experiments()["mc_proposed_minus_relative_damping"],
    sample_count=4)}


@pytest.fixture(scope="module")
def module_runs(tmp_path_factory):
    return synthetic_runs(tmp_path_factory.mktemp("report"), ROWS,
                          definitions=FEWER_DRAWS)


@pytest.fixture
def runs(module_runs):
    module_runs._logs.clear()
    return module_runs


@pytest.fixture
def tables(runs):
    return {t.key: t for t in report_tables(runs)}


@pytest.fixture(scope="module")
def runs_without_mc(tmp_path_factory):
    return synthetic_runs(tmp_path_factory.mktemp("report_no_mc"),
                          NO_MC_ROWS)


def test_tables_in_the_pages_order(tables, runs_without_mc):
    """The Monte Carlo's two tables between the map and the runs; none of
    them without its runs."""
    assert list(tables) == PAGE_ORDER
    assert [t.key for t in report_tables(runs_without_mc)] == [
        "paper", "force_mse", "map", "runs"]


def test_no_monte_carlo_tables_without_the_proposed_controllers_draws(
        tmp_path):
    """The differences are from the proposed controller: without its draws
    there is nothing to pair the others with."""
    rows = {**NO_MC_ROWS, **{k: v for k, v in MC_ROWS.items()
                             if not k.startswith("mc_proposed")}}
    keys = [t.key for t in report_tables(synthetic_runs(tmp_path, rows))]
    assert keys == ["paper", "force_mse", "map", "runs"]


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
        "26.24 N²", "7.123 N²", "0–10.00 s", "26.24 N² (0–10.00 s)", "—",
        CIRCLE["proposed"]]
    assert list(cells["baseline"].values())[1:] == [
        "64 N²", "19.5 N²", "0–7.25 s", "64 N² against the proposed "
        "22.67 N² (0–7.25 s)", "0.354", CIRCLE["baseline"]]
    # Its synthetic run has no log: the table says so.
    assert list(cells["the paper's method"].values())[1:] == [
        "no run", "—", "—", "—", "—", CIRCLE["paper"]]
    assert list(cells["baseline + moving support"].values())[1:] == [
        "49 N²", "—", "0–10.00 s", "50.74 N² against the proposed 26.24 N² "
        "(0–10.00 s)", "0.517",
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


# --------------------------------------------------------------------------
# The paired Monte Carlo's tables.

MC_HEADER = [
    "controller", "circle: on the ball (Wilson 95 %)",
    "position RMSE, median of the held draws (m)",
    "Δ on the ball vs proposed (Newcombe, simultaneous level)",
    "its p (exact McNemar, Holm-adjusted)",
    "Δ position RMSE vs proposed, every draw, a fall worst: median of "
    "pairs (sign-test interval)",
    "its p (sign test, Holm-adjusted)",
    "Δ position RMSE vs proposed, draws both held: median of pairs "
    "(sign-test interval)",
    "light balls held 15 s (0.3 / 0.5 kg, R 0.5 m)", "reading", "reproduce"]
(HELD, MEDIAN, D_HELD, P_HELD, D_RANKED, P_RANKED, D_SURVIVORS, LIGHT,
 READING, REPRODUCE) = MC_HEADER[1:]
# The Bonferroni levels of the two tables' intervals: the Monte Carlo
# table compares five rows with the proposed one (paper, baseline, less
# force_split, less relative_damping, plus foot_placement), the ladder
# three.
MC_LEVEL, LADDER_LEVEL = 1 - 0.05 / 5, 1 - 0.05 / 3


def wilson(k, n):
    """The on-the-ball cell: k of n with the Wilson 95 % interval."""
    low, high = wilson_interval(k, n)
    return f"{k}/{n} ({low:.2f}–{high:.2f})"


def signed(value, digits):
    if math.isinf(value):
        return "+∞" if value > 0 else "-∞"
    return f"{value:+.{digits}f}"


def interval(estimate, low, high, digits, unit=""):
    unit = "" if math.isinf(estimate) else unit
    return (f"{signed(estimate, digits)}{unit} ({signed(low, digits)} to "
            f"{signed(high, digits)})")


def held_cell(both, only_proposed, only_this, neither, level):
    """Δ on the ball: Newcombe's interval by bisection (paired_reference),
    this row first."""
    n = both + only_proposed + only_this + neither
    low, high = newcombe_by_bisection(both, only_this, only_proposed,
                                      neither, level)
    return (f"{interval((only_this - only_proposed) / n, low, high, 2)}, "
            f"{only_this} / {only_proposed} discordant of {n}")


def rmse_cells(label, level):
    """(every draw, both held) cells of a row's RMSE differences: b - a on
    the draws both held and a fall (this row's; the proposed controller
    holds every draw) +inf; the median by numpy or of the middle two, the
    interval the order statistics paired_reference.order_statistic_rank
    picks by exact counting."""
    held, ranked = [], []
    for i, d in enumerate(DIFFERENCES[label]):
        if d == "fell":
            ranked.append(math.inf)
        elif d != "error":
            held.append((PROPOSED_RMSE[i] + d) - PROPOSED_RMSE[i])
            ranked.append(held[-1])

    def cell(values, tail):
        x, n = sorted(values), len(values)
        k = order_statistic_rank(n, level)
        low, high = (x[k - 1], x[n - k]) if k else (-math.inf, math.inf)
        middle = x[(n - 1) // 2:n // 2 + 1]
        estimate = (math.inf if math.inf in middle
                    else float(np.median(values)))
        return f"{interval(estimate, low, high, 3, ' m')}, {tail(n)}"
    worse = sum(d > 0 for d in ranked)
    better = sum(d < 0 for d in ranked)
    return (cell(ranked, lambda n: f"{worse} worse / {better} better of "
                 f"{n}"),
            cell(held, lambda n: f"{n} draws") if held else "—, 0 draws")


def p_cell(adjusted, raw):
    return f"{float(adjusted):.2g} (unadjusted {float(raw):.2g})"


def held_median(label, extra=()):
    values = [PROPOSED_RMSE[i] + d for i, d in enumerate(DIFFERENCES[label])
              if d not in ("fell", "error")] + list(extra)
    return f"{np.median(values):.3f}"


F = Fraction
# The exact p-values, unadjusted: McNemar (the discordant pairs) and the
# sign test (worse against better), each twice the smaller binomial tail
# (checked against paired_reference below).  Holm's adjustment by hand:
# sorted ascending, times 5, 4, 3, 2, 1 (the ladder: 3, 2, 1), never
# below an earlier one.
#   McNemar: paper 0 v 11 -> 2/2^11 = 1/1024 (x5 = 5/1024); less
#   force_split 0 v 10 -> 1/512 (x4 = 1/128); plus foot_placement 0 v 3 ->
#   1/4 (x3 = 3/4); baseline and less relative_damping none discordant
#   -> 1.
#   Sign test: less force_split 12 v 0 -> 1/2048 (x5 = 5/2048); paper
#   11 v 0 -> 1/1024 (x4 = 1/256); plus foot_placement 10 v 2 -> 2 (1 +
#   12 + 66) / 4096 = 79/2048 (x3 = 237/2048 = 0.116: unadjusted it is
#   below 0.05, adjusted not); baseline 9 v 3 -> 2 (1 + 12 + 66 + 220) /
#   4096 = 299/2048 (x2); less relative_damping 3 v 1 -> 2 (1 + 4) / 16 =
#   5/8 (x1).
#   The ladder's sign tests: plus ball_task 12 v 0 -> 1/2048 (x3); plus
#   rolling_contact 11 v 0 -> 1/1024 (x2 = 1/512); plus force_split and
#   relative_damping 1 v 11 -> 2 (1 + 12) / 4096 = 13/2048 (x1); its
#   McNemar p all 1 (no discordant pair, or one).
P_VALUES = {
    "paper": ((F(5, 1024), F(1, 1024)), (F(1, 256), F(1, 1024))),
    "baseline": ((1, 1), (F(299, 1024), F(299, 2048))),
    "proposed - force_split": ((F(1, 128), F(1, 512)),
                               (F(5, 2048), F(1, 2048))),
    "proposed - relative_damping": ((1, 1), (F(5, 8), F(5, 8))),
    "proposed + foot_placement": ((F(3, 4), F(1, 4)),
                                  (F(237, 2048), F(79, 2048))),
    "paper + rolling_contact": ((1, 1), (F(1, 512), F(1, 1024))),
    "paper + ball_task": ((1, 1), (F(3, 2048), F(1, 2048))),
    "paper + force_split + relative_damping": ((1, 1),
                                               (F(13, 2048), F(13, 2048))),
}
# Each row's pairs (both held, only the proposed one held, only this one,
# neither) and discordant sign counts (worse, better) behind them.
COUNTS = {
    "paper": ((0, 11, 0, 0), (11, 0)),
    "baseline": ((12, 0, 0, 0), (9, 3)),
    "proposed - force_split": ((2, 10, 0, 0), (12, 0)),
    "proposed - relative_damping": ((4, 0, 0, 0), (3, 1)),
    "proposed + foot_placement": ((9, 3, 0, 0), (10, 2)),
    "paper + rolling_contact": ((11, 0, 0, 0), (11, 0)),
    "paper + ball_task": ((12, 0, 0, 0), (12, 0)),
    "paper + force_split + relative_damping": ((11, 1, 0, 0), (1, 11)),
}


def paired_cells(label, level):
    counts = COUNTS[label][0]
    (held_adjusted, held_raw), (ranked_adjusted, ranked_raw) = P_VALUES[
        label]
    ranked, survivors = rmse_cells(label, level)
    return {D_HELD: held_cell(*counts, level),
            P_HELD: p_cell(held_adjusted, held_raw), D_RANKED: ranked,
            P_RANKED: p_cell(ranked_adjusted, ranked_raw),
            D_SURVIVORS: survivors}


MC_CELLS = {
    "proposed": {HELD: wilson(12, 12), MEDIAN: "0.062", D_HELD: "—",
                 P_HELD: "—", D_RANKED: "—", P_RANKED: "—",
                 D_SURVIVORS: "—", LIGHT: "fell at 1.25 s / held",
                 READING: "—"},
    # The error draw is neither held nor fallen, nor paired.  Every draw
    # a fall: +inf, read as tracking worse.
    "paper": {HELD: wilson(0, 11), MEDIAN: "—",
              **paired_cells("paper", MC_LEVEL),
              D_SURVIVORS: "—, 0 draws", LIGHT: "error / fell at 0.25 s",
              READING: "holds fewer draws; tracks worse"},
    # Every draw held by both: the interval keeps a width; the RMSE
    # differences straddle zero.
    "baseline": {HELD: wilson(12, 12), MEDIAN: held_median("baseline"),
                 **paired_cells("baseline", MC_LEVEL),
                 LIGHT: "fell at 0.50 s / fell at 0.75 s",
                 READING: "no difference shown"},
    "proposed - force_split": {
        HELD: wilson(2, 12), MEDIAN: "0.061",
        **paired_cells("proposed - force_split", MC_LEVEL),
        LIGHT: "fell at 0.40 s / fell at 0.60 s",
        READING: "holds fewer draws; tracks worse"},
    # Four pairs: whatever their p, no reading.
    "proposed - relative_damping": {
        HELD: wilson(4, 4), MEDIAN: "0.059",
        **paired_cells("proposed - relative_damping", MC_LEVEL),
        LIGHT: "held / held", READING: "too few draws to read (4 < 5)"},
    # Its sign test's unadjusted p is below 0.05, Holm's is not.
    "proposed + foot_placement": {
        HELD: wilson(9, 12),
        MEDIAN: held_median("proposed + foot_placement"),
        **paired_cells("proposed + foot_placement", MC_LEVEL),
        LIGHT: "held / fell at 2.00 s", READING: "no difference shown"},
}
LADDER_CELLS = {
    "paper + rolling_contact": {
        HELD: wilson(11, 11), MEDIAN: held_median("paper + rolling_contact"),
        **paired_cells("paper + rolling_contact", LADDER_LEVEL),
        LIGHT: "— / —", READING: "tracks worse"},
    # Shown by its test (Holm 3/2048), smaller than the 5 mm threshold.
    "paper + ball_task": {
        HELD: wilson(12, 12), MEDIAN: held_median("paper + ball_task"),
        **paired_cells("paper + ball_task", LADDER_LEVEL),
        LIGHT: "— / —", READING: "no difference shown"},
    # Its draw the proposed controller did not run counts in its own cells
    # (12/13, the median with 0.02) but is paired with nothing; the fall
    # ranks worst, the eleven others better.
    "paper + force_split + relative_damping": {
        HELD: wilson(12, 13), MEDIAN: held_median(
            "paper + force_split + relative_damping", [0.02]),
        **paired_cells("paper + force_split + relative_damping",
                       LADDER_LEVEL),
        LIGHT: "held / held", READING: "tracks better"},
}
SAMPLES = ("--sample ball.mass=1:4 --sample ball.radius=0.7:1.2 "
           "--sample ball.friction=0.6:1 --sample initial.robot_offset.0="
           "-0.05:0.05 --sample initial.robot_offset.1=-0.05:0.05")


def mc_command(*sets, draws=20):
    # A list value quoted for the shell.
    sets = "".join(f" --set '{s}'" if "[" in s else f" --set {s}"
                   for s in sets)
    return (f"ballbot sweep ball_circle{sets} {SAMPLES} --runs {draws} "
            f"--seed 1 --duration 20; ballbot sweep ball_hold{sets} --grid "
            "ball.mass=0.3,0.5 --grid ball.radius=0.5 --duration 15")


MC_COMMANDS = {
    "proposed": mc_command("controller.kind=proposed"),
    "paper": mc_command("controller.kind=paper"),
    "baseline": mc_command("controller.kind=baseline"),
    "proposed + foot_placement": mc_command(
        "controller.kind=proposed", "controller.add=[foot_placement]"),
    "proposed - force_split": mc_command(
        "controller.kind=proposed", "controller.ablate=[force_split]"),
    "proposed - relative_damping": mc_command(
        "controller.kind=proposed", "controller.ablate=[relative_damping]",
        draws=4),
    "paper + rolling_contact": mc_command(
        "controller.kind=paper", "controller.add=[rolling_contact]"),
    "paper + ball_task": mc_command(
        "controller.kind=paper", "controller.add=[ball_task]"),
    "paper + force_split + relative_damping": mc_command(
        "controller.kind=paper",
        "controller.add=[force_split,relative_damping]"),
}


def test_expected_cells_rest_on_the_known_figures():
    """The test's own figures: the Wilson interval of 12/12 and 9/12 as
    tabulated; each hand-worked p against exact binomial counting and
    Holm's step-down; the counts against the fixture; and the interval
    of a table whose pairs all agree is not of zero width."""
    assert wilson(12, 12) == "12/12 (0.76–1.00)"
    assert wilson(9, 12) == "9/12 (0.47–0.91)"
    for tables, labels in (
            (5, ["paper", "baseline", "proposed - force_split",
                 "proposed - relative_damping",
                 "proposed + foot_placement"]),
            (3, ["paper + rolling_contact", "paper + ball_task",
                 "paper + force_split + relative_damping"])):
        for column in (0, 1):
            raw = [P_VALUES[label][column][1] for label in labels]
            for label in labels:
                counts, signs = COUNTS[label]
                discordant = (counts[2], counts[1]) if column == 0 else signs
                assert P_VALUES[label][column][1] == two_sided_binomial_p(
                    *discordant), label
            for alpha in (0.001, 0.005, 0.01, 0.05, 0.2):
                rejected = {labels[i] for i in holm_rejected(raw, alpha)}
                assert rejected == {label for label in labels
                                    if P_VALUES[label][column][0] <= alpha}
    for label, ((both, only_a, only_b, neither), (worse, better)) in (
            COUNTS.items()):
        outcomes = DIFFERENCES[label][:12]
        assert both == sum(d not in ("fell", "error") for d in outcomes)
        assert only_a == outcomes.count("fell") and only_b == neither == 0
        assert worse == outcomes.count("fell") + sum(
            d > 0 for d in outcomes if d not in ("fell", "error"))
    assert MC_CELLS["baseline"][D_HELD].startswith("+0.00 (-0.")
    width = 1 - 12 / (12 + z_of(MC_LEVEL)**2)
    assert MC_CELLS["baseline"][D_HELD] == (
        f"+0.00 (-{width:.2f} to +{width:.2f}), 0 / 0 discordant of 12")
    assert width > 0.3


def test_monte_carlo_table_cell_by_cell(tables):
    """The controllers (in CONTROLLERS' order), then the proposed one less
    or plus each part that ran (in mc_variants' order): held k/n with its
    Wilson interval, the median RMSE of the held draws, the paired
    differences from the proposed controller with their intervals at the
    table's simultaneous level and Holm-adjusted p, the light balls and
    what the adjusted figures show."""
    mc = tables["monte_carlo"]
    assert mc.title == ("Paired Monte Carlo: the three controllers and the "
                        "proposed one less or plus one part")
    assert mc.header == MC_HEADER
    cells = table_cells(mc)
    assert list(cells) == list(MC_CELLS)
    for label, expected in MC_CELLS.items():
        assert {k: cells[label][k] for k in expected} == expected, label
        assert cells[label][REPRODUCE] == MC_COMMANDS[label], label
    assert mc.note.startswith("20 draws (seed 1): ball 1–4 kg, R 0.7–1.2 m")


@pytest.mark.parametrize("key, m, level", [("monte_carlo", 5, "99 %"),
                                           ("ladder", 3, "98.33 %")])
def test_monte_carlo_notes_say_each_columns_method_and_level(tables, key,
                                                             m, level):
    note = tables[key].note
    for method in ("Wilson score 95 %", "Newcombe's interval for paired "
                   "proportions (1998, method 10", "exact McNemar test",
                   "a fall ranked worse than any RMSE", "exact sign test",
                   "Holm-adjusted (step-down)",
                   "the practical threshold fixed before the runs: 0.15 "
                   "of the draws held, 5 mm of position RMSE",
                   "at least 5 pairs"):
        assert method in note, method
    assert (f"m = {m} compared rows: each at the Bonferroni level 1 − "
            f"0.05/m = {level}") in note


def test_ladder_table_holds_the_papers_method_plus_our_additions(tables):
    """Only the `paper + ...` rows, in mc_variants' order (each addition,
    then the fewest with which it holds), against the proposed
    controller as the Monte Carlo table is."""
    ladder = tables["ladder"]
    assert ladder.title == ("The ladder: the paper's method plus our "
                            "additions, on the same draws")
    assert ladder.header == MC_HEADER
    cells = table_cells(ladder)
    assert list(cells) == list(LADDER_CELLS)
    for label, expected in LADDER_CELLS.items():
        assert {k: cells[label][k] for k in expected} == expected, label
        assert cells[label][REPRODUCE] == MC_COMMANDS[label], label


def _by_row_order(rows_a, rows_b, keys):
    return [(a, b) for a, b in zip(rows_a, rows_b)
            if a["status"] == "ok" and b["status"] == "ok"]


def _by_case_id(rows_a, rows_b, keys):
    by_case = {b["case"]: b for b in rows_b if b["status"] == "ok"}
    return [(a, by_case[a["case"]]) for a in rows_a
            if a["status"] == "ok" and a["case"] in by_case]


@pytest.mark.parametrize("wrong", [_by_row_order, _by_case_id])
def test_draws_paired_by_row_order_or_case_id_would_show(runs, monkeypatch,
                                                         wrong):
    """The fixture tells pairing by the sampled values from pairing by
    position or by case id (the shuffled ablation's row changes), so that
    the cell-by-cell test above catches either."""
    monkeypatch.setattr(paired_module, "paired", wrong)
    tables = {t.key: t for t in report_tables(runs)}
    row = table_cells(tables["monte_carlo"])["proposed + foot_placement"]
    expected = MC_CELLS["proposed + foot_placement"]
    assert row[D_RANKED] != expected[D_RANKED]
    assert row[D_SURVIVORS] != expected[D_SURVIVORS]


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
        "ramp", "controller.kind=proposed", "on the ball", "0.333", "41.54",
        "0.712", "0.87", "runs/ramp/cases/000-synthetic/"]
    assert by_folder["runs/map/cases/005-synthetic/"] == [
        "map", "controller.kind=proposed, ball.mass=0.3, ball.radius=0.6",
        "error", "—", "—", "—", "—", "runs/map/cases/005-synthetic/"]
    # A sampled case: its values are the sample's keys (MC_RANGES').
    folder = "runs/mc_proposed_plus_foot_placement/cases/000-5a6b7c8d/"
    assert by_folder[folder] == [
        "mc_proposed_plus_foot_placement",
        "ball.mass=1.75, ball.radius=1.0, ball.friction=0.8, "
        "initial.robot_offset.0=-0.02, initial.robot_offset.1=-0.01",
        "fell at 5.00 s", "0.95", "—", "—", "—", folder]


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
    header and cells (the Monte Carlo's: see the next test)."""
    page, shown = _page_tables(tables, runs)
    keys = [k for k in PAGE_ORDER if k not in ("monte_carlo", "ladder")]
    assert [t for t in shown if t not in (
        tables["monte_carlo"].title, tables["ladder"].title)] == [
        tables[k].title for k in keys]
    for key in keys:
        table = tables[key]
        assert shown[table.title] == [table.header, *table.rows], key
    assert page.index("Figures") < page.index(tables["force_mse"].title)
    assert "64 N² against the proposed 22.67 N² (0–7.25 s)" in page
    assert "4 of 7" in page


def test_page_holds_the_monte_carlo_tables_between_the_map_and_the_runs(
        tables, runs):
    page, shown = _page_tables(tables, runs)
    assert list(shown) == [tables[k].title for k in PAGE_ORDER]
    for key in ("monte_carlo", "ladder"):
        table = tables[key]
        assert shown[table.title] == [table.header, *table.rows], key
    assert html.escape(tables["monte_carlo"].note) in page


def test_page_without_the_monte_carlo(runs_without_mc):
    tables = {t.key: t for t in report_tables(runs_without_mc)}
    _, shown = _page_tables(tables, runs_without_mc)
    assert list(shown) == [tables[k].title for k in (
        "paper", "force_mse", "map", "runs")]


def test_results_markdown_holds_every_table_but_the_runs(tables):
    markdown = results_markdown(list(tables.values()), META, [])
    for key in ("paper", "force_mse", "map", "monte_carlo", "ladder"):
        assert f"**{tables[key].title}**" in markdown, key
    assert f"**{tables['runs'].title}**" not in markdown
    assert markdown.index(tables["map"].title) < markdown.index(
        tables["monte_carlo"].title) < markdown.index(tables["ladder"].title)
    assert "| baseline | 2 kg / 0.4 m | 2 of 4 |" in markdown
    row = MC_CELLS["proposed + foot_placement"]
    assert ("| proposed + foot_placement | " + " | ".join(
        row[column] for column in MC_HEADER[1:-1])
        + " | `ballbot sweep ball_circle") in markdown
    assert ("| proposed + foot_placement | 9/12 (0.47–0.91) | 0.080 | "
            "-0.25 (-0.61 to +0.15), 0 / 3 discordant of 12 | 0.75 "
            "(unadjusted 0.25) | +0.016 m (-0.003 to +∞), 10 worse / 2 "
            "better of 12 | 0.12 (unadjusted 0.039) | +0.011 m (-0.008 to "
            "+0.026), 9 draws | held / fell at 2.00 s | no difference shown "
            "| `ballbot sweep ball_circle") in markdown


def test_synthetic_rows_refuse_keys_that_are_neither_swept_nor_summary(
        tmp_path):
    """A misspelt key in a fixture fails rather than leaving its cell
    empty; swept keys other than a grid's can be declared, and a sampled
    experiment's are its ranges' keys without being declared."""
    with pytest.raises(KeyError, match="ball_position_rmse"):
        synthetic_runs(tmp_path / "a", {"line": [{"ball_position_rmse": 1}]})
    runs = synthetic_runs(tmp_path / "b", {"line": [{"seed": 3, **UP}]},
                          keys={"line": ["seed"]})
    assert runs.row("line", seed=3)["case"] == "000-synthetic"
    assert runs.row("line", seed=3)["on_ball"] is True
    runs = synthetic_runs(tmp_path / "c", {"mc_proposed": [
        {**DRAWS[1], **UP}]})
    sweep = runs.results["mc_proposed"].sweep
    assert sweep.keys == list(MC_RANGES)
    assert sweep.definition["mode"] == "sample"
    assert runs.row("mc_proposed", **{"ball.mass": 3.5})["ball.radius"] == 1.1
    with pytest.raises(KeyError, match=r"\['ball\.mas'\]"):
        synthetic_runs(tmp_path / "d", {"mc_proposed_light": [
            {"ball.mas": 0.3, "ball.radius": 0.5}]})


def test_reading_takes_each_threshold_and_the_adjusted_p():
    """The held difference against 0.15 and the RMSE against 5 mm (not
    the other's), each on its Holm-adjusted p, and no reading on fewer
    than 5 pairs whatever the figures."""
    counts = HeldCounts(2, 10, 8, 0)
    held = HeldDifference(-0.1, -0.3, 0.1, 0.001, counts)
    rmse = RmseDifference(0.004, 0.001, 0.006, 0.001, 20, 15, 5)
    assert _reading(held, 0.001, rmse, 0.001) == "no difference shown"
    bigger = held._replace(estimate=0.2)
    assert _reading(bigger, 0.001, rmse, 0.001) == "holds more draws"
    assert _reading(bigger._replace(estimate=-0.2), 0.001, rmse,
                    0.001) == "holds fewer draws"
    assert _reading(bigger, 0.06, rmse, 0.001) == "no difference shown"
    worse = rmse._replace(estimate=0.006)
    assert _reading(held, 0.001, worse, 0.001) == "tracks worse"
    assert _reading(held, 0.001, worse._replace(estimate=-0.006),
                    0.001) == "tracks better"
    assert _reading(bigger, 0.001, worse, 0.04) == (
        "holds more draws; tracks worse")
    assert _reading(held, 0.001, worse, 0.06) == "no difference shown"
    # Exactly MIN_PAIRS pairs: read as any other.
    five = HeldDifference(-0.2, -0.6, 0.3, 0.5, HeldCounts(3, 1, 0, 1))
    assert _reading(five, 0.5, worse._replace(n=5), 0.5) == (
        "no difference shown")
    few = HeldCounts(1, 3, 0, 0)
    assert _reading(HeldDifference(-0.75, -1, 0.1, 0.0001, few), 0.0001,
                    worse._replace(n=4), 0.0001) == (
        "too few draws to read (4 < 5)")


def yoga(kind, radius, pressure, outcome):
    return {"controller.kind": kind, "ball.radius": radius,
            "ball.pressure": pressure, **outcome}


# The inflated ball's map: the proposed controller holds 0.45 m at
# 1200 Pa, 0.3 and 0.325 m at 1600 Pa (0.28 m falls there) and 0.28 m at
# 2400 Pa (0.3 m ended in an error); the baseline only 0.375 m at 2400
# Pa; the paper's method (between them in CONTROLLERS) did not run.
YOGA_ROWS = [
    yoga("proposed", 0.45, 1200.0, UP), yoga("proposed", 0.325, 1600.0, UP),
    yoga("proposed", 0.3, 1600.0, UP),
    yoga("proposed", 0.28, 1600.0, fell(3.5)),
    yoga("proposed", 0.28, 2400.0, UP),
    yoga("proposed", 0.3, 2400.0, ERROR),
    yoga("baseline", 0.45, 1200.0, fell(0.8)),
    yoga("baseline", 0.3, 1600.0, fell(1.1)),
    yoga("baseline", 0.375, 2400.0, UP),
]


def test_yoga_map_table(tmp_path):
    """After the stabilization map: per controller that ran, the smallest
    radius held at each pressure (not the largest, not one that fell or
    ended in an error), the cells held, the command."""
    runs = synthetic_runs(tmp_path, {**NO_MC_ROWS, "yoga_map": YOGA_ROWS})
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
        ["baseline", "none held", "none held", "0.375 m", "1 of 3",
         f"ballbot sweep yoga_ball_hold --set controller.kind=baseline "
         f"{grid}"]]
    assert table.note == (
        "yoga_ball_hold's ball (ball.kind: inflated, thin shell, friction "
        "0.9) at each radius and pressure; the contact's stiffness and sag "
        "follow from them (docs/model.md, \"The inflated ball\").")


def test_notes_and_titles_as_written(tables):
    """The Monte Carlo table's note word for word (m = 5, 99 %), the
    contact-force table's title and note, the paper table's title."""
    assert tables["monte_carlo"].note == (
        "20 draws (seed 1): ball 1–4 kg, R 0.7–1.2 m, μ 0.6–1.0, the robot "
        "offset ±5 cm in x and y; the circle (r 0.7 m, 0.3 m/s) for 20 s. "
        "Every row meets the same draws (a row run on fewer, see its k/n, "
        "meets the first of them, and its paired figures use those). On "
        "the ball: k of n with the Wilson score 95 % interval of that row "
        "alone. Δ on the ball: this row's share of draws held less the "
        "proposed one's on the same draws, with Newcombe's interval for "
        "paired proportions (1998, method 10: Wilson score intervals "
        "combined with the pairs' correlation; it keeps its width when "
        "every pair agrees) and the discordant pairs (held by this row "
        "only / by the proposed one only); its p: the exact McNemar test "
        "(the discordant pairs binomial with p 1/2). Δ position RMSE, "
        "every draw: the median over the pairs of this row's RMSE less the "
        "proposed one's, a fall ranked worse than any RMSE (+∞ when only "
        "this row fell, -∞ when only the proposed one did) and two falls a "
        "tie; its p: the exact sign test, its interval the sign test's "
        "(order statistics, unbounded when the pairs are too few for the "
        "level). Δ position RMSE, draws both held: the same median and "
        "interval over the draws both held, and how many (shown, never "
        "read: it leaves the falls out). The intervals of this table are "
        "simultaneous over its m = 5 compared rows: each at the Bonferroni "
        "level 1 − 0.05/m = 99 %. The p-values are Holm-adjusted "
        "(step-down) over the same m rows, each column on its own, beside "
        "the unadjusted p. A reading (\"holds more/fewer draws\", \"tracks "
        "better/worse\") needs the Holm-adjusted p at most 0.05, at least 5 "
        "pairs and a difference at least the practical threshold fixed "
        "before the runs: 0.15 of the draws held, 5 mm of position RMSE; "
        "otherwise \"no difference shown\" (or too few draws). The light "
        "balls are one run each: shown, not read.")
    assert tables["ladder"].note == tables["monte_carlo"].note.replace(
        "m = 5", "m = 3").replace("= 99 %", "= 98.33 %")
    force = tables["force_mse"]
    assert force.title == (
        "Contact-force MSE on the circle (simulated force against the "
        "WBIC command, stance feet, all four legs)")
    assert force.note == (
        "A run that falls covers only the seconds before its fall; the "
        "ratio compares both controllers over the same seconds. The first "
        "MSE (summary contact_force_mse_n2) is the mean over scheduled-"
        "stance samples of the squared vector error; the paper's reading "
        "(contact_force_component_mse_n2) is the mean over every sample, "
        "each component and all four legs (a swing leg's zero command "
        "against its zero force counts), the paper's \"between the real "
        "contact force and the WBIC command among four legs\".")
    assert tables["paper"].title == "The paper's results and this project's"
    assert tables["runs"].title == "Every run"


def reversed_rows(rows):
    return {name: list(reversed(r)) for name, r in rows.items()}


def test_tables_do_not_depend_on_the_rows_order(tables, tmp_path):
    """Every experiment's rows in reverse order (the proposed controller's
    no longer first): the paper, contact-force and map tables are the
    same, each cell read from its own controller's row."""
    other = {t.key: t for t in report_tables(synthetic_runs(
        tmp_path, reversed_rows(NO_MC_ROWS)))}
    for key in ("paper", "force_mse", "map"):
        assert other[key].rows == tables[key].rows, key


def test_paper_table_of_missing_and_failed_runs(tmp_path):
    """Runs that ended in an error or did not run read "error" / "no
    run" (not a figure); a ratio without the baseline's log reads "—"; a
    lean run that fell says so."""
    rows = dict(NO_MC_ROWS)
    rows["ramp"] = [ROWS["ramp"][0], ROWS["ramp"][1], paper(**ERROR)]
    rows["circle"] = [ROWS["circle"][0],
                      {k: v for k, v in ROWS["circle"][1].items()
                       if k != "log"}, paper(**ERROR)]
    rows["line"] = [ROWS["line"][0], paper(**ERROR)]
    rows["turn"] = [ROWS["turn"][0], paper(**ERROR)]
    rows["circle_trunk_lean"] = [{**fell(6.5), "pitch_mean_rad": -0.0449,
                                  "roll_mean_rad": -0.152}]
    cells = table_cells({t.key: t for t in report_tables(
        synthetic_runs(tmp_path, rows))}["paper"])
    ramp, mse, ratio, _, paths, gaits, pitch = (
        cells[label] for label in PAPER_LABELS)
    assert ramp[PAPER_METHOD] == "error"
    assert mse[PAPER_METHOD] == "error"
    assert ratio["here: proposed"] == "—"
    assert paths[PAPER_METHOD] == (
        "line: error; sinusoid: on the ball, position RMSE 0.34 m; "
        "circle: error; turn: error")
    assert gaits[PAPER_METHOD] == ("trot: error (circle); bound: fell at "
                                   "1.75 s; pronk: error")
    assert pitch["here: proposed"].endswith(
        "by the trunk's tilt (trunk): pitch -0.045 rad, roll -0.15 rad "
        "(fell at 6.50 s)")
    rows["circle_trunk_lean"] = [ERROR]
    cells = table_cells({t.key: t for t in report_tables(
        synthetic_runs(tmp_path / "error", rows))}["paper"])
    assert cells[PAPER_LABELS[-1]]["here: proposed"].endswith(
        "; by the trunk's tilt (trunk): error")


def test_force_window_follows_a_shorter_circle(tmp_path):
    """Circles of 6 s: each MSE over 0-6 s.  The proposed log's first 25
    samples (t <= 6 s): 20 at 16 N^2 and 5 at 36, (320 + 180) / 25 = 20
    N^2; the baseline's 64 N^2; the ratio 20 / 64 = 0.3125."""
    runs = synthetic_runs(tmp_path, NO_MC_ROWS, durations={"circle": 6.0})
    tables = {t.key: t for t in report_tables(runs)}
    force = table_cells(tables["force_mse"])
    assert force["proposed"]["its window"] == "0–6.00 s"
    assert force["proposed"][
        "MSE over the window shared with the proposed run"] == (
        "20 N² (0–6.00 s)")
    assert force["baseline"][
        "MSE over the window shared with the proposed run"] == (
        "64 N² against the proposed 20 N² (0–6.00 s)")
    assert force["baseline"]["proposed / this (same window)"] == "0.312"
    assert table_cells(tables["paper"])[
        "contact-force MSE vs the WBIC command, first 6 s, 4 legs "
        "(circle)"]["reproduce"] == (
        "ballbot run ball_circle --duration 6 --set controller.kind=proposed")


def test_cell_texts_at_their_edges(runs):
    """Off the ball a run that stayed up is "up"; one draw is "1 draw";
    no row is "no run"; an experiment the report did not run has no
    duration; signed infinities."""
    from drake_ballbot.experiments.report_tables import (
        _held_text,
        _signed,
        _survivors_text,
        _up,
    )
    assert _up({"status": "ok", "on_ball": None, "fell": False}) == "up"
    assert _up({"status": "ok", "on_ball": True}) == "on the ball"
    assert _up(None) == "no run"
    assert _held_text([]) == "no run"
    assert _survivors_text(RmseDifference(0.0123, -math.inf, math.inf,
                                          1.0, 1, 1, 0)) == (
        "+0.012 m (-∞ to +∞), 1 draw")
    assert (_signed(math.inf), _signed(-math.inf), _signed(None),
            _signed(0.5)) == ("+∞", "-∞", "—", "+0.50")
    assert runs.duration("not_an_experiment") is None
    assert runs.duration("circle") == 40
    # A row paired with nothing.
    from drake_ballbot.experiments.paired import (
        on_ball_difference,
        ranked_rmse_difference,
    )
    from drake_ballbot.experiments.report_tables import (
        _held_difference_text,
        _interval_text,
        _p_text,
        _ranked_text,
    )
    assert _held_difference_text(on_ball_difference([])) == "—, 0 draws"
    assert _ranked_text(ranked_rmse_difference([])) == "—, 0 draws"
    assert _interval_text(None, None, None) == "—"
    assert _p_text(None, None) == "—"


LOG_ROWS = {**NO_MC_ROWS, "circle": [
    {k: v for k, v in ROWS["circle"][0].items() if k != "log"},
    ROWS["circle"][1],
    # The paper's method with a log: 25 N^2 throughout.
    paper(**fell(15.5), contact_force_mse_n2=71.5,
          log=force_log(lambda k: [5.0, 0.0, 0.0]))],
    # No error at all in the shared window: no ratio (not a division by
    # zero).
    "circle_baseline_moving_support": [
        {**UP, "contact_force_mse_n2": 0.0,
         "log": force_log(lambda k: [0.0, 0.0, 0.0])}]}


def test_force_table_without_the_proposed_log(tmp_path):
    """Without the proposed run's log nothing is shared: each run's own
    figures, "—" for the rest."""
    force = table_cells({t.key: t for t in report_tables(synthetic_runs(
        tmp_path, LOG_ROWS))}["force_mse"])
    assert list(force["proposed"].values())[1:-1] == [
        "no run", "—", "—", "—", "—"]
    assert list(force["baseline"].values())[1:-1] == [
        "64 N²", "19.5 N²", "0–7.25 s", "—", "—"]
    assert list(force["the paper's method"].values())[1:-1] == [
        "71.5 N²", "—", "0–10.00 s", "—", "—"]


def test_force_table_reads_each_controllers_log(tmp_path):
    """With the proposed log back: the paper's method over its own log
    (25 N^2 against the proposed 26.24 N^2 over 10 s, ratio 1.05); a run
    with no error in the shared window has no ratio."""
    rows = {**LOG_ROWS, "circle": [ROWS["circle"][0],
                                   *LOG_ROWS["circle"][1:]]}
    force = table_cells({t.key: t for t in report_tables(synthetic_runs(
        tmp_path, rows))}["force_mse"])
    shared = "MSE over the window shared with the proposed run"
    ratio = "proposed / this (same window)"
    assert force["the paper's method"][shared] == (
        "25 N² against the proposed 26.24 N² (0–10.00 s)")
    assert force["the paper's method"][ratio] == "1.05"
    assert force["baseline + moving support"][shared] == (
        "0 N² against the proposed 26.24 N² (0–10.00 s)")
    assert force["baseline + moving support"][ratio] == "—"
