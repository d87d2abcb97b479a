"""Validation: every key, type and value of a scenario checked, each
problem reported as a one-line ScenarioError naming the file, the key and
what is allowed.

`check_tree` checks parsed YAML against the schema before it is typed;
`validate` checks the values of a typed Scenario.
"""

import dataclasses as dc
import math
import types
import typing

from drake_ballbot.scenario.controller import (
    ABLATIONS,
    BALL_CONTACT_MODES,
    BALL_MODELS,
    CONTROLLER_KINDS,
    GAITS,
)
from drake_ballbot.scenario.names import waypoints_path
from drake_ballbot.scenario.schema import (
    BALL_KINDS,
    BALL_REFERENCES,
    BALL_TRUTH_PARTS,
    CONTACT_APPROXIMATIONS,
    ESTIMATION_KINDS,
    FEET_CONTACT_MODES,
    FLAT_REFERENCES,
    KD_VELOCITY_SCHEDULES,
    LEAN_MODES,
    PUSH_BODIES,
    ROBOT_TRUTH_PARTS,
    TILT_REFERENCES,
    ScenarioError,
    field_type,
    schema_fields,
)


# The marker tracker's marker count: a rotation needs three markers off a
# line (four leave one to spare); the 25-vertex FEM ball has 18 on its
# surface.
MIN_MARKERS = 4
MAX_MARKERS = 18


def check_tree(data, schema, prefix, origin):
    """Checks keys and types against the dataclass schema, naming the key."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{origin}: {prefix.rstrip('.') or 'scenario'} must be a mapping "
            f"with keys {', '.join(schema_fields(schema))}")
    fields = schema_fields(schema)
    for key, value in data.items():
        if key not in fields:
            raise ScenarioError(
                f"{origin}: unknown key '{prefix}{key}' (allowed: "
                f"{', '.join(fields)})")
        _check_value(value, field_type(schema, key), prefix + key, origin)


def _check_value(value, kind, key, origin):
    origin_kind = typing.get_origin(kind)
    if origin_kind in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(kind) if a is not type(None)][0]
        if value is None:
            return
        return _check_value(value, inner, key, origin)
    if dc.is_dataclass(kind):
        return check_tree(value, kind, key + ".", origin)
    if origin_kind is list:
        (item_kind,) = typing.get_args(kind)
        if not isinstance(value, list):
            raise ScenarioError(
                f"{origin}: {key} must be a list, got {value!r}")
        for i, item in enumerate(value):
            _check_value(item, item_kind, f"{key}[{i}]", origin)
        return
    ok = {
        float: isinstance(value, (int, float)) and not isinstance(value,
                                                                  bool),
        int: isinstance(value, int) and not isinstance(value, bool),
        bool: isinstance(value, bool),
        str: isinstance(value, str),
    }[kind]
    if not ok:
        raise ScenarioError(
            f"{origin}: {key} must be {_KIND_NAMES[kind]}, got {value!r}")
    if kind is float:
        try:
            finite = math.isfinite(value)
        except OverflowError:
            finite = False
        if not finite:
            raise ScenarioError(
                f"{origin}: {key} must be a finite number, got {value!r}")
    if kind is int and abs(value) >= 2**31:
        raise ScenarioError(
            f"{origin}: {key} = {value}: must be below 2^31")


_KIND_NAMES = {float: "a number", int: "an integer", bool: "true or false",
               str: "a string"}


# --------------------------------------------------------------------------
# Value checks.


def _check_use_truth(e, has_ball, origin):
    parts = ROBOT_TRUTH_PARTS + (BALL_TRUTH_PARTS if has_ball else ())
    for part in e.use_truth:
        _one_of(part, parts, origin, "estimation.use_truth")
    _require(not e.use_truth or e.kind == "estimator", origin,
             "estimation.use_truth", e.use_truth,
             "needs estimation.kind: estimator (true_state reads the "
             "plant already)")


def _require(condition, origin, key, value, allowed):
    if not condition:
        raise ScenarioError(f"{origin}: {key} = {value!r}: {allowed}")


def _one_of(value, allowed, origin, key):
    _require(value in allowed, origin, key, value,
             f"allowed: {', '.join(allowed)}")


def _positive(value, origin, key):
    _require(value > 0, origin, key, value, "must be > 0")


def _non_negative(value, origin, key):
    _require(value >= 0, origin, key, value, "must be >= 0")


def _length(value, n, origin, key):
    _require(len(value) == n, origin, key, value, f"must have {n} numbers")


def validate(s, origin="<scenario>"):
    """Refuses impossible values with a one-line ScenarioError."""
    # The name is a folder's (runs/<name>): one path component.
    _require(not any(c in s.name for c in "/\\") and s.name not in (
        ".", ".."), origin, "name", s.name,
        "must be usable as a folder name (no / or \\)")
    _positive(s.duration, origin, "duration")
    if s.ball is not None:
        b = s.ball
        _positive(b.radius, origin, "ball.radius")
        _positive(b.mass, origin, "ball.mass")
        _non_negative(b.friction, origin, "ball.friction")
        _positive(b.hydroelastic_modulus, origin, "ball.hydroelastic_modulus")
        _non_negative(b.resolution_hint, origin, "ball.resolution_hint")
        _non_negative(b.dissipation, origin, "ball.dissipation")
        _length(b.initial_position, 2, origin, "ball.initial_position")
        _one_of(b.kind, BALL_KINDS, origin, "ball.kind")
        if b.kind == "inflated":
            _validate_inflated(s, origin)
        if b.kind == "deformable":
            _validate_deformable(s, origin)
    _non_negative(s.ground.friction, origin, "ground.friction")
    p = s.plant
    _positive(p.time_step, origin, "plant.time_step")
    _one_of(p.discrete_contact_approximation, CONTACT_APPROXIMATIONS, origin,
            "plant.discrete_contact_approximation")
    _one_of(p.feet_contact, FEET_CONTACT_MODES, origin, "plant.feet_contact")
    _positive(p.foot_stiffness, origin, "plant.foot_stiffness")
    _non_negative(p.foot_dissipation, origin, "plant.foot_dissipation")
    _positive(p.foot_hydroelastic_modulus, origin,
              "plant.foot_hydroelastic_modulus")
    _length(s.initial.robot_offset, 2, origin, "initial.robot_offset")
    _require(0.15 <= s.initial.stance_height <= 0.38, origin,
             "initial.stance_height", s.initial.stance_height,
             "must be between 0.15 and 0.38 (the legs' reach)")
    _validate_controller(s.controller, origin)
    _validate_reference(s, origin)
    for i, push in enumerate(s.disturbances):
        key = f"disturbances[{i}]"
        _non_negative(push.time, origin, f"{key}.time")
        _length(push.impulse, 3, origin, f"{key}.impulse")
        _one_of(push.body, PUSH_BODIES, origin, f"{key}.body")
        _require(push.duration >= s.plant.time_step, origin,
                 f"{key}.duration", push.duration,
                 f"must be at least plant.time_step ({s.plant.time_step} s): "
                 "the plant samples the force once per step")
        _require(push.body != "ball" or s.ball is not None, origin,
                 f"{key}.body", push.body, "there is no ball (flat ground)")
    _positive(s.fall.max_tilt, origin, "fall.max_tilt")
    _non_negative(s.fall.trunk_clearance, origin, "fall.trunk_clearance")
    _non_negative(s.fall.off_ball_time, origin, "fall.off_ball_time")
    _positive(s.fall.check_period, origin, "fall.check_period")
    _non_negative(s.metrics.settle_time, origin, "metrics.settle_time")
    _positive(s.metrics.force_mse_window, origin, "metrics.force_mse_window")
    _positive(s.output.log_period, origin, "output.log_period")
    _positive(s.output.replay_fps, origin, "output.replay_fps")
    _validate_robustness(s, origin)


def _validate_robustness(s, origin):
    """seed, sensors, estimation, actuators, faults."""
    _require(s.seed >= 0, origin, "seed", s.seed, "must be >= 0")
    imu = s.sensors.imu
    for key in ("gyro_noise", "gyro_bias", "accel_noise", "accel_bias"):
        _non_negative(getattr(imu, key), origin, f"sensors.imu.{key}")
    j = s.sensors.joints
    _require(0 <= j.encoder_bits <= 24, origin, "sensors.joints.encoder_bits",
             j.encoder_bits, "must be between 0 (none) and 24")
    _non_negative(j.position_noise, origin, "sensors.joints.position_noise")
    _non_negative(j.velocity_noise, origin, "sensors.joints.velocity_noise")
    b = s.sensors.ball
    _require(0 < b.rate <= 1.0 / s.plant.time_step, origin,
             "sensors.ball.rate", b.rate,
             f"must be > 0 and at most 1 / plant.time_step "
             f"({1.0 / s.plant.time_step:g} Hz)")
    _non_negative(b.position_noise, origin, "sensors.ball.position_noise")
    _non_negative(b.orientation_noise, origin,
                  "sensors.ball.orientation_noise")
    _require(0 <= b.latency <= 1.0, origin, "sensors.ball.latency",
             b.latency, "must be between 0 and 1 s")
    _require(MIN_MARKERS <= b.markers <= MAX_MARKERS, origin,
             "sensors.ball.markers", b.markers,
             f"must be between {MIN_MARKERS} and {MAX_MARKERS} (the "
             f"coarsest FEM ball's surface vertices)")
    _non_negative(b.marker_noise, origin, "sensors.ball.marker_noise")
    e = s.estimation
    _one_of(e.kind, ESTIMATION_KINDS, origin, "estimation.kind")
    _non_negative(e.tilt_gain, origin, "estimation.tilt_gain")
    _one_of(e.tilt_reference, TILT_REFERENCES, origin,
            "estimation.tilt_reference")
    _non_negative(e.gyro_bias_gain, origin, "estimation.gyro_bias_gain")
    _positive(e.ball_process_noise, origin, "estimation.ball_process_noise")
    _check_use_truth(e, s.ball is not None, origin)
    a = s.actuators
    _non_negative(a.latency, origin, "actuators.latency")
    steps = a.latency / s.plant.time_step
    _require(abs(steps - round(steps)) < 1e-6, origin, "actuators.latency",
             a.latency, f"must be a multiple of plant.time_step "
             f"({s.plant.time_step} s)")
    _positive(a.battery_voltage, origin, "actuators.battery_voltage")
    f = s.faults
    for key in ("mpc_failure_rate", "sensor_dropout_rate"):
        value = getattr(f, key)
        _require(0 <= value < 1, origin, f"faults.{key}", value,
                 "must be a fraction in [0, 1)")
    _require(f.mpc_failure_rate == 0 or s.controller.kind != "stand", origin,
             "faults.mpc_failure_rate", f.mpc_failure_rate,
             "the stand controller has no MPC")
    _require(f.sensor_dropout_rate == 0 or (
        s.ball is not None and e.kind == "estimator"), origin,
        "faults.sensor_dropout_rate", f.sensor_dropout_rate,
        "drops ball-tracker frames: needs a ball and estimation.kind "
        "estimator")
    if f.nan_time is not None:
        _non_negative(f.nan_time, origin, "faults.nan_time")


def _validate_inflated(s, origin):
    """The inflated ball: a pressure, a thin wall and point-contact feet
    (that geometry properties give its contact at that pressure is the
    world's check, world/checks.py)."""
    b = s.ball
    _positive(b.pressure, origin, "ball.pressure")
    _non_negative(b.damping_ratio, origin, "ball.damping_ratio")
    _require(b.shell, origin, "ball.shell", b.shell,
             "an inflated ball is a thin shell: must be true")
    _require(s.plant.feet_contact == "point", origin, "plant.feet_contact",
             s.plant.feet_contact, "the inflated ball is point contact: "
             "allowed: point")


def _validate_deformable(s, origin):
    """The FEM ball: a solid, a modulus (or a pressure to take it from), a
    mesh that runs, a plant SAP serves, point-contact feet, no pushes on
    it (the mesh and the plant are the world's checks, world/checks.py)."""
    b = s.ball
    _require(not b.shell, origin, "ball.shell", b.shell,
             "a deformable ball is a solid FEM sphere: must be false")
    _non_negative(b.youngs_modulus, origin, "ball.youngs_modulus")
    _require(0.0 <= b.poissons_ratio < 0.5, origin, "ball.poissons_ratio",
             b.poissons_ratio, "must be in [0, 0.5)")
    _require(b.youngs_modulus > 0 or b.pressure > 0, origin, "ball.pressure",
             b.pressure, "must be > 0 when ball.youngs_modulus is 0 (the "
             "modulus is the one that sags as the inflated ball at it)")
    # Drake's deformable contact ignores the feet's hydroelastic
    # properties: the mode would change nothing on the FEM ball.
    _require(s.plant.feet_contact == "point", origin, "plant.feet_contact",
             s.plant.feet_contact, "the deformable ball's contact is "
             "Drake's deformable contact: allowed: point")
    for i, push in enumerate(s.disturbances):
        # An ExternallyAppliedSpatialForce acts on a rigid body only.
        _require(push.body != "ball", origin, f"disturbances[{i}].body",
                 push.body, "pushes on a deformable ball are not "
                 "supported: allowed: trunk")


def _validate_controller(c, origin):
    _one_of(c.kind, CONTROLLER_KINDS, origin, "controller.kind")
    _one_of(c.gait, GAITS, origin, "controller.gait")
    _positive(c.gait_cycle, origin, "controller.gait_cycle")
    _non_negative(c.gait_start, origin, "controller.gait_start")
    _one_of(c.ball_model, BALL_MODELS, origin, "controller.ball_model")
    for key in ("ablate", "add"):
        for i, part in enumerate(getattr(c, key)):
            _one_of(part, ABLATIONS, origin, f"controller.{key}[{i}]")
    m = c.mpc
    _positive(m.period, origin, "controller.mpc.period")
    _require(1 <= m.horizon <= 30, origin, "controller.mpc.horizon",
             m.horizon, "must be between 1 and 30")
    _positive(m.mu, origin, "controller.mpc.mu")
    _positive(m.f_max, origin, "controller.mpc.f_max")
    _positive(m.mass, origin, "controller.mpc.mass")
    _length(m.inertia, 3, origin, "controller.mpc.inertia")
    _require(min(m.inertia) > 0, origin, "controller.mpc.inertia", m.inertia,
             "must be > 0")
    _length(m.state_weights, 12, origin, "controller.mpc.state_weights")
    _require(min(m.state_weights) >= 0, origin, "controller.mpc.state_weights",
             m.state_weights, "must be >= 0")
    _positive(m.force_weight, origin, "controller.mpc.force_weight")
    _non_negative(m.horizontal_force_weight, origin,
                  "controller.mpc.horizontal_force_weight")
    _non_negative(m.torque_weight, origin, "controller.mpc.torque_weight")
    _positive(m.eps_abs, origin, "controller.mpc.eps_abs")
    _positive(m.eps_rel, origin, "controller.mpc.eps_rel")
    _positive(m.max_iter, origin, "controller.mpc.max_iter")
    w = c.wbic
    _positive(w.period, origin, "controller.wbic.period")
    for key in ("kp_orientation", "kd_orientation", "kp_position",
                "kd_position", "kp_foot", "kd_foot", "joint_kp", "joint_kd"):
        value = getattr(w, key)
        _length(value, 3, origin, f"controller.wbic.{key}")
        _require(min(value) >= 0, origin, f"controller.wbic.{key}", value,
                 "must be >= 0")
    _positive(w.floating_base_weight, origin,
              "controller.wbic.floating_base_weight")
    _positive(w.reaction_force_weight, origin,
              "controller.wbic.reaction_force_weight")
    _positive(w.f_max, origin, "controller.wbic.f_max")
    _one_of(w.ball_contact, BALL_CONTACT_MODES, origin,
            "controller.wbic.ball_contact")
    _non_negative(w.planned_min_effective_mass, origin,
                  "controller.wbic.planned_min_effective_mass")
    _non_negative(c.swing.height, origin, "controller.swing.height")
    _non_negative(c.swing.max_offset, origin, "controller.swing.max_offset")
    fp = c.foot_placement
    for key in ("robot_torque_weight", "ball_torque_weight",
                "max_displacement"):
        _non_negative(getattr(fp, key), origin,
                      f"controller.foot_placement.{key}")
    for key in ("displacement_weight", "force_weight"):
        _positive(getattr(fp, key), origin,
                  f"controller.foot_placement.{key}")
    for key in ("kp", "kd"):
        value = getattr(c.stand, key)
        _length(value, 3, origin, f"controller.stand.{key}")
        _require(min(value) >= 0, origin, f"controller.stand.{key}", value,
                 "must be >= 0")


def _validate_reference(s, origin):
    r = s.reference
    if s.ball is None:
        _one_of(r.kind, FLAT_REFERENCES, origin, "reference.kind")
    else:
        _require(r.kind in BALL_REFERENCES, origin, "reference.kind", r.kind,
                 f"on the ball allowed: {', '.join(BALL_REFERENCES)} "
                 "(velocity is for flat ground)")
    _non_negative(r.ramp_time, origin, "reference.ramp_time")
    for i, row in enumerate(r.profile):
        _length(row, 4, origin, f"reference.profile[{i}]")
    times = [row[0] for row in r.profile]
    _require(times == sorted(times), origin, "reference.profile", times,
             "rows must be in increasing time")
    _non_negative(r.start_time, origin, "reference.start_time")
    _non_negative(r.speed, origin, "reference.speed")
    _positive(r.radius, origin, "reference.radius")
    _non_negative(r.amplitude, origin, "reference.amplitude")
    _positive(r.wavelength, origin, "reference.wavelength")
    _non_negative(r.acceleration, origin, "reference.acceleration")
    _non_negative(r.top_speed, origin, "reference.top_speed")
    _one_of(r.kd_velocity_schedule, KD_VELOCITY_SCHEDULES, origin,
            "reference.kd_velocity_schedule")
    _one_of(r.lean, LEAN_MODES, origin, "reference.lean")
    g = r.gains
    for f in dc.fields(g):
        _non_negative(getattr(g, f.name), origin, f"reference.gains.{f.name}")
    if r.kind == "waypoints":
        _require(bool(r.waypoints_file), origin, "reference.waypoints_file",
                 r.waypoints_file, "a CSV file with columns t,x,y is needed "
                 "for reference.kind waypoints")
        path = waypoints_path(s)
        _require(path.is_file(), origin, "reference.waypoints_file",
                 r.waypoints_file, f"no such file ({path})")
        from drake_ballbot.core.waypoints import read_waypoints
        try:
            read_waypoints(path)
        except ValueError as e:
            raise ScenarioError(f"{origin}: reference.waypoints_file = "
                                f"{r.waypoints_file!r}: {e}") from None
