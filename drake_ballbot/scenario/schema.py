"""The schema: the whole experiment as one dataclass tree.

Every field is documented here; the scenario files in diagrams/ set what
differs from these defaults.  Units are SI throughout (m, kg, s, N, rad);
vectors are expressed in the world frame W unless a name says otherwise.
The controllers' parameters are in `scenario.controller`.
"""

import dataclasses as dc
import typing
from typing import Optional

from drake_ballbot.core.errors import ScenarioError  # noqa: F401 (API)
from drake_ballbot.scenario.controller import ControllerConfig

FLAT_REFERENCES = ("velocity",)
BALL_REFERENCES = ("hold", "line", "sinusoid", "circle", "turn", "ramp",
                   "waypoints")
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap")
FEET_CONTACT_MODES = ("point", "hydroelastic")
PUSH_BODIES = ("trunk", "ball")
ESTIMATION_KINDS = ("true_state", "estimator")
TILT_REFERENCES = ("gravity", "motion")
# estimation.use_truth's parts (estimation/truth_mixer.py).
ROBOT_TRUTH_PARTS = ("orientation", "angular_velocity", "trunk_position",
                     "trunk_velocity")
BALL_TRUTH_PARTS = ("ball_position", "ball_velocity", "ball_angular_velocity")
KD_VELOCITY_SCHEDULES = ("rocking", "constant")
LEAN_MODES = ("com", "trunk")
BALL_KINDS = ("rigid", "inflated", "deformable")


@dc.dataclass
class BallConfig:
    """The ball: a free rigid body, its contact by `kind`.

    Args:
        kind: rigid (compliant hydroelastic, stiff: hydroelastic_modulus,
            resolution_hint, dissipation) or inflated (an air-filled thin
            shell of gauge `pressure`: point contact whose stiffness and
            dissipation follow from pressure, radius and damping_ratio,
            drake_ballbot/world/balls/inflated.py, docs/model.md "The inflated
            ball") or deformable (a solid FEM sphere, Drake's DeformableModel:
            youngs_modulus, poissons_ratio, resolution_hint;
            drake_ballbot/world/balls/deformable.py, docs/model.md "The FEM
            ball").
        radius: sphere radius R (m); half the diameter.
        mass: ball mass (kg).
        friction: Coulomb friction of the ball surface.  The feet are given
            the same coefficient on a ball scene, so foot-ball contact has
            exactly this friction; ball-ground contact combines it with
            `ground.friction` (Drake's rule 2ab/(a+b)).
        shell: a thin shell (I = 2/3 m R^2) instead of a solid ball
            (I = 2/5 m R^2).
        hydroelastic_modulus: compliant hydroelastic modulus of the ball (Pa).
        resolution_hint: tessellation size of the ball's pressure field mesh
            (m); 0 means 0.1 R.  deformable: the FEM mesh's (Drake's
            sphere mesher); 0 means 0.5 R (129 vertices, the finest
            allowed).
        dissipation: Hunt-Crossley dissipation (s/m) of the ball's contacts.
        initial_position: [x, y] of the ball centre at the start (m).
        pressure: inflated: the gauge pressure inside (Pa).
        damping_ratio: inflated: the damping ratio of each contact pair's
            load on its stiffness (0.2: a bounce keeps about half its
            speed, our assumption for a vinyl wall).
        youngs_modulus: deformable: Young's modulus E of the solid (Pa);
            0 means the E whose Hertz sag under the robot and the ball
            equals the inflated ball's ground sag at `pressure`.
        poissons_ratio: deformable: Poisson's ratio nu of the solid.
        spin_friction: inflated: the ground patch's friction torque
            against the ball's spin about the vertical, which its point
            contact lacks (drake_ballbot/world/patch_friction.py); false leaves
            the spin free.
    """
    kind: str = "rigid"
    radius: float = 1.0
    mass: float = 2.0
    friction: float = 0.9
    shell: bool = False
    hydroelastic_modulus: float = 1e7
    resolution_hint: float = 0.0
    dissipation: float = 5.0
    initial_position: list[float] = dc.field(
        default_factory=lambda: [0.0, 0.0])
    pressure: float = 0.0
    damping_ratio: float = 0.2
    youngs_modulus: float = 0.0
    poissons_ratio: float = 0.45
    spin_friction: bool = True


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
class BallPdGains:
    """Gains of the ball-tracking terms (docs/design.md, "The torque
    reference the path needs").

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
        ki_path: feedback of the position error's integral, taken in the
            path's frame (along and across its heading, so that a bias
            that turns with the robot, as on a circle, is integrated as
            the constant it is there), into the same velocity (1/s^2;
            its part bounded at 0.1 m/s).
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
    ki_path: float = 0.0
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
            damped harder and a heavy one less (docs/design.md, "The rocking
            mode"); constant uses kd_velocity on every ball.  Both
            are the same on the paper's ball.
        lean: how the robot makes the lean the ball's acceleration needs
            (its centre of mass `lean` ahead of the ball's ground point,
            control/reference/ball_reference.py): com slides the level trunk
            over its feet; trunk tilts the trunk's vertical axis onto the line
            from the feet to that centre of mass (pitch, roll with
            tan = lean / h, h the centre of mass's height above the feet)
            and puts the feet under the hips along that axis.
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
    lean: str = "com"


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

    On the deformable ball the tracker fits the pose to `markers` surface
    vertices of the FEM mesh, each seen with `marker_noise`
    (world/sensors/marker_sensor.py); position_noise and orientation_noise
    are the rigid and inflated balls' (the pose is read from their state).

    Args:
        rate: frames per second (Hz).
        position_noise: white noise on the centre (m, per axis).
        orientation_noise: white noise on the orientation (rad, per axis).
        latency: time from capture to delivery (s).
        markers: markers on the deformable ball (4 to 18: the coarsest
            FEM mesh has 18 surface vertices), spread by farthest-point
            sampling (world/sensors/markers.py).
        marker_noise: white noise on each marker's position (m, per axis).
    """
    rate: float = 100.0
    position_noise: float = 0.001
    orientation_noise: float = 0.005
    latency: float = 0.01
    markers: int = 10
    marker_noise: float = 0.001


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
        tilt_reference: what the accelerometer's reading is taken to show
            for tilt: gravity (the trunk at rest, readings far from 1 g
            skipped) or motion (gravity plus the trunk filter's
            acceleration; a soft ball's default, SOFT_BALL_DEFAULTS).
        gyro_bias_gain: how fast it estimates the gyro's bias (1/s^2).
        ball_process_noise: the ball filter's acceleration noise, square
            root of its spectral density (m/s^2/sqrt(Hz)).
        use_truth: parts of the estimate the controller takes from the
            plant instead (a diagnosis: which estimate breaks a run;
            estimation/truth_mixer.py): any of orientation,
            angular_velocity, trunk_position, trunk_velocity,
            ball_position, ball_velocity, ball_angular_velocity.  The
            logs and the summary's estimation errors stay the
            estimator's.
    """
    kind: str = "true_state"
    moving_support: bool = True
    tilt_gain: float = 0.5
    tilt_reference: str = "gravity"
    gyro_bias_gain: float = 0.05
    ball_process_noise: float = 2.0
    use_truth: list[str] = dc.field(default_factory=list)


@dc.dataclass
class ActuatorsConfig:
    """Between the controller's command and the plant.

    Args:
        latency: time from the controller's command (feed-forward torques
            and joint targets) to the joints (s); a multiple of
            plant.time_step.
        torque_speed_limit: limit each joint's torque by the Mini Cheetah
            motor's torque-speed curve (battery voltage, K_T 0.05, winding
            0.173 ohm, gear ratios 6 / 6 / 9.33;
            drake_ballbot/world/actuators.py). The joint PD then runs in that
            motor model instead of the plant.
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
        name: the run's name: summary.json's `scenario` and the default
            output folder runs/<name>; empty means the file's name without
            .yaml (a run folder's scenario.yaml sets the original's).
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
    name: str = ""
    # Filled by load_scenario, not read from YAML: the scenario file's
    # folder (waypoints files are relative to it), and {dotted key: the
    # rule that gave its value} for the keys with_kind_defaults filled in
    # (scenario/writing.py says so beside them).
    source_dir: str = ""
    rule_defaults: dict[str, str] = dc.field(default_factory=dict)


# Filled by load_scenario, not read from YAML.
NOT_FROM_YAML = ("source_dir", "rule_defaults")


def schema_fields(schema):
    """{name: field} of a schema dataclass, as YAML may set them."""
    return {f.name: f for f in dc.fields(schema) if f.name not in
            NOT_FROM_YAML}


def field_type(schema, key):
    """The annotated type of field `key` of a schema dataclass."""
    return typing.get_type_hints(schema)[key]
