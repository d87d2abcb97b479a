"""The simulated world, the robot's side: the plant and its scene, the ball
kinds and their physics (balls/), contact reporting, actuators, pushes,
patch friction, the command delay, and what the robot has to sense with
(sensors/).  Builds without the controller's side (control/,
estimation/)."""
