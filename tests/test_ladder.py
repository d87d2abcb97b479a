"""The ladder (experiments/ladder.py) and its tables
(experiments/ladder_tables.py): its rows, the draws they share, the
greedy path's logic on made-up outcomes, and the tables read from a
synthetic ladder folder (synthetic_ladder.py) cell by cell: each row
paired with its reference by the draw's index (not by row order, not by
case id), a refused draw taken from the row without the part, errors and
a row of fewer draws, against figures computed here another way
(paired_reference.py); the Holm adjustment and the simultaneous level;
each note's methods; the greedy path and the weight tables; the tables'
order."""

import dataclasses as dc
from fractions import Fraction
import json
import math
from pathlib import Path
import re
import statistics
import sys

import pytest

from drake_ballbot.experiments import ladder
from drake_ballbot.experiments import ladder_tables
from drake_ballbot.experiments import paired as paired_module
from drake_ballbot.experiments.paired import (
    HeldCounts,
    HeldDifference,
    RmseDifference,
)
from drake_ballbot.experiments.sweep_results import (
    case_row,
    write_results_csv,
)

from paired_reference import (
    holm_rejected,
    newcombe_by_bisection,
    order_statistic_rank,
    two_sided_binomial_p,
    wilson_by_bisection,
)
import synthetic_ladder as sl


def test_rows_name_what_they_switch():
    row = ladder.paper_plus(["ball_task"])
    assert row.add == ("rolling_contact", "ball_task")   # what it needs
    assert row.overrides == ("controller.kind=paper",
                             "controller.add=[rolling_contact,ball_task]")
    assert row.label == "paper + rolling_contact + ball_task"
    minus = ladder.ours_minus("equivalent_mass")
    assert minus.ablate == ("equivalent_mass", "force_split", "ball_bias")
    assert minus.label == ("proposed - equivalent_mass - force_split - "
                           "ball_bias")
    assert ladder.weight_row("baseline", 0.0).overrides == (
        "controller.kind=baseline",)
    weighted = ladder.weight_row("paper", 3e-4)
    assert "controller.mpc.horizontal_force_weight=0.0003" in \
        weighted.overrides
    assert "controller.add=[horizontal_force_weight]" in weighted.overrides


def test_every_row_meets_the_same_draws():
    sets = ladder.draw_sets()
    assert sets["hold"].cases == sets["circle"].cases
    assert len(sets["circle"].cases) == ladder.CIRCLE_DRAWS
    light = sets["light"].cases
    assert len(light) == ladder.LIGHT_DRAWS * len(ladder.LIGHT_MASSES)
    assert {c["ball.mass"] for c in light} == set(ladder.LIGHT_MASSES)
    radii = [c["ball.radius"] for c in light]
    assert min(radii) >= 0.45 and max(radii) <= 0.55
    assert ladder.draw_sets()["circle"].cases == sets["circle"].cases


def test_a_part_that_cannot_act_on_a_set_shares_the_row_it_equals():
    sets = ladder.draw_sets()
    row = ladder.paper_plus(["lean_feedforward"])
    assert ladder.effective(row, sets["circle"]) == row
    # A hold never accelerates: the row is the paper's method there.
    assert ladder.effective(row, sets["hold"]).label == "paper"
    minus = ladder.ours_minus("acceleration_feedforward")
    assert ladder.effective(minus, sets["light"]).label == "proposed"


def _draw(held, rmse=0.05, fall=3.0):
    return {"status": "ok", "on_ball": held, "fell": not held,
            "fall_time_s": None if held else fall, "sim_time_s": 20.0,
            "ball_position_rmse_m": rmse if held else None}


@dc.dataclass
class _Swept:
    rows: list
    output: Path


def test_the_greedy_path_takes_the_best_candidate_until_a_row_holds(
        monkeypatch, tmp_path):
    # Made-up outcomes: the paper falls everywhere; adding
    # relative_damping holds half; adding force_split on top holds all.
    def outcome(label, n):
        if "relative_damping" in label and "force_split" in label:
            return [_draw(True) for _ in range(n)]
        if "relative_damping" in label:
            return [_draw(i % 2 == 0) for i in range(n)]
        if "force_split" in label:
            return [_draw(False, fall=5.0) for _ in range(n)]
        return [_draw(False) for _ in range(n)]

    judged = []

    def fake_run_rows(rows, sets, output, workers=None):
        judged.append([len(s.cases) for s in sets])
        return {r.label: {s.name: _Swept(outcome(r.label, len(s.cases)),
                                         Path(output) / r.slug / s.name)
                          for s in sets} for r in rows}

    monkeypatch.setattr(ladder, "run_rows", fake_run_rows)
    path = ladder.greedy(tmp_path, log=lambda *_: None)
    assert [label for label, _, _ in path] == [
        "paper", "paper + relative_damping",
        "paper + relative_damping + force_split"]
    # Candidates on the first CANDIDATE_DRAWS draws, steps on all.
    full = [len(s.cases) for s in ladder.draw_sets().values()]
    few = [min(n, ladder.CANDIDATE_DRAWS) for n in full]
    assert judged == [full, few, full, few, full]
    scores = path[1][2]
    assert scores["relative_damping"][0] > scores["force_split"][0]
    # A later fall beats an earlier one when no draw is held.
    assert scores["force_split"][1] > scores["surface_raibert"][1]


# --------------------------------------------------------------------------
# The tables (ladder_tables.py) on a synthetic ladder folder
# (synthetic_ladder.py): results.csv files as a sweep writes them, one row's
# circle shuffled, every row's case ids hashed on their own, a refused
# draw, an error, a row that ran fewer draws and one with no run at all.
# Each expected cell is computed here from the outcomes, by other means
# than paired.py's (paired_reference.py), and each hand-worked p-value and
# Holm adjustment is checked against exact counting below.

COMPARE_HEADER = [
    "row", "hold 10 s held (Wilson 95 %)", "circle 20 s held",
    "light balls 15 s held",
    "circle position RMSE, median of the held draws (m)",
    "Δ held vs the reference, every set (Newcombe, simultaneous level)",
    "its p (exact McNemar, Holm-adjusted)",
    "Δ circle position RMSE, every draw, a fall worst: median of pairs "
    "(sign-test interval)",
    "its p (sign test, Holm-adjusted)",
    "Δ circle position RMSE, draws both held (sign-test interval)",
    "reading", "overrides"]
(HOLD, CIRCLE, LIGHT, MEDIAN, D_HELD, P_HELD, D_RANKED, P_RANKED,
 D_SURVIVORS, READING, OVERRIDES) = COMPARE_HEADER[1:]
SETS = ("hold", "circle", "light")
# The rows each table compares with its reference (pairs in at least one
# set): four against the paper's method, two against the proposed
# controller (G has no pair).  Their Bonferroni levels:
PAPER_PLUS_M, OURS_MINUS_M = 4, 2
LEVELS = {"paper_plus": 1 - 0.05 / PAPER_PLUS_M,
          "ours_minus": 1 - 0.05 / OURS_MINUS_M}
REFERENCE = {"paper_plus": sl.PAPER, "ours_minus": sl.PROPOSED}
STAGE_OF = {**dict.fromkeys(sl.PAPER_PLUS[1:], "paper_plus"),
            **dict.fromkeys(sl.OURS_MINUS[1:], "ours_minus")}
# The rows as the ladder makes them (their labels and --set overrides).
ROWS = {sl.PAPER: ladder.paper_plus([]),
        sl.A: ladder.paper_plus(["rolling_contact"]),
        sl.B: ladder.paper_plus(["ball_task"]),
        sl.C: ladder.paper_plus(["relative_damping"]),
        sl.D: ladder.paper_plus(["surface_raibert"]),
        sl.PROPOSED: ladder.Row("proposed"),
        sl.E: ladder.ours_minus("force_split"),
        sl.F: ladder.ours_minus("relative_damping"),
        sl.G: ladder.ours_minus("equivalent_mass")}

F_ = Fraction
# Each row's pairs, every set pooled (both held, only the reference held,
# only this row held, neither), and its circle's ranked signs (worse,
# better; the rest ties), counted by hand from synthetic_ladder.OUTCOMES
# (and recounted below).
PAIRS = {sl.A: ((18, 0, 11, 1), (1, 11)),
         sl.B: ((17, 1, 6, 6), (8, 1)),
         sl.C: ((6, 1, 2, 1), (2, 2)),
         sl.D: ((3, 14, 3, 8), (8, 0)),
         sl.E: ((23, 5, 0, 2), (12, 0)),
         sl.F: ((3, 1, 0, 0), (3, 1)),
         sl.G: ((0, 0, 0, 0), (0, 0))}
# (Holm-adjusted, raw) p of the held column and of the ranked RMSE: the
# raw ones twice the smaller binomial tail (McNemar: only this row held
# against only the reference; the sign test: worse against better).
# Holm by hand, ascending, times m, m - 1, ..., never below an earlier:
#   paper_plus held: A 1/1024 x4 = 1/256; D 417/32768 x3 = 1251/32768
#   (0.038); B 1/8 x2 = 1/4; C 1.
#   paper_plus ranked: A 13/2048 x4 = 13/512; D 1/128 x3 = 3/128, below
#   A's, so 13/512 too; B 5/128 x2 = 5/64 (unadjusted below 0.05,
#   adjusted not); C 1.
#   ours_minus held: E 1/16 x2 = 1/8; F 1.  Ranked: E 1/2048 x2 = 1/1024;
#   F 5/8.  G: no test.
P_VALUES = {
    sl.A: ((F_(1, 256), F_(1, 1024)), (F_(13, 512), F_(13, 2048))),
    sl.B: ((F_(1, 4), F_(1, 8)), (F_(5, 64), F_(5, 128))),
    sl.C: ((1, 1), (1, 1)),
    sl.D: ((F_(1251, 32768), F_(417, 32768)), (F_(13, 512), F_(1, 128))),
    sl.E: ((F_(1, 8), F_(1, 16)), (F_(1, 1024), F_(1, 2048))),
    sl.F: ((1, 1), (F_(5, 8), F_(5, 8))),
}
READINGS = {
    # Both shown: Holm's p, the pairs and the thresholds.
    sl.A: "holds more draws; tracks better",
    # Its sign test's p is below 0.05 unadjusted, not after Holm's, with
    # a median over the 5 mm threshold.
    sl.B: "no difference shown",
    sl.C: "no difference shown",
    # The held difference is shown only after Holm's adjustment (0.038);
    # the median of the ranked differences is a fall: +inf.
    sl.D: "holds fewer draws; tracks worse",
    # Shown by its test (1/1024), under the 5 mm threshold.
    sl.E: "no difference shown",
    sl.F: "too few draws to read (4 < 5)",
    sl.G: "too few draws to read (0 < 5)",
}


def effective(label):
    """{set: [outcome]} of a row as the tables read it: a refused draw is
    the row without the part's."""
    out = {}
    for name, draws in sl.OUTCOMES[label].items():
        out[name] = [sl.OUTCOMES[sl.WITHOUT_THE_PART[label]][name][i]
                     if d == sl.REFUSED else d for i, d in enumerate(draws)]
    return out


def outcome_pairs(reference, label, sets=SETS):
    """[(reference outcome, row outcome)] of the draws both ran, by draw
    index, an error paired with nothing."""
    ref, row = effective(reference), effective(label)
    return [(a, b) for name in sets if name in ref and name in row
            for a, b in zip(ref[name], row[name])
            if sl.ERROR not in (a, b)]


def wilson(k, n):
    low, high = wilson_by_bisection(k, n, 0.95)
    return f"{k}/{n} ({low:.2f}–{high:.2f})"


def signed(value, digits):
    if math.isinf(value):
        return "+∞" if value > 0 else "-∞"
    return f"{value:+.{digits}f}"


def interval(estimate, low, high, digits, unit=""):
    unit = "" if math.isinf(estimate) else unit
    return (f"{signed(estimate, digits)}{unit} ({signed(low, digits)} to "
            f"{signed(high, digits)})")


def p_cell(adjusted, raw):
    return f"{float(adjusted):.2g} (unadjusted {float(raw):.2g})"


def own_cells(label):
    """The row's own columns: k/n held per set (errors no run) and the
    median RMSE of its held circle draws."""
    sets = effective(label)
    cells = {}
    for column, name in zip((HOLD, CIRCLE, LIGHT), SETS):
        ran = [d for d in sets.get(name, []) if d != sl.ERROR]
        cells[column] = (wilson(sum(sl.held(d) for d in ran), len(ran))
                         if ran else "no run")
    rmse = [d for d in sets.get("circle", []) if sl.held(d)]
    cells[MEDIAN] = f"{statistics.median(rmse):.3f}" if rmse else "—"
    return cells


def ranked(reference, label):
    """The circle's paired differences, a fall worst: b - a when both
    held, +inf when only this row fell, -inf when only the reference
    did, 0 for two falls."""
    out = []
    for a, b in outcome_pairs(reference, label, ["circle"]):
        if sl.held(a) and sl.held(b):
            out.append(b - a)
        elif sl.held(a) or sl.held(b):
            out.append(math.inf if sl.held(a) else -math.inf)
        else:
            out.append(0.0)
    return out


def median_cell(values, level, tail):
    """A median with its order-statistic interval (the rank by exact
    counting), '—, 0 draws' for none."""
    if not values:
        return "—, 0 draws"
    x, n = sorted(values), len(values)
    k = order_statistic_rank(n, level)
    low, high = (x[k - 1], x[n - k]) if k else (-math.inf, math.inf)
    return (f"{interval(statistics.median(x), low, high, 3, ' m')}, "
            f"{tail(n)}")


def expected_cells(label):
    stage = STAGE_OF[label]
    reference, level = REFERENCE[stage], LEVELS[stage]
    (both, only_ref, only_row, neither), (worse, better) = PAIRS[label]
    n = both + only_ref + only_row + neither
    cells = {**own_cells(label), READING: READINGS[label],
             OVERRIDES: " ".join(ROWS[label].overrides)}
    if n:
        low, high = newcombe_by_bisection(both, only_row, only_ref, neither,
                                          level)
        cells[D_HELD] = (f"{interval((only_row - only_ref) / n, low, high, 2)}"
                         f", {only_row} / {only_ref} discordant of {n}")
        (held_adjusted, held_raw), (rank_adjusted, rank_raw) = P_VALUES[
            label]
        cells[P_HELD] = p_cell(held_adjusted, held_raw)
        cells[P_RANKED] = p_cell(rank_adjusted, rank_raw)
    else:
        cells[D_HELD] = "—, 0 draws"
        cells[P_HELD] = cells[P_RANKED] = "—"
    cells[D_RANKED] = median_cell(
        ranked(reference, label), level,
        lambda k: f"{worse} worse / {better} better of {k}")
    survivors = [b - a for a, b in outcome_pairs(reference, label,
                                                 ["circle"])
                 if sl.held(a) and sl.held(b)]
    cells[D_SURVIVORS] = median_cell(
        survivors, level, lambda k: f"{k} draw{'s' if k != 1 else ''}")
    return cells


def reference_cells(label):
    return {**own_cells(label), D_HELD: "reference", P_HELD: "—",
            D_RANKED: "—", P_RANKED: "—", D_SURVIVORS: "—", READING: "—",
            OVERRIDES: " ".join(ROWS[label].overrides)}


def cells_of(table):
    return {row[0]: dict(zip(table.header, row)) for row in table.rows}


@pytest.fixture(scope="module")
def ladder_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ladder")
    sl.write_ladder(folder)
    return folder


# The tables anew for each test (mutation testing runs against a mutant
# only the tests that called the mutated function).
@pytest.fixture
def tables(ladder_folder):
    return {t.key: t for t in ladder_tables.ladder_tables(ladder_folder)}


def test_the_expected_cells_rest_on_the_outcomes_and_exact_counting():
    """The hand counts against the outcomes; each raw p against exact
    binomial counting; each Holm adjustment against Holm's step-down
    rejections at several levels; the fixture's rows as the ladder names
    them; and the figures the cells round clear of a rounding
    boundary."""
    for label, row in ROWS.items():
        assert row.label == label
    for label, ((both, only_ref, only_row, neither), signs) in PAIRS.items():
        reference = REFERENCE[STAGE_OF[label]]
        pairs = outcome_pairs(reference, label)
        assert (both, only_ref, only_row, neither) == (
            sum(bool(sl.held(a) and sl.held(b)) for a, b in pairs),
            sum(bool(sl.held(a) and not sl.held(b)) for a, b in pairs),
            sum(bool(sl.held(b) and not sl.held(a)) for a, b in pairs),
            sum(bool(not sl.held(a) and not sl.held(b)) for a, b in pairs))
        differences = ranked(reference, label)
        assert signs == (sum(d > 0 for d in differences),
                         sum(d < 0 for d in differences))
        if label in P_VALUES:
            (_, held_raw), (_, rank_raw) = P_VALUES[label]
            assert held_raw == two_sided_binomial_p(only_row, only_ref)
            assert rank_raw == two_sided_binomial_p(*signs)
    for stage, labels in (("paper_plus", [sl.A, sl.B, sl.C, sl.D]),
                          ("ours_minus", [sl.E, sl.F])):
        for column in (0, 1):
            raw = [P_VALUES[k][column][1] for k in labels]
            for alpha in (0.001, 0.004, 0.01, 0.03, 0.05, 0.1, 0.3):
                rejected = {labels[i] for i in holm_rejected(raw, alpha)}
                assert rejected == {k for k in labels
                                    if P_VALUES[k][column][0] <= alpha}, (
                    stage, column, alpha)
    # Each figure a cell rounds to 3 decimals (the medians, the ends of
    # the intervals, the held RMSE's median) is clear of a rounding
    # boundary, so that float noise cannot flip a cell.
    for label in PAIRS:
        reference = REFERENCE[STAGE_OF[label]]
        survivors = [b - a for a, b in outcome_pairs(reference, label,
                                                     ["circle"])
                     if sl.held(a) and sl.held(b)]
        held_rmse = [d for d in effective(label)["circle"] if sl.held(d)]
        figures = [statistics.median(held_rmse)] if held_rmse else []
        for values in (ranked(reference, label), survivors):
            if values:
                x = sorted(values)
                k = order_statistic_rank(len(x), LEVELS[STAGE_OF[label]])
                figures += [statistics.median(x), *(
                    (x[k - 1], x[len(x) - k]) if k else ())]
        for x in figures:
            if math.isfinite(x):
                assert abs((x * 1000) % 1 - 0.5) > 1e-3, (label, x)


@pytest.mark.parametrize("stage, key, title", [
    ("paper_plus", "ladder_paper",
     "The ladder: the paper's method plus each of our parts alone"),
    ("ours_minus", "ladder_ours",
     "The proposed controller less each of its parts alone")])
def test_comparison_table_cell_by_cell(tables, stage, key, title):
    """The reference first, then the stage's rows in ladder.json's order:
    each set's share held with its Wilson interval, the median RMSE of
    the held circle draws, the differences from the reference on the
    same draws (paired by the draw's index) with their intervals at the
    table's simultaneous level and Holm-adjusted p, the reading and the
    row's overrides."""
    table = tables[key]
    assert table.title == title
    assert table.header == COMPARE_HEADER
    reference = REFERENCE[stage]
    labels = [k for k, s in STAGE_OF.items() if s == stage]
    cells = cells_of(table)
    assert list(cells) == [reference, *labels]
    assert {k: cells[reference][k] for k in COMPARE_HEADER[1:]} == (
        reference_cells(reference))
    for label in labels:
        expected = expected_cells(label)
        assert {k: cells[label][k] for k in expected} == expected, label


def test_figures_that_the_cells_show():
    """A few cells spelt out, so that a slip shared by the test's own
    arithmetic and the code's shows: A's shuffled circle, the refused
    draws of B taken from A, D's fall median and its Holm-raised p."""
    cells = {k: expected_cells(k) for k in (sl.A, sl.B, sl.D, sl.G)}
    assert cells[sl.A][D_RANKED] == (
        "-0.024 m (-∞ to -0.006), 1 worse / 11 better of 12")
    assert cells[sl.A][D_SURVIVORS] == "-0.014 m (-0.031 to +0.004), 8 draws"
    assert cells[sl.A][D_HELD].endswith("11 / 0 discordant of 30")
    assert cells[sl.B][CIRCLE].startswith("9/12 ")
    assert cells[sl.B][HOLD].startswith("11/12 ")
    assert cells[sl.B][D_RANKED] == (
        "+0.006 m (+0.000 to +0.019), 8 worse / 1 better of 12")
    assert cells[sl.D][D_RANKED] == (
        "+∞ (+0.000 to +∞), 8 worse / 0 better of 11")
    assert cells[sl.D][P_RANKED] == "0.025 (unadjusted 0.0078)"
    assert cells[sl.D][P_HELD] == "0.038 (unadjusted 0.013)"
    assert cells[sl.G][D_SURVIVORS] == "—, 0 draws"
    assert own_cells(sl.G) == {HOLD: "no run", CIRCLE: "no run",
                               LIGHT: "no run", MEDIAN: "—"}


def _by_row_order(rows_a, rows_b, keys):
    return [(a, b) for a, b in zip(rows_a, rows_b)
            if a["status"] == "ok" and b["status"] == "ok"]


def _by_case_id(rows_a, rows_b, keys):
    by_case = {b["case"]: b for b in rows_b if b["status"] == "ok"}
    return [(a, by_case[a["case"]]) for a in rows_a
            if a["status"] == "ok" and a["case"] in by_case]


@pytest.mark.parametrize("wrong", [_by_row_order, _by_case_id])
def test_draws_paired_by_row_order_or_case_id_would_show(
        ladder_folder, monkeypatch, wrong):
    """The fixture tells pairing by the draw's index from pairing by
    position (A's circle is shuffled) or by the whole case id (each row
    hashes its own), so that the cell-by-cell test catches either."""
    monkeypatch.setattr(paired_module, "paired", wrong)
    tables = {t.key: t for t in ladder_tables.ladder_tables(ladder_folder)}
    row = cells_of(tables["ladder_paper"])[sl.A]
    expected = expected_cells(sl.A)
    assert row[D_RANKED] != expected[D_RANKED]
    assert row[D_SURVIVORS] != expected[D_SURVIVORS]


def test_without_the_refused_draws_taken_the_cells_would_differ(
        ladder_folder, monkeypatch):
    """B's refused draws, left as errors, would change its cells: the
    substitution is what the expected cells rest on."""
    monkeypatch.setattr(ladder_tables, "_REFUSED",
                        re.compile("no such error text"))
    tables = {t.key: t for t in ladder_tables.ladder_tables(ladder_folder)}
    row = cells_of(tables["ladder_paper"])[sl.B]
    expected = expected_cells(sl.B)
    assert row[CIRCLE] == wilson(7, 10) != expected[CIRCLE]
    assert row[D_RANKED] != expected[D_RANKED]


@pytest.mark.parametrize("stage, m, level", [("paper_plus", 4, "98.75 %"),
                                             ("ours_minus", 2, "97.5 %")])
def test_comparison_notes_say_each_columns_method_and_level(tables, stage, m,
                                                            level):
    key = {"paper_plus": "ladder_paper", "ours_minus": "ladder_ours"}[stage]
    note = tables[key].note
    for method in ("Wilson score 95 %", "Newcombe's interval for paired "
                   "proportions (1998, method 10", "exact McNemar test",
                   "a fall ranked worse than any RMSE", "exact sign test",
                   "order statistics", "shown, never read",
                   "Holm-adjusted over the same rows, each column on its "
                   "own", "the practical threshold fixed before the runs: "
                   "0.15 of the draws held, 5 mm of position RMSE",
                   "at least 5 pairs", "adjusted p at most 0.05",
                   "the row without it (the same run)"):
        assert method in note, method
    assert (f"m = {m} compared rows: each at the Bonferroni level 1 − "
            f"0.05/m = {level}") in note
    assert f"held less {REFERENCE[stage]}'s on the same draws" in note
    assert note.endswith(f"Reproduce: ballbot ladder --stage {stage}.")
    # The draws it describes are the ladder's.
    sets = ladder.draw_sets()
    mass, radius, friction, offset, _ = ladder.MC_RANGES.values()
    assert (f"hold {sets['hold'].duration:g} s and circle "
            f"{sets['circle'].duration:g} s on the same "
            f"{ladder.CIRCLE_DRAWS} balls ({mass[0]:g}–{mass[1]:g} kg, R "
            f"{radius[0]:g}–{radius[1]:g} m, μ {friction[0]:.1f}–"
            f"{friction[1]:.1f}, the robot ±{100 * offset[1]:g} cm off the "
            f"apex, seed {ladder.MC_SEED}), and {ladder.LIGHT_DRAWS} light "
            f"balls per mass ({ladder.LIGHT_MASSES[0]:g} and "
            f"{ladder.LIGHT_MASSES[1]:g} kg, R {ladder.LIGHT_RADIUS:g} m ± "
            f"10 %") in note
    assert f"seed {ladder.LIGHT_SEED}) held {sets['light'].duration:g} s" \
        in note


def test_greedy_table(tables, ladder_folder):
    """Each step of the path, its sets' shares held (from ladder.json's
    draws), whether it holds as the ladder decided it (ladder.holds: of
    the draws that ran) and its three best candidates by (held, seconds,
    drift)."""
    table = tables["ladder_greedy"]
    assert table.title == ("The greedy path from the paper's method: at each "
                           "step the part that helps most")
    assert table.header == ["step", "row", "hold held", "circle held",
                            "light held", "holds", "best candidates"]
    outcomes = {**sl.OUTCOMES, **sl.GREEDY_OUTCOMES}

    def shares(label):
        out = []
        for name in SETS:
            ran = [d for d in outcomes[label][name] if d != sl.ERROR]
            out.append(wilson(sum(sl.held(d) for d in ran), len(ran)))
        return out
    assert table.rows == [
        ["0", sl.PAPER, *shares(sl.PAPER), "no", ""],
        ["1", sl.GREEDY_1, *shares(sl.GREEDY_1), "no",
         "force_split: 14 held, 812 s on the ball; relative_damping: 14 "
         "held, 655 s on the ball; surface_raibert: 9 held, 902 s on the "
         "ball"],
        ["2", sl.GREEDY_2, *shares(sl.GREEDY_2), "yes",
         "relative_damping: 25 held, 1020 s on the ball; surface_raibert: "
         "25 held, 1020 s on the ball; rolling_contact: 21 held, 700 s on "
         "the ball"]]
    # "holds" is the ladder's own decision on the same draws (the last
    # step's circle: 10 of the 11 that ran, one an error).
    data = json.loads((ladder_folder / "ladder.json").read_text())
    for row, step in zip(table.rows, data["greedy"]):
        draws = {n: e["draws"] for n, e in step["result"].items()}
        assert row[5] == ("yes" if ladder.holds(draws) else "no")
    assert shares(sl.GREEDY_2)[1].startswith("10/11 ")
    assert table.note == (
        f"Candidates are judged on the first {ladder.CANDIDATE_DRAWS} draws "
        "of each set (draws held, then seconds on the ball, then drift); "
        "the chosen step runs on all of them. A row holds when at least "
        f"{100 * ladder.HOLDS_FRACTION:g} % of its hold and of its circle "
        "draws stay on the ball to the end. Reproduce: ballbot ladder "
        "--stage greedy.")


def test_weight_table(tables):
    """Per row of the weight stage: its controller and weight, the share
    of hold and circle draws held and the mean seconds on the ball (a
    fall's time, else the run's)."""
    table = tables["ladder_weight"]
    assert table.title == (
        "The R-MPC's extra weight on the horizontal forces "
        "(controller.mpc.horizontal_force_weight; 0: the part off)")
    assert table.header == ["controller", "weight (per N²)",
                            "hold 10 s held", "circle 20 s held",
                            "mean seconds on the ball (hold / circle)"]
    # Means by hand: (1.3 + 0.9 + 2.6 + 1.1 + 0.7) / 5 = 1.32, (1.2 + 0.8
    # + 1.9 + 1.4 + 0.6) / 5 = 1.18; (10 + 6.4 + 10 + 10 + 3.3) / 5 = 7.94,
    # (5.2 + 7.9 + 20 + 2.8 + 11.3) / 5 = 9.44; 10, (4 x 20 + 17.6) / 5 =
    # 19.52.
    assert table.rows == [
        ["paper", "0", wilson(0, 5), wilson(0, 5), "1.3 / 1.2"],
        ["paper", "0.0003", wilson(3, 5), wilson(1, 5), "7.9 / 9.4"],
        ["proposed", "4e-05", wilson(5, 5), wilson(4, 5), "10.0 / 19.5"]]
    assert [f"{kind} horizontal weight = {weight}" for kind, weight, *_ in
            table.rows] == [ladder.weight_row(k, w).label
                            for k, w in sl.WEIGHTS]
    assert table.note == (
        f"The first {ladder.CANDIDATE_DRAWS} draws of the hold and the "
        "circle. MIT's alpha on every force is 4e-5. Reproduce: ballbot "
        "ladder --stage weight.")


def test_tables_in_the_pages_order_and_only_of_the_stages_run(
        ladder_folder, tmp_path):
    """The paper's method plus each part, the greedy path, the proposed
    controller less each part, the weight (report_page's order, whatever
    ladder.json's); a stage that did not run has no table (the paper's
    method's runs of the greedy path make no paper_plus table); no
    ladder.json, no table."""
    assert [t.key for t in ladder_tables.ladder_tables(ladder_folder)] == [
        "ladder_paper", "ladder_greedy", "ladder_ours", "ladder_weight"]
    for stages, keys in ((("greedy",), ["ladder_greedy"]),
                         (("weight", "ours_minus"),
                          ["ladder_ours", "ladder_weight"]),
                         (("paper_plus",), ["ladder_paper"])):
        folder = tmp_path / "_".join(stages)
        sl.write_ladder(folder, stages)
        assert [t.key for t in ladder_tables.ladder_tables(folder)] == keys
    assert ladder_tables.ladder_tables(tmp_path / "none") == []
    # A stage without its reference row: no table.
    folder = tmp_path / "no_reference"
    data = sl.write_ladder(folder, ("ours_minus",))
    del data["ours_minus"][sl.PROPOSED]
    (folder / "ladder.json").write_text(json.dumps(data))
    assert ladder_tables.ladder_tables(folder) == []


def test_comparison_note_word_for_word(tables):
    """The whole note, as the page shows it under the paper_plus table."""
    assert tables["ladder_paper"].note == (
        "The draws, the same for every row (experiments/ladder.py): hold "
        "10 s and circle 20 s on the same 20 balls (1–4 kg, R 0.7–1.2 m, "
        "μ 0.6–1.0, the robot ±5 cm off the apex, seed 1), and 10 light "
        "balls per mass (0.3 and 0.5 kg, R 0.5 m ± 10 %, μ 0.6–1.0, ±5 cm, "
        "seed 2) held 15 s. Held: k of n, with the Wilson score 95 % "
        "interval of that set alone. Δ held: this row's share of draws "
        "held less paper's on the same draws, every set pooled, with "
        "Newcombe's interval for paired proportions (1998, method 10: "
        "Wilson score intervals combined with the pairs' correlation; it "
        "keeps its width when every pair agrees) and the discordant pairs "
        "(held by this row only / by the reference only); its p: the exact "
        "McNemar test. Δ circle position RMSE, every draw: the median over "
        "the circle's pairs of this row's RMSE less the reference's, a "
        "fall ranked worse than any RMSE (+∞ when only this row fell) and "
        "two falls a tie; its p: the exact sign test, its interval the "
        "sign test's (order statistics). The survivors' difference (the "
        "draws both held) is shown, never read. The intervals are "
        "simultaneous over the m = 4 compared rows: each at the Bonferroni "
        "level 1 − 0.05/m = 98.75 %; the p-values are Holm-adjusted over "
        "the same rows, each column on its own. A reading needs the "
        "adjusted p at most 0.05, at least 5 pairs and a difference at "
        "least the practical threshold fixed before the runs: 0.15 of the "
        "draws held, 5 mm of position RMSE. A draw on which a row's part "
        "cannot act is the row without it (the same run). Reproduce: "
        "ballbot ladder --stage paper_plus.")


def test_compare_rows_returns_the_level_and_m(ladder_folder):
    data = json.loads((ladder_folder / "ladder.json").read_text())
    known = ladder_tables.entries(data)
    rows = {k: ladder_tables.load_row(ladder_folder, k, known)
            for k in sl.OURS_MINUS}
    body, level, m = ladder_tables.compare_rows(
        sl.PROPOSED, rows.pop(sl.PROPOSED), rows)
    assert (level, m) == (LEVELS["ours_minus"], OURS_MINUS_M)
    assert [row[0] for row in body] == list(sl.OURS_MINUS)
    # One row alone: m = 1, the level of one interval (95 %).
    body, level, m = ladder_tables.compare_rows(
        sl.PROPOSED, ladder_tables.load_row(ladder_folder, sl.PROPOSED,
                                            known), {sl.E: rows[sl.E]})
    assert (level, m) == (0.95, 1)


def _ran(draw, up=True, rmse=0.05):
    return {"draw": draw, "status": "ok", "on_ball": up, "fell": not up,
            "ball_position_rmse_m": rmse}


def test_rows_without_a_circle_set_have_no_rmse_cells():
    """A reference or a row that ran no circle (only the hold): its median
    and RMSE cells are empty, its held difference still paired."""
    reference = {"hold": [_ran(i) for i in range(6)]}
    row = {"hold": [_ran(i, up=i < 2) for i in range(6)]}
    body, level, m = ladder_tables.compare_rows("proposed", reference,
                                                {"proposed - x": row})
    cells = dict(zip(COMPARE_HEADER, body[1]))
    assert body[0][4] == cells[MEDIAN] == "—"
    assert cells[CIRCLE] == "no run"
    assert cells[D_HELD].endswith("0 / 4 discordant of 6")
    assert cells[D_RANKED] == cells[D_SURVIVORS] == "—, 0 draws"
    assert cells[P_RANKED] == "—"
    assert (level, m) == (0.95, 1)


def test_one_survivor_is_one_draw():
    assert ladder_tables.survivors_text(RmseDifference(
        0.0123, -math.inf, math.inf, 1.0, 1, 1, 0)) == (
        "+0.012 m (-∞ to +∞), 1 draw")
    assert ladder_tables.survivors_text(RmseDifference(
        None, None, None, None, 0, 0, 0)) == "—, 0 draws"


def test_each_refused_draw_from_the_row_without_the_part_it_names(tmp_path):
    """Draws refusing different parts each go to the row without that
    part; one whose row did not run the set, or not that draw, stays an
    error."""
    def write(folder, rows):
        (tmp_path / folder).mkdir(parents=True)
        write_results_csv(tmp_path / folder / "results.csv", [], rows)

    def refused(case, part):
        return case_row(case, {}, {}, error=(
            f"ScenarioError: ball_circle: controller.add: {part}: adding it "
            "changes nothing here: x"))

    def held_row(case, rmse):
        return case_row(case, {}, {"on_ball": True, "fell": False,
                                   "ball_position_rmse_m": rmse})
    label = "paper + rolling_contact + ball_task"
    write("both", [refused("000-aaaa1111", "ball_task"),
                   refused("001-aaaa2222", "rolling_contact"),
                   refused("002-aaaa3333", "rolling_contact")])
    write("no_task", [held_row("000-bbbb1111", 0.031)])
    write("no_contact", [held_row("000-cccc1111", 0.042),
                         held_row("001-cccc2222", 0.043)])
    known = {label: {"circle": {"folder": "both"}},
             "paper + rolling_contact": {"hold": {"folder": "no_task"}},
             "paper + ball_task": {"circle": {"folder": "no_contact"}}}
    rows = ladder_tables.load_row(tmp_path, label, known)["circle"]
    assert [r["status"] for r in rows] == ["error", "ok", "error"]
    assert rows[1]["case"] == "001-cccc2222" and rows[1]["substituted"]
    assert rows[1]["ball_position_rmse_m"] == 0.043
    # The row without the part not in the ladder at all: an error.
    del known["paper + ball_task"]
    rows = ladder_tables.load_row(tmp_path, label, known)["circle"]
    assert [r["status"] for r in rows] == ["error"] * 3


def test_greedy_and_weight_tables_of_steps_that_lack_a_set():
    step = {"row": "paper", "candidates": {}, "result": {
        "circle": {"folder": "x", "draws": [_ran(0), _ran(1)]}}}
    table = ladder_tables.greedy_table({"greedy": [step]})
    assert table.rows == [["0", "paper", "no run", wilson(2, 2), "no run",
                           "no", ""]]
    assert ladder_tables.greedy_table({}).rows == []
    label = ladder.weight_row("baseline", 1e-3).label
    table = ladder_tables.weight_table({"weight": {label: {
        "hold": {"folder": "x", "draws": [
            {**_ran(0), "sim_time_s": 10.0},
            {**_ran(1, up=False), "fall_time_s": 3.2, "sim_time_s": 3.2}]}}}})
    assert table.rows == [["baseline", "0.001", wilson(1, 2), "no run",
                           "6.6 / —"]]
    table = ladder_tables.weight_table({"weight": {label: {
        "circle": {"folder": "x", "draws": [
            {**_ran(0), "sim_time_s": 20.0}]}}}})
    assert table.rows == [["baseline", "0.001", "no run", wilson(1, 1),
                           "— / 20.0"]]
    assert ladder_tables.weight_table({}).rows == []


def test_main_prints_the_tables_in_markdown(ladder_folder, capsys,
                                            monkeypatch, tmp_path):
    """`python -m drake_ballbot.experiments.ladder_tables [DIR]`: the
    tables in markdown, in their order (DIR from the command line; without
    one docs/studies/ladder, here none)."""
    from drake_ballbot.experiments.report_page import markdown_table
    tables = ladder_tables.ladder_tables(ladder_folder)
    expected = "\n".join(markdown_table(t) for t in tables) + "\n"
    assert ladder_tables.main([str(ladder_folder)]) == 0
    out = capsys.readouterr().out
    assert out == expected
    assert "| paper + rolling_contact | 12/12 (0.76–1.00) |" in out
    monkeypatch.setattr(sys, "argv", ["ladder_tables", str(ladder_folder)])
    assert ladder_tables.main() == 0
    assert capsys.readouterr().out == expected
    monkeypatch.chdir(tmp_path)
    assert ladder_tables.main([]) == 0
    assert capsys.readouterr().out == "\n"


def test_read_rows_reads_a_sweeps_results_csv(ladder_folder):
    """Numbers as floats, the sweep's true / false as booleans, empty as
    None (the error text as text), `draw` the index of the case id; in
    the file's order."""
    rows = ladder_tables.read_rows(
        ladder_folder / "rows" / sl.slug(sl.A) / "circle")
    order = sl.FILE_ORDER[sl.A, "circle"]
    assert [r["draw"] for r in rows] == list(order)
    assert [r["case"] for r in rows] == [sl.case_id(sl.A, "circle", i)
                                         for i in order]
    first = rows[0]
    assert first["on_ball"] is True and first["fell"] is False
    assert first["ball_position_rmse_m"] == sl.OUTCOMES[sl.A]["circle"][7]
    assert first["fall_time_s"] is None and first["error"] == ""
    assert first["ball.mass"] == ladder.draw_sets()["circle"].cases[7][
        "ball.mass"]
    assert first["scenario"] == "ball_circle" and first["status"] == "ok"
    fallen = ladder_tables.read_rows(
        ladder_folder / "rows" / sl.slug(sl.PAPER) / "circle")[1]
    assert fallen["on_ball"] is False and fallen["fell"] is True
    assert fallen["fall_time_s"] == 1.42
    assert fallen["fall_reason"] == "trunk tilt"
    error = ladder_tables.read_rows(
        ladder_folder / "rows" / sl.slug(sl.D) / "circle")[7]
    assert error["status"] == "error" and error["on_ball"] is None
    assert error["error"] == sl.ERROR_TEXT


def test_a_refused_draw_is_taken_from_the_row_without_the_part(
        ladder_folder):
    """B's refused draws are A's runs of the same draw (A's case, marked
    substituted); an error that is not a refusal stays an error; a
    refusal whose row without the part did not run that set stays too."""
    data = json.loads((ladder_folder / "ladder.json").read_text())
    known = ladder_tables.entries(data)
    rows = ladder_tables.load_row(ladder_folder, sl.B, known)
    a_rows = ladder_tables.load_row(ladder_folder, sl.A, known)
    for name, draws in ((("circle", (3, 4)), ("hold", (5,)))):
        for i, row in enumerate(rows[name]):
            if i in draws:
                same = next(r for r in a_rows[name] if r["draw"] == i)
                assert row == {**same, "substituted": True}
                assert row["case"] == sl.case_id(sl.A, name, i)
            else:
                assert row["case"] == sl.case_id(sl.B, name, i)
                assert "substituted" not in row
    assert rows["circle"][4]["on_ball"] is True
    assert rows["circle"][4]["ball_position_rmse_m"] == 0.047
    d_rows = ladder_tables.load_row(ladder_folder, sl.D, known)
    assert d_rows["circle"][7]["status"] == "error"
    assert "substituted" not in d_rows["circle"][7]
    without = {**known, sl.A: {"circle": known[sl.A]["circle"]}}
    rows = ladder_tables.load_row(ladder_folder, sl.B, without)
    assert rows["hold"][5]["status"] == "error"
    assert rows["circle"][3]["substituted"]
    assert set(rows) == set(SETS)


def test_entries_take_every_stage_a_stages_own_row_first(ladder_folder):
    data = json.loads((ladder_folder / "ladder.json").read_text())
    known = ladder_tables.entries(data)
    assert set(known) == {*sl.PAPER_PLUS, *sl.OURS_MINUS, *sl.GREEDY,
                          *sl.WEIGHT_OUTCOMES}
    assert known[sl.PAPER] is data["paper_plus"][sl.PAPER]
    assert known[sl.GREEDY_1] == data["greedy"][1]["result"]
    assert known[sl.A]["circle"]["folder"] == str(
        Path("rows") / sl.slug(sl.A) / "circle")


def test_overrides_are_the_ladders_rows():
    """The overrides column of every row the ladder's two comparison
    stages run is that row's --set list."""
    for stage in ("paper_plus", "ours_minus"):
        for row in ladder.stage_rows(stage):
            assert ladder_tables._overrides(row.label) == " ".join(
                row.overrides), row.label


def test_reading_takes_each_threshold_and_the_adjusted_p():
    """The held difference against 0.15 and the RMSE against 5 mm (not
    the other's), each on its Holm-adjusted p, and no reading on fewer
    than 5 pairs whatever the figures."""
    reading = ladder_tables.reading
    counts = HeldCounts(2, 10, 8, 0)
    held = HeldDifference(-0.1, -0.3, 0.1, 0.001, counts)
    rmse = RmseDifference(0.004, 0.001, 0.006, 0.001, 20, 15, 5)
    assert reading(held, 0.001, rmse, 0.001) == "no difference shown"
    bigger = held._replace(estimate=0.2)
    assert reading(bigger, 0.001, rmse, 0.001) == "holds more draws"
    assert reading(bigger._replace(estimate=-0.2), 0.001, rmse,
                   0.001) == "holds fewer draws"
    assert reading(bigger, 0.06, rmse, 0.001) == "no difference shown"
    worse = rmse._replace(estimate=0.006)
    assert reading(held, 0.001, worse, 0.001) == "tracks worse"
    assert reading(held, 0.001, worse._replace(estimate=-0.006),
                   0.001) == "tracks better"
    assert reading(bigger, 0.001, worse, 0.04) == (
        "holds more draws; tracks worse")
    assert reading(held, 0.001, worse, 0.06) == "no difference shown"
    # At the thresholds exactly: read.
    assert reading(held._replace(estimate=0.15), 0.05, rmse,
                   0.001) == "holds more draws"
    assert reading(held, 0.001, rmse._replace(estimate=-0.005),
                   0.05) == "tracks better"
    few = HeldCounts(1, 3, 0, 0)
    assert reading(HeldDifference(-0.75, -1, 0.1, 0.0001, few), 0.0001,
                   worse._replace(n=4), 0.0001) == (
        "too few draws to read (4 < 5)")
    # Five pairs are enough, to read or to say nothing is shown.
    five = HeldCounts(0, 5, 0, 0)
    assert reading(HeldDifference(-1.0, -1, -0.5, 0.06, five), 0.04,
                   worse._replace(n=5), 0.2) == "holds fewer draws"
    assert reading(HeldDifference(-1.0, -1, -0.5, 0.06, five), 0.2,
                   worse._replace(n=5), 0.2) == "no difference shown"


def test_the_weight_tables_mean_seconds_leave_error_draws_out(tmp_path):
    """An error draw is not a run: the mean seconds leave it out, as the
    held column does (not 0 s on the ball)."""
    draws = [{"status": "ok", "on_ball": False, "fell": True,
              "fall_time_s": 3.0, "sim_time_s": 3.0},
             {"status": "error"},
             {"status": "ok", "on_ball": False, "fell": True,
              "fall_time_s": 5.0, "sim_time_s": 5.0}]
    data = {"weight": {"paper horizontal weight = 0": {
        "hold": {"folder": "h", "draws": draws},
        "circle": {"folder": "c", "draws": draws[:1]}}}}
    row = ladder_tables.weight_table(data).rows[0]
    assert row[-1] == "4.0 / 3.0"
