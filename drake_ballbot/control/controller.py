"""make_controller(): the controller sub-diagram for a scenario.

    gait ──► reference ──► MPC ──► WBIC ──► actuation, desired_state
               │             ▲  ▲     ▲
               └► footholds ─┘  └ swing ┘

Exported input ports: robot_state (37) and, with a ball, ball_state (13).
Exported output ports: actuation (12) and desired_state (24) for the plant,
and the signals worth logging (see `LOGGED_OUTPUTS`).
"""

import dataclasses as dc

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_ballbot.control.ball_reference import BallReference
from drake_ballbot.control.footstep import FootholdPlanner
from drake_ballbot.control.gait import Gait, GaitScheduler
from drake_ballbot.control.mpc import ConvexMpc
from drake_ballbot.control.paths import read_waypoints
from drake_ballbot.control.stand import StandController
from drake_ballbot.control.swing import SwingController
from drake_ballbot.control.velocity_reference import VelocityReference
from drake_ballbot.control.wbic import Wbic
from drake_ballbot.scenario import waypoints_path

# Controller outputs that `simulation` logs when the controller has them.
LOGGED_OUTPUTS = ("body_reference", "contact", "mpc_forces", "wbic_forces",
                  "footholds", "mpc_diagnostics", "wbic_diagnostics",
                  "ball_path", "force_reference", "ball_torque_reference")


@dc.dataclass
class ControllerParts:
    """What make_controller built, for tests and callers."""
    diagram: object
    gait: Gait = None
    systems: dict = dc.field(default_factory=dict)


def joint_pd_gains(controller_config):
    """(kp, kd) per joint (12 each) executed by the plant's joint PD."""
    if controller_config.kind == "stand":
        kp, kd = controller_config.stand.kp, controller_config.stand.kd
    else:
        kp, kd = (controller_config.wbic.joint_kp,
                  controller_config.wbic.joint_kd)
    return np.tile(kp, 4), np.tile(kd, 4)


def friction_coefficient(scenario):
    """mu used by MPC and WBIC: the MPC's value, but never above the
    surface's real friction."""
    surface = (scenario.ball.friction if scenario.ball is not None
               else scenario.ground.friction)
    return min(scenario.controller.mpc.mu, surface)


def make_controller(scenario, *, nominal_joints, ball=None):
    """Builds the controller Diagram for `scenario`.

    Args:
        scenario: the Scenario.
        nominal_joints: the 12 joint angles of the starting stance (the stand
            controller holds them).
        ball: BallParameters when the robot is on a ball.
    Returns a ControllerParts.
    """
    c = scenario.controller
    builder = DiagramBuilder()
    if c.kind == "stand":
        stand = builder.AddNamedSystem("stand", StandController(
            nominal_joints))
        builder.ExportInput(stand.get_input_port(), "robot_state")
        builder.ExportOutput(stand.GetOutputPort("actuation"), "actuation")
        builder.ExportOutput(stand.GetOutputPort("desired_state"),
                             "desired_state")
        diagram = builder.Build()
        diagram.set_name("controller")
        return ControllerParts(diagram=diagram, systems={"stand": stand})
    return _locomotion_controller(builder, scenario, ball)


def _make_reference(scenario, ball):
    c = scenario.controller
    if ball is None:
        return VelocityReference(scenario.reference,
                                 scenario.initial.stance_height,
                                 c.wbic.period)
    waypoints = (read_waypoints(waypoints_path(scenario))
                 if scenario.reference.kind == "waypoints" else None)
    return BallReference(scenario.reference, ball=ball,
                         body_height=scenario.initial.stance_height,
                         period=c.wbic.period,
                         start_xy=scenario.ball.initial_position,
                         start_yaw=scenario.initial.yaw, waypoints=waypoints,
                         duration=scenario.duration)


def _locomotion_controller(builder, scenario, ball):
    c = scenario.controller
    proposed = c.kind == "proposed" and ball is not None
    mu = friction_coefficient(scenario)
    mpc_cfg = dc.replace(c.mpc, mu=mu)
    gait = Gait.named(c.gait, cycle=c.gait_cycle, start=c.gait_start)
    has_ball = ball is not None
    add = builder.AddNamedSystem
    systems = {
        "gait": add("gait", GaitScheduler(gait, mpc_cfg.horizon,
                                          mpc_cfg.period)),
        "reference": add("reference", _make_reference(scenario, ball)),
        "mpc": add("mpc", ConvexMpc(mpc_cfg, has_ball=has_ball,
                                    use_force_reference=proposed)),
        "footholds": add("footholds", FootholdPlanner(
            gait, c.swing, ball=ball, mpc_config=mpc_cfg,
            foot_placement=c.foot_placement if proposed else None,
            body_height=scenario.initial.stance_height)),
        "swing": add("swing", SwingController(gait, c.swing, c.wbic.period)),
        "wbic": add("wbic", Wbic(c.wbic, mu=mu, ball=ball,
                                 equivalent_mass=proposed)),
    }
    _fan_out(builder, systems, "robot_state")
    if has_ball:
        _fan_out(builder, systems, "ball_state")

    def connect(source, output, destination, input_name=None):
        builder.Connect(systems[source].GetOutputPort(output),
                        systems[destination].GetInputPort(input_name or
                                                          output))

    connect("gait", "contact_table", "mpc")
    connect("gait", "contact", "swing")
    connect("gait", "phase", "swing")
    connect("gait", "contact", "wbic")
    for name in ("mpc", "footholds", "wbic"):
        connect("reference", "body_reference", name)
    connect("footholds", "footholds", "mpc")
    connect("footholds", "footholds", "swing")
    connect("mpc", "forces", "wbic")
    connect("swing", "swing_reference", "wbic")
    if has_ball:
        connect("reference", "force_reference", "mpc")
    else:
        zero = systems["mpc"].GetInputPort("force_reference")
        zero_source = builder.AddNamedSystem(
            "no_force_reference", ConstantVectorSource(np.zeros(3)))
        builder.Connect(zero_source.get_output_port(), zero)
    if systems["footholds"].qp is not None:
        connect("mpc", "force_plan", "footholds")
        connect("gait", "contact_table", "footholds")
        connect("reference", "ball_torque_reference", "footholds")

    builder.ExportOutput(systems["wbic"].GetOutputPort("actuation"),
                         "actuation")
    builder.ExportOutput(systems["wbic"].GetOutputPort("desired_state"),
                         "desired_state")
    exported = {
        "body_reference": ("reference", "body_reference"),
        "contact": ("gait", "contact"),
        "mpc_forces": ("mpc", "forces"),
        "wbic_forces": ("wbic", "forces"),
        "footholds": ("footholds", "footholds"),
        "mpc_diagnostics": ("mpc", "diagnostics"),
        "wbic_diagnostics": ("wbic", "diagnostics"),
    }
    if has_ball:
        exported.update({
            "ball_path": ("reference", "ball_path"),
            "force_reference": ("reference", "force_reference"),
            "ball_torque_reference": ("reference", "ball_torque_reference"),
        })
    for name, (system, port) in exported.items():
        builder.ExportOutput(systems[system].GetOutputPort(port), name)
    diagram = builder.Build()
    diagram.set_name("controller")
    return ControllerParts(diagram=diagram, gait=gait, systems=systems)


def _fan_out(builder, systems, port_name):
    """Exports `port_name` once and feeds every system that has it."""
    exported = False
    for system in systems.values():
        if not system.HasInputPort(port_name):
            continue
        port = system.GetInputPort(port_name)
        if not exported:
            builder.ExportInput(port, port_name)
            exported = True
        else:
            builder.ConnectInput(port_name, port)


