"""The whole experiment as one dataclass tree, loaded from YAML.

`load_scenario(path, overrides)` reads a file from `diagrams/`, applies dotted
overrides (``ball.mass=0.5``), checks every key, type and value, and returns a
`Scenario`.  Any problem raises `ScenarioError` whose message is one line
naming the file, the key and what is allowed; the `ballbot` command prints it
and exits with status 2.

Units are SI throughout (m, kg, s, N, rad).  Vectors expressed in the world
frame W unless a name says otherwise.
"""

import copy
import dataclasses as dc
import math
from pathlib import Path
import re
import types
import typing
from typing import Optional

from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
import yaml

GAITS = ("stand", "trot", "bound", "pronk", "pace")
CONTROLLER_KINDS = ("proposed", "baseline", "stand")
FLAT_REFERENCES = ("velocity",)
BALL_REFERENCES = ("hold", "line", "sinusoid", "circle", "turn", "ramp",
                   "waypoints")
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")
FEET_CONTACT_MODES = ("point", "hydroelastic")
PUSH_BODIES = ("trunk", "ball")
BALL_CONTACT_MODES = ("auto", "planned", "reaction")
# Parts of the proposed controller that `controller.ablate` can switch off
# (README "Ablations").
ABLATIONS = ("equivalent_mass", "force_reference", "torque_tracking",
             "foot_placement", "moving_support", "lean_feedforward",
             "relative_damping")
ESTIMATION_KINDS = ("true_state", "estimator")
KD_VELOCITY_SCHEDULES = ("rocking", "constant")


class ScenarioError(ValueError):
    """Bad scenario input; the message is one line meant for the user."""


class _Loader(yaml.SafeLoader):
    """PyYAML's SafeLoader, but reading 1e-4 as a number (YAML 1.2) rather
    than as the string '1e-4' (YAML 1.1 wants 1.0e-4)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"""^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"""),
    list("-+0123456789"))


def _parse_yaml(text):
    return yaml.load(text, Loader=_Loader)


# --------------------------------------------------------------------------
# The schema.  Every field is documented; defaults come from the paper (ball)
# and from the MIT Cheetah-Software controller (gains, weights, gaits).


@dc.dataclass
class BallConfig:
    """The ball: a free rigid sphere with compliant hydroelastic contact.

    Args:
        radius: sphere radius R (m).
        mass: ball mass (kg).
        friction: Coulomb friction of the ball surface.  The feet are given
            the same coefficient on a ball scene, so foot-ball contact has
            exactly this friction; ball-ground contact combines it with
            `ground.friction` (Drake's rule 2ab/(a+b)).
        shell: a thin shell (I = 2/3 m R^2) instead of a solid ball
            (I = 2/5 m R^2).
        hydroelastic_modulus: compliant hydroelastic modulus of the ball (Pa).
        resolution_hint: tessellation size of the ball's pressure field mesh
            (m); 0 means 0.1 R.
        dissipation: Hunt-Crossley dissipation (s/m) of the ball's contacts.
        initial_position: [x, y] of the ball centre at the start (m).
    """
    radius: float = 1.0
    mass: float = 2.0
    friction: float = 0.9
    shell: bool = False
    hydroelastic_modulus: float = 1e7
    resolution_hint: float = 0.0
    dissipation: float = 5.0
    initial_position: list[float] = dc.field(
        default_factory=lambda: [0.0, 0.0])


@dc.dataclass
class GroundConfig:
    """The ground half-space z <= 0 (rigid hydroelastic).

    Args:
        friction: Coulomb friction of the ground surface.
    """
    friction: float = 0.8


@dc.dataclass
class PlantConfig:
    """The discrete MultibodyPlant.

    Args:
        time_step: plant period (s).
        discrete_contact_approximation: lagged, similar or sap.
        feet_contact: point (feet without hydroelastic properties, point
            contact by fallback) or hydroelastic (rigid hydroelastic feet
            pressing into the compliant ball; on flat ground the feet are
            then compliant against the rigid ground).
        foot_stiffness: point-contact stiffness of the feet (N/m).
        foot_dissipation: Hunt-Crossley dissipation of the feet (s/m).
        foot_hydroelastic_modulus: modulus of the feet when they are
            compliant (feet_contact: hydroelastic on flat ground) (Pa).
    """
    time_step: float = 0.001
    discrete_contact_approximation: str = "lagged"
    feet_contact: str = "point"
    foot_stiffness: float = 3e4
    foot_dissipation: float = 10.0
    foot_hydroelastic_modulus: float = 5e6


@dc.dataclass
class InitialConfig:
    """The initial state; everything starts at rest.

    Args:
        robot_offset: [x, y] of the trunk relative to the ball apex (on flat
            ground: relative to the origin) (m).
        yaw: initial trunk yaw (rad).
        stance_height: height of the trunk origin above the mean foot centre
            in the nominal stance (m).
    """
    robot_offset: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    yaw: float = 0.0
    stance_height: float = 0.28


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
        force_weight: alpha of R = alpha I on the forces.
        force_reference_weight: extra weight of ||f - f_ref||^2 on the
            horizontal forces, on the ball (proposed controller only).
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
    force_reference_weight: float = 1e-3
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
        ball_contact: how the proposed WBIC treats the ball under the
            stance feet: planned (a last task turns the ball as the MPC's
            forces would, so that their tangential parts are applied),
            reaction (the ball's reaction follows from the body tasks), or
            auto: planned on balls whose effective mass m_b + I_b / R^2 is
            at least planned_min_effective_mass, reaction on lighter ones,
            which the planned forces throw around (README "Control
            design").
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
        kind: proposed, baseline or stand.
        gait: stand, trot, bound, pronk or pace.
        gait_cycle: gait period (s).
        gait_start: time the gait starts; before it all four feet stand, so
            that the contacts settle before the first lift-off (s).
        moving_support: on the ball, account for the rolling surface under
            the stance feet (MPC lever arms carried by the surface, Raibert
            foothold relative to the surface, swing feet leaving and landing
            with it).  null (default): on for the proposed controller, off
            for the baseline (the flat-ground stack, as the paper's baseline);
            true/false force it either way.
        ablate: parts of the proposed controller switched off, from
            equivalent_mass, force_reference, torque_tracking,
            foot_placement, moving_support, lean_feedforward,
            relative_damping (README "Ablations").
        mpc, swing, wbic, foot_placement, stand: the parts' parameters.
    """
    kind: str = "proposed"
    gait: str = "trot"
    gait_cycle: float = 0.26
    gait_start: float = 0.1
    moving_support: Optional[bool] = None
    ablate: list[str] = dc.field(default_factory=list)
    mpc: MpcConfig = dc.field(default_factory=MpcConfig)
    swing: SwingConfig = dc.field(default_factory=SwingConfig)
    wbic: WbicConfig = dc.field(default_factory=WbicConfig)
    foot_placement: FootPlacementConfig = dc.field(
        default_factory=FootPlacementConfig)
    stand: StandConfig = dc.field(default_factory=StandConfig)


@dc.dataclass
class BallPdGains:
    """Gains of the ball-tracking terms (README "Control design", 2).

    Args:
        kp_velocity, kd_velocity: robot reference velocity feedback on the
            offset of the robot's centre of mass from the ball (less the
            lean) and on the robot-ball relative velocity (1/s, -).
        kp_torque, kd_torque: the paper's PD on the ball's position and
            velocity error in the reference ball torque,
            tau_b_ref = rho z x (a_path + kp e_p + kd e_v), per unit of the
            ball's rolling inertia rho = m_b R + I_b / R so that they fit
            any ball (1/s^2, 1/s; 3.6 and 1.8 are 10 N and 5 N s on the
            paper's 2 kg, 1 m ball).
        kp_path, kd_path: feedback of the ball's position and velocity error
            into the reference ball velocity (1/s, -).
        max_pd_acceleration: bound on the PD's acceleration
            |kp e_p + kd e_v| (m/s^2; 0: none).  The paper's circle peaks
            at 2.4 as its 0.7 m start error fades in, so 2.5 leaves it as
            it was; a 1.5 m circle at 0.5 m/s asked 5.2 and threw the robot
            off the ball.
    """
    kp_velocity: float = 3.0
    kd_velocity: float = 1.0
    kp_torque: float = 3.6
    kd_torque: float = 1.8
    kp_path: float = 0.5
    kd_path: float = 0.0
    max_pd_acceleration: float = 2.5


@dc.dataclass
class ReferenceConfig:
    """The command: a velocity on flat ground, a ball path on the ball.

    Args:
        kind: velocity (flat ground), or hold, line, sinusoid, circle, turn,
            ramp, waypoints (on the ball); empty means velocity on flat
            ground and hold on the ball.
        vx, vy, yaw_rate: velocity command in the body's heading frame
            (m/s, m/s, rad/s); `yaw_rate` is also the in-place turn rate.
        ramp_time: the velocity command rises linearly over this time (s).
        profile: optional rows [t, vx, vy, yaw_rate], linearly interpolated,
            replacing the constant command (flat ground).
        start_time: time the ball path starts moving (s).
        speed: ball path speed (m/s).
        heading: direction of line and sinusoid paths (rad).
        radius: circle radius (m).
        amplitude, wavelength: sinusoid shape (m).
        acceleration, top_speed: ramp path: a step to `speed`, then constant
            acceleration up to `top_speed` (m/s^2, m/s).
        waypoints_file: CSV with columns t,x,y (relative to the scenario
            file's folder when not absolute).
        gains: the ball PD gains.
        kd_velocity_schedule: rocking scales `gains.kd_velocity` with the
            ball's rocking frequency sqrt(M g / rho) against that of the
            paper's ball (2 kg, 1 m, solid): kd = kd_velocity
            sqrt(rho_paper / rho), so a light ball, which rocks faster, is
            damped harder and a heavy one less (README "Why turning lost
            light balls"); constant uses kd_velocity on every ball.  Both
            are the same on the paper's ball.
    """
    kind: str = ""
    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0
    ramp_time: float = 1.0
    profile: list[list[float]] = dc.field(default_factory=list)
    start_time: float = 1.0
    speed: float = 0.3
    heading: float = 0.0
    radius: float = 0.7
    amplitude: float = 0.5
    wavelength: float = 4.0
    acceleration: float = 0.05
    top_speed: float = 1.0
    waypoints_file: str = ""
    gains: BallPdGains = dc.field(default_factory=BallPdGains)
    kd_velocity_schedule: str = "rocking"


@dc.dataclass
class Push:
    """A push: a constant force over `duration` delivering `impulse`.

    Args:
        time: start time (s).
        impulse: [x, y, z] impulse in world (N s).
        body: trunk or ball.
        duration: how long the force acts (s).
    """
    time: float = 1.0
    impulse: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])
    body: str = "trunk"
    duration: float = 0.05


@dc.dataclass
class FallConfig:
    """When the run counts as a fall (and ends early).

    Args:
        max_tilt: limit on |roll| and |pitch| (rad); 0.7 rad = 40 deg, the
            MIT locomotion safety limit.
        trunk_clearance: trunk box closer than this to the ground or the
            ball surface counts as touching (m).
        off_ball_time: no foot on the ball for longer than this is a fall (s);
            0 means one gait cycle.
        check_period: how often the monitor looks (s).
    """
    max_tilt: float = 0.7
    trunk_clearance: float = 0.005
    off_ball_time: float = 0.0
    check_period: float = 0.01


@dc.dataclass
class MetricsConfig:
    """Summary figures.

    Args:
        settle_time: tracking metrics skip this window at the start (s).
        force_mse_window: contact-force MSE covers [0, this] (s).
    """
    settle_time: float = 2.0
    force_mse_window: float = 10.0


@dc.dataclass
class OutputConfig:
    """What a run writes.

    Args:
        log_period: sampling period of log.npz (s).
        replay_fps: frames per second of replay.html.
        replay: write replay.html.
        plots: write the PNG plots.
    """
    log_period: float = 0.004
    replay_fps: float = 32.0
    replay: bool = True
    plots: bool = True


@dc.dataclass
class ImuConfig:
    """The trunk IMU (used with `estimation.kind: estimator`).

    Standard deviations per axis.  The white noises are the MIT simulator's
    (Cheetah-Software `simulator-defaults.yaml`: 0.005 for both, drawn
    there uniformly in +-0.005; here Gaussian with that standard
    deviation).  The MIT simulator has no bias; the defaults are a
    calibrated MEMS IMU's residual turn-on bias (our assumption), drawn once
    per run.

    Args:
        gyro_noise: white noise per sample (rad/s).
        gyro_bias: standard deviation of the constant bias (rad/s).
        accel_noise: white noise per sample (m/s^2).
        accel_bias: standard deviation of the constant bias (m/s^2).
    """
    gyro_noise: float = 0.005
    gyro_bias: float = 0.001
    accel_noise: float = 0.005
    accel_bias: float = 0.02


@dc.dataclass
class JointSensorsConfig:
    """The joint encoders (with `estimation.kind: estimator`).

    The MIT simulator reads joints exactly; the defaults are our
    assumptions for a real drive: an encoder of 14 bits per rotor turn
    (seen through the gear ratio: 6.4e-5 rad at abad and hip, 4.1e-5 rad at
    the knee) and rate noise from differentiating it.

    Args:
        encoder_bits: rotor encoder resolution in bits per turn (0: no
            quantization).
        position_noise: white noise on the angles (rad).
        velocity_noise: white noise on the rates (rad/s).
    """
    encoder_bits: int = 14
    position_noise: float = 0.0
    velocity_noise: float = 0.05


@dc.dataclass
class BallSensorConfig:
    """The ball tracker (motion capture), with `estimation.kind: estimator`.

    Defaults at the level of a typical optical motion-capture system
    tracking a large marker set: 100 frames/s, 1 mm and 5 mrad of noise,
    10 ms from capture to delivery.

    Args:
        rate: frames per second (Hz).
        position_noise: white noise on the centre (m, per axis).
        orientation_noise: white noise on the orientation (rad, per axis).
        latency: time from capture to delivery (s).
    """
    rate: float = 100.0
    position_noise: float = 0.001
    orientation_noise: float = 0.005
    latency: float = 0.01


@dc.dataclass
class SensorsConfig:
    """What the estimator reads.  Unused with `estimation.kind:
    true_state`, where the controller reads the plant.

    Args:
        imu, joints, ball: see their classes.
    """
    imu: ImuConfig = dc.field(default_factory=ImuConfig)
    joints: JointSensorsConfig = dc.field(default_factory=JointSensorsConfig)
    ball: BallSensorConfig = dc.field(default_factory=BallSensorConfig)


@dc.dataclass
class EstimationConfig:
    """What the controller's robot_state / ball_state inputs carry.

    Args:
        kind: true_state (the plant's state, as in the paper) or estimator
            (sensors + the state estimator, drake_ballbot/estimation/).
        moving_support: the trunk filter takes the stance feet as carried
            by the ball's rolling surface (false: fixed feet, MIT's flat-
            ground assumption; for comparison).
        tilt_gain: how fast the accelerometer corrects roll and pitch (1/s).
        gyro_bias_gain: how fast it estimates the gyro's bias (1/s^2).
        ball_process_noise: the ball filter's acceleration noise, square
            root of its spectral density (m/s^2/sqrt(Hz)).
    """
    kind: str = "true_state"
    moving_support: bool = True
    tilt_gain: float = 0.5
    gyro_bias_gain: float = 0.05
    ball_process_noise: float = 2.0


@dc.dataclass
class ActuatorsConfig:
    """Between the controller's command and the plant.

    Args:
        latency: time from the controller's command (feed-forward torques
            and joint targets) to the joints (s); a multiple of
            plant.time_step.
        torque_speed_limit: limit each joint's torque by the Mini Cheetah
            motor's torque-speed curve (battery voltage, K_T 0.05, winding
            0.173 ohm, gear ratios 6 / 6 / 9.33; drake_ballbot/actuators.py).
            The joint PD then runs in that motor model instead of the plant.
        battery_voltage: V_max of the torque-speed curve (V).
    """
    latency: float = 0.0
    torque_speed_limit: bool = False
    battery_voltage: float = 24.0


@dc.dataclass
class FaultsConfig:
    """Faults injected at random (reproducible from `seed`) or at a time.

    Args:
        mpc_failure_rate: fraction of MPC solves made to fail (the MPC's
            fallback, the previous plan shifted, is used instead).
        sensor_dropout_rate: fraction of ball-tracker frames lost.
        nan_time: from this time the controller's robot_state input has a
            NaN; the run ends with fall_reason "non-finite state" (s; null:
            never).
    """
    mpc_failure_rate: float = 0.0
    sensor_dropout_rate: float = 0.0
    nan_time: Optional[float] = None


@dc.dataclass
class Scenario:
    """One closed-loop experiment.

    Args:
        description: one line shown by `ballbot list`.
        duration: simulated time (s).
        ball: the ball; absent (null) means flat ground.
        ground, plant, initial, controller, reference, fall, metrics,
            output: see their classes.
        disturbances: a list of pushes.
        seed: seeds every random draw of the run (sensor noise and biases,
            tracker dropouts, MPC failures); the same scenario and seed
            give the same run.
        sensors, estimation, actuators, faults: see their classes.
    """
    description: str = ""
    duration: float = 10.0
    ball: Optional[BallConfig] = None
    ground: GroundConfig = dc.field(default_factory=GroundConfig)
    plant: PlantConfig = dc.field(default_factory=PlantConfig)
    initial: InitialConfig = dc.field(default_factory=InitialConfig)
    controller: ControllerConfig = dc.field(default_factory=ControllerConfig)
    reference: ReferenceConfig = dc.field(default_factory=ReferenceConfig)
    disturbances: list[Push] = dc.field(default_factory=list)
    fall: FallConfig = dc.field(default_factory=FallConfig)
    metrics: MetricsConfig = dc.field(default_factory=MetricsConfig)
    output: OutputConfig = dc.field(default_factory=OutputConfig)
    seed: int = 0
    sensors: SensorsConfig = dc.field(default_factory=SensorsConfig)
    estimation: EstimationConfig = dc.field(default_factory=EstimationConfig)
    actuators: ActuatorsConfig = dc.field(default_factory=ActuatorsConfig)
    faults: FaultsConfig = dc.field(default_factory=FaultsConfig)
    # Filled by load_scenario, not read from YAML.
    name: str = ""
    source_dir: str = ""


_NOT_FROM_YAML = ("name", "source_dir")


# --------------------------------------------------------------------------
# Loading.


def load_scenario(path, overrides=()):
    """Loads a scenario file and applies dotted `KEY=VALUE` overrides."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"{path}: no such scenario file")
    try:
        data = _parse_yaml(path.read_text())
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark else ""
        raise ScenarioError(f"{path}: not valid YAML{where}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ScenarioError(f"{path}: cannot be read ({e})") from None
    if data is None:  # an empty file: all defaults
        data = {}
    if not isinstance(data, dict):
        raise ScenarioError(f"{path}: the top level must be a mapping of keys")
    had_ball = data.get("ball") is not None
    for override in overrides:
        _apply_override(data, override, path)
    _follow_support_change(data, had_ball, overrides)
    return scenario_from_data(data, origin=str(path), name=path.stem,
                              source_dir=str(path.parent.resolve()))


def _follow_support_change(data, had_ball, overrides):
    """When --set adds the ball to a flat scenario (or removes it) without
    also setting reference.kind, the reference follows: a flat velocity
    command becomes `hold`, a ball path becomes a velocity command."""
    if any(o.split("=", 1)[0].strip() == "reference.kind" for o in overrides):
        return
    has_ball = data.get("ball") is not None
    reference = data.get("reference")
    if has_ball == had_ball or not isinstance(reference, dict):
        return
    kind = reference.get("kind")
    if has_ball and kind in FLAT_REFERENCES:
        reference["kind"] = "hold"
    elif not has_ball and kind in BALL_REFERENCES:
        reference["kind"] = "velocity"


# The baseline's own gains (README "The baseline's own gains"): the defaults
# of these keys when controller.kind is baseline on the ball, found by
# examples/baseline_search.py on the ball.  A value the scenario sets wins.
# Flat ground keeps the plain defaults: the flat-ground stack (also
# controller.kind baseline) was tuned with them, and the ball's swing gain
# and gait cycle slow a flat bound at 0.5 m/s to 0.2 m/s.
BASELINE_DEFAULTS = {
    "reference.gains.kp_velocity": 3.14,
    "reference.gains.kd_velocity": 2.52,
    "reference.gains.kp_path": 0.726,
    "controller.swing.velocity_gain": 0.0548,
    "controller.wbic.floating_base_weight": 2.30,
    "controller.gait_cycle": 0.259,
    # Searched with a constant relative damping; the rocking schedule came
    # later and is not part of the baseline's search.
    "reference.kd_velocity_schedule": "constant",
}


def with_baseline_defaults(data):
    """`data` with BASELINE_DEFAULTS filled in where a baseline scenario on
    the ball leaves those keys unset."""
    controller = data.get("controller")
    if (data.get("ball") is None or not isinstance(controller, dict)
            or controller.get("kind") != "baseline"):
        return data
    data = copy.deepcopy(data)
    for key, value in BASELINE_DEFAULTS.items():
        node = data
        *sections, leaf = key.split(".")
        for section in sections:
            node = node.setdefault(section, {})
            if not isinstance(node, dict):
                break
        else:
            node.setdefault(leaf, value)
    return data


def scenario_from_data(data, *, origin="<data>", name="", source_dir="."):
    """Builds and validates a Scenario from a plain dict (parsed YAML)."""
    _check_tree(data, Scenario, "", origin)
    data = with_baseline_defaults(data)
    scenario = yaml_load_typed(schema=Scenario, data=yaml.safe_dump(data))
    scenario.name = name
    scenario.source_dir = source_dir
    if not scenario.reference.kind:
        scenario.reference.kind = "velocity" if scenario.ball is None else (
            "hold")
    validate(scenario, origin)
    return scenario


def dump_scenario(scenario):
    """YAML text of a scenario; `scenario_from_data` of it round-trips."""
    text = yaml_dump_typed(scenario)
    data = yaml.safe_load(text)
    for key in _NOT_FROM_YAML:
        data.pop(key, None)
    return yaml.safe_dump(data, sort_keys=False)


def _apply_override(data, override, path):
    key, sep, text = override.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ScenarioError(
            f"{path}: --set {override!r}: expected KEY=VALUE, e.g. "
            "ball.mass=0.5")
    try:
        value = _parse_yaml(text) if text.strip() else ""
    except yaml.YAMLError:
        raise ScenarioError(
            f"{path}: --set {key}: {text!r} is not a YAML value") from None
    node, schema = data, Scenario
    parts = key.split(".")
    for depth, part in enumerate(parts[:-1]):
        if isinstance(node, list):
            child = node[_list_index(node, parts, depth, path, key)]
        else:
            child = node.get(part)
            if child is None:
                child = _missing_section(schema, part)
                node[part] = child
        if not isinstance(child, (dict, list)):
            raise ScenarioError(
                f"{path}: --set {key}: {'.'.join(parts[:depth + 1])} is not "
                "a section")
        node, schema = child, _member_schema(schema, part)
    if isinstance(node, list):
        node[_list_index(node, parts, len(parts) - 1, path, key)] = value
    else:
        node[parts[-1]] = value


def _list_index(items, parts, depth, path, key):
    """The index that parts[depth] names in `items`, the list at
    parts[:depth] (`initial.robot_offset.0`), or a one-line error."""
    where = ".".join(parts[:depth])
    if not parts[depth].isdigit():
        raise ScenarioError(
            f"{path}: --set {key}: {where} is a list; address an element by "
            f"its index, e.g. {where}.0")
    index = int(parts[depth])
    if index >= len(items):
        raise ScenarioError(
            f"{path}: --set {key}: {where} has {len(items)} elements "
            f"(indices 0 to {len(items) - 1})" if items else
            f"{path}: --set {key}: {where} is an empty list")
    return index


def _missing_section(schema, part):
    """What a key absent from the file starts as before an override goes
    into it: the schema's default for a list (so that one element of
    `initial.robot_offset` can be set alone), else an empty mapping."""
    if dc.is_dataclass(schema) and part in _schema_fields(schema):
        default = getattr(schema(), part)
        if isinstance(default, list):
            return default
    return {}


def _member_schema(schema, part):
    """The schema type of `part` inside `schema` (a dataclass, or a list
    type whose elements `part` indexes); None where the schema says
    nothing (an unknown key is reported later by _check_tree)."""
    if schema is None:
        return None
    if typing.get_origin(schema) is list:
        return typing.get_args(schema)[0]
    if not dc.is_dataclass(schema) or part not in _schema_fields(schema):
        return None
    kind = _field_type(schema, part)
    if typing.get_origin(kind) in (typing.Union, types.UnionType):
        kind = [a for a in typing.get_args(kind) if a is not type(None)][0]
    return kind


def _schema_fields(schema):
    return {f.name: f for f in dc.fields(schema) if f.name not in
            _NOT_FROM_YAML}


def _check_tree(data, schema, prefix, origin):
    """Checks keys and types against the dataclass schema, naming the key."""
    if not isinstance(data, dict):
        raise ScenarioError(
            f"{origin}: {prefix.rstrip('.') or 'scenario'} must be a mapping "
            f"with keys {', '.join(_schema_fields(schema))}")
    fields = _schema_fields(schema)
    for key, value in data.items():
        if key not in fields:
            raise ScenarioError(
                f"{origin}: unknown key '{prefix}{key}' (allowed: "
                f"{', '.join(fields)})")
        _check_value(value, _field_type(schema, key), prefix + key, origin)


def _field_type(schema, key):
    return typing.get_type_hints(schema)[key]


def _check_value(value, kind, key, origin):
    origin_kind = typing.get_origin(kind)
    if origin_kind in (typing.Union, types.UnionType):
        inner = [a for a in typing.get_args(kind) if a is not type(None)][0]
        if value is None:
            return
        return _check_value(value, inner, key, origin)
    if dc.is_dataclass(kind):
        return _check_tree(value, kind, key + ".", origin)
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
    _validate_initial_stance(s, origin)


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
    e = s.estimation
    _one_of(e.kind, ESTIMATION_KINDS, origin, "estimation.kind")
    _non_negative(e.tilt_gain, origin, "estimation.tilt_gain")
    _non_negative(e.gyro_bias_gain, origin, "estimation.gyro_bias_gain")
    _positive(e.ball_process_noise, origin, "estimation.ball_process_noise")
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


def _validate_initial_stance(s, origin):
    """The starting stance must exist: feet on the ball, legs in reach."""
    from drake_ballbot.scene import nominal_stance
    try:
        nominal_stance(s)
    except ValueError as e:
        raise ScenarioError(
            f"{origin}: initial.robot_offset = {s.initial.robot_offset} "
            f"(initial.stance_height {s.initial.stance_height}): no starting "
            f"stance: {e}") from None


def _validate_controller(c, origin):
    _one_of(c.kind, CONTROLLER_KINDS, origin, "controller.kind")
    _one_of(c.gait, GAITS, origin, "controller.gait")
    _positive(c.gait_cycle, origin, "controller.gait_cycle")
    _non_negative(c.gait_start, origin, "controller.gait_start")
    for i, part in enumerate(c.ablate):
        _one_of(part, ABLATIONS, origin, f"controller.ablate[{i}]")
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
    _non_negative(m.force_reference_weight, origin,
                  "controller.mpc.force_reference_weight")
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
        from drake_ballbot.control.paths import read_waypoints
        try:
            read_waypoints(path)
        except ValueError as e:
            raise ScenarioError(f"{origin}: reference.waypoints_file = "
                                f"{r.waypoints_file!r}: {e}") from None


def waypoints_path(scenario):
    """The waypoints CSV, resolved against the scenario file's folder."""
    path = Path(scenario.reference.waypoints_file)
    if not path.is_absolute():
        path = Path(scenario.source_dir) / path
    return path
