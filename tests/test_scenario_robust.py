"""The scenario keys of a run facing a real robot (`seed`, `sensors`,
`estimation`, `actuators`, `faults`): their documented defaults, the new
diagrams, and every impossible value refused with a one-line ScenarioError
(exit 2 from the command line)."""

import numpy as np
import pytest

from conftest import DIAGRAMS
from drake_ballbot import cli
from drake_ballbot.scenario import ScenarioError, load_scenario

BALL_FILE = DIAGRAMS / "ball_hold.yaml"
FLAT_FILE = DIAGRAMS / "stand_flat.yaml"


def test_defaults_are_todays_behaviour_and_documented_levels():
    s = load_scenario(BALL_FILE)
    assert s.seed == 0
    assert s.estimation.kind == "true_state"
    assert s.actuators.latency == 0.0
    assert s.actuators.torque_speed_limit is False
    assert s.faults.mpc_failure_rate == 0.0
    assert s.faults.sensor_dropout_rate == 0.0
    assert s.faults.nan_time is None
    # MIT simulator white noise; motion capture at 100 Hz, 1 mm, 10 ms.
    assert s.sensors.imu.gyro_noise == 0.005
    assert s.sensors.imu.accel_noise == 0.005
    assert s.sensors.ball.rate == 100.0
    assert s.sensors.ball.position_noise == 0.001
    assert s.sensors.ball.latency == 0.01


def test_new_diagrams():
    s = load_scenario(DIAGRAMS / "ball_circle_sensors.yaml")
    assert s.estimation.kind == "estimator"
    assert s.actuators.torque_speed_limit and s.actuators.latency > 0
    assert s.reference.kind == "circle" and s.duration == 40.0
    push = load_scenario(DIAGRAMS / "ball_push_rolling.yaml")
    assert push.reference.kind == "circle"
    impulses = np.array([p.impulse for p in push.disturbances])
    np.testing.assert_allclose(np.linalg.norm(impulses, axis=1), 5.0,
                               atol=0.01)
    # The first push is perpendicular to the circle's heading at 12 s.
    heading = (12.0 - 1.5) * 0.3 / 0.7
    assert abs(impulses[0, :2] @ [np.cos(heading), np.sin(heading)]) < 0.01


def test_overrides_reach_the_new_sections():
    s = load_scenario(BALL_FILE, [
        "seed=7", "sensors.imu.gyro_bias=0", "sensors.joints.encoder_bits=0",
        "sensors.ball.rate=200", "estimation.kind=estimator",
        "estimation.moving_support=false", "actuators.latency=0.003",
        "faults.nan_time=2.5", "faults.sensor_dropout_rate=0.2"])
    assert s.seed == 7 and s.sensors.imu.gyro_bias == 0.0
    assert s.sensors.joints.encoder_bits == 0
    assert s.sensors.ball.rate == 200.0
    assert s.estimation.moving_support is False
    assert s.actuators.latency == 0.003
    assert s.faults.nan_time == 2.5


# The sensors are read by the estimator only (true_state refuses their
# keys as unused, tests/test_scenario.py).
ESTIMATOR = "estimation.kind=estimator"
BAD = [
    (["sensors.imu.gyro_nois=1"], ["'sensors.imu.gyro_nois'", "gyro_noise"]),
    (["sensors.lidar.rate=10"], ["'sensors.lidar'", "imu"]),
    (["faults.nan=1"], ["'faults.nan'", "nan_time"]),
    (["estimation.kind=kalman"], ["estimation.kind", "kalman", "true_state",
                                  "estimator"]),
    (["seed=-1"], ["seed", ">= 0"]),
    (["seed=1.5"], ["seed", "an integer"]),
    ([ESTIMATOR, "sensors.imu.accel_noise=-0.1"],
     ["sensors.imu.accel_noise", ">= 0"]),
    ([ESTIMATOR, "sensors.joints.encoder_bits=40"],
     ["sensors.joints.encoder_bits", "24"]),
    ([ESTIMATOR, "sensors.ball.rate=0"], ["sensors.ball.rate", "> 0"]),
    ([ESTIMATOR, "sensors.ball.rate=5000"], ["sensors.ball.rate", "1000"]),
    ([ESTIMATOR, "sensors.ball.latency=-0.01"],
     ["sensors.ball.latency", "between"]),
    (["actuators.latency=0.0015"], ["actuators.latency", "multiple",
                                    "plant.time_step"]),
    (["actuators.latency=-0.001"], ["actuators.latency", ">= 0"]),
    (["actuators.torque_speed_limit=3"], ["actuators.torque_speed_limit",
                                            "true or false"]),
    (["actuators.battery_voltage=0"], ["actuators.battery_voltage", "> 0"]),
    (["faults.mpc_failure_rate=1.5"], ["faults.mpc_failure_rate",
                                       "[0, 1)"]),
    (["faults.mpc_failure_rate=1"], ["faults.mpc_failure_rate", "[0, 1)"]),
    (["faults.sensor_dropout_rate=0.1"], ["faults.sensor_dropout_rate",
                                          "estimator"]),
    (["faults.nan_time=-1"], ["faults.nan_time", ">= 0"]),
    (["faults.nan_time=abc"], ["faults.nan_time", "a number"]),
    (["controller.kind=stand", "faults.mpc_failure_rate=0.1"],
     ["faults.mpc_failure_rate", "no MPC"]),
]


@pytest.mark.parametrize("overrides, fragments", BAD,
                         ids=[";".join(o) for o, _ in BAD])
def test_impossible_values_raise_one_line_error(overrides, fragments):
    with pytest.raises(ScenarioError) as error:
        load_scenario(BALL_FILE, overrides)
    message = str(error.value)
    assert "\n" not in message
    for fragment in [str(BALL_FILE), *fragments]:
        assert fragment in message, (fragment, message)


def test_dropout_on_flat_ground_is_refused():
    with pytest.raises(ScenarioError, match="needs a ball"):
        load_scenario(FLAT_FILE, ["estimation.kind=estimator",
                                  "faults.sensor_dropout_rate=0.1"])


def test_command_line_exits_2_on_a_bad_new_key(capsys):
    code = cli.main(["run", str(BALL_FILE), "--set",
                     "estimation.kind=kalman"])
    assert code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "estimation.kind" in err and "Traceback" not in err
