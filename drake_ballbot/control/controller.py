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

from drake_ballbot.control.feet.footstep import FootholdPlanner
from drake_ballbot.control.feet.gait import Gait, GaitScheduler
from drake_ballbot.control.feet.swing import SwingController
from drake_ballbot.control.mpc.mpc import ConvexMpc
from drake_ballbot.control.reference.ball_reference import (
    PAPER_BALL_ROLLING_INERTIA,
    BallReference,
    rolling_inertia,
)
from drake_ballbot.control.reference.velocity_reference import (
    VelocityReference,
)
from drake_ballbot.control.stand import StandController
from drake_ballbot.control.wbic.wbic import Wbic
from drake_ballbot.core.jit import compile_kernels
from drake_ballbot.core.seeds import stream_seed
from drake_ballbot.core.waypoints import read_waypoints
from drake_ballbot.scenario import (
    BASELINE_PARTS,
    DEFAULT_PARTS,
    PAPER_PARTS,
    PART_GROUPS,
    PART_NAMES,
    ScenarioError,
    expand_parts,
    waypoints_path,
)

# Controller outputs that `simulation` logs when the controller has them.
LOGGED_OUTPUTS = ("body_reference", "contact", "mpc_forces", "wbic_forces",
                  "footholds", "mpc_diagnostics", "wbic_diagnostics",
                  "ball_path", "force_reference", "ball_torque_reference",
                  "foot_placement_diagnostics")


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


def make_controller(scenario, *, nominal_joints, ball=None, replace=None):
    """Builds the controller Diagram for `scenario`.

    Args:
        scenario: the Scenario.
        nominal_joints: the 12 joint angles of the starting stance (the stand
            controller holds them).
        ball: BallParameters when the robot is on a ball.
        replace: optional {name: LeafSystem} used instead of the default part
            of that name ("gait", "reference", "mpc", "footholds", "swing",
            "wbic"); it must have the same named ports as the part it
            replaces (ports it lacks are left unconnected).
    Returns a ControllerParts.
    """
    c = scenario.controller
    # Before anything runs: a tick never pays for a compilation.
    compile_kernels()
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
    return _locomotion_controller(builder, scenario, ball, replace or {})


def _make_reference(scenario, ball, parts):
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
                         duration=scenario.duration, parts=parts)


def controller_parts(scenario):
    """{part: on} for every name of PART_NAMES.  On the ball: the kind's
    parts (proposed: DEFAULT_PARTS; paper: PAPER_PARTS; baseline:
    BASELINE_PARTS, the ball-tracking reference the paper gives both
    controllers; the proposed one with `reference.lean: trunk` also
    rolling_lever_arms), with `controller.moving_support` (when set)
    forcing its three parts, plus `controller.add`, less
    `controller.ablate`.  On flat ground: none."""
    c = scenario.controller
    if scenario.ball is None:
        return dict.fromkeys(PART_NAMES, False)
    parts = kind_parts(scenario)
    for name in expand_parts(c.add):
        parts[name] = True
    for name in expand_parts(c.ablate):
        parts[name] = False
    return parts


def kind_parts(scenario):
    """{part: on} of the scenario's controller kind on the ball, before
    `controller.add` and `controller.ablate`."""
    c = scenario.controller
    kind_set = {"proposed": DEFAULT_PARTS, "paper": PAPER_PARTS}.get(
        c.kind, BASELINE_PARTS)
    parts = {name: name in kind_set for name in PART_NAMES}
    if c.kind == "proposed" and scenario.reference.lean == "trunk":
        # A tilting trunk needs the loaded feet carried by the rolling ball
        # over the MPC's horizon: without it the circle falls at 1.56 s
        # (docs/results.md, "Which parts are on").
        parts["rolling_lever_arms"] = True
    if c.moving_support is not None:
        for name in PART_GROUPS["moving_support"]:
            parts[name] = c.moving_support
    return parts


# The parts a part works through: without one of them it changes nothing.
NEEDS = {
    "force_split": (("equivalent_mass",), "it carries A~'s reaction in the "
                    "forces"),
    "ball_bias": (("equivalent_mass",), "it is a term of A~'s reaction"),
    "ball_task": (("rolling_contact",), "it is the last task, and stance "
                  "feet pinned in world leave it no freedom"),
}
# Parts that act through what they feed: one of these must be on.
FEEDS = {
    "weight_torque": (("torque_tracking", "foot_placement"),
                      "it adds to tau_b_ref"),
    "acceleration_feedforward": (("force_reference", "torque_tracking",
                                  "foot_placement"),
                                 "it adds to f_ref and tau_b_ref"),
}
# Paths whose point never accelerates.
STILL_PATHS = ("hold", "turn")


def idle_parts(scenario, ball, parts):
    """{part: why} for each part that is on in `parts` but cannot change
    anything in this scenario: a part it works through is off, the number
    it scales is zero, the path never accelerates, or this ball leaves it
    nothing to do.  (A part that can act may still change little: that is
    for a run to show.)"""
    c, r = scenario.controller, scenario.reference
    why = {}

    def idle(name, reason):
        if parts.get(name):
            why.setdefault(name, reason)

    for name, (needed, what) in NEEDS.items():
        missing = [n for n in needed if not parts[n]]
        if missing:
            idle(name, f"{what}: needs {' and '.join(missing)}")
    for name, (fed, what) in FEEDS.items():
        if not any(parts[n] for n in fed):
            idle(name, f"{what}, which only {', '.join(fed)} use (all off)")
    if ball is not None and not planned_ball_contact(c.wbic, ball, parts):
        idle("ball_task", "this ball's WBIC mode is reaction "
             "(controller.wbic.ball_contact, or the mode switch on a ball "
             "lighter than controller.wbic.planned_min_effective_mass)")
    if c.mpc.horizontal_force_weight == 0:
        idle("horizontal_force_weight",
             "controller.mpc.horizontal_force_weight is 0")
    if c.wbic.stance_damping == 0:
        idle("stance_damping", "controller.wbic.stance_damping is 0")
    if c.mpc.torque_weight == 0:
        idle("torque_tracking", "controller.mpc.torque_weight is 0")
    if r.kind in STILL_PATHS:
        for name in ("lean_feedforward", "acceleration_feedforward"):
            idle(name, f"a {r.kind} path never accelerates")
    if r.gains.kd_velocity == 0:
        for name in ("relative_damping", "rocking_schedule"):
            idle(name, "reference.gains.kd_velocity is 0")
    if (ball is not None and r.kd_velocity_schedule == "rocking"
            and abs(rolling_inertia(ball) / PAPER_BALL_ROLLING_INERTIA - 1)
            < 1e-9):
        idle("rocking_schedule", "on a ball of the paper ball's rolling "
             "inertia its factor is 1")
    if r.kd_velocity_schedule == "constant":
        idle("rocking_schedule", "reference.kd_velocity_schedule is constant")
    return why


def check_requested_parts(scenario, ball, parts):
    """Raises ScenarioError when `controller.add` or `controller.ablate`
    asks for a part that cannot act here, or leaves on a part that cannot
    act without one it removed (a switch that would change nothing)."""
    c = scenario.controller
    if scenario.ball is None:
        for key in ("add", "ablate"):
            if getattr(c, key):
                raise ScenarioError(
                    f"{scenario.name}: controller.{key} = "
                    f"{getattr(c, key)}: the parts act "
                    "on the ball only; on flat ground none is on")
        return
    before = idle_parts(scenario, ball, kind_parts(scenario))
    added = dict(kind_parts(scenario),
                 **dict.fromkeys(expand_parts(c.add), True))
    for key, base in (("add", parts), ("ablate", added)):
        # An added part must act with everything else as it ends up; an
        # ablated one must have acted before the ablations.
        for name in expand_parts(getattr(c, key)):
            trial = dict(base, **{name: True})
            reason = idle_parts(scenario, ball, trial).get(name)
            if reason:
                verb = "adding" if key == "add" else "ablating"
                raise ScenarioError(
                    f"{scenario.name}: controller.{key}: {name}: {verb} it "
                    "changes nothing "
                    f"here: {reason}")
    for name, reason in idle_parts(scenario, ball, parts).items():
        if name not in before:
            raise ScenarioError(
                f"{scenario.name}: controller.ablate = {c.ablate}: leaves "
                f"{name} on with "
                f"nothing to do ({reason}); switch it off too")


def planned_ball_contact(wbic_config, ball, parts=None):
    """Whether this ball's mode has the WBIC's ball task (which also needs
    the `ball_task` part, Wbic): `controller.wbic.ball_contact`; auto:
    only on balls of effective mass m_b + I_b / R^2 of at least
    planned_min_effective_mass."""
    if ball is None or wbic_config.ball_contact == "reaction":
        return False
    if wbic_config.ball_contact == "planned":
        return True
    effective_mass = ball.mass + ball.inertia / ball.radius**2
    return effective_mass >= wbic_config.planned_min_effective_mass


def _locomotion_controller(builder, scenario, ball, replace):
    c = scenario.controller
    on = controller_parts(scenario)
    check_requested_parts(scenario, ball, on)
    mu = friction_coefficient(scenario)
    mpc_cfg = dc.replace(c.mpc, mu=mu)
    gait = Gait.named(c.gait, cycle=c.gait_cycle, start=c.gait_start)
    has_ball = ball is not None
    defaults = {
        "gait": lambda: GaitScheduler(gait, mpc_cfg.horizon, mpc_cfg.period,
                                      period=c.wbic.period),
        "reference": lambda: _make_reference(scenario, ball, on),
        "mpc": lambda: ConvexMpc(
            mpc_cfg, ball_radius=ball.radius if has_ball else None,
            ball_rolling_inertia=rolling_inertia(ball) if has_ball else None,
            use_force_reference=on["force_reference"],
            horizontal_force_weight=on["horizontal_force_weight"],
            track_ball_torque=on["torque_tracking"],
            moving_support=on["rolling_lever_arms"],
            failure_rate=scenario.faults.mpc_failure_rate,
            failure_seed=stream_seed(scenario.seed, "mpc_failures")),
        "footholds": lambda: FootholdPlanner(
            gait, c.swing, period=c.wbic.period, ball=ball,
            mpc_config=mpc_cfg,
            foot_placement=(c.foot_placement if on["foot_placement"]
                            else None),
            surface_raibert=on["surface_raibert"],
            landing_velocity=on["landing_velocity"]),
        "swing": lambda: SwingController(
            gait, c.swing, c.wbic.period,
            match_support=on["landing_velocity"]),
        "wbic": lambda: Wbic(c.wbic, mu=mu, ball=ball, parts=on,
                             planned_ball_contact=planned_ball_contact(
                                 c.wbic, ball, on)),
    }
    unknown = set(replace) - set(defaults)
    if unknown:
        raise ValueError(f"replace: unknown part(s) {sorted(unknown)}; "
                         f"allowed: {', '.join(defaults)}")
    systems = {name: builder.AddNamedSystem(
        name, replace[name] if name in replace else make())
        for name, make in defaults.items()}
    _fan_out(builder, systems, "robot_state")
    if has_ball:
        _fan_out(builder, systems, "ball_state")

    def connect(source, output, destination, input_name=None):
        source, destination = systems[source], systems[destination]
        input_name = input_name or output
        if source.HasOutputPort(output) and destination.HasInputPort(
                input_name):
            builder.Connect(source.GetOutputPort(output),
                            destination.GetInputPort(input_name))

    connect("gait", "contact_table", "mpc")
    connect("gait", "contact", "swing")
    connect("gait", "phase", "swing")
    connect("gait", "contact", "wbic")
    for name in ("mpc", "footholds", "wbic"):
        connect("reference", "body_reference", name)
    connect("footholds", "footholds", "mpc")
    connect("footholds", "footholds", "swing")
    connect("footholds", "foothold_velocities", "swing")
    connect("mpc", "forces", "wbic")
    connect("swing", "swing_reference", "wbic")
    for port in ("force_reference", "ball_torque_reference"):
        if systems["reference"].HasOutputPort(port):
            connect("reference", port, "mpc")
        elif systems["mpc"].HasInputPort(port):
            zero = builder.AddNamedSystem(f"no_{port}",
                                          ConstantVectorSource(np.zeros(3)))
            builder.Connect(zero.get_output_port(),
                            systems["mpc"].GetInputPort(port))
    if systems["footholds"].HasInputPort("force_plan"):
        connect("mpc", "force_plan", "footholds")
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
            "foot_placement_diagnostics": ("footholds",
                                           "foot_placement_diagnostics"),
        })
    for name, (system, port) in exported.items():
        if systems[system].HasOutputPort(port):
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


