"""Building and running the closed-loop diagram of a scenario.

    build_simulation(scenario, meshcat=None) -> Simulation
    simulate(scenario, ...) -> RunResult   (log arrays + summary figures)

The Diagram holds the plant + SceneGraph (scene.py), the controller
sub-diagram (control/controller.py) and what connects it to the plant
(interface.py: sensors, estimator, latency, motor model, faults, when the
scenario asks for them), the fall monitor, the contact force reporter,
pushes, loggers and, when a Meshcat is given, its visualizers.
"""

import dataclasses as dc
import time

from pydrake.geometry import (
    Meshcat,
    MeshcatParams,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
)
from pydrake.multibody.meshcat import (
    ContactVisualizer,
    ContactVisualizerParams,
)
from pydrake.multibody.plant import ExternallyAppliedSpatialForceMultiplexer
from pydrake.multibody.tree import PdControllerGains
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_ballbot.control.ball_model import BallParameters
from drake_ballbot.control.controller import (
    LOGGED_OUTPUTS,
    joint_pd_gains,
    make_controller,
)
from drake_ballbot.control.feet.gait import GAIT_TABLES
from drake_ballbot.core import robot
from drake_ballbot.run.interface import connect_controller
from drake_ballbot.run.monitor import FALL_REASONS, FallMonitor
from drake_ballbot.world import scene as scene_module, stance
from drake_ballbot.world.balls import inflated, kinds
from drake_ballbot.world.checks import check_world
from drake_ballbot.world.contact_forces import (
    ContactFlags,
    ContactForceReporter,
)
from drake_ballbot.world.disturbances import PushGenerator
from drake_ballbot.world.patch_friction import (
    PatchSpinFriction,
    drake_combined_friction,
    patch_spin_torque,
    stable_slip_rate,
)


@dc.dataclass
class Simulation:
    """A built diagram and handles into it."""
    scenario: object
    diagram: object
    scene: object
    controller: object       # ControllerParts
    monitor: object
    loggers: dict            # name -> VectorLogSink
    labels: dict             # name -> list of column names
    meshcat: object = None
    visualizer: object = None
    interface: object = None  # interface.Interface
    # The FEM ball's node positions at the replay's frame rate (with a
    # Meshcat, on the deformable ball): record_fem_ball's input.
    replay_nodes: object = None   # VectorLogSink


@dc.dataclass
class RunResult:
    """What a run produced."""
    scenario: object
    log: dict                # name -> array (N, n); "time" -> (N,)
    labels: dict
    sim_time: float
    wall_time: float
    fell: bool
    fall_time: float
    fall_reason: str
    summary: dict = dc.field(default_factory=dict)
    fem_surface: dict = None  # the FEM ball's replay surface (viz)


def ball_parameters(scenario):
    """The ball the controller plans with: with controller.ball_model
    loaded, the rolling radius and the feet's surface radius under the
    robot's weight on the gait's mean number of stance feet
    (kinds.loaded_radii; R and R on a rigid ball); with rigid, R and R.
    Footholds land on R and the stance height is measured from R either
    way (BallParameters); on the loaded inflated ball the support's centre
    is held at r_g and the footholds are pulled toward the ball's axis.
    The deformable ball uses the same loaded model with Hertz's sags
    (deformable.fem_sags) and the FEM's own inertia (0.915 of 2/5 m R^2 at 129
    vertices)."""
    if scenario.ball is None:
        return None
    radius = surface_radius = scenario.ball.radius
    centre_height = None
    foothold_scale = 1.0
    if scenario.controller.ball_model == "loaded":
        radius, surface_radius = kinds.loaded_radii(
            scenario, stance_feet=sum(GAIT_TABLES[
                scenario.controller.gait][1]))
        if scenario.ball.kind != "rigid":
            centre_height = radius
            foothold_scale = ((surface_radius + robot.FOOT_RADIUS)
                              / (scenario.ball.radius + robot.FOOT_RADIUS))
    return BallParameters(
        radius=radius, mass=scenario.ball.mass,
        inertia=kinds.ball_rotational_inertia(scenario.ball),
        surface_radius=surface_radius, unloaded_radius=scenario.ball.radius,
        centre_height=centre_height, foothold_scale=foothold_scale)


def check_parts(scenario):
    """Raises ScenarioError when the scenario's `controller.add` or
    `controller.ablate` asks for a part that cannot act there
    (control/controller.py, check_requested_parts)."""
    from drake_ballbot.control.controller import (
        check_requested_parts,
        controller_parts,
    )
    if scenario.controller.kind == "stand":
        return
    check_requested_parts(scenario, ball_parameters(scenario),
                          controller_parts(scenario))


def _set_joint_pd(plant, robot_instance, kp, kd):
    names = [f"{leg}_{joint}" for leg in robot.LEGS for joint in robot.JOINTS]
    for k, name in enumerate(names):
        actuator = plant.GetJointActuatorByName(name, robot_instance)
        plant.get_mutable_joint_actuator(actuator.index()).set_controller_gains(
            PdControllerGains(p=kp[k], d=kd[k]))


def _apply_forces(builder, scenario, scene):
    """Feeds the plant's applied spatial forces: the pushes and, on an
    inflated ball, its ground patch's spin friction."""
    plant = scene.plant
    sources = []
    if scenario.disturbances:
        bodies = {"trunk": scene.trunk_body.index()}
        if scene.ball_body is not None:   # validation: none on the FEM ball
            bodies["ball"] = scene.ball_body.index()
        sources.append(builder.AddNamedSystem("pushes", PushGenerator(
            scenario.disturbances, bodies)).get_output_port())
    if kinds.is_inflated(scenario) and scenario.ball.spin_friction:
        spin = builder.AddNamedSystem(
            "patch_spin_friction", _patch_spin_friction(scenario, scene))
        builder.Connect(scene.ball_state, spin.get_input_port())
        sources.append(spin.get_output_port())
    if len(sources) == 1:
        builder.Connect(sources[0],
                        plant.get_applied_spatial_force_input_port())
    elif sources:
        mux = builder.AddNamedSystem(
            "applied_forces",
            ExternallyAppliedSpatialForceMultiplexer(len(sources)))
        for i, source in enumerate(sources):
            builder.Connect(source, mux.get_input_port(i))
        builder.Connect(mux.get_output_port(),
                        plant.get_applied_spatial_force_input_port())


def _patch_spin_friction(scenario, scene):
    """PatchSpinFriction for the inflated ball of `scenario`, regularized
    at the smallest stable slip rate under the robot and the ball."""
    ball = scenario.ball
    mu = drake_combined_friction(ball.friction, scenario.ground.friction)
    slip_rate = stable_slip_rate(
        patch_spin_torque(inflated.ball_load(scenario), ball.pressure,
                          mu),
        scene.plant.time_step(), kinds.ball_rotational_inertia(ball))
    return PatchSpinFriction(
        ball_body_index=scene.ball_body.index(), radius=ball.radius,
        pressure=ball.pressure,
        ground_stiffness=inflated.contact(
            scenario).ground_stiffness,
        friction=mu, slip_rate=slip_rate)


def build_simulation(scenario, *, meshcat=None, replace=None):
    """Builds the closed-loop Diagram of `scenario`.

    `replace` ({part name: LeafSystem}) swaps parts of the controller, see
    control.controller.make_controller.  A scenario the world cannot be
    built for is refused first (world/checks.py; run.scenarios loads with
    the same checks)."""
    check_world(scenario, scenario.name or "<scenario>")
    builder = DiagramBuilder()
    kp, kd = joint_pd_gains(scenario.controller)
    # With the torque-speed limit the joint PD runs in the motor model
    # (interface.py); a plant actuator with PD gains but no desired state
    # would ignore its actuation input, so it gets no gains then.
    plant_pd = not scenario.actuators.torque_speed_limit
    scene = scene_module.add_scene(
        builder, scenario,
        before_finalize=(lambda plant, robot: _set_joint_pd(
            plant, robot, kp, kd)) if plant_pd else None)
    plant = scene.plant
    _, q_nominal = stance.nominal_stance(scenario)
    ball = ball_parameters(scenario)
    parts = make_controller(scenario, nominal_joints=q_nominal, ball=ball,
                            replace=replace)
    controller = builder.AddNamedSystem("controller", parts.diagram)
    robot_state = plant.get_state_output_port(scene.robot)
    # Directly, or through sensors, estimator, latency and motor model.
    interface = connect_controller(builder, scenario, scene, controller,
                                   gait=parts.gait, joint_gains=(kp, kd),
                                   ball=ball)

    reporter = builder.AddNamedSystem("contact_forces", ContactForceReporter(
        plant, scene.foot_bodies, scene.ball_body,
        leg_bodies=scene.leg_bodies, trunk_body=scene.trunk_body,
        deformable_ball=(scene.deformable_ball.geometry_id
                         if scene.deformable_ball is not None else None)))
    builder.Connect(plant.get_contact_results_output_port(),
                    reporter.get_input_port())

    off_ball = scenario.fall.off_ball_time or scenario.controller.gait_cycle
    monitor = builder.AddNamedSystem("fall_monitor", FallMonitor(
        scenario.fall, ball_radius=scene.ball_radius if scene.has_ball
        else None, off_ball_time=off_ball,
        input_check_period=(scenario.controller.wbic.period
                            if interface.watch_inputs else None)))
    builder.Connect(robot_state, monitor.GetInputPort("robot_state"))
    builder.Connect(reporter.GetOutputPort("contacts"),
                    monitor.GetInputPort("contacts"))
    if scene.has_ball:
        builder.Connect(scene.ball_state, monitor.GetInputPort("ball_state"))
    if interface.watch_inputs:
        builder.Connect(interface.robot_state,
                        monitor.GetInputPort("controller_robot_state"))
        if scene.has_ball:
            builder.Connect(interface.ball_state,
                            monitor.GetInputPort("controller_ball_state"))

    _apply_forces(builder, scenario, scene)

    loggers, labels = _add_loggers(builder, scenario, scene, controller,
                                   reporter, monitor, interface)
    visualizer = replay_nodes = None
    if meshcat is not None:
        period = 1.0 / scenario.output.replay_fps
        if scene.ball_nodes is not None:
            replay_nodes = LogVectorOutput(scene.ball_nodes, builder, period)
            replay_nodes.set_name("log_replay_nodes")
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene.scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=period))
        ContactVisualizer.AddToBuilder(
            builder, plant, meshcat,
            ContactVisualizerParams(publish_period=period,
                                    newtons_per_meter=200.0))
    diagram = builder.Build()
    diagram.set_name("ballbot")
    return Simulation(scenario=scenario, diagram=diagram, scene=scene,
                      controller=parts, monitor=monitor, loggers=loggers,
                      labels=labels, meshcat=meshcat, visualizer=visualizer,
                      interface=interface, replay_nodes=replay_nodes)


def _add_loggers(builder, scenario, scene, controller, reporter, monitor,
                 interface):
    plant = scene.plant
    period = scenario.output.log_period
    sources = {
        "robot_state": (plant.get_state_output_port(scene.robot),
                        plant.GetStateNames(scene.robot, False)),
        "net_actuation": (plant.get_net_actuation_output_port(scene.robot),
                          plant.GetActuatorNames(scene.robot, False)),
        "foot_forces": (reporter.GetOutputPort("foot_forces"),
                        _xyz_labels("foot_force")),
        "fall_status": (monitor.get_output_port(),
                        ["fell", "fall_time", "reason", "last_on_ball"]),
    }
    if scene.has_ball:
        sources["ball_state"] = (scene.ball_state, scene.ball_state_names)
        sources["foot_on_ball"] = (reporter.GetOutputPort("foot_on_ball"),
                                   ["FR", "FL", "HR", "HL"])
    sources["contacts"] = (reporter.GetOutputPort("contacts"),
                           list(ContactFlags._fields))
    sources.update(interface.logged)  # the estimates, with an estimator
    for name in LOGGED_OUTPUTS:
        if controller.HasOutputPort(name):
            port = controller.GetOutputPort(name)
            sources[name] = (port, [f"{name}_{i}" for i in range(port.size())])
    loggers, labels = {}, {}
    for name, (port, names) in sources.items():
        loggers[name] = LogVectorOutput(port, builder, period)
        # Named by what it logs (the diagram's picture and ports table).
        loggers[name].set_name(f"log_{name}")
        labels[name] = list(names)
    return loggers, labels


def _xyz_labels(prefix):
    return [f"{leg}_{prefix}_{axis}" for leg in ("FR", "FL", "HR", "HL")
            for axis in "xyz"]


def make_meshcat(port=None):
    """A Meshcat server on localhost only."""
    return Meshcat(MeshcatParams(host="localhost", port=port))


def simulate(scenario, *, duration=None, meshcat=None, live=False,
             progress=None, chunk=0.1, replace=None):
    """Runs `scenario` and returns a RunResult (summary included).

    Args:
        duration: simulated seconds (default: scenario.duration); the
            result's scenario has it as its duration.
        meshcat: a Meshcat to draw in and record (None: no visualization).
        live: also update the Meshcat scene while simulating (otherwise it
            only records, which is cheaper).
        progress: callable(sim_time, wall_time) called after every chunk.
        chunk: simulated seconds between progress calls.
        replace: {part name: LeafSystem} swapping controller parts.
    """
    from drake_ballbot.run.metrics import compute_summary
    from drake_ballbot.run.viz import draw_reference, record_fem_ball

    duration = scenario.duration if duration is None else duration
    if duration != scenario.duration:
        # The scenario as it runs (the reference's path tables are made
        # for it; the run's scenario.yaml writes it): rerunning that file
        # without --duration is then the same run.
        scenario = dc.replace(scenario, duration=duration)
    sim = build_simulation(scenario, meshcat=meshcat, replace=replace)
    simulator = Simulator(sim.diagram)
    context = simulator.get_mutable_context()
    plant_context = sim.scene.plant.GetMyMutableContextFromRoot(context)
    stance.set_initial_state(sim.scene, plant_context)
    if meshcat is not None:
        draw_reference(meshcat, scenario, duration)
        sim.visualizer.StartRecording(set_transforms_while_recording=live)
    start = time.perf_counter()
    simulator.Initialize()
    t = 0.0
    while t < duration - 1e-9:
        # The last chunk ends exactly at `duration` (no rounding drift).
        target = duration if t + chunk > duration - 1e-9 else t + chunk
        status = simulator.AdvanceTo(target)
        t = context.get_time()
        if progress is not None:
            progress(t, time.perf_counter() - start)
        if status.reason().name == "kReachedTerminationCondition":
            break
    wall = time.perf_counter() - start
    log = {"time": None}
    for name, logger in sim.loggers.items():
        data = logger.FindLog(context)
        log[name] = data.data().T.copy()
        log["time"] = data.sample_times().copy()
    fem_surface = None
    if meshcat is not None:
        sim.visualizer.StopRecording()
        if sim.replay_nodes is not None:
            nodes = sim.replay_nodes.FindLog(context)
            fem_surface = record_fem_ball(
                meshcat, sim.visualizer.get_mutable_recording(),
                sim.scene.deformable_ball, nodes.sample_times(),
                nodes.data().T)
        sim.visualizer.PublishRecording()
    status = sim.monitor.get_output_port().Eval(
        sim.monitor.GetMyContextFromRoot(context))
    fell = bool(status[0] > 0)
    result = RunResult(
        scenario=scenario, log=log, labels=sim.labels, sim_time=t,
        wall_time=wall, fell=fell, fall_time=float(status[1]) if fell
        else None, fall_reason=FALL_REASONS[int(status[2])] if fell
        else None, fem_surface=fem_surface)
    result.summary = compute_summary(result)
    return result
