"""A run folder is enough to rerun it: scenario.yaml (the scenario as it
ran, every key its kinds use, the rules' values marked) reloads to the
same Scenario, run.json records the command, seeds, versions, commit and
machine, and a short closed-loop run rerun from its scenario.yaml gives
the same summary figures, bit for bit."""

import dataclasses as dc
import json
import subprocess

import pytest

from drake_ballbot import cli
from drake_ballbot.run import provenance
from drake_ballbot.scenario import (
    SMALL_SOFT_BALL_DEFAULTS,
    SMALL_SOFT_BALL_RADIUS,
    ScenarioError,
    load_scenario,
)
from drake_ballbot.scenario.kinds import unused_keys
from drake_ballbot.scenario.names import waypoints_path
from drake_ballbot.scenario.writing import (
    SCENARIO_FILE,
    scenario_text,
    write_scenario,
)

from conftest import DIAGRAMS

DIAGRAM_FILES = sorted(DIAGRAMS.glob("*.yaml"))
# Summary keys that time the run rather than describe it.
TIMING = ("wall_time_s", "real_time_factor")


def _figures(summary):
    return {k: v for k, v in summary.items()
            if k not in TIMING and "_ms_" not in k}


def _comparable(scenario):
    data = dc.asdict(scenario)
    for key in ("source_dir", "rule_defaults"):
        data.pop(key)
    # The waypoints file is copied beside scenario.yaml: compare its text.
    if scenario.reference.kind == "waypoints":
        data["reference"]["waypoints_file"] = waypoints_path(
            scenario).read_text()
    return data


VARIANTS = [(path, []) for path in DIAGRAM_FILES] + [
    (DIAGRAMS / "yoga_ball_hold.yaml", ["controller.kind=baseline"]),
    (DIAGRAMS / "yoga_ball_line.yaml", ["controller.kind=paper"]),
    (DIAGRAMS / "ball_circle.yaml", ["ball.mass=1.2345678901234567",
                                     "reference.speed=0.1",
                                     "plant.foot_stiffness=1e-5",
                                     "seed=12"]),
    (DIAGRAMS / "ball_hold.yaml", ["controller.kind=baseline"]),
    (DIAGRAMS / "stand_flat.yaml", ["description='on: null'"]),
]


@pytest.mark.parametrize("path, overrides", VARIANTS,
                         ids=[f"{p.stem} {' '.join(o)}" for p, o in VARIANTS])
def test_the_written_scenario_reloads_to_the_same_scenario(path, overrides,
                                                           tmp_path):
    original = load_scenario(path, overrides)
    written = write_scenario(original, tmp_path)
    assert written == tmp_path / SCENARIO_FILE
    again = load_scenario(written)
    assert again.name == original.name
    assert _comparable(again) == _comparable(original)
    # Written once more, it is the same text but for the rules' comments
    # (the values are now the file's own).
    # Only rules for keys the file leaves out (unused) apply again.
    from drake_ballbot.scenario.kinds import is_unused
    assert all(is_unused(key, unused_keys(again))
               for key in again.rule_defaults)
    assert "DEFAULTS)" not in scenario_text(again)
    assert _comparable(load_scenario(write_scenario(again, tmp_path))) == (
        _comparable(original))


def test_the_rules_values_are_marked_and_stay_when_the_radius_changes(
        tmp_path):
    """yoga_ball_line's gait cycle comes from SMALL_SOFT_BALL_DEFAULTS; the
    written file says so on its line, and sets it: edited to a ball above
    SMALL_SOFT_BALL_RADIUS it keeps 0.2 s, where --set on the original
    file (the rule applying again) gives the controller's own 0.26 s."""
    yoga = DIAGRAMS / "yoga_ball_line.yaml"
    text = write_scenario(load_scenario(yoga), tmp_path).read_text()
    cycle = SMALL_SOFT_BALL_DEFAULTS["controller.gait_cycle"]
    assert (f"  gait_cycle: {cycle}  # default for an inflated ball under "
            f"R {SMALL_SOFT_BALL_RADIUS:g} m (SMALL_SOFT_BALL_DEFAULTS)"
            in text)
    assert "does NOT apply the rule" in text
    assert "ki_path: 0.2  # default for the proposed controller" in text
    large = SMALL_SOFT_BALL_RADIUS + 0.1
    edited = tmp_path / "edited.yaml"
    edited.write_text(text.replace("radius: 0.325", f"radius: {large}"))
    assert load_scenario(edited).controller.gait_cycle == cycle
    assert load_scenario(yoga, [f"ball.radius={large}"]).controller \
        .gait_cycle != cycle


def test_keys_the_kinds_do_not_use_are_left_out(tmp_path):
    rigid = scenario_text(load_scenario(DIAGRAMS / "ball_line.yaml"))
    assert "pressure:" not in rigid and "youngs_modulus" not in rigid
    assert "hydroelastic_modulus:" in rigid
    reference = rigid.split("\nreference:\n", 1)[1].split("\n", 12)
    assert not any(line.startswith("  radius:") for line in reference)
    assert "sensors:" not in rigid          # estimation.kind true_state
    inflated = scenario_text(load_scenario(DIAGRAMS / "yoga_ball_line.yaml"))
    assert "pressure: 1600.0" in inflated
    assert "\n  hydroelastic_modulus" not in inflated
    stand = scenario_text(load_scenario(DIAGRAMS / "stand_flat.yaml"))
    assert "  mpc:" not in stand and "  stand:" in stand
    assert "gains:" not in stand            # a flat velocity command
    sensors = scenario_text(load_scenario(
        DIAGRAMS / "ball_circle_sensors.yaml"))
    assert "sensors:" in sensors and "tilt_gain:" in sensors
    assert unused_keys(load_scenario(DIAGRAMS / "ball_circle_sensors.yaml"))


# --------------------------------------------------------------------------
# Keys the chosen kind does not use.


UNUSED = [
    (DIAGRAMS / "ball_hold.yaml", ["ball.pressure=2000"],
     ["ball.pressure", "ball.kind rigid (the default)",
      "hydroelastic_modulus"]),
    (DIAGRAMS / "yoga_ball_hold.yaml", ["ball.youngs_modulus=2e4"],
     ["ball.youngs_modulus", "ball.kind inflated", "pressure"]),
    (DIAGRAMS / "yoga_ball_hold.yaml", ["ball.dissipation=3"],
     ["ball.dissipation", "ball.kind inflated"]),
    (DIAGRAMS / "yoga_ball_deformable.yaml", ["ball.spin_friction=false"],
     ["ball.spin_friction", "ball.kind deformable", "youngs_modulus"]),
    (DIAGRAMS / "ball_hold.yaml", ["sensors.imu.gyro_noise=0.01"],
     ["sensors.imu.gyro_noise", "estimation.kind true_state"]),
    (DIAGRAMS / "ball_hold.yaml", ["estimation.tilt_gain=1"],
     ["estimation.tilt_gain", "estimation.kind true_state"]),
    (DIAGRAMS / "ball_line.yaml", ["reference.radius=0.5"],
     ["reference.radius", "reference.kind line", "speed, heading"]),
    (DIAGRAMS / "flat_trot.yaml", ["reference.speed=0.5"],
     ["reference.speed", "reference.kind velocity", "vx"]),
    (DIAGRAMS / "stand_flat.yaml", ["controller.mpc.horizon=5"],
     ["controller.mpc.horizon", "controller.kind stand"]),
    (DIAGRAMS / "ball_hold.yaml", ["controller.stand.kp=[1, 1, 1]"],
     ["controller.stand.kp", "controller.kind proposed"]),
]


@pytest.mark.parametrize("path, overrides, fragments", UNUSED,
                         ids=[" ".join(o) for _, o, _ in UNUSED])
def test_a_key_its_kind_does_not_use_is_refused(path, overrides, fragments,
                                                capsys, tmp_path):
    with pytest.raises(ScenarioError) as error:
        load_scenario(path, overrides)
    message = str(error.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    args = ["run", str(path), "--quiet", "--output", str(tmp_path / "out")]
    for override in overrides:
        args += ["--set", override]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert fragments[0] in err


def test_a_file_that_sets_an_unused_key_is_refused(tmp_path):
    path = tmp_path / "rigid.yaml"
    path.write_text("ball:\n  radius: 1.0\n  pressure: 1600\n")
    with pytest.raises(ScenarioError, match="ball.pressure is not used by "
                       "ball.kind rigid"):
        load_scenario(path)


def test_a_kind_changed_by_set_drops_the_files_keys_it_does_not_use():
    """--set ball.kind=rigid on the inflated ball's file: its pressure
    goes (the rigid ball does not read it) rather than being refused;
    --set ball=null on a circle drops the circle's radius."""
    rigid = load_scenario(DIAGRAMS / "yoga_ball_hold.yaml",
                          ["ball.kind=rigid", "ball.shell=false"])
    assert rigid.ball.pressure == 0.0
    flat = load_scenario(DIAGRAMS / "ball_circle.yaml", ["ball=null"])
    assert flat.ball is None and flat.reference.kind == "velocity"
    assert flat.reference.radius == 0.7   # the schema's, not the file's
    with pytest.raises(ScenarioError, match="ball.pressure"):
        load_scenario(DIAGRAMS / "yoga_ball_hold.yaml",
                      ["ball.kind=rigid", "ball.shell=false",
                       "ball.pressure=900"])


# --------------------------------------------------------------------------
# run.json


def test_git_is_null_outside_a_checkout_and_without_git(tmp_path,
                                                        monkeypatch):
    assert provenance.git_commit(tmp_path) == (None, None)
    commit, dirty = provenance.git_commit()
    if commit is not None:
        assert len(commit) == 40 and isinstance(dirty, bool)

    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")
    monkeypatch.setattr(subprocess, "run", no_git)
    assert provenance.git_commit() == (None, None)


def test_the_record_names_what_and_where(tmp_path):
    start = provenance.RunStart(command=["ballbot", "run", "x"],
                                scenario_file=DIAGRAMS / "ball_hold.yaml",
                                overrides=["seed=3"], duration=1.5)
    scenario = load_scenario(DIAGRAMS / "ball_hold.yaml", ["seed=3"])
    record = provenance.run_record(start, scenario)
    assert record["command"] == ["ballbot", "run", "x"]
    assert record["overrides"] == ["seed=3"] and record["duration_s"] == 1.5
    assert record["seeds"] == {"seed": 3}
    assert record["versions"]["drake"] and record["versions"]["numpy"]
    assert record["versions"]["numba"] and record["versions"]["python"]
    assert record["package"]["name"] == "drake-ballbot"
    assert record["machine"]["cpu_count"] >= 1
    assert record["start_time"].endswith("+00:00")
    assert record["wall_time_s"] >= 0
    assert record["git"] is None or set(record["git"]) == {"commit", "dirty"}
    json.dumps(record)


# --------------------------------------------------------------------------
# The closed loop rerun from its folder.


def test_a_run_rerun_from_its_scenario_yaml_gives_the_same_figures(tmp_path):
    """yoga_ball_line for 1.5 s (its rules' values, the duration given on
    the command line) and its rerun from scenario.yaml alone: every
    summary figure but the timing ones is the same number."""
    first, second = tmp_path / "first", tmp_path / "second"
    common = ["--quiet", "--set", "output.replay=false", "--set",
              "output.plots=false"]
    assert cli.main(["run", str(DIAGRAMS / "yoga_ball_line.yaml"),
                     "--duration", "1.5", "--output", str(first),
                     *common]) == 0
    assert cli.main(["run", str(first / SCENARIO_FILE), "--quiet",
                     "--output", str(second)]) == 0
    a = json.loads((first / "summary.json").read_text())
    b = json.loads((second / "summary.json").read_text())
    assert a["sim_time_s"] == pytest.approx(1.5)
    assert _figures(a) == _figures(b)
    record = json.loads((first / "run.json").read_text())
    assert record["duration_s"] == 1.5
    assert record["overrides"] == ["output.replay=false",
                                   "output.plots=false"]
    assert record["command"][:2] == ["ballbot", "run"]
    assert "duration: 1.5" in (first / SCENARIO_FILE).read_text()


def test_a_rerun_of_a_run_folder_goes_beside_it(tmp_path, monkeypatch,
                                                capsys):
    """runs/<name>/scenario.yaml's default output, runs/<name>, is the
    record itself: the rerun goes to runs/<name>-rerun instead, and says
    so in one line."""
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "runs" / "stand_flat"
    folder.mkdir(parents=True)
    write_scenario(load_scenario(DIAGRAMS / "stand_flat.yaml",
                                 ["duration=0.2", "output.replay=false",
                                  "output.plots=false"]), folder)
    record = (folder / SCENARIO_FILE).read_text()
    assert cli.main(["run", "runs/stand_flat/scenario.yaml", "--quiet"]) == 0
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and "stand_flat-rerun" in err[0]
    assert sorted(p.name for p in folder.iterdir()) == [SCENARIO_FILE]
    assert (folder / SCENARIO_FILE).read_text() == record
    rerun = tmp_path / "runs" / "stand_flat-rerun"
    assert (rerun / "summary.json").is_file()


def _lines(text):
    return [line for line in text.splitlines() if line.strip()]
