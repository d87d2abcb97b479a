"""The controllers' parameters and their defaults.

Defaults come from the MIT Cheetah-Software controller (gains, weights,
gaits) and, for the parts the paper adds, from tuning on the paper's 2 kg,
1 m ball (docs/design.md).  `BASELINE_DEFAULTS` holds the baseline's own
gains on the ball, found by a search (docs/design.md, "The baseline's own
gains").
"""

import copy
import dataclasses as dc
from typing import Optional

GAITS = ("stand", "trot", "bound", "pronk", "pace")
CONTROLLER_KINDS = ("proposed", "paper", "baseline", "stand")
BALL_CONTACT_MODES = ("auto", "planned", "reaction")
BALL_MODELS = ("loaded", "rigid")


@dc.dataclass(frozen=True)
class Part:
    """One mechanism of the ball controllers, switched by name.

    Args:
        name: its name in `controller.ablate` and `controller.add`.
        in_paper: whether the paper's method has it.
        layer: the system it lives in (reference, mpc, footholds, swing,
            wbic).
        where: module and function that implement it.
        removes: what switching it off takes away.
        default: on in the proposed controller unless the scenario says
            otherwise (docs/results.md, "Which parts are on").
        shown_on: (scenario, overrides, seconds): where it acts, as the
            switch test shows (tests/test_part_switches.py): switched from
            the proposed controller of that scenario with those overrides
            (added when off there, ablated when on), the state differs
            within those seconds.
    """
    name: str
    in_paper: bool
    layer: str
    where: str
    removes: str
    default: bool = True
    shown_on: tuple = ("ball_circle", (), 1.0)


# Every mechanism, one per switch (docs/design.md "Mechanisms").  The
# proposed controller has those with `default` (`controller.add` restores
# the rest); `controller.kind: paper` only those with in_paper; the
# baseline the reference's that the proposed controller has (the paper
# gives both controllers the same ball-tracking PD).
PARTS = (
    Part("equivalent_mass", True, "wbic",
         "wbic_kernels.dynamics_mass, wbic_priority_kernels.task_mass",
         "A~ = A_r + J_r^T (J_b^T)^+ A_b J_b^+ J_r in place of the robot's "
         "own A_r in the WBIC (its projections, floating-base equation and "
         "torques): the ball's reaction to the stance feet's acceleration",
         shown_on=("ball_circle",
                   ("controller.ablate=[force_split,ball_bias]",), 1.0)),
    Part("force_reference", True, "mpc", "mpc_program.MpcProblem.solve",
         "the R-MPC's force reference: ‖f − f_ref‖_R with f_ref from the "
         "ball's PD (‖f − m g‖_R, horizontal part zero, instead)",
         default=False,
         shown_on=("ball_circle", (), 2.0)),
    Part("horizontal_force_weight", False, "mpc",
         "mpc_kernels.qp_data",
         "the extra weight controller.mpc.horizontal_force_weight on the "
         "planned forces' horizontal parts (about f_ref with "
         "force_reference, about zero without; R = alpha I alone instead)",
         default=False),
    Part("foot_placement", True, "footholds", "footstep.foot_placement_qp",
         "the foot placement QP (the Raibert footholds alone)",
         default=False),
    Part("stance_damping", True, "wbic",
         "wbic_kernels.add_stance_damping",
         "MIT's Cartesian damping of each stance foot toward rest in world "
         "(controller.wbic.stance_damping N s/m, added to the WBIC's "
         "torques)",
         default=False),
    Part("rolling_contact", False, "wbic", "wbic_task_kernels.tick_tasks",
         "stance feet as points of the rolling ball (pinned in world "
         "instead, as on flat ground)",
         default=False),
    Part("force_split", False, "wbic", "wbic_qp_kernels.force_qp",
         "the ball's reaction carried in the forces (f = f_mpc - K a_F, "
         "the relaxation about the ground's share, A in the dynamics) "
         "instead of in the mass matrix A~; needs equivalent_mass"),
    Part("zero_torque_projection", False, "wbic", "wbic_qp_kernels.force_qp",
         "the planned forces and their relaxation projected onto those "
         "that put no torque on the ball about its ground point (P f "
         "instead of f)"),
    Part("ball_bias", False, "wbic",
         "wbic_task_kernels.tick_tasks, wbic_kernels.dynamics_bias",
         "the velocity-product term of the ball's reaction, K (Jdot_c v - "
         "Jdot_b w_b), beside A~'s (A~ alone, as the paper writes it); "
         "needs equivalent_mass"),
    Part("ball_task", False, "wbic", "wbic_task_kernels.tick_tasks",
         "the last task, the ball turning as the MPC's forces would turn "
         "it (on the balls controller.wbic.ball_contact picks); needs "
         "rolling_contact",
         default=False,
         shown_on=("ball_circle", ("controller.add=[rolling_contact]",),
                   1.0)),
    Part("torque_tracking", False, "mpc", "mpc_program.MpcProblem.solve",
         "the ball-torque term of the R-MPC",
         shown_on=("ball_circle",
                   ("controller.ablate=[acceleration_feedforward]",), 1.0)),
    Part("rolling_lever_arms", False, "mpc",
         "mpc_horizon_kernels.horizon_data",
         "loaded feet carried by the rolling ball over the MPC horizon "
         "(fixed in world instead)",
         default=False),
    Part("surface_raibert", False, "footholds",
         "footstep_kernels.heuristic_footholds",
         "the Raibert foothold relative to the rolling surface (to the "
         "world instead)"),
    Part("landing_velocity", False, "swing",
         "footstep_kernels.footholds_tick, swing_kernels",
         "swing feet leaving and landing with the surface's velocity "
         "(at rest in world instead)"),
    Part("lean_feedforward", False, "reference",
         "ball_reference_kernels.reference_tick",
         "the lean for the path's acceleration in the robot's velocity "
         "command (f_ref and tau_b_ref unchanged)",
         shown_on=("ball_circle", (), 2.0)),
    Part("relative_damping", False, "reference",
         "ball_reference_kernels.reference_tick",
         "damping of the robot-ball relative velocity (of the robot's own "
         "velocity instead, as the paper prints)"),
    Part("rocking_schedule", False, "reference",
         "ball_reference.relative_damping_gain",
         "the damping gain in proportion to the ball's rocking frequency "
         "(kd_velocity as it is instead)",
         shown_on=("ball_hold", ("ball.mass=0.5", "ball.radius=0.5"), 1.0)),
    Part("acceleration_feedforward", False, "reference",
         "ball_reference_kernels.reference_tick",
         "the path's acceleration in f_ref (M a) and tau_b_ref (rho a): the "
         "paper's PD terms alone",
         shown_on=("ball_circle", (), 2.0)),
    Part("weight_torque", False, "reference",
         "ball_reference_kernels.reference_tick",
         "the robot's weight torque beyond the reference lean, "
         "M g (d - lean), in tau_b_ref",
         default=False),
)
PART_NAMES = tuple(part.name for part in PARTS)
PAPER_PARTS = tuple(part.name for part in PARTS if part.in_paper)
DEFAULT_PARTS = tuple(part.name for part in PARTS if part.default)
REFERENCE_PARTS = tuple(part.name for part in PARTS
                        if part.layer == "reference")
# The baseline's: the ball-tracking reference the paper gives both
# controllers, as the proposed controller's reference has it (its
# acceleration feed-forward feeds f_ref and tau_b_ref, which the baseline's
# MPC does not use).
BASELINE_PARTS = ("lean_feedforward", "relative_damping", "rocking_schedule")
# Names that stand for several parts (what `ablate` took before the parts
# were split).
PART_GROUPS = {"moving_support": ("rolling_lever_arms", "surface_raibert",
                                  "landing_velocity")}
# What `controller.ablate` and `controller.add` accept.
ABLATIONS = PART_NAMES + tuple(PART_GROUPS)


def expand_parts(names):
    """The part names of `names`, groups replaced by their parts."""
    out = []
    for name in names:
        for part in PART_GROUPS.get(name, (name,)):
            if part not in out:
                out.append(part)
    return out


@dc.dataclass
class MpcConfig:
    """Convex single-rigid-body MPC (Di Carlo 2018) and R-MPC (the paper).

    Args:
        period: time between solves (s); also the horizon step.
        horizon: number of steps.
        mu: friction coefficient of the friction pyramids.
        f_max: largest normal force per stance foot (N).
        mass: lumped mass of the model (kg).
        inertia: lumped body inertia diag in body axes (kg m^2).
        state_weights: Q for [roll, pitch, yaw, x, y, z, wx, wy, wz, vx, vy,
            vz].
        force_weight: alpha of R = alpha I on the forces (MIT's 4e-5).
        horizontal_force_weight: extra weight on the planned forces'
            horizontal parts (about f_ref with the force reference, about
            zero without), with the part horizontal_force_weight only.
        torque_weight: weight of the ball-torque tracking term, per unit of
            the ball's time scale: w_tau = torque_weight rho / (m g) on
            |tau_b - tau_b_ref|^2, rho = m_b R + I_b / R (proposed
            controller on the ball only; 3e-4 on the paper's ball).
        eps_abs, eps_rel, max_iter: OSQP tolerances and iteration cap.
    """
    period: float = 0.026
    horizon: int = 10
    mu: float = 0.4
    f_max: float = 120.0
    mass: float = 9.0
    inertia: list[float] = dc.field(default_factory=lambda: [0.07, 0.26,
                                                             0.242])
    state_weights: list[float] = dc.field(default_factory=lambda: [
        0.25, 0.25, 10.0, 2.0, 2.0, 50.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.1])
    force_weight: float = 4e-5
    horizontal_force_weight: float = 1e-3
    torque_weight: float = 9.5e-3
    eps_abs: float = 1e-4
    eps_rel: float = 1e-4
    max_iter: int = 400


@dc.dataclass
class SwingConfig:
    """Swing-foot trajectories and the Raibert foothold.

    Args:
        height: swing apex height above the lift-off/touch-down line (m).
        velocity_gain: Raibert feedback gain k on (v - v_ref) (s).
        max_offset: clamp on the foothold offset from the hip (m).
    """
    height: float = 0.06
    velocity_gain: float = 0.03
    max_offset: float = 0.3


@dc.dataclass
class WbicConfig:
    """Whole-body impulse control (Kim 2019).

    Args:
        period: control period (s).
        kp_orientation, kd_orientation: body orientation task gains.
        kp_position, kd_position: body position task gains.
        kp_foot, kd_foot: swing-foot task gains.
        joint_kp, joint_kd: joint PD gains (abad, hip, knee) sent with the
            feed-forward torques; executed by the plant at every step.
        floating_base_weight: Q of the floating-base acceleration relaxation
            (MIT uses 0.1; 1.0 keeps more of the body tasks, which the ball
            needs and flat ground tolerates).
        reaction_force_weight: Q of the reaction-force relaxation.
        f_max: normal-force bound in the QP (N).
        stance_damping: MIT's stance-leg Cartesian damping (N s/m), added
            to the torques of each stance leg with the part stance_damping
            (diag(7, 7, 7) in Cheetah-Software's LocomotionControlStep).
        ball_contact: how the WBIC with the part ball_task treats the ball
            under the stance feet: planned (a last task turns the ball as
            the MPC's forces would, so that their tangential parts are
            applied), reaction (the ball's reaction follows from the body
            tasks), or auto: planned on balls whose effective mass m_b +
            I_b / R^2 is at least planned_min_effective_mass, reaction on
            lighter ones, which the planned forces throw around
            (docs/design.md).
        planned_min_effective_mass: the threshold of `auto` (kg).
    """
    period: float = 0.002
    kp_orientation: list[float] = dc.field(default_factory=lambda: [100.0] * 3)
    kd_orientation: list[float] = dc.field(default_factory=lambda: [10.0] * 3)
    kp_position: list[float] = dc.field(default_factory=lambda: [100.0] * 3)
    kd_position: list[float] = dc.field(default_factory=lambda: [10.0] * 3)
    kp_foot: list[float] = dc.field(default_factory=lambda: [500.0] * 3)
    kd_foot: list[float] = dc.field(default_factory=lambda: [10.0] * 3)
    joint_kp: list[float] = dc.field(default_factory=lambda: [3.0, 3.0, 3.0])
    joint_kd: list[float] = dc.field(default_factory=lambda: [1.0, 0.2, 0.2])
    floating_base_weight: float = 1.0
    reaction_force_weight: float = 1.0
    f_max: float = 1500.0
    stance_damping: float = 7.0
    ball_contact: str = "auto"
    planned_min_effective_mass: float = 2.0


@dc.dataclass
class FootPlacementConfig:
    """The paper's foot placement QP on the sphere (proposed controller).

    Args:
        enabled: run the QP (otherwise footholds are the moving-support
            Raibert heuristic alone).
        robot_torque_weight: Q_r on the change of torque on the robot.
        ball_torque_weight: Q_b on the ball-torque tracking error.
        displacement_weight: R_dp on the foothold displacements (> 0).
        force_weight: R_df on the force slacks (> 0); the slacks are
            discarded, so R_df >> R_dp makes the displacements, not the
            slacks, produce the torque.
        max_displacement: bound on each component of each displacement
            (m).
    """
    enabled: bool = True
    robot_torque_weight: float = 0.1
    ball_torque_weight: float = 1.0
    displacement_weight: float = 100.0
    force_weight: float = 100.0
    max_displacement: float = 0.03


@dc.dataclass
class StandConfig:
    """Joint PD of the stand controller.

    Args:
        kp, kd: gains (abad, hip, knee).
    """
    kp: list[float] = dc.field(default_factory=lambda: [80.0, 80.0, 80.0])
    kd: list[float] = dc.field(default_factory=lambda: [1.0, 1.0, 1.0])


@dc.dataclass
class ControllerConfig:
    """Which controller runs, and its parameters.

    Args:
        kind: proposed (the parts of PARTS with `default`), paper (the
            paper's method as published: the parts with in_paper,
            docs/design.md "The paper's controller"), baseline (the
            flat-ground stack with the ball-tracking reference) or stand.
        gait: stand, trot, bound, pronk or pace.
        gait_cycle: gait period (s).
        gait_start: time the gait starts; before it all four feet stand, so
            that the contacts settle before the first lift-off (s).
        moving_support: on the ball, account for the rolling surface under
            the stance feet (MPC lever arms carried by the surface, Raibert
            foothold relative to the surface, swing feet leaving and landing
            with it).  null (default): the kind's parts (the proposed
            controller has the last two, the lever arms being off by
            default; the baseline none, the flat-ground stack, as the
            paper's baseline); true/false force its three parts
            (PART_GROUPS) either way.
        ablate: parts switched off (PARTS by name; moving_support stands
            for its three parts), docs/design.md "Mechanisms".
        add: parts switched on that the kind lacks (the paper's method
            plus one of ours, for example).
        ball_model: the ball the controller plans with (reference, MPC,
            footholds, WBIC, estimator): loaded (the rolling radius and the
            feet's surface under the load, drake_ballbot/run/simulation.py
            ball_parameters; on a rigid ball the same as rigid) or rigid
            (the unloaded sphere of radius R, for comparison).
        mpc, swing, wbic, foot_placement, stand: the parts' parameters.
    """
    kind: str = "proposed"
    gait: str = "trot"
    gait_cycle: float = 0.26
    gait_start: float = 0.1
    moving_support: Optional[bool] = None
    ablate: list[str] = dc.field(default_factory=list)
    add: list[str] = dc.field(default_factory=list)
    ball_model: str = "loaded"
    mpc: MpcConfig = dc.field(default_factory=MpcConfig)
    swing: SwingConfig = dc.field(default_factory=SwingConfig)
    wbic: WbicConfig = dc.field(default_factory=WbicConfig)
    foot_placement: FootPlacementConfig = dc.field(
        default_factory=FootPlacementConfig)
    stand: StandConfig = dc.field(default_factory=StandConfig)


# The baseline's own gains (docs/design.md, "The baseline's own gains"): the
# defaults of these keys when controller.kind is baseline on the ball, found
# by examples/baseline_search.py on the hold and the circle.  A value the
# scenario sets wins.  Flat ground keeps the plain defaults: the flat-ground
# stack (also controller.kind baseline) was tuned with them, and the ball's
# swing gain and gait cycle slow a flat bound at 0.5 m/s to 0.2 m/s.
BASELINE_DEFAULTS = {
    "reference.gains.kp_velocity": 3.14,
    "reference.gains.kd_velocity": 2.52,
    "reference.gains.kp_path": 0.726,
    "controller.swing.velocity_gain": 0.0548,
    "controller.wbic.floating_base_weight": 2.30,
    "controller.gait_cycle": 0.259,
    # Searched with a constant relative damping: with the rocking schedule
    # these gains hold 11 of the Monte Carlo's 20 circles, with it constant
    # 19 (docs/design.md "The baseline's own gains").
    "reference.kd_velocity_schedule": "constant",
}
# The baseline tuned for the tasks it is compared on (the paper tunes each
# controller's ball-tracking PD separately): by reference.kind, the gains a
# `ballbot sweep` search found for the stabilization map (hold) and the
# speed ramp, over BASELINE_DEFAULTS (which hold the circle, where these
# fall; docs/design.md "The baseline's own gains").
BASELINE_TASK_DEFAULTS = {
    "hold": {
        "reference.gains.kp_velocity": 4.449,
        "reference.gains.kd_velocity": 2.422,
        "reference.gains.kp_path": 0.254,
        "controller.swing.velocity_gain": 0.03247,
        "controller.wbic.floating_base_weight": 2.237,
        "controller.gait_cycle": 0.2217,
        # Searched with the rocking schedule, as the proposed controller's.
        "reference.kd_velocity_schedule": "rocking",
    },
}
BASELINE_TASK_DEFAULTS["ramp"] = dict(BASELINE_TASK_DEFAULTS["hold"])


# The paper's controller (controller.kind paper): what the paper leaves
# open, from the MIT stack it builds on (docs/design.md "The paper's
# controller", the table of its settings).  MIT's WBIC weights its
# floating-base relaxation 0.1 (WBC_Ctrl.cpp) where the proposed controller
# and the baseline use 1.0 and their searched values.
#
# Its gains: the baseline's two searches (the same 97 configurations'
# budget, keys, ranges, scenarios and objective; examples/gain_search.py,
# results in docs/studies/gain_search_paper), with the paper's printed
# damping of the robot's own velocity.  None of the 97 held any task; the
# defaults are the best of the first search's harder tasks (the
# baseline's defaults came from that stage), with MIT's floating-base
# weight replaced by the searched one, as for the baseline.
PAPER_DEFAULTS = {
    "controller.wbic.floating_base_weight": 4.699883959551435,
    "reference.gains.kp_velocity": 4.793681015899891,
    "reference.gains.kd_velocity": 2.3896383314052914,
    "reference.gains.kp_path": 0.6715876339807033,
    "controller.swing.velocity_gain": 0.12675346373525195,
    "controller.gait_cycle": 0.20361883662192046,
}
# The best of the second search (the ramp and the light hold, then the
# whole map and the circle), for the hold and the ramp, as the baseline's
# BASELINE_TASK_DEFAULTS.
PAPER_TASK_DEFAULTS = {
    "hold": {
        "controller.wbic.floating_base_weight": 0.3903330474929677,
        "reference.gains.kp_velocity": 2.784975063351575,
        "reference.gains.kd_velocity": 2.614018130078642,
        "reference.gains.kp_path": 0.3612640590141576,
        "controller.swing.velocity_gain": 0.08972761008108196,
        "controller.gait_cycle": 0.2620210881777166,
    },
}
PAPER_TASK_DEFAULTS["ramp"] = dict(PAPER_TASK_DEFAULTS["hold"])
# MIT's WBIC weights its floating-base relaxation 0.1 (WBC_Ctrl.cpp): the
# value the searches started from, ranked last of B3's four finalists.
MIT_FLOATING_BASE_WEIGHT = 0.1


def paper_defaults(reference_kind):
    """The paper's controller's default gains on the ball for this
    reference.kind ("" is the hold)."""
    return {**PAPER_DEFAULTS,
            **PAPER_TASK_DEFAULTS.get(reference_kind or "hold", {})}


def baseline_defaults(reference_kind):
    """The baseline's default gains on the ball for this reference.kind
    ("" is the hold)."""
    return {**BASELINE_DEFAULTS,
            **BASELINE_TASK_DEFAULTS.get(reference_kind or "hold", {})}


# A soft ball's defaults (ball.kind inflated or deformable, every controller
# kind).  The estimator's tilt reference is the accelerometer less the
# trunk's acceleration (estimation.tilt_reference motion): the trunk
# bouncing on the sinking feet leaves the at-rest reference 0.016 rad off in
# pitch on the yoga ball, whose false 0.16 m/s^2 in the trunk filter rolled
# the held ball 0.26 m away (RMS, 10 s; orientation_filter.py).
SOFT_BALL_DEFAULTS = {
    "estimation.tilt_reference": "motion",
}
# A small soft ball's (radius below SMALL_SOFT_BALL_RADIUS): a shorter gait
# cycle.  A stance foot sinks into the wall on a spring of a few hundred
# N/m (inflated.foot_stiffness), whose period under half the robot (0.55 s
# at 65 cm / 1600 Pa) is far longer than a stance; the shorter the stance,
# the less each foot sinks and the less load moves between the diagonals.
# Paired over ten inflated balls of R 0.30-0.45 m on the circle, 0.20 s held
# 10/10 and 0.26 s 7/10; over ten of R 0.6-1.2 m on the line, 0.26 s held
# 7/10 and 0.20 s 6/10, tracking 8 mm worse (docs/design.md "The gait cycle
# on a soft ball"), so larger soft balls keep the controller's own cycle.
SMALL_SOFT_BALL_RADIUS = 0.5   # m, between the two samples' radii
SMALL_SOFT_BALL_DEFAULTS = {
    "controller.gait_cycle": 0.2,
}
# A small inflated ball's, besides (docs/limits.md "The inflated ball"; not
# measured on the FEM ball, which keeps the schema's): the trunk 1 cm
# lower over its feet (initial.stance_height 0.27 instead of 0.28).  With
# the estimator the 65 cm yoga ball's 30 s circle held 6 of 10 seeds
# instead of 2, none falling early (4 of 10 did, while the ball is driven
# out to the path).
SMALL_INFLATED_BALL_DEFAULTS = {
    "initial.stance_height": 0.27,
}
# And, for the proposed controller there (the baseline keeps its searched
# gains), no Raibert feedback on the trunk's velocity in the footholds
# (controller.swing.velocity_gain 0 instead of 0.03): with the estimator
# the velocity's error moved every foothold, and the circle's falls one
# lap in stopped: 9 of 10 held instead of 6, the line 5 of 5 instead of 4,
# the hold 4 of 5 as before, the true state as before.  And an integral of
# the ball's position error in the path's frame (reference.gains.ki_path,
# ball_reference_kernels.path_integral): with the estimator the ball ran
# 6-10 cm outside the circle, the estimated offset of the centre of mass
# from the ball 3.5-6.5 mm back and up to 4.2 mm sideways in the trunk's
# frame (examples/estimate_bias.py); the circle's 30 s
# RMSE went from 0.079-0.105 m (9 of 10 seeds held) to 0.032-0.053 m
# (10 of 10), the true state's from 0.022 to 0.017 m (docs/limits.md).
PROPOSED_SMALL_INFLATED_BALL_DEFAULTS = {
    "controller.swing.velocity_gain": 0.0,
    "reference.gains.ki_path": 0.2,
}


def _fill_defaults(data, defaults):
    """`data` with each dotted key of `defaults` set where it is unset."""
    for key, value in defaults.items():
        node = data
        *sections, leaf = key.split(".")
        for section in sections:
            node = node.setdefault(section, {})
            if not isinstance(node, dict):
                break
        else:
            node.setdefault(leaf, value)


def _is_small(ball):
    """Whether the ball section's radius is below SMALL_SOFT_BALL_RADIUS.
    Unset, it is the schema's default (1 m: not small; a test keeps the
    two in step); a value that is not a number is left to validation."""
    radius = ball.get("radius")
    return (isinstance(radius, (int, float))
            and radius < SMALL_SOFT_BALL_RADIUS)


def with_kind_defaults(data):
    """`data` with the defaults of its ball and controller filled in where
    the scenario leaves those keys unset: a soft ball's
    (SOFT_BALL_DEFAULTS, and SMALL_SOFT_BALL_DEFAULTS below
    SMALL_SOFT_BALL_RADIUS, with SMALL_INFLATED_BALL_DEFAULTS on an
    inflated one and PROPOSED_SMALL_INFLATED_BALL_DEFAULTS for the
    proposed controller there), then, for a baseline scenario on the ball, the
    baseline's for its reference.kind (baseline_defaults)."""
    ball = data.get("ball")
    controller = data.get("controller")
    if not isinstance(ball, dict):
        return data
    data = copy.deepcopy(data)
    if ball.get("kind", "rigid") != "rigid":
        _fill_defaults(data, SOFT_BALL_DEFAULTS)
        if _is_small(ball):
            _fill_defaults(data, SMALL_SOFT_BALL_DEFAULTS)
            if ball.get("kind") == "inflated":
                _fill_defaults(data, SMALL_INFLATED_BALL_DEFAULTS)
                kind = (controller.get("kind", ControllerConfig.kind)
                        if isinstance(controller, dict)
                        else ControllerConfig.kind)
                if kind == "proposed":
                    _fill_defaults(data,
                                   PROPOSED_SMALL_INFLATED_BALL_DEFAULTS)
    if isinstance(controller, dict) and controller.get("kind") == "paper":
        reference = data.get("reference")
        kind = (reference.get("kind", "") if isinstance(reference, dict)
                else "")
        _fill_defaults(data, paper_defaults(kind))
    if isinstance(controller, dict) and controller.get("kind") == "baseline":
        reference = data.get("reference")
        kind = (reference.get("kind", "") if isinstance(reference, dict)
                else "")
        _fill_defaults(data, baseline_defaults(kind))
    return data
