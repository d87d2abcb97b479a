"""`ballbot report` (drake_ballbot.experiments.report): the experiment set
runs through the sweep engine and writes index.html whose every image
exists, results.md with the tables of docs/results.md, and a rerun
resumes; bad input exits 2 with one line before anything runs.

The runs are 0.2 s long (the report's smoke duration): the page and its
plumbing are what is tested here, not the numbers."""

from html.parser import HTMLParser
import json

import pytest

from drake_ballbot import cli
from drake_ballbot.experiments import report as report_module
from drake_ballbot.experiments.report import (
    EXPERIMENTS,
    README_BEGIN,
    README_END,
    mc_experiments,
    run_report,
    update_readme,
)
from drake_ballbot.experiments.sweep import prepare_sweep

from conftest import DIAGRAMS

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
    """The whole quick set (the paired Monte Carlo is the full report's;
    its tables are tested on synthetic runs in test_report_monte_carlo)."""
    out = tmp_path_factory.mktemp("report")
    return run_report(out, quick=True, duration=0.2, workers=2,
                      progress=False)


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
    # The inflated ball's map: a column per pressure of the quick grid.
    yoga = tables["yoga_map"]
    assert [row[0] for row in yoga.rows] == ["proposed", "paper", "baseline"]
    assert [c for c in yoga.header if "Pa" in c] == [
        "smallest held at 1600 Pa", "smallest held at 2400 Pa"]
    page = smoke.index.read_text()
    assert "1810.2" in page and "0.5 kg / 0.5 m" in page  # the paper's
    assert "git commit" in page and "drake 1.58.0" in page
    assert "replay.html" in page
    # The Monte Carlo is left out of --quick, and said so in one phrase.
    assert "monte_carlo" not in tables
    assert any("paired Monte Carlo (66 experiments)" in n
               for n in smoke.notes)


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


def test_ablation_draws_are_the_first_draws_of_the_others():
    reduced = {e.name: e for e in mc_experiments(ablation_draws=10)}
    full = {e.name: e for e in mc_experiments()}
    assert set(reduced) == set(full)
    for name, e in reduced.items():
        cases = e.cases(quick=False)
        ablation = name.startswith(("mc_proposed_minus_",
                                    "mc_proposed_plus_"))
        if ablation and not name.endswith("_light"):
            assert cases == full[name].cases(quick=False)[:10]
        else:
            assert cases == full[name].cases(quick=False)


def test_every_monte_carlo_experiment_is_a_valid_scenario(tmp_path):
    experiments = mc_experiments()
    assert len(experiments) == 66
    for e in experiments:
        prepare_sweep(DIAGRAMS / f"{e.scenario}.yaml", e.base(),
                      e.cases(quick=False), duration=e.duration,
                      output=tmp_path / e.name)
    # Every circle row meets the same draws.
    circles = [e.cases(quick=False) for e in experiments
               if not e.name.endswith("_light")]
    assert all(c == circles[0] for c in circles) and len(circles[0]) == 20


def test_experiment_set_is_data():
    names = [e.name for e in EXPERIMENTS]
    assert len(names) == len(set(names))
    assert set(report_module.REQUIRED) <= set(names)
    by_name = {e.name: e for e in EXPERIMENTS}
    assert len(by_name["map"].cases(quick=False)) == 3 * 5 * 5
    assert all(e.quick_duration < e.duration for e in EXPERIMENTS)
    # The Monte Carlo's rows: three controllers, each part removed, each
    # addition to the paper's method, and the paper's two-part holder.
    from drake_ballbot.experiments.report_set import ADDITIONS, mc_variants
    from drake_ballbot.scenario import PART_NAMES
    variants = mc_variants()
    assert len(variants) == 3 + len(PART_NAMES) + len(ADDITIONS) + 1
    assert len({v.slug for v in variants}) == len(variants)


@pytest.mark.parametrize("args, fragments", [
    (["--workers", "0"], ["--workers"]),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:9"], ["--workers",
                                                             "--scheduler"]),
    (["--scheduler", "tcp://127.0.0.1:9"], ["--scheduler", "cannot connect"]),
    (["--readme", "no_such_readme.md"], ["--readme", "no_such_readme.md"]),
    (["--quick", "--smoke-duration", "0"], ["--smoke-duration"]),
    (["--ablation-draws", "0"], ["--ablation-draws", "between 1 and 20"]),
    (["--ablation-draws", "21"], ["--ablation-draws", "between 1 and 20"]),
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
