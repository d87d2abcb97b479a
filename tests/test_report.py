"""`ballbot report` (drake_ballbot.experiments.report): the experiment set
runs through the sweep engine and writes index.html whose every image
exists, results.md with the tables of docs/results.md, and a rerun
resumes; bad input exits 2 with one line before anything runs; the
ladder's tables come from `--ladder DIR` (a missing ladder leaves a
note), and standing is an experiment of the set.

The runs are 0.2 s long (the report's smoke duration): the page and its
plumbing are what is tested here, not the numbers (the tables' are
test_report_tables' and test_ladder's, on synthetic results)."""

from html import escape as html_escape
from html.parser import HTMLParser
import json
from pathlib import Path

import pytest

from drake_ballbot import cli
from drake_ballbot.experiments import report as report_module
from drake_ballbot.experiments.ladder_tables import DEFAULT_FOLDER
from drake_ballbot.experiments.report import (
    EXPERIMENTS,
    README_BEGIN,
    README_END,
    Report,
    ladder_note,
    run_report,
    update_readme,
)
from drake_ballbot.experiments.report_page import meta_text
from drake_ballbot.experiments.report_set import CONTROLLERS
from drake_ballbot.experiments.sweep import prepare_sweep
from drake_ballbot.scenario import load_scenario, resolve_scenario_path

from conftest import DIAGRAMS
from synthetic_ladder import write_ladder

PNG = b"\x89PNG\r\n\x1a\n"


class _Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.sources = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.sources.append(dict(attrs)["src"])


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """The whole quick set, with a ladder folder that has no ladder.json
    (the ladder's tables are tested on a synthetic ladder in
    test_report_tables and test_ladder)."""
    out = tmp_path_factory.mktemp("report")
    return run_report(out, quick=True, duration=0.2, workers=2,
                      progress=False, ladder=out / "no_ladder")


def test_index_references_only_images_that_exist(smoke):
    parser = _Images()
    parser.feed(smoke.index.read_text())
    names = {"fig3_speed_ramp.png", "fig4_ball_torque.png",
             "fig5_contact_force_y.png", "fig6_tracking_3d.png",
             "fig7_circle_attitude_velocity.png", "stabilization_map.png",
             "yoga_map.png"}
    assert names <= set(parser.sources)
    for source in parser.sources:
        assert "/" not in source  # beside index.html
        assert (smoke.output / source).read_bytes()[:8] == PNG, source


def test_every_experiment_ran_and_the_tables_say_so(smoke):
    expected = {e.name: len(e.cases(quick=True)) for e in EXPERIMENTS}
    assert {n: len(r.rows) for n, r in smoke.results.items()} == expected
    assert all(r.errors == 0 for r in smoke.results.values())
    tables = {t.key: t for t in smoke.tables}
    assert len(tables["paper"].rows) == 7
    assert len(tables["runs"].rows) == sum(len(r.rows) for r in
                                           smoke.results.values())
    assert [row[0] for row in tables["map"].rows] == ["proposed", "paper",
                                                      "baseline"]
    assert [row[0] for row in tables["stand"].rows] == list(CONTROLLERS)
    # The inflated ball's map: a column per pressure of the quick grid.
    yoga = tables["yoga_map"]
    assert [row[0] for row in yoga.rows] == ["proposed", "paper", "baseline"]
    assert [c for c in yoga.header if "Pa" in c] == [
        "smallest held at 1600 Pa", "smallest held at 2400 Pa"]
    page = smoke.index.read_text()
    assert "1810.2" in page and "0.5 kg / 0.5 m" in page  # the paper's
    assert "git commit" in page and "drake 1.58.0" in page
    assert "replay.html" in page
    # No ladder in its folder: none of its tables, and a note says so.
    assert not [k for k in tables if k.startswith("ladder")]
    note = ladder_note(smoke.output / "no_ladder")
    assert note in smoke.notes and html_escape(note) in page


def test_results_markdown_and_readme_block(smoke, tmp_path):
    markdown = (smoke.output / "results.md").read_text()
    assert "| result | paper: proposed |" in markdown
    assert "`ballbot run ball_ramp --duration 0.2" in markdown
    data = json.loads((smoke.output / "report.json").read_text())
    assert data["meta"]["quick"] is True
    readme = tmp_path / "README.md"
    readme.write_text(f"# title\n\n{README_BEGIN}\nold table\n{README_END}"
                      "\n\nafter\n")
    update_readme(readme, markdown)
    text = readme.read_text()
    assert "old table" not in text and "| result |" in text
    assert text.startswith("# title") and text.endswith("after\n")


def test_rerun_would_resume_every_case(smoke):
    """The same report into the same folder finds every case finished (the
    rerun itself is the sweep engine's, tested in test_sweep)."""
    from drake_ballbot.experiments.sweep_engine import _SweepState
    sweeps = report_module._prepare(list(EXPERIMENTS), smoke.output, True,
                                    0.2, [])
    assert set(sweeps) == {e.name for e in EXPERIMENTS}
    for name, sweep in sweeps.items():
        assert _SweepState.load(sweep).todo == [], name
        assert [c for c, _ in sweep.cases] == [
            r["case"] for r in smoke.results[name].rows]


def test_experiment_set_is_data():
    names = [e.name for e in EXPERIMENTS]
    assert len(names) == len(set(names))
    assert set(report_module.REQUIRED) <= set(names)
    by_name = {e.name: e for e in EXPERIMENTS}
    assert len(by_name["map"].cases(quick=False)) == 3 * 5 * 5
    assert all(e.quick_duration < e.duration for e in EXPERIMENTS)
    # No experiment of the old paired Monte Carlo: that is the ladder's.
    assert not [n for n in names if n.startswith("mc_")]


def test_stand_is_each_controller_holding_the_papers_ball(tmp_path):
    """The stand experiment: ball_hold (the paper's 2 kg, 1 m ball, as
    its table's title says) 10 s, 4 s with --quick, a case per
    controller; its cases load."""
    stand = {e.name: e for e in EXPERIMENTS}["stand"]
    assert (stand.scenario, stand.duration, stand.quick_duration) == (
        "ball_hold", 10.0, 4.0)
    assert stand.grid == {"controller.kind": CONTROLLERS}
    assert set(CONTROLLERS) == {"proposed", "paper", "baseline"}
    assert stand.in_quick and stand.cases(quick=True) == stand.cases(
        quick=False) == [{"controller.kind": k} for k in CONTROLLERS]
    scenario = load_scenario(resolve_scenario_path(stand.scenario))
    assert (scenario.ball.mass, scenario.ball.radius) == (2.0, 1.0)
    # The note's path start and fade-in are the paths' defaults.
    circle = load_scenario(resolve_scenario_path("ball_circle"))
    assert (circle.reference.start_time, circle.reference.ramp_time) == (
        1.0, 1.0)
    sweep = prepare_sweep(DIAGRAMS / f"{stand.scenario}.yaml", stand.base(),
                          stand.cases(quick=False), duration=stand.duration,
                          output=tmp_path / "stand")
    assert len(sweep.cases) == 3


@pytest.mark.parametrize("args, fragments", [
    (["--workers", "0"], ["--workers"]),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], ["--workers",
                                                             "--scheduler"]),
    (["--scheduler", "tcp://127.0.0.1:9"], ["--scheduler", "cannot connect"]),
    (["--readme", "no_such_readme.md"], ["--readme", "no_such_readme.md"]),
    (["--quick", "--smoke-duration", "0"], ["--smoke-duration"]),
    # The old Monte Carlo's option is gone (--ladder DIR replaced it).
    (["--ablation-draws", "10"], ["unrecognized arguments",
                                  "--ablation-draws"]),
])
def test_bad_report_input_exits_2_with_one_line(args, fragments, tmp_path,
                                                capsys):
    out = tmp_path / "out"
    assert cli.main(["report", *args, "--output", str(out)]) == 2
    captured = capsys.readouterr()
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1, captured.err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert "Traceback" not in captured.err
    assert not (out / "runs").exists()


def test_readme_option_writes_docs_results_by_default():
    """`ballbot report --readme` (no FILE) writes the tables into
    docs/results.md, the page that holds the markers; a FILE still wins."""
    from pathlib import Path
    parser = cli._parser()
    assert parser.parse_args(["report", "--readme"]).readme == Path(
        "docs/results.md")
    assert parser.parse_args(["report", "--readme", "x.md"]).readme == Path(
        "x.md")
    assert parser.parse_args(["report"]).readme is None


def test_ladder_option_names_the_folder_whose_tables_the_page_shows():
    """`--ladder DIR` (default docs/studies/ladder, where the repository
    keeps the ladder's results) as a Path."""
    parser = cli._parser()
    assert parser.parse_args(["report"]).ladder == DEFAULT_FOLDER == Path(
        "docs/studies/ladder")
    assert parser.parse_args(["report", "--ladder", "runs/ladder"]).ladder \
        == Path("runs/ladder")


def test_report_command_hands_the_ladder_to_run_report(monkeypatch,
                                                       tmp_path):
    """The command passes --ladder (and its other options) to run_report;
    nothing is run here."""
    asked = {}

    def fake_run_report(output, **kwargs):
        asked.update(kwargs, output=output)
        return Report(output=output, index=output / "index.html",
                      results={}, tables=[], images=[], wall_time=0.0,
                      notes=[])
    monkeypatch.setattr(report_module, "run_report", fake_run_report)
    out = tmp_path / "out"
    assert cli.main(["report", "--quick", "--quiet", "--output", str(out),
                     "--ladder", str(tmp_path / "lad")]) == 0
    assert asked["ladder"] == tmp_path / "lad"
    assert asked["output"] == out and asked["quick"] is True
    assert asked["progress"] is False
    assert cli.main(["report", "--output", str(out)]) == 0
    assert asked["ladder"] == DEFAULT_FOLDER


def test_a_missing_ladder_leaves_a_note(tmp_path):
    """No ladder.json in the folder: a note that says where, and how to
    run it; a ladder, or no ladder asked for (None): no note."""
    assert ladder_note(tmp_path / "lad") == (
        f"No ladder in {tmp_path / 'lad'} (ballbot ladder --output "
        f"{tmp_path / 'lad'} runs it): its tables are left out.")
    (tmp_path / "empty").mkdir()
    assert ladder_note(tmp_path / "empty").startswith("No ladder in ")
    write_ladder(tmp_path / "ladder", ("greedy",))
    assert ladder_note(tmp_path / "ladder") is None
    assert ladder_note(str(tmp_path / "ladder")) is None
    assert ladder_note(None) is None


def test_the_meta_line_says_the_ladder_it_read():
    meta = {"quick": True, "smoke_duration": None, "wall_time_s": 1.0,
            "cases_run": 2, "cases_resumed": 0, "git_commit": "0123abc",
            "git_dirty": False, "date": "2025-01-01",
            "versions": {"drake-ballbot": "0.0", "drake": "1.58.0",
                         "python": "3.12", "dask": "2025.1"}}
    assert meta_text({**meta, "ladder": "docs/studies/ladder"}).endswith(
        "Reproduce: ballbot report --quick --ladder docs/studies/ladder")
    assert meta_text({**meta, "ladder": None}).endswith(
        "Reproduce: ballbot report --quick")
