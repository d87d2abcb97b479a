"""Scenario loading (drake_ballbot.scenario): the diagrams load, dotted
overrides apply, dump/load round-trips, and every bad input raises a one-line
ScenarioError naming the key and what is allowed."""

import dataclasses as dc

import pytest
import yaml

from drake_ballbot import scenario as sc
from drake_ballbot.scenario import (
    Scenario,
    ScenarioError,
    dump_scenario,
    load_scenario,
    scenario_from_data,
)

from conftest import DIAGRAMS

DIAGRAM_FILES = sorted(DIAGRAMS.glob("*.yaml"))
BALL_FILE = DIAGRAMS / "ball_hold.yaml"
FLAT_FILE = DIAGRAMS / "stand_flat.yaml"


def _comparable(scenario):
    data = dc.asdict(scenario)
    data.pop("name")
    data.pop("source_dir")
    data.pop("rule_defaults")   # what loading filled in, not a value
    return data


def test_there_are_diagrams():
    names = {p.stem for p in DIAGRAM_FILES}
    assert {"stand_flat", "ball_passive", "flat_trot", "ball_hold"} <= names


@pytest.mark.parametrize("path", DIAGRAM_FILES, ids=lambda p: p.stem)
def test_every_diagram_loads(path):
    s = load_scenario(path)
    assert isinstance(s, Scenario)
    assert s.name == path.stem
    assert s.description
    raw = yaml.safe_load(path.read_text())
    assert (s.ball is None) == (raw.get("ball") is None)
    assert s.duration == pytest.approx(raw.get("duration", 10.0))
    assert s.reference.kind  # defaulted when empty


@pytest.mark.parametrize("path", DIAGRAM_FILES, ids=lambda p: p.stem)
def test_dump_round_trips(path):
    s = load_scenario(path)
    text = dump_scenario(s)
    # source_dir is not part of the YAML; waypoints files resolve against it.
    again = scenario_from_data(yaml.safe_load(text), source_dir=s.source_dir)
    assert _comparable(again) == _comparable(s)


def test_dump_round_trips_non_defaults():
    s = load_scenario(BALL_FILE, [
        "ball.mass=0.5", "ball.shell=true", "ball.initial_position=[0.1, 2]",
        "controller.mpc.horizon=12", "reference.kind=circle",
        "disturbances=[{time: 2.0, impulse: [1, 2, 3], body: ball}]",
        "initial.robot_offset=[0.05, -0.02]"])
    again = scenario_from_data(yaml.safe_load(dump_scenario(s)))
    assert _comparable(again) == _comparable(s)
    assert again.disturbances[0].body == "ball"
    assert again.controller.mpc.horizon == 12


def test_defaults_of_reference_kind():
    assert scenario_from_data({}).reference.kind == "velocity"
    assert scenario_from_data({"ball": {}}).reference.kind == "hold"


def test_overrides_apply():
    s = load_scenario(BALL_FILE, ["ball.mass=0.5", "duration=3",
                                  "controller.mpc.horizon=8",
                                  "controller.gait=pronk",
                                  "initial.robot_offset=[0.1, -0.05]"])
    assert s.ball.mass == 0.5
    assert s.ball.radius == 1.0  # untouched keys keep the file's values
    assert s.duration == 3.0
    assert s.controller.mpc.horizon == 8
    assert s.controller.gait == "pronk"
    assert s.initial.robot_offset == [0.1, -0.05]
    assert load_scenario(BALL_FILE).ball.mass == 2.0


def test_override_creates_ball_section_on_flat_scenario():
    assert load_scenario(FLAT_FILE).ball is None
    s = load_scenario(FLAT_FILE, ["ball.mass=0.5"])
    assert s.ball is not None
    assert s.ball.mass == 0.5
    assert s.ball.radius == sc.BallConfig().radius
    assert s.reference.kind == "hold"


def test_override_ball_null_removes_ball():
    s = load_scenario(BALL_FILE, ["ball=null", "reference.kind=velocity"])
    assert s.ball is None
    assert s.controller.kind == "proposed"


def test_loaded_scenario_records_its_source(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("duration: 2.5\n")
    s = load_scenario(path)
    assert s.name == "mine"
    assert s.source_dir == str(tmp_path.resolve())
    assert s.duration == 2.5


def _assert_one_line(error, *fragments):
    message = str(error.value)
    assert "\n" not in message, message
    for fragment in fragments:
        assert fragment in message, (fragment, message)


# (overrides, fragments the message must contain)
BAD_OVERRIDES = [
    (["foo=1"], ["'foo'", "allowed", "duration", "ball"]),
    (["ball.mas=1"], ["'ball.mas'", "allowed", "mass", "radius"]),
    (["controller.mpc.horizn=3"], ["controller.mpc.horizn", "horizon"]),
    (["duration=abc"], ["duration", "a number", "abc"]),
    (["controller.mpc.horizon=1.5"], ["controller.mpc.horizon",
                                      "an integer"]),
    (["ball.shell=3"], ["ball.shell", "true or false"]),
    (["reference.kd_velocity_schedule=linear"],
     ["reference.kd_velocity_schedule", "linear", "rocking", "constant"]),
    (["reference.lean=sideways"],
     ["reference.lean", "sideways", "com", "trunk"]),
    (["ball.radius=0"], ["ball.radius", "> 0"]),
    (["ball.radius=-0.5"], ["ball.radius", "> 0"]),
    (["ball.mass=0"], ["ball.mass", "> 0"]),
    (["ball.mass=-2"], ["ball.mass", "> 0"]),
    (["ball.friction=-0.1"], ["ball.friction", ">= 0"]),
    (["ground.friction=-0.1"], ["ground.friction", ">= 0"]),
    (["controller.gait=gallop"], ["controller.gait", "gallop", "trot",
                                  "bound", "pronk", "pace", "stand"]),
    (["controller.kind=pid"], ["controller.kind", "pid", "proposed",
                               "paper", "baseline", "stand"]),
    (["reference.kind=waypoints"], ["reference.waypoints_file", "CSV"]),
    (["reference.kind=waypoints", "reference.waypoints_file=nope.csv"],
     ["reference.waypoints_file", "nope.csv", "no such file"]),
    (["reference.kind=velocity"], ["reference.kind", "velocity", "hold"]),
    (["duration=-1"], ["duration", "> 0"]),
    (["duration=.inf"], ["duration", "finite"]),
    (["ball=3"], ["ball", "mapping"]),
    (["ball.initial_position=[1]"], ["ball.initial_position", "2 numbers"]),
    (["controller.ablate=[foot_placement,wings]"],
     ["controller.ablate[1]", "wings", "equivalent_mass", "force_reference",
      "torque_tracking", "foot_placement", "rolling_contact", "force_split",
      "ball_task", "zero_torque_projection", "ball_bias",
      "horizontal_force_weight", "stance_damping", "rolling_lever_arms",
      "surface_raibert", "landing_velocity", "lean_feedforward",
      "relative_damping", "rocking_schedule", "acceleration_feedforward",
      "weight_torque", "moving_support"]),
    (["controller.add=[magic]"], ["controller.add[0]", "magic",
                                  "rolling_contact"]),
    (["controller.ablate=torque_tracking"], ["controller.ablate",
                                             "a list"]),
    (["controller.wbic.ball_contact=glue"],
     ["controller.wbic.ball_contact", "planned", "reaction"]),
    (["controller.foot_placement.force_weight=0"],
     ["controller.foot_placement.force_weight", "> 0"]),
]


def test_every_ablation_is_accepted_and_switches_its_part_off():
    from drake_ballbot.control.controller import controller_parts
    from drake_ballbot.scenario import ABLATIONS, DEFAULT_PARTS, PART_GROUPS
    default = controller_parts(load_scenario(BALL_FILE))
    assert {name for name, on in default.items() if on} == set(DEFAULT_PARTS)
    everything = load_scenario(BALL_FILE, [
        f"controller.add=[{','.join(ABLATIONS)}]"])
    assert all(controller_parts(everything).values())
    for part in ABLATIONS:
        scenario = load_scenario(BALL_FILE, [
            f"controller.add=[{','.join(ABLATIONS)}]",
            f"controller.ablate=[{part}]"])
        assert scenario.controller.ablate == [part]
        parts = controller_parts(scenario)
        off = PART_GROUPS.get(part, (part,))
        assert not any(parts[name] for name in off)
        assert all(on for name, on in parts.items() if name not in off)


def test_the_parts_off_by_default_are_the_ones_the_monte_carlo_cleared():
    # docs/results.md "Which parts are on": the parts the proposed
    # controller leaves off; `add` restores each.
    from drake_ballbot.control.controller import controller_parts
    from drake_ballbot.scenario import DEFAULT_PARTS, PART_NAMES
    off = set(PART_NAMES) - set(DEFAULT_PARTS)
    assert off == {"force_reference", "horizontal_force_weight",
                   "foot_placement", "stance_damping", "rolling_contact",
                   "ball_task", "rolling_lever_arms", "weight_torque"}
    for part in off:
        parts = controller_parts(load_scenario(
            BALL_FILE, [f"controller.add=[{part}]"]))
        assert {name for name, on in parts.items() if on} == (
            set(DEFAULT_PARTS) | {part})


def test_a_tilting_trunk_gets_the_rolling_lever_arms():
    from drake_ballbot.control.controller import controller_parts
    trunk = controller_parts(load_scenario(BALL_FILE,
                                           ["reference.lean=trunk"]))
    assert trunk["rolling_lever_arms"]
    assert not controller_parts(load_scenario(BALL_FILE))[
        "rolling_lever_arms"]
    assert not controller_parts(load_scenario(BALL_FILE, [
        "reference.lean=trunk", "controller.ablate=[rolling_lever_arms]"]))[
        "rolling_lever_arms"]


def test_each_kind_has_its_parts_and_add_switches_one_on():
    from drake_ballbot.control.controller import controller_parts
    from drake_ballbot.scenario import PAPER_PARTS
    paper_set = {"equivalent_mass", "force_reference", "foot_placement",
                 "stance_damping"}
    paper = controller_parts(load_scenario(BALL_FILE,
                                           ["controller.kind=paper"]))
    assert {name for name, on in paper.items() if on} == paper_set
    assert set(PAPER_PARTS) == paper_set
    baseline = controller_parts(load_scenario(
        BALL_FILE, ["controller.kind=baseline"]))
    assert {name for name, on in baseline.items() if on} == {
        "lean_feedforward", "relative_damping", "rocking_schedule"}
    plus = controller_parts(load_scenario(BALL_FILE, [
        "controller.kind=paper", "controller.add=[moving_support]"]))
    assert {name for name, on in plus.items() if on} == paper_set | {
        "rolling_lever_arms", "surface_raibert", "landing_velocity"}
    flat = controller_parts(load_scenario(FLAT_FILE))
    assert not any(flat.values())


@pytest.mark.parametrize("overrides, fragments", BAD_OVERRIDES,
                         ids=[";".join(o) for o, _ in BAD_OVERRIDES])
def test_bad_values_raise_one_line_error(overrides, fragments):
    with pytest.raises(ScenarioError) as error:
        load_scenario(BALL_FILE, overrides)
    _assert_one_line(error, str(BALL_FILE), *fragments)


def test_unknown_nested_key_in_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("ball:\n  radius: 1.0\n  mas: 2.0\n")
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    _assert_one_line(error, str(path), "'ball.mas'", "allowed", "mass")


def test_flat_reference_kind_rejected_on_flat_ground():
    with pytest.raises(ScenarioError) as error:
        load_scenario(FLAT_FILE, ["reference.kind=hold"])
    _assert_one_line(error, "reference.kind", "hold", "velocity")


def test_missing_scenario_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    _assert_one_line(error, str(path), "no such scenario file")


def test_invalid_yaml_file(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("duration: [1, 2\n")
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    _assert_one_line(error, str(path), "not valid YAML")


def test_top_level_must_be_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError) as error:
        load_scenario(path)
    _assert_one_line(error, str(path), "mapping")


@pytest.mark.parametrize("override", ["ballmass", "=3", "ball.mass"])
def test_malformed_set(override):
    with pytest.raises(ScenarioError) as error:
        load_scenario(BALL_FILE, [override])
    _assert_one_line(error, "--set", "KEY=VALUE")


def test_override_through_a_value_is_refused():
    with pytest.raises(ScenarioError) as error:
        load_scenario(BALL_FILE, ["ball.mass.x=3"])
    _assert_one_line(error, "ball.mass", "not a section")


def test_waypoints_file_resolved_against_scenario_folder(tmp_path):
    (tmp_path / "path.csv").write_text("t,x,y\n0,0,0\n1,1,0\n")
    scenario_file = tmp_path / "wp.yaml"
    scenario_file.write_text(
        "ball: {}\nreference:\n  kind: waypoints\n"
        "  waypoints_file: path.csv\n")
    s = load_scenario(scenario_file)
    assert sc.waypoints_path(s) == tmp_path.resolve() / "path.csv"


def test_scenario_from_data_errors_are_one_line():
    with pytest.raises(ScenarioError) as error:
        scenario_from_data({"ball": {"radius": 0.0}})
    _assert_one_line(error, "ball.radius", "> 0")
    with pytest.raises(ScenarioError) as error:
        scenario_from_data({"duration": "abc"})
    _assert_one_line(error, "duration", "a number")


def test_override_addresses_a_list_element_by_index():
    """`--set initial.robot_offset.0=0.05` sets one element; a list the file
    does not have starts from the schema's default."""
    s = load_scenario(BALL_FILE, ["initial.robot_offset.0=0.05",
                                  "controller.mpc.state_weights.5=40"])
    assert s.initial.robot_offset == [0.05, 0.0]
    weights = sc.MpcConfig().state_weights
    weights[5] = 40.0
    assert s.controller.mpc.state_weights == weights
    push_file = DIAGRAMS / "ball_push.yaml"
    pushes = load_scenario(push_file, ["disturbances.1.time=5"]).disturbances
    assert pushes[1].time == 5.0
    assert pushes[0] == load_scenario(push_file).disturbances[0]


@pytest.mark.parametrize("override, fragments", [
    ("initial.robot_offset.2=1", ["initial.robot_offset", "2 elements"]),
    ("initial.robot_offset.x=1", ["initial.robot_offset", "a list", "index"]),
    ("disturbances.0.time=1", ["disturbances", "empty list"]),
    ("initial.robot_offset.0=abc", ["initial.robot_offset[0]", "a number"]),
])
def test_bad_list_index_override(override, fragments):
    with pytest.raises(ScenarioError) as error:
        load_scenario(BALL_FILE, [override])
    _assert_one_line(error, *fragments)


def test_the_baseline_has_its_own_default_gains():
    from drake_ballbot.scenario import BASELINE_DEFAULTS
    circle = DIAGRAMS / "ball_circle.yaml"
    proposed = load_scenario(circle)
    baseline = load_scenario(circle, ["controller.kind=baseline"])
    assert baseline.reference.gains.kd_velocity == BASELINE_DEFAULTS[
        "reference.gains.kd_velocity"]
    assert baseline.controller.gait_cycle == BASELINE_DEFAULTS[
        "controller.gait_cycle"]
    assert (proposed.reference.gains.kd_velocity
            != baseline.reference.gains.kd_velocity)
    # The baseline's circle gains were searched with a constant damping;
    # its hold and ramp gains with the rocking schedule, as the proposed
    # controller has it.
    assert proposed.reference.kd_velocity_schedule == "rocking"
    assert baseline.reference.kd_velocity_schedule == "constant"
    assert load_scenario(BALL_FILE, [
        "controller.kind=baseline"]).reference.kd_velocity_schedule == (
        "rocking")
    # A value the scenario sets wins over the baseline's default.
    mine = load_scenario(circle, ["controller.kind=baseline",
                                  "reference.gains.kd_velocity=0.7"])
    assert mine.reference.gains.kd_velocity == 0.7
    assert mine.controller.gait_cycle == BASELINE_DEFAULTS[
        "controller.gait_cycle"]


@pytest.mark.parametrize("scenario, kind", [
    ("ball_hold.yaml", "hold"), ("ball_ramp.yaml", "ramp"),
    ("ball_circle.yaml", "circle"), ("ball_line.yaml", "line")])
def test_the_baseline_is_tuned_for_its_task(scenario, kind):
    from drake_ballbot.scenario import (
        BASELINE_TASK_DEFAULTS,
        baseline_defaults,
    )
    loaded = load_scenario(DIAGRAMS / scenario, ["controller.kind=baseline"])
    assert loaded.reference.kind == kind
    expected = baseline_defaults(kind)
    assert loaded.reference.gains.kp_velocity == expected[
        "reference.gains.kp_velocity"]
    assert loaded.controller.wbic.floating_base_weight == expected[
        "controller.wbic.floating_base_weight"]
    assert (kind in BASELINE_TASK_DEFAULTS) == (
        expected["controller.gait_cycle"]
        != baseline_defaults("circle")["controller.gait_cycle"])
    # The task follows an override of reference.kind.
    moved = load_scenario(DIAGRAMS / "ball_hold.yaml", [
        "controller.kind=baseline", f"reference.kind={kind}"])
    assert moved.controller.gait_cycle == expected["controller.gait_cycle"]


def test_a_small_inflated_ball_gets_the_lower_stance():
    """Below SMALL_SOFT_BALL_RADIUS an inflated ball gets
    SMALL_INFLATED_BALL_DEFAULTS' stance height unless the scenario sets
    one; a larger inflated ball, a rigid one and the FEM ball keep the
    schema's."""
    from drake_ballbot.scenario import (
        SMALL_INFLATED_BALL_DEFAULTS,
        SMALL_SOFT_BALL_RADIUS,
        InitialConfig,
    )
    low = SMALL_INFLATED_BALL_DEFAULTS["initial.stance_height"]
    assert low < InitialConfig().stance_height
    yoga = DIAGRAMS / "yoga_ball_hold.yaml"
    assert load_scenario(yoga).initial.stance_height == low
    mine = load_scenario(yoga, ["initial.stance_height=0.3"])
    assert mine.initial.stance_height == 0.3
    large = load_scenario(yoga, [f"ball.radius={SMALL_SOFT_BALL_RADIUS}"])
    rigid = load_scenario(yoga, ["ball.kind=rigid", "ball.shell=false"])
    fem = load_scenario(DIAGRAMS / "yoga_ball_deformable.yaml")
    assert fem.ball.radius < SMALL_SOFT_BALL_RADIUS
    for own in (large, rigid, fem):
        assert own.initial.stance_height == InitialConfig().stance_height
    # The proposed controller's footholds lose their velocity feedback
    # there; the baseline keeps its own searched gain.
    from drake_ballbot.scenario import (
        PROPOSED_SMALL_INFLATED_BALL_DEFAULTS,
        SwingConfig,
    )
    gain = PROPOSED_SMALL_INFLATED_BALL_DEFAULTS[
        "controller.swing.velocity_gain"]
    assert gain != SwingConfig().velocity_gain
    assert load_scenario(yoga).controller.swing.velocity_gain == gain
    for own in (large, rigid, fem):
        assert own.controller.swing.velocity_gain == (
            SwingConfig().velocity_gain)
    baseline = load_scenario(yoga, ["controller.kind=baseline"])
    assert baseline.controller.swing.velocity_gain not in (
        gain, SwingConfig().velocity_gain)
    # And the path error's integral: the proposed controller's only.
    from drake_ballbot.scenario import BallPdGains
    ki = PROPOSED_SMALL_INFLATED_BALL_DEFAULTS["reference.gains.ki_path"]
    assert ki > 0 and BallPdGains().ki_path == 0
    assert load_scenario(yoga).reference.gains.ki_path == ki
    assert load_scenario(
        yoga, ["reference.gains.ki_path=0"]).reference.gains.ki_path == 0
    for own in (large, rigid, fem, baseline,
                load_scenario(yoga, ["controller.kind=paper"])):
        assert own.reference.gains.ki_path == 0


@pytest.mark.parametrize("kind", ["proposed", "baseline", "paper"])
def test_a_small_soft_ball_gets_the_shorter_gait_cycle(kind):
    """Every controller on an inflated or deformable ball below
    SMALL_SOFT_BALL_RADIUS gets SMALL_SOFT_BALL_DEFAULTS' cycle unless the
    scenario sets one; a larger soft ball and a rigid one keep the
    controller's own; every soft ball gets the estimator's motion tilt
    reference, a rigid one the at-rest reference."""
    from drake_ballbot.scenario import (
        SMALL_SOFT_BALL_DEFAULTS,
        SMALL_SOFT_BALL_RADIUS,
        Scenario,
    )
    soft_cycle = SMALL_SOFT_BALL_DEFAULTS["controller.gait_cycle"]
    yoga = DIAGRAMS / "yoga_ball_hold.yaml"
    soft = load_scenario(yoga, [f"controller.kind={kind}"])
    assert soft.ball.kind == "inflated"
    assert soft.ball.radius < SMALL_SOFT_BALL_RADIUS
    assert soft.controller.gait_cycle == soft_cycle
    mine = load_scenario(yoga, [f"controller.kind={kind}",
                                "controller.gait_cycle=0.3"])
    assert mine.controller.gait_cycle == 0.3
    large = load_scenario(yoga, [f"controller.kind={kind}",
                                 f"ball.radius={SMALL_SOFT_BALL_RADIUS}"])
    rigid = load_scenario(yoga, [f"controller.kind={kind}",
                                 "ball.kind=rigid", "ball.shell=false"])
    for own in (large, rigid):
        assert own.controller.gait_cycle != soft_cycle
    assert large.controller.gait_cycle == rigid.controller.gait_cycle
    # A ball section without a radius is the schema's default ball, and
    # gets the cycle that radius calls for.
    from drake_ballbot.scenario import BallConfig
    unset = scenario_from_data({"ball": {"kind": "inflated", "shell": True,
                                         "pressure": 2000.0, "mass": 1.0}})
    assert unset.ball.radius == BallConfig().radius
    assert (unset.controller.gait_cycle == soft_cycle) == (
        BallConfig().radius < SMALL_SOFT_BALL_RADIUS)
    assert soft.estimation.tilt_reference == "motion"
    assert large.estimation.tilt_reference == "motion"
    assert rigid.estimation.tilt_reference == "gravity"
    if kind not in ("baseline", "paper"):   # both have searched cycles
        assert rigid.controller.gait_cycle == Scenario().controller.gait_cycle


def test_flat_ground_keeps_the_plain_defaults():
    """The baseline's defaults were searched on the ball; the flat-ground
    stack (controller.kind baseline too) keeps the gains it was tuned
    with, and gets the ball's once the ball is set."""
    from drake_ballbot.scenario import Scenario, baseline_defaults
    plain = Scenario()
    flat = load_scenario(DIAGRAMS / "flat_bound.yaml")
    assert flat.controller.kind == "baseline" and flat.ball is None
    assert flat.controller.gait_cycle == plain.controller.gait_cycle
    assert (flat.controller.swing.velocity_gain
            == plain.controller.swing.velocity_gain)
    assert (flat.controller.wbic.floating_base_weight
            == plain.controller.wbic.floating_base_weight)
    on_ball = load_scenario(DIAGRAMS / "flat_bound.yaml", ["ball.radius=1.0"])
    assert on_ball.controller.gait_cycle == baseline_defaults(
        on_ball.reference.kind)["controller.gait_cycle"]
