"""TruthMixer (estimation.use_truth), driven through its ports: the named
parts come from the plant, every other element from the estimate; in a
run the controller reads the mixture while the logs keep the estimator's
own output; bad part names and use_truth without the estimator are
refused with one line."""

import numpy as np
import pytest

from drake_ballbot.core.layouts import BALL_STATE_SIZE, ROBOT_STATE_SIZE
from drake_ballbot.estimation.truth_mixer import (
    BALL_PARTS,
    ROBOT_PARTS,
    TRUTH_PARTS,
    TruthMixer,
)
from drake_ballbot.scenario import ScenarioError, load_scenario

from conftest import DIAGRAMS


def _outputs(mixer, estimate, truth, ball_estimate=None, ball_truth=None):
    context = mixer.CreateDefaultContext()
    mixer.GetInputPort("estimated_robot_state").FixValue(context, estimate)
    mixer.GetInputPort("true_robot_state").FixValue(context, truth)
    robot = mixer.GetOutputPort("robot_state").Eval(context)
    if ball_estimate is None:
        return robot, None
    mixer.GetInputPort("estimated_ball_state").FixValue(context,
                                                        ball_estimate)
    mixer.GetInputPort("true_ball_state").FixValue(context, ball_truth)
    return robot, mixer.GetOutputPort("ball_state").Eval(context)


def test_no_part_passes_the_estimate_through():
    estimate, truth = np.arange(ROBOT_STATE_SIZE), -np.ones(ROBOT_STATE_SIZE)
    robot, _ = _outputs(TruthMixer([], has_ball=False), estimate, truth)
    np.testing.assert_array_equal(robot, estimate)


@pytest.mark.parametrize("part", TRUTH_PARTS)
def test_each_part_replaces_exactly_its_elements(part):
    estimate = np.arange(ROBOT_STATE_SIZE, dtype=float)
    truth = -1.0 - estimate
    ball_estimate = 100.0 + np.arange(BALL_STATE_SIZE)
    ball_truth = -ball_estimate
    robot, ball = _outputs(TruthMixer([part], has_ball=True), estimate,
                           truth, ball_estimate, ball_truth)
    expected_robot = estimate.copy()
    expected_ball = ball_estimate.copy()
    if part in ROBOT_PARTS:
        expected_robot[ROBOT_PARTS[part]] = truth[ROBOT_PARTS[part]]
    else:
        expected_ball[BALL_PARTS[part]] = ball_truth[BALL_PARTS[part]]
    np.testing.assert_array_equal(robot, expected_robot)
    np.testing.assert_array_equal(ball, expected_ball)
    # The parts' slices are where the plant's layouts keep them.
    assert ROBOT_PARTS["trunk_velocity"] == slice(22, 25)
    assert BALL_PARTS["ball_velocity"] == slice(10, 13)


def test_an_unknown_part_is_refused():
    with pytest.raises(ValueError, match="allowed"):
        TruthMixer(["trunk_speed"], has_ball=False)


@pytest.mark.parametrize("overrides, fragments", [
    (["estimation.kind=estimator", "estimation.use_truth=[trunk_speed]"],
     ["estimation.use_truth", "trunk_speed", "trunk_velocity"]),
    (["estimation.use_truth=[trunk_velocity]"],
     ["estimation.use_truth", "estimation.kind: estimator"]),
])
def test_bad_use_truth_is_one_line(overrides, fragments):
    with pytest.raises(ScenarioError) as error:
        load_scenario(DIAGRAMS / "ball_hold.yaml", overrides)
    message = str(error.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, message


def test_ball_parts_need_a_ball():
    with pytest.raises(ScenarioError, match="ball_velocity"):
        load_scenario(DIAGRAMS / "stand_flat.yaml", [
            "estimation.kind=estimator",
            "estimation.use_truth=[ball_velocity]"])


def test_in_a_run_the_controller_reads_the_mixture_and_the_log_the_estimate():
    from drake_ballbot.run.simulation import build_simulation, simulate
    scenario = load_scenario(DIAGRAMS / "ball_hold.yaml", [
        "estimation.kind=estimator",
        "estimation.use_truth=[trunk_velocity,ball_velocity]"])
    diagram = build_simulation(scenario).diagram
    mixer = diagram.GetSubsystemByName("truth_mixer")
    assert mixer.parts == ("trunk_velocity", "ball_velocity")
    result = simulate(scenario, duration=0.1)
    assert not result.fell
    # The estimator's own trunk velocity is logged, not the plant's.
    error = (result.log["estimated_robot_state"][:, 22:25]
             - result.log["robot_state"][:, 22:25])
    assert np.abs(error).max() > 1e-4
