"""The README and docs/ stay true to the code: every `ballbot` command they
show parses and its scenario (with every --set, and for a sweep every case)
loads; every relative link and image exists; the README stays a front
door; and `ballbot report --readme` has its block to write in
docs/results.md.

Nothing is simulated: whether a command's run gives the figures the page
states is for the acceptance runs and the person re-measuring them."""

import re
import shlex

import pytest

from drake_ballbot import cli
from drake_ballbot.experiments.report_page import README_BEGIN, README_END
from drake_ballbot.experiments.sweep import cases_from_args, prepare_sweep
from drake_ballbot.scenario import load_scenario, resolve_scenario_path

from conftest import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# Placeholders of a synopsis, not a command to run.
PLACEHOLDERS = ("[", "<", "SCENARIO", "KEY", "PART", "RUN_DIR", "FILE",
                "DIR", "SCHED", "...", "$")


def _fenced_lines(text):
    """The lines of ```bash and plain ``` blocks, continuations joined,
    comments dropped."""
    lines = []
    for block in re.findall(r"```(?:bash)?\n(.*?)```", text, re.S):
        joined = block.replace("\\\n", " ")
        lines += [line.split("  #")[0].strip()
                  for line in joined.splitlines()]
    return lines


def _is_command(span):
    """An inline span that is a whole command, not the name of one
    (`ballbot run`, `ballbot sweep --sample`): `ballbot list`,
    `ballbot report ...`, or a subcommand with its scenario."""
    words = span.split()
    return words[1:2] in (["list"], ["report"]) or (
        len(words) >= 3 and not words[2].startswith("-"))


def commands(text):
    """The `ballbot ...` commands of a page: in code blocks, and inline
    code spans that hold a whole command (whitespace normalized)."""
    found = [line for line in _fenced_lines(text)
             if line.startswith("ballbot ")]
    found += [span for span in re.findall(r"`(ballbot [^`]+)`",
                                          text.replace("\n", " "))
              if _is_command(span)]
    return [" ".join(c.split()) for c in found
            if not any(p in c for p in PLACEHOLDERS)]


def _page_commands():
    out = []
    for page in PAGES:
        for command in dict.fromkeys(commands(page.read_text())):
            out.append(pytest.param(command, id=f"{page.name}: {command}"))
    return out


def test_the_pages_show_commands():
    assert len(_page_commands()) >= 20


@pytest.mark.parametrize("command", _page_commands())
def test_every_command_parses_and_its_scenarios_load(command, tmp_path):
    argv = shlex.split(command)[1:]
    args = cli._parser().parse_args(argv)
    if args.command == "run":
        scenario = load_scenario(resolve_scenario_path(args.scenario),
                                 args.overrides)
        assert args.duration is None or args.duration > 0
        assert scenario.name
    elif args.command == "sweep":
        cases, definition = cases_from_args(args)
        prepare_sweep(args.scenario, args.overrides, cases,
                      duration=args.duration, output=tmp_path / "sweep",
                      definition=definition, ladder=args.ladder)
    elif args.command == "diagram":
        scenario = load_scenario(resolve_scenario_path(args.scenario),
                                 args.overrides)
        assert args.max_depth >= 1 and scenario.name
    else:
        assert args.command in ("list", "report", "ladder", "diagram")


def links(text):
    """Relative targets of markdown links and images (anchors dropped)."""
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    return [t.split("#")[0] for t in targets
            if not re.match(r"[a-z]+:", t) and t.split("#")[0]]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_link_and_image_exists(page):
    missing = [t for t in links(page.read_text())
               if not (page.parent / t).exists()]
    assert missing == []


def test_the_readme_is_a_front_door():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 250
    for command in ("make demo", "make test"):
        assert command in text
    for page in ("usage", "design", "model", "estimation", "results",
                 "speed", "limits"):
        assert f"docs/{page}.md" in text


def test_results_page_has_the_report_block():
    text = (ROOT / "docs" / "results.md").read_text()
    assert text.count(README_BEGIN) == 1 and text.count(README_END) == 1
    assert text.index(README_BEGIN) < text.index(README_END)


def test_the_command_finder_sees_commands_and_skips_synopses():
    page = ("Run `ballbot run ball_line --duration 8` or\n\n```bash\n"
            "ballbot sweep ball_hold \\\n    --grid ball.mass=1,2  # two\n"
            "ballbot run SCENARIO [--set KEY=VALUE]\n```\n")
    assert commands(page) == ["ballbot sweep ball_hold --grid ball.mass=1,2",
                              "ballbot run ball_line --duration 8"]
    assert links("see [a](a.md#x), [b](https://b.org) and ![c](img/c.png)"
                 ) == ["a.md", "img/c.png"]


def test_readme_lists_every_mechanism_where_the_code_has_it():
    """The README's table of controller.ablate / controller.add names is
    scenario.PARTS row by row, and each `where` names a module of
    drake_ballbot/control/ (in its stage's folder) and (when it says one) a
    function there."""
    import importlib
    from drake_ballbot.scenario import PARTS
    text = (ROOT / "README.md").read_text()
    section = text.split("## The mechanisms, one switch each")[1].split(
        "\n## ")[0]
    rows = [[cell.strip() for cell in line.strip("|").split("|")]
            for line in section.splitlines() if line.startswith("| `")]
    assert [(r[0].strip("`"), r[1], r[2], r[4].strip("`"))
            for r in rows] == [
        (p.name, "yes" if p.in_paper else "no", "yes" if p.default else "no",
         p.where) for p in PARTS]
    import pkgutil
    import drake_ballbot.control as control
    # A module of control/ by its name, in whichever stage's folder.
    modules = {info.name.rpartition(".")[2]: info.name
               for info in pkgutil.walk_packages(control.__path__,
                                                 "drake_ballbot.control.")
               if not info.ispkg}
    for part in PARTS:
        for place in part.where.split(", "):
            module, _, function = place.partition(".")
            loaded = importlib.import_module(modules[module])
            for name in function.split("."):
                if name:
                    loaded = getattr(loaded, name)
