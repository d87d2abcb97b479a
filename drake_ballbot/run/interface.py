"""How the controller meets the plant (the hardware interface).

`connect_controller` wires the controller's inputs and outputs to the plant
as the scenario asks:

    plant ──► [sensors ──► StateEstimator] ──► [NaN fault] ──► controller
    controller ──► [CommandDelay] ──► [MotorModel] ──► plant

With the defaults (estimation.kind true_state, no latency, no torque-speed
limit, no fault) every bracket is absent: the controller reads the plant's
state and its commands reach the plant's actuation and joint-PD inputs
directly, as before.
"""

import dataclasses as dc

import numpy as np

from drake_ballbot.core.layouts import (
    BALL_POSITION,
    ROBOT_STATE_SIZE,
    X_JOINTS,
    X_POSITION,
    X_QUATERNION,
)
from drake_ballbot.estimation.estimator import StateEstimator
from drake_ballbot.estimation.sinkage import FootSinkage
from drake_ballbot.estimation.truth_mixer import TruthMixer
from drake_ballbot.world import stance
from drake_ballbot.world.actuators import MotorModel
from drake_ballbot.world.balls import inflated, kinds
from drake_ballbot.world.command_delay import CommandDelay
from drake_ballbot.world.sensors.ball_sensor import BallSensor
from drake_ballbot.world.sensors.encoders import JointEncoders
from drake_ballbot.world.sensors.fault_injector import NonFiniteInjector
from drake_ballbot.world.sensors.imu import ImuSensor
from drake_ballbot.world.sensors.marker_sensor import MarkerBallSensor
from drake_ballbot.world.sensors.markers import choose_markers, fit_noise


@dc.dataclass
class Interface:
    """Handles to what connect_controller built."""
    robot_state: object            # the port feeding controller robot_state
    ball_state: object = None      # ... and ball_state (None: no ball)
    watch_inputs: bool = False     # the controller reads something else
    #                                than the plant's state
    systems: dict = dc.field(default_factory=dict)
    logged: dict = dc.field(default_factory=dict)  # name -> (port, labels)


def _guess_states(scenario):
    """The estimate before the first readings: the nominal stance above
    the ball's apex (the real offset is the estimator's to find)."""
    guess = dc.replace(scenario, initial=dc.replace(
        scenario.initial, robot_offset=[0.0, 0.0]))
    X_WB, q_joints = stance.nominal_stance(guess)
    robot_state = np.zeros(ROBOT_STATE_SIZE)
    robot_state[X_QUATERNION] = X_WB.rotation().ToQuaternion().wxyz()
    robot_state[X_POSITION] = X_WB.translation()
    robot_state[X_JOINTS] = q_joints
    ball_state = None
    if scenario.ball is not None:
        ball_state = np.zeros(13)
        ball_state[0] = 1.0
        ball_state[BALL_POSITION] = [*scenario.ball.initial_position,
                           kinds.loaded_radii(scenario)[0]]
    return robot_state, ball_state


def foot_sinkage(scenario):
    """The estimator's dimples (sinkage.FootSinkage) in the scenario's soft
    ball, by the controller's loaded model (kinds.loaded_radii for 1-4
    stance feet); None on a rigid ball or with controller.ball_model
    rigid.  The inflated ball's lag is its foot pair's dissipation, its
    feet's contact point Drake's stiffness-weighted one and the robot
    starts in its four dimples; the FEM ball's depth follows its load at
    once, from the undeformed mesh it starts on, the contact on the rigid
    foot's surface."""
    ball = scenario.ball
    if (ball is None or ball.kind == "rigid"
            or scenario.controller.ball_model != "loaded"):
        return None
    depths = tuple(ball.radius - kinds.loaded_radii(scenario, n)[1]
                   for n in range(1, 5))
    if not kinds.is_inflated(scenario):
        return FootSinkage(depths=depths)
    contact = inflated.contact(scenario)
    return FootSinkage(
        depths=depths, dissipation=contact.foot_dissipation,
        initial_depth=depths[3],
        contact_fraction=contact.ball_stiffness / (
            contact.ball_stiffness + contact.feet_stiffness))


# The marker tracker's frame, logged (the rigid trackers' are not: their
# frames are the plant's state plus noise).
MEASUREMENT_NAMES = ["valid", "stamp", "x", "y", "z", "qw", "qx", "qy", "qz"]


def _ball_tracker(scenario, scene):
    """(tracker, its input's source port, position variance, orientation
    variance): on the FEM ball the marker tracker, whose pose noise is its
    fit's (markers.fit_noise, mean over the axes); else BallSensor, with
    the configured noise."""
    config = scenario.sensors.ball
    faults = dict(dropout_rate=scenario.faults.sensor_dropout_rate,
                  seed=scenario.seed)
    fem = scene.deformable_ball
    if fem is None:
        return (BallSensor(config, **faults), scene.ball_state,
                config.position_noise**2, config.orientation_noise**2)
    from drake_ballbot.world.balls.deformable import surface_vertices
    from drake_ballbot.world.balls.deformable_state import centroid
    reference = fem.reference_positions
    markers = choose_markers(reference, surface_vertices(fem.tetrahedra),
                             config.markers)
    tracker = MarkerBallSensor(config, reference, markers,
                               centroid(reference, fem.vertex_masses),
                               **faults)
    position, rotation = fit_noise(tracker.r_CM, config.marker_noise)
    return (tracker, scene.ball_nodes, np.trace(position) / 3,
            np.trace(rotation) / 3)


def _add_estimator(builder, scenario, scene, gait, period, ball):
    plant = scene.plant
    sensors = scenario.sensors
    systems = {}
    tracker = tracked = None
    position_variance = sensors.ball.position_noise**2
    orientation_variance = sensors.ball.orientation_noise**2
    if scene.has_ball:
        tracker, tracked, position_variance, orientation_variance = (
            _ball_tracker(scenario, scene))
    imu = builder.AddNamedSystem("imu", ImuSensor(
        sensors.imu, period=period, seed=scenario.seed,
        gravity_W=plant.gravity_field().gravity_vector()))
    builder.Connect(plant.get_state_output_port(scene.robot),
                    imu.GetInputPort("robot_state"))
    builder.Connect(plant.get_generalized_acceleration_output_port(
        scene.robot), imu.GetInputPort("generalized_acceleration"))
    encoders = builder.AddNamedSystem("joint_encoders", JointEncoders(
        sensors.joints, period=period, seed=scenario.seed))
    builder.Connect(plant.get_state_output_port(scene.robot),
                    encoders.GetInputPort("robot_state"))
    guess_robot, guess_ball = _guess_states(scenario)
    estimator = StateEstimator(
        scenario.estimation, period=period, gait=gait,
        ball_radius=ball.unloaded_radius if ball is not None else None,
        sinkage=foot_sinkage(scenario),
        ball_position_variance=position_variance,
        ball_orientation_variance=orientation_variance,
        initial_yaw=scenario.initial.yaw, guess_robot_state=guess_robot,
        guess_ball_state=guess_ball,
        start_xy=scenario.initial.robot_offset)
    estimator = builder.AddNamedSystem("estimator", estimator)
    builder.Connect(imu.get_output_port(), estimator.GetInputPort("imu"))
    builder.Connect(encoders.get_output_port(),
                    estimator.GetInputPort("joints"))
    systems.update(imu=imu, joint_encoders=encoders, estimator=estimator)
    if tracker is not None:
        builder.AddNamedSystem("ball_sensor", tracker)
        builder.Connect(tracked, tracker.get_input_port())
        builder.Connect(tracker.get_output_port(),
                        estimator.GetInputPort("ball_measurement"))
        systems["ball_sensor"] = tracker
    return systems


def _mix_in_truth(builder, scenario, scene, interface):
    """Puts the TruthMixer between the estimator and the controller
    (estimation.use_truth); the logs keep the estimator's output."""
    plant = scene.plant
    mixer = builder.AddNamedSystem("truth_mixer", TruthMixer(
        scenario.estimation.use_truth, has_ball=scene.has_ball))
    ports = [("robot_state", interface.robot_state,
              plant.get_state_output_port(scene.robot))]
    if scene.has_ball:
        ports.append(("ball_state", interface.ball_state, scene.ball_state))
    for name, estimate, truth in ports:
        builder.Connect(estimate, mixer.GetInputPort(f"estimated_{name}"))
        builder.Connect(truth, mixer.GetInputPort(f"true_{name}"))
    interface.robot_state = mixer.GetOutputPort("robot_state")
    if scene.has_ball:
        interface.ball_state = mixer.GetOutputPort("ball_state")
    interface.systems["truth_mixer"] = mixer


def connect_controller(builder, scenario, scene, controller, *, gait,
                       joint_gains, ball=None):
    """Connects `controller` (the controller Diagram added to `builder`)
    to the plant of `scene`; returns an Interface.

    Args:
        gait: the controller's Gait (the estimator's contact schedule), or
            None.
        joint_gains: (kp, kd), 12 each, of the joint PD.
        ball: the controller's BallParameters (the estimator stands the
            feet on its unloaded radius, less their dimples on a soft
            ball: foot_sinkage), or None.
    """
    plant = scene.plant
    period = scenario.controller.wbic.period
    interface = Interface(robot_state=plant.get_state_output_port(
        scene.robot))
    if scene.has_ball:
        interface.ball_state = scene.ball_state
    if scenario.estimation.kind == "estimator":
        systems = _add_estimator(builder, scenario, scene, gait, period,
                                 ball)
        estimator = systems["estimator"]
        interface.systems.update(systems)
        interface.robot_state = estimator.GetOutputPort("robot_state")
        interface.logged["estimated_robot_state"] = (
            interface.robot_state,
            plant.GetStateNames(scene.robot, False))
        interface.logged["imu"] = (systems["imu"].get_output_port(), [
            "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z"])
        if scene.has_ball:
            interface.ball_state = estimator.GetOutputPort("ball_state")
            interface.logged["estimated_ball_state"] = (
                interface.ball_state, scene.ball_state_names)
        if isinstance(systems.get("ball_sensor"), MarkerBallSensor):
            interface.logged["ball_measurement"] = (
                systems["ball_sensor"].get_output_port(), MEASUREMENT_NAMES)
        interface.watch_inputs = True
        if scenario.estimation.use_truth:
            _mix_in_truth(builder, scenario, scene, interface)
    if scenario.faults.nan_time is not None:
        injector = builder.AddNamedSystem("nan_fault", NonFiniteInjector(
            ROBOT_STATE_SIZE, nan_time=scenario.faults.nan_time,
            period=period))
        builder.Connect(interface.robot_state, injector.get_input_port())
        interface.robot_state = injector.get_output_port()
        interface.systems["nan_fault"] = injector
        interface.watch_inputs = True
    builder.Connect(interface.robot_state,
                    controller.GetInputPort("robot_state"))
    if scene.has_ball and controller.HasInputPort("ball_state"):
        builder.Connect(interface.ball_state,
                        controller.GetInputPort("ball_state"))

    actuation = controller.GetOutputPort("actuation")
    desired = controller.GetOutputPort("desired_state")
    steps = round(scenario.actuators.latency / scenario.plant.time_step)
    if steps > 0:
        _, q_joints = stance.nominal_stance(scenario)
        delays = []
        for name, port, initial in (
                ("actuation_delay", actuation, np.zeros(12)),
                ("desired_state_delay", desired,
                 np.concatenate([q_joints, np.zeros(12)]))):
            delay = builder.AddNamedSystem(name, CommandDelay(
                port.size(), steps=steps, period=scenario.plant.time_step,
                initial=initial))
            builder.Connect(port, delay.get_input_port())
            delays.append(delay.get_output_port())
            interface.systems[name] = delay
        actuation, desired = delays
    if scenario.actuators.torque_speed_limit:
        kp, kd = joint_gains
        motor = builder.AddNamedSystem("motors", MotorModel(
            kp, kd, battery_voltage=scenario.actuators.battery_voltage))
        builder.Connect(actuation, motor.GetInputPort("actuation"))
        builder.Connect(desired, motor.GetInputPort("desired_state"))
        builder.Connect(plant.get_state_output_port(scene.robot),
                        motor.GetInputPort("robot_state"))
        # The PD runs in the motor model: the plant's actuators have no
        # gains (simulation.build_simulation) and no desired state.
        builder.Connect(motor.get_output_port(),
                        plant.get_actuation_input_port(scene.robot))
        interface.systems["motors"] = motor
    else:
        builder.Connect(actuation,
                        plant.get_actuation_input_port(scene.robot))
        builder.Connect(desired,
                        plant.get_desired_state_input_port(scene.robot))
    return interface

