"""The `ballbot` command: bad input exits 2 with one line on stderr naming
the key (no traceback), `ballbot list` lists the diagrams, and a short run
writes summary.json, log.npz, replay.html and the plots."""

import json
import subprocess

import numpy as np
import pytest
import yaml

from drake_ballbot import cli
from drake_ballbot.run.metrics import SUMMARY_KEYS

from conftest import BALLBOT, DIAGRAMS, ROOT

STAND = str(DIAGRAMS / "stand_flat.yaml")
BALL = str(DIAGRAMS / "ball_hold.yaml")


def _ballbot(*args, timeout=120):
    return subprocess.run([str(BALLBOT), *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=timeout)


def _lines(text):
    return [line for line in text.splitlines() if line.strip()]


# (arguments, fragments the one stderr line must contain)
BAD_INPUT = [
    (["run", BALL, "--set", "foo=1"], ["'foo'", "allowed"]),
    (["run", BALL, "--set", "ball.mas=1"], ["'ball.mas'", "mass"]),
    (["run", BALL, "--set", "duration=abc"], ["duration", "a number"]),
    (["run", BALL, "--set", "ball.radius=0"], ["ball.radius", "> 0"]),
    (["run", BALL, "--set", "ball.mass=-1"], ["ball.mass", "> 0"]),
    (["run", BALL, "--set", "ball.friction=-0.2"], ["ball.friction",
                                                    ">= 0"]),
    (["run", BALL, "--set", "controller.gait=gallop"], ["controller.gait",
                                                        "trot"]),
    (["run", BALL, "--set", "controller.kind=pid"], ["controller.kind",
                                                     "proposed"]),
    (["run", BALL, "--set", "reference.kind=waypoints", "--set",
      "reference.waypoints_file=missing.csv"], ["reference.waypoints_file",
                                                "missing.csv"]),
    (["run", str(DIAGRAMS / "no_such_scenario.yaml")],
     ["no_such_scenario.yaml", "no such scenario file"]),
    (["run", BALL, "--set", "ballmass"], ["--set", "KEY=VALUE"]),
    (["run", STAND, "--duration", "0"], ["--duration", "> 0"]),
    (["run", STAND, "--duration", "-1"], ["--duration", "> 0"]),
    (["run", STAND, "--duration", "abc"], ["--duration"]),
    (["frobnicate"], ["frobnicate"]),
    ([], ["command"]),
    (["run", BALL, "--set", "reference.lean=sideways"],
     ["reference.lean", "sideways", "com", "trunk"]),
    # A part that cannot act where it is asked for (test_part_switches.py).
    (["run", BALL, "--set", "controller.add=[ball_task]"],
     ["controller.add", "ball_task", "changes nothing", "rolling_contact"]),
]
IDS = [" ".join(a[1:] if len(a) > 1 else a).replace(str(DIAGRAMS) + "/", "")
       for a, _ in BAD_INPUT]


@pytest.mark.parametrize("args, fragments", BAD_INPUT, ids=IDS)
def test_bad_input_in_process(args, fragments, capsys):
    assert cli.main(args) == 2
    captured = capsys.readouterr()
    lines = _lines(captured.err)
    assert len(lines) == 1, captured.err
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert "Traceback" not in captured.err


def test_bad_lean_in_a_scenario_file_exits_2(tmp_path, capsys):
    """`reference.lean: sideways` written in the file (not --set)."""
    path = tmp_path / "lean.yaml"
    path.write_text("ball:\n  radius: 1.0\nreference:\n  kind: circle\n"
                    "  lean: sideways\n")
    assert cli.main(["run", str(path), "--quiet", "--output",
                     str(tmp_path / "out")]) == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 1, lines
    for fragment in ("lean.yaml", "reference.lean", "sideways", "com",
                     "trunk"):
        assert fragment in lines[0], (fragment, lines[0])


@pytest.mark.parametrize("args, fragments", [
    BAD_INPUT[1], BAD_INPUT[3], BAD_INPUT[9], BAD_INPUT[10], BAD_INPUT[11],
    BAD_INPUT[12]], ids=[IDS[i] for i in (1, 3, 9, 10, 11, 12)])
def test_bad_input_subprocess(args, fragments):
    result = _ballbot(*args)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = _lines(result.stderr)
    assert len(lines) == 1, result.stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    assert result.stdout == ""


def test_list_prints_one_line_per_diagram():
    result = _ballbot("list")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    lines = _lines(result.stdout)
    files = sorted(DIAGRAMS.glob("*.yaml"))
    assert len(lines) == len(files)
    for line, path in zip(lines, files):
        name, description = line.split(None, 1)
        assert name == path.stem
        assert description.strip() == yaml.safe_load(
            path.read_text())["description"]
        assert "invalid" not in description


def test_list_marks_invalid_scenarios(tmp_path, capsys):
    (tmp_path / "good.yaml").write_text("description: fine\n")
    (tmp_path / "bad.yaml").write_text("duration: -3\n")
    assert cli.main(["list", "--dir", str(tmp_path)]) == 0
    lines = _lines(capsys.readouterr().out)
    assert len(lines) == 2
    assert lines[0].startswith("bad") and "invalid" in lines[0]
    assert "duration" in lines[0]
    assert lines[1].split() == ["good", "fine"]


def test_scenario_by_name_resolves_to_diagrams():
    assert cli.resolve_scenario_path("stand_flat") == (
        DIAGRAMS / "stand_flat.yaml")


def test_short_run_writes_outputs(tmp_path):
    out = tmp_path / "out"
    result = _ballbot("run", STAND, "--duration", "0.3", "--output",
                      str(out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "Traceback" not in result.stderr
    summary = json.loads((out / "summary.json").read_text())
    missing = set(SUMMARY_KEYS) - set(summary)
    assert not missing
    assert summary["scenario"] == "stand_flat"
    assert summary["sim_time_s"] == pytest.approx(0.3, abs=1e-6)
    assert summary["fell"] is False
    log = np.load(out / "log.npz")
    t = log["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.3, abs=1e-9)
    arrays = [k for k in log.files if k != "time" and
              not k.endswith("__names")]
    assert "robot_state" in arrays and "foot_forces" in arrays
    for name in arrays:
        data = log[name]
        names = log[f"{name}__names"]
        assert data.shape == (t.size, names.size), name
        assert np.all(np.isfinite(data)), name
    assert list(log["robot_state__names"][:7]) == [
        "body_qw", "body_qx", "body_qy", "body_qz", "body_x", "body_y",
        "body_z"]
    html = (out / "replay.html").read_text()
    assert "<html" in html.lower() and len(html) > 10000
    assert (out / "trunk_and_ball.png").stat().st_size > 1000
    assert (out / "trunk_and_ball.png").read_bytes()[:8] == (
        b"\x89PNG\r\n\x1a\n")


@pytest.mark.parametrize("value", ["inf", "nan"])
def test_non_finite_duration_is_bad_input(value, monkeypatch, capsys,
                                          tmp_path):
    """--duration inf would simulate forever: it is refused like a scenario
    file's `duration: .inf` ("must be finite").  simulate is replaced so that
    a missing check fails at once instead of running forever."""
    import drake_ballbot.run.simulation as simulation

    def no_simulation(*args, **kwargs):
        raise AssertionError(f"simulate() called for --duration {value}")

    monkeypatch.setattr(simulation, "simulate", no_simulation)
    monkeypatch.setattr(simulation, "make_meshcat", lambda *a, **k: None)
    code = cli.main(["run", STAND, "--duration", value, "--quiet",
                     "--output", str(tmp_path / "out")])
    assert code == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 1 and "--duration" in lines[0]


# --------------------------------------------------------------------------
# ballbot diagram


def test_diagram_writes_the_graph_the_svg_and_the_ports(tmp_path, capsys):
    import shutil
    base = tmp_path / "d" / "loop"
    ports = tmp_path / "ports.md"
    assert cli.main(["diagram", BALL, "--output", str(base) + ".svg",
                     "--ports", str(ports)]) == 0
    dot = (base.with_suffix(".dot")).read_text()
    assert dot.startswith("digraph") and "controller" in dot
    if shutil.which("dot"):
        assert "<svg" in base.with_suffix(".svg").read_text()
    table = ports.read_text()
    assert "### `ballbot/plant` (MultibodyPlant)" in table
    assert "| input | `robot_state` | 37 |" in table     # the controller's
    assert "| output | `contact_results` | abstract |" in table
    for part in ("gait", "reference", "mpc", "footholds", "swing", "wbic"):
        assert f"`{part}`" in table.split("## Systems")[0]
    assert "Traceback" not in capsys.readouterr().err


def test_diagram_without_graphviz_writes_the_dot_and_says_so(
        tmp_path, capsys, monkeypatch):
    import shutil
    monkeypatch.setattr(shutil, "which", lambda name: None)
    base = tmp_path / "loop"
    assert cli.main(["diagram", STAND, "--output", str(base)]) == 0
    assert base.with_suffix(".dot").is_file()
    assert not base.with_suffix(".svg").exists()
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and "dot" in err[0] and "graphviz" in err[0]


def test_diagram_bad_input_is_one_line(tmp_path, capsys):
    assert cli.main(["diagram", BALL, "--max-depth", "0", "--output",
                     str(tmp_path / "x")]) == 2
    assert cli.main(["diagram", BALL, "--set", "ball.pressure=5"]) == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 2 and "--max-depth" in lines[0]
    assert "ball.pressure" in lines[1]


def test_the_docs_ports_page_is_what_the_command_writes():
    """docs/ports.md is `make diagram`'s output for the code as it is (a
    change of the systems' ports shows here: run `make diagram`)."""
    from drake_ballbot.run.diagram import ports_markdown
    from drake_ballbot.scenario import load_scenario
    from drake_ballbot.run.simulation import build_simulation
    page = ROOT / "docs" / "ports.md"
    command = ("ballbot diagram ball_circle_sensors --output "
               "docs/diagram.svg --ports docs/ports.md")
    assert command in (ROOT / "Makefile").read_text().replace(
        "\\\n\t\t", "")
    sim = build_simulation(load_scenario(DIAGRAMS /
                                         "ball_circle_sensors.yaml"))
    assert page.read_text() == ports_markdown(sim, command)
    assert (ROOT / "docs" / "diagram.svg").read_text().count("<svg") == 1


# --------------------------------------------------------------------------
# Drake's log


def _drake_warning():
    """A warning from Drake's C++ (its URDF parser on a tag it ignores),
    which reaches Python's logging as the logger "drake"."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    parser.AddModelsFromString(
        '<robot name="r"><link name="a"/><link name="b"><inertial><mass '
        'value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" '
        'iyz="0"/></inertial></link><joint name="j" type="revolute"><parent '
        'link="a"/><child link="b"/><axis xyz="0 0 1"/><limit effort="1" '
        'velocity="1" lower="0" upper="1"/><safety_controller '
        'k_velocity="1"/></joint></robot>', "urdf")


@pytest.fixture
def drake_logger():
    import logging
    logger = logging.getLogger("drake")
    saved = logger.level, logger.propagate, list(logger.handlers)
    yield logger
    logger.setLevel(saved[0])
    logger.propagate = saved[1]
    logger.handlers[:] = saved[2]


@pytest.mark.parametrize("verbose, env, shown", [
    (False, None, False), (True, None, True), (False, "warning", True),
    (False, "error", False)])
def test_drake_warnings_show_with_verbose_or_the_environment(
        verbose, env, shown, drake_logger, monkeypatch, capsys):
    from drake_ballbot.run import logs
    if env is None:
        monkeypatch.delenv(logs.DRAKE_LOG_ENV, raising=False)
    else:
        monkeypatch.setenv(logs.DRAKE_LOG_ENV, env)
    logs.configure_drake_logs(verbose=verbose)
    _drake_warning()
    err = capsys.readouterr().err
    assert ("drake WARNING:" in err and "safety_controller" in err) == shown
    assert drake_logger.propagate is False


def test_a_bad_drake_log_level_is_bad_input(drake_logger, monkeypatch,
                                            capsys):
    from drake_ballbot.run import logs
    monkeypatch.setenv(logs.DRAKE_LOG_ENV, "loud")
    assert cli.main(["list"]) == 2
    lines = _lines(capsys.readouterr().err)
    assert len(lines) == 1 and logs.DRAKE_LOG_ENV in lines[0]
    assert "warning" in lines[0]
