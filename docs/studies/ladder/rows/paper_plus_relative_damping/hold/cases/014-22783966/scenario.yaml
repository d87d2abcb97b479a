# The scenario as it ran (ball_hold), every key its kinds use written out:
# `ballbot run THIS_FOLDER/scenario.yaml --output DIR` reruns it, bit for bit
# on the same versions (run.json beside it says which ran it, and how).
# Keys that the chosen kinds (ball.kind, reference.kind, estimation.kind,
# controller.kind) do not use are left out.
# A value marked "default for ..." or "the baseline's default ..." came
# from a rule of with_kind_defaults (drake_ballbot/scenario/controller.py)
# that picks defaults by the ball's kind and radius and the controller's
# kind.  Written here it is set explicitly: a rerun with an edited
# ball.radius, ball.kind or controller.kind does NOT apply the rule
# again.  Delete a marked line to get the rule's value for the edited
# scenario.
name: ball_hold
description: Proposed controller trots on the ball (R = 1 m, 2 kg, mu = 0.9) and holds it in place
duration: 10.0  # simulated seconds, as run (--duration included)
ball:
  kind: rigid
  radius: 0.9411061940996682
  mass: 1.4515744912635324
  friction: 0.9578863448784694
  shell: false
  hydroelastic_modulus: 10000000.0
  resolution_hint: 0.0
  dissipation: 5.0
  initial_position: [0.0, 0.0]
ground:
  friction: 0.8
plant:
  time_step: 0.001
  discrete_contact_approximation: lagged
  feet_contact: point
  foot_stiffness: 30000.0
  foot_dissipation: 10.0
  foot_hydroelastic_modulus: 5000000.0
initial:
  robot_offset: [-0.007728309305456274, 0.00895020620840481]
  yaw: 0.0
  stance_height: 0.28
controller:
  kind: paper
  gait: trot
  gait_cycle: 0.2620210881777166  # default from with_kind_defaults (scenario/controller.py)
  gait_start: 0.1
  moving_support: null
  ablate: []
  add: [relative_damping]
  ball_model: loaded
  mpc:
    period: 0.026
    horizon: 10
    mu: 0.4
    f_max: 120.0
    mass: 9.0
    inertia: [0.07, 0.26, 0.242]
    state_weights: [0.25, 0.25, 10.0, 2.0, 2.0, 50.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.1]
    force_weight: 4.0e-05
    horizontal_force_weight: 0.001
    torque_weight: 0.0095
    eps_abs: 0.0001
    eps_rel: 0.0001
    max_iter: 400
  swing:
    height: 0.06
    velocity_gain: 0.08972761008108196  # default from with_kind_defaults (scenario/controller.py)
    max_offset: 0.3
  wbic:
    period: 0.002
    kp_orientation: [100.0, 100.0, 100.0]
    kd_orientation: [10.0, 10.0, 10.0]
    kp_position: [100.0, 100.0, 100.0]
    kd_position: [10.0, 10.0, 10.0]
    kp_foot: [500.0, 500.0, 500.0]
    kd_foot: [10.0, 10.0, 10.0]
    joint_kp: [3.0, 3.0, 3.0]
    joint_kd: [1.0, 0.2, 0.2]
    floating_base_weight: 0.3903330474929677  # default from with_kind_defaults (scenario/controller.py)
    reaction_force_weight: 1.0
    f_max: 1500.0
    stance_damping: 7.0
    ball_contact: auto
    planned_min_effective_mass: 2.0
  foot_placement:
    enabled: true
    robot_torque_weight: 0.1
    ball_torque_weight: 1.0
    displacement_weight: 100.0
    force_weight: 100.0
    max_displacement: 0.03
reference:
  kind: hold
  ramp_time: 1.0
  start_time: 1.0
  gains:
    kp_velocity: 2.784975063351575  # default from with_kind_defaults (scenario/controller.py)
    kd_velocity: 2.614018130078642  # default from with_kind_defaults (scenario/controller.py)
    kp_torque: 3.6
    kd_torque: 1.8
    kp_path: 0.3612640590141576  # default from with_kind_defaults (scenario/controller.py)
    kd_path: 0.0
    ki_path: 0.0
    max_pd_acceleration: 2.5
  kd_velocity_schedule: rocking
  lean: com
disturbances: []
fall:
  max_tilt: 0.7
  trunk_clearance: 0.005
  off_ball_time: 0.0
  check_period: 0.01
metrics:
  settle_time: 2.0
  force_mse_window: 10.0
output:
  log_period: 0.004
  replay_fps: 32.0
  replay: false
  plots: false
seed: 0  # every random draw of the run (noise, biases, faults)
estimation:
  kind: true_state
actuators:
  latency: 0.0
  torque_speed_limit: false
  battery_voltage: 24.0
faults:
  mpc_failure_rate: 0.0
  sensor_dropout_rate: 0.0
  nan_time: null
