"""The ladder (experiments/ladder.py) and its tables
(experiments/ladder_tables.py): its rows, the draws they share, the
greedy path's logic on made-up outcomes, and the tables read from sweep
folders written here."""

import csv
import dataclasses as dc
import json
from pathlib import Path

import pytest

from drake_ballbot.experiments import ladder
from drake_ballbot.experiments import ladder_tables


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


def _write(folder, draws):
    folder.mkdir(parents=True)
    keys = sorted({k for d in draws for k in d})
    with open(folder / "results.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, ["case", *keys])
        writer.writeheader()
        for i, d in enumerate(draws):
            writer.writerow({"case": f"{i:03d}-abcd", **{
                k: "" if v is None else v for k, v in d.items()}})


def test_the_tables_pair_draws_and_read_only_what_they_allow(tmp_path):
    # The reference holds 3 of 12; one row holds all 12 (a difference of
    # 0.75 that the draws show), one row holds the same 3 but tracks the
    # circle 1 mm better (below the 5 mm threshold: not read).
    rng_rmse = [0.041, 0.057, 0.049, 0.062]
    data = {"paper_plus": {}}

    def row(label, held, shift=0.0):
        entry = {}
        for name, n in (("hold", 4), ("circle", 4), ("light", 4)):
            draws = [_draw(i < held.get(name, 0), rng_rmse[i] + shift)
                     for i in range(n)]
            folder = tmp_path / "rows" / label.replace(" + ", "_") / name
            _write(folder, draws)
            entry[name] = {"folder": str(folder.relative_to(tmp_path)),
                           "draws": draws}
        data["paper_plus"][label] = entry

    row("paper", {"hold": 1, "circle": 1, "light": 1})
    row("paper + relative_damping", {"hold": 4, "circle": 4, "light": 4})
    row("paper + surface_raibert", {"hold": 1, "circle": 1, "light": 1},
        shift=-0.001)
    (tmp_path / "ladder.json").write_text(json.dumps(data))
    table = ladder_tables.tables(tmp_path)["paper_plus"]
    lines = {line.split(" | ")[0].strip("| "): line
             for line in table.splitlines()[2:]}
    assert "| 1/4 | 1/4 | 1/4 |" in lines["paper"]
    damped = lines["paper + relative_damping"]
    assert "4/4 | 4/4 | 4/4" in damped and "+0.75" in damped
    assert damped.endswith("helps |")
    raibert = lines["paper + surface_raibert"]
    assert raibert.endswith("not shown |")
    assert "−0.0010" in raibert or "-0.0010" in raibert
    # The interval keeps its width where every pair agrees.
    assert "+0.00 (" in raibert and "+0.00 to +0.00" not in raibert


def test_a_refused_draw_is_taken_from_the_row_without_the_part(tmp_path):
    refused = {"status": "error", "error": (
        "ScenarioError: ball_circle: controller.add: ball_task: adding it "
        "changes nothing here: this ball's WBIC mode is reaction")}
    base = [_draw(True, 0.03), _draw(False)]
    _write(tmp_path / "a" / "circle", base)
    _write(tmp_path / "b" / "circle", [_draw(True, 0.02), refused])
    known = {"paper + rolling_contact": {"circle": {"folder": "a/circle"}},
             "paper + rolling_contact + ball_task": {
                 "circle": {"folder": "b/circle"}}}
    rows = ladder_tables.load_row(
        tmp_path, "paper + rolling_contact + ball_task", known)["circle"]
    assert rows[0]["ball_position_rmse_m"] == pytest.approx(0.02)
    assert rows[1]["status"] == "ok" and rows[1]["substituted"]
    assert rows[1]["on_ball"] is False
